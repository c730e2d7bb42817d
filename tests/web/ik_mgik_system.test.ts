/**
 * The restructured MGIK iteration (web/src/ik/mgik.ts) against eq. 5.15 solved directly:
 * Σ*'s rows L from the repacked tables equal the full Σ* bit for bit, and one MGIK step,
 * assembled in the m-sized system (m = 3 × pinned) from those rows, equals the 60 × 60
 * normal equations of eq. 5.14 to 1e-9 on random poses, roots, targets and pinned subsets.
 */
import { describe, expect, it } from 'vitest';
import {
	chain_axes,
	chain_fk,
	chain_state,
	effector_jacobian,
	effector_positions,
	EFFECTOR_COUNT,
	FULL_MASK,
	to_hips_frame,
} from '../../web/src/ik/chain';
import { MGIK_DEFAULTS, MGIKSolver } from '../../web/src/ik/mgik';
import type { GPPrior } from '../../web/src/ik/prior';
import { rng } from '../../web/src/math/random';
import { chain, cluster_factors, gauss, load_prior, random_rotation, sample_pose } from './ik_setup';

const priors: [string, GPPrior][] = [
	['gp-10', load_prior('gp-10')],
	['gp-100', load_prior('gp-100')],
];
const n = chain.dim;

/** x = A⁻¹ b for a dense n × n A (row-major), Gaussian elimination with partial pivoting. */
function dense_solve(a: Float64Array, b: Float64Array, size: number): Float64Array {
	const m = Float64Array.from(a),
		x = Float64Array.from(b);
	for (let c = 0; c < size; c++) {
		let p = c;
		for (let r = c + 1; r < size; r++) if (Math.abs(m[r * size + c]) > Math.abs(m[p * size + c])) p = r;
		for (let k = 0; k < size; k++) [m[c * size + k], m[p * size + k]] = [m[p * size + k], m[c * size + k]];
		[x[c], x[p]] = [x[p], x[c]];
		for (let r = c + 1; r < size; r++) {
			const f = m[r * size + c] / m[c * size + c];
			for (let k = c; k < size; k++) m[r * size + k] -= f * m[c * size + k];
			x[r] -= f * x[c];
		}
	}
	for (let r = size - 1; r >= 0; r--) {
		let s = x[r];
		for (let k = r + 1; k < size; k++) s -= m[r * size + k] * x[k];
		x[r] = s / m[r * size + r];
	}
	return x;
}

describe('Σ*[L, :] from the repacked tables', () => {
	it.each(priors)(
		'%s: equals the full Σ* entry for entry, bit for bit, for every pinned subset',
		(_, prior) => {
			const random = rng(prior.clusters + 7),
				solver = new MGIKSolver(chain, prior);
			const mean = new Float64Array(n),
				weights = new Float64Array(prior.clusters),
				full = new Float64Array(n * n),
				rows = new Float64Array(n * n);
			const target = new Float64Array(15),
				state = chain_state(chain),
				factors = cluster_factors(prior);
			let compared = 0,
				differing = 0;
			for (let mask = 1; mask <= FULL_MASK; mask++) {
				chain_fk(chain, state, [1, 0, 0, 0], [0, 0, 0], sample_pose(prior, factors, random));
				effector_positions(chain, state, target);
				prior.predict(target, mask, mean, weights);
				prior.covariance(weights, full);
				const { rows: layout } = solver.layout(mask);
				prior.covariance_rows(weights, layout, rows);
				for (let r = 0; r < layout.l; r++) {
					for (let s = 0; s < n; s++) {
						compared++;
						if (rows[r * n + s] !== full[layout.perm[r] * n + layout.perm[s]]) differing++;
					}
				}
			}
			expect(compared).toBeGreaterThan(31 * 15 * 60);
			expect(differing).toBe(0);
		},
		60_000,
	); // 31 subsets, each building α and the tables once
});

