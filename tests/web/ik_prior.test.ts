import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { chain_fk, chain_state, effector_positions } from '../../web/src/ik/chain';
import { cholesky_factor } from '../../web/src/ik/linalg';
import { read_ik_prior } from '../../web/src/ik/prior';
import { chain, cluster_factors, gauss, load_prior, sample_pose } from './ik_setup';
import { rng } from '../../web/src/math/random';
import { readJson, repo } from './fixtures';

interface GoldenCase {
	prior: string;
	mask: number;
	target: number[];
	mean: number[];
	weights: number[];
	covariance?: number[][];
	theta?: number[];
	log_density?: number;
}

const golden = readJson('tests/fixtures/ik_gp_golden.json') as { cases: GoldenCase[] };
const priors = { 'gp-10': load_prior('gp-10'), 'gp-100': load_prior('gp-100') };

const maxDiff = (a: ArrayLike<number>, b: ArrayLike<number>): number => {
	expect(a.length).toBe(b.length);
	let worst = 0;
	for (let i = 0; i < a.length; i++) worst = Math.max(worst, Math.abs(a[i] - b[i]));
	return worst;
};

describe('GP prior parity with training/ik/prior.py (tests/fixtures/ik_gp_golden.json)', () => {
	it('covers both priors, several pinned subsets and targets', () => {
		expect(new Set(golden.cases.map((c) => c.prior))).toEqual(new Set(['gp-10', 'gp-100']));
		expect(new Set(golden.cases.map((c) => c.mask)).size).toBeGreaterThanOrEqual(5);
	});

	it.each(golden.cases.map((c, i) => [`${c.prior} mask ${c.mask.toString(2).padStart(5, '0')} #${i}`, c] as const))(
		'%s: μ*, w̃ to ≤ 1e-6',
		(_, c) => {
			const prior = priors[c.prior as keyof typeof priors];
			const mean = new Float64Array(60),
				weights = new Float64Array(prior.clusters);
			prior.predict(c.target, c.mask, mean, weights);
			expect(maxDiff(mean, c.mean)).toBeLessThanOrEqual(1e-6);
			expect(maxDiff(weights, c.weights)).toBeLessThanOrEqual(1e-6);
			if (c.covariance) {
				const cov = prior.covariance(weights, new Float64Array(3600));
				expect(maxDiff(cov, c.covariance.flat())).toBeLessThanOrEqual(1e-6);
				expect(Math.abs(prior.log_density(c.theta!, mean, cov) - c.log_density!)).toBeLessThanOrEqual(1e-6);
			}
		},
	);
});

describe('Σ* is symmetric positive definite', () => {
	it.each(Object.entries(priors))(
		'%s: over 10,000 random targets and pinned subsets',
		(_, prior) => {
			const random = rng(prior.clusters),
				state = chain_state(chain),
				factors = cluster_factors(prior);
			const mean = new Float64Array(60),
				weights = new Float64Array(prior.clusters);
			const cov = new Float64Array(3600),
				work = new Float64Array(3600),
				target = new Float64Array(15);
			let minPivot = Infinity,
				asymmetric = 0,
				notSpd = 0,
				badWeights = 0,
				nonFinite = 0;
			for (let trial = 0; trial < 10000; trial++) {
				const mask = 1 + Math.floor(random() * 31);
				const kind = trial % 4;
				if (kind < 2) {
					// reachable: FK of a training-like pose, maybe moved a little
					chain_fk(chain, state, [1, 0, 0, 0], [0, 0, 0], sample_pose(prior, factors, random, 1.5));
					effector_positions(chain, state, target);
					if (kind === 1) for (let r = 0; r < 15; r++) target[r] += 10 * gauss(random);
				} else {
					// anywhere, up to far outside the data (k* underflows there)
					const spread = kind === 2 ? 100 : 1e4;
					for (let r = 0; r < 15; r++) target[r] = spread * gauss(random);
				}
				prior.predict(target, mask, mean, weights);
				prior.covariance(weights, cov);
				// plain counters, not expect() per entry: 10,000 × 1,770 assertions would take minutes
				for (let a = 0; a < 60; a++) for (let b = 0; b < a; b++) if (cov[a * 60 + b] !== cov[b * 60 + a]) asymmetric++;
				work.set(cov);
				if (!cholesky_factor(work, 60)) notSpd++;
				else for (let a = 0; a < 60; a++) minPivot = Math.min(minPivot, work[a * 61]);
				let sum = 0;
				for (let j = 0; j < prior.clusters; j++) {
					if (!(weights[j] >= 0)) badWeights++;
					sum += weights[j];
				}
				if (!(Math.abs(sum - 1) < 1e-12)) badWeights++;
				for (let a = 0; a < 60; a++) if (!Number.isFinite(mean[a])) nonFinite++;
			}
			expect({ asymmetric, notSpd, badWeights, nonFinite }).toEqual({
				asymmetric: 0,
				notSpd: 0,
				badWeights: 0,
				nonFinite: 0,
			});
			// Σ* ⪰ εI with ε = 1e-4: every Cholesky pivot is at least √ε (up to float32 storage)
			expect(minPivot).toBeGreaterThan(0.99e-2);
		},
		120_000,
	);
});

describe('prior tables are validated', () => {
	const header = readJson('public/ik/gp-10.json') as Record<string, unknown>;
	const bytes = readFileSync(repo('public/ik/gp-10.bin'));
	const bin = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);

	it('names the bad field', () => {
		expect(() => read_ik_prior({ ...header, format: 'x' }, bin, 'gp-10.json')).toThrow(/field "format"/);
		expect(() => read_ik_prior({ ...header, effectors: ['Head'] }, bin, 'gp-10.json')).toThrow(/field "effectors"/);
		expect(() => read_ik_prior(header, bin.slice(0, 1000), 'gp-10.json')).toThrow(/field "bytes"/);
		const tables = (header.tables as Record<string, unknown>[]).map((t) =>
			t.name === 'means' ? { ...t, shape: [10, 59] } : t,
		);
		expect(() => read_ik_prior({ ...header, tables }, bin, 'gp-10.json')).toThrow(/tables\[2\]\.shape/);
	});

	it('rejects non-finite table values', () => {
		const broken = bin.slice(0);
		const means = (header.tables as { name: string; offset: number }[]).find((t) => t.name === 'means')!;
		new DataView(broken).setFloat64(means.offset, Number.NaN, true);
		expect(() => read_ik_prior(header, broken, 'gp-10.json')).toThrow(/non-finite/);
	});
});