describe('one MGIK step in the m-sized system equals eq. 5.15 solved in all 60 coordinates', () => {
	it.each(priors)(
		'%s: random poses, roots, targets and pinned subsets, λ₁ = 0 and λ₁ > 0, to 1e-9 rad',
		(_, prior) => {
			const random = rng(prior.clusters + 11),
				state = chain_state(chain),
				factors = cluster_factors(prior);
			const jac = new Float64Array(15 * n),
				positions = new Float64Array(15),
				hips = new Float64Array(15),
				q = new Float64Array(4);
			const mean = new Float64Array(n),
				weights = new Float64Array(prior.clusters),
				sigma = new Float64Array(n * n),
				out = new Float64Array(n);
			let worst = 0,
				checked = 0;
			for (let trial = 0; trial < 60; trial++) {
				const mask = 1 + (trial % FULL_MASK),
					lambda1 = trial % 2 === 0 ? 0.0 : 0.5;
				const solver = new MGIKSolver(chain, prior, { lambda1, maxStepCm: 1e9, maxAngleStep: 1e9 });
				const theta = sample_pose(prior, factors, random),
					rootRotation = random_rotation(random),
					rootPosition = [gauss(random) * 100, 90, gauss(random) * 100];
				// targets a few cm from the start pose's effectors, so that one step makes progress
				const moved = Float64Array.from(theta, (v) => v + 0.05 * gauss(random));
				chain_fk(chain, state, rootRotation, rootPosition, moved);
				const targets = Float64Array.from(effector_positions(chain, state, new Float64Array(15)));
				const stats = solver.solve({ theta, rootRotation, rootPosition, targets, mask }, out, { maxIterations: 1 });
				if (stats.iterations !== 1) continue;
				// eq. 5.15 with its step damping in the prior's metric, multiplied through by Σ*/2:
				//   (Σ* JᵀJ + γ I) Δθ = Σ* Jᵀ Δe + (λ₂/2)(μ* − θ),   γ = λ₁ + λ₂/2,  λ₂ = scale · |Δe| + min
				chain_fk(chain, state, rootRotation, rootPosition, theta);
				effector_positions(chain, state, positions);
				chain_axes(chain, state, theta);
				jac.fill(0.0);
				effector_jacobian(chain, state, mask, jac);
				const de = new Float64Array(15);
				let norm2 = 0;
				for (let i = 0; i < EFFECTOR_COUNT; i++) {
					if (!((mask >> i) & 1)) continue;
					for (let c = 0; c < 3; c++) {
						de[3 * i + c] = targets[3 * i + c] - positions[3 * i + c];
						norm2 += de[3 * i + c] ** 2;
					}
				}
				const lambda2 = MGIK_DEFAULTS.lambda2Scale * Math.sqrt(norm2) + MGIK_DEFAULTS.lambda2Min,
					gamma = lambda1 + 0.5 * lambda2;
				to_hips_frame(rootRotation, rootPosition, targets, hips, q);
				prior.predict(hips, mask, mean, weights);
				prior.covariance(weights, sigma);
				const jtj = new Float64Array(n * n),
					jtde = new Float64Array(n);
				for (let a = 0; a < n; a++) {
					for (let u = 0; u < 15; u++) jtde[a] += jac[u * n + a] * de[u];
					for (let b = 0; b < n; b++) for (let u = 0; u < 15; u++) jtj[a * n + b] += jac[u * n + a] * jac[u * n + b];
				}
				const lhs = new Float64Array(n * n),
					rhs = new Float64Array(n);
				for (let a = 0; a < n; a++) {
					for (let b = 0; b < n; b++) {
						let s = 0;
						for (let c = 0; c < n; c++) s += sigma[a * n + c] * jtj[c * n + b];
						lhs[a * n + b] = s + (a === b ? gamma : 0);
					}
					let s = 0;
					for (let c = 0; c < n; c++) s += sigma[a * n + c] * jtde[c];
					rhs[a] = s + 0.5 * lambda2 * (mean[a] - theta[a]);
				}
				const step = dense_solve(lhs, rhs, n);
				for (let a = 0; a < n; a++) worst = Math.max(worst, Math.abs(out[a] - theta[a] - step[a]));
				checked++;
			}
			expect(checked).toBeGreaterThan(50);
			expect(worst).toBeLessThanOrEqual(1e-9);
		},
		60_000,
	);

	it('the m-sized system is what each iteration factors: 3 rows per pinned effector', () => {
		const solver = new MGIKSolver(chain, priors[0][1]);
		for (let mask = 1; mask <= FULL_MASK; mask++) {
			const { reach, rows } = solver.layout(mask);
			let pinned = 0;
			for (let i = 0; i < EFFECTOR_COUNT; i++) pinned += (mask >> i) & 1;
			expect(reach.length).toBe(pinned);
			expect(reach[reach.length - 1]).toBe(rows.l);
		}
		expect(solver.layout(FULL_MASK).rows.l).toBe(39);
	});
});
