import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { archive_missing, unpack_clips } from '../../scripts/dataset_archive.mjs';
import { quat_inv, quat_log, quat_mul, quat_rotate } from '../../web/src/math/quat';
import { parse_bvh } from '../../web/src/skeleton/bvh';
import { bvh_to_local } from '../../web/src/skeleton/fk';
import { encode, ROOT_FEATURES } from '../../web/src/skeleton/pose';
import { readJson } from './fixtures';
import { CCDSolver } from '../../web/src/ik/ccd';
import { chain_fk, chain_state, effector_positions, FULL_MASK } from '../../web/src/ik/chain';
import { GPSolver } from '../../web/src/ik/gp';
import { JDLSSolver } from '../../web/src/ik/jdls';
import { MGIKSolver } from '../../web/src/ik/mgik';
import { IKInputError, type IKSolver, solve_pose } from '../../web/src/ik/solver';
import {
	chain,
	cluster_factors,
	dataset,
	gauss,
	load_prior,
	mean_theta,
	random_rotation,
	sample_pose,
} from './ik_setup';
import { rng } from '../../web/src/math/random';
import { property_check } from './ik_property';

const p10 = load_prior('gp-10'),
	p100 = load_prior('gp-100');
const golden_fk = readJson('tests/fixtures/fk_golden.json') as {
	validation_clips: { file: string; frames: number[] }[];
};
const golden_gp = readJson('tests/fixtures/ik_gp_golden.json') as {
	cases: { prior: string; mask: number; target: number[]; mean: number[] }[];
};
const names = dataset.spec.skeleton.names,
	H = dataset.spec.hips;
const idx = (name: string): number => names.indexOf(name);
const all = (): IKSolver[] => [
	new JDLSSolver(chain),
	new MGIKSolver(chain, p10),
	new MGIKSolver(chain, p100),
	new GPSolver(chain, p10),
	new CCDSolver(chain),
];
const finite = (a: ArrayLike<number>): boolean => Array.from(a).every(Number.isFinite);

function reachable(seed: number, trials: number) {
	const random = rng(seed),
		state = chain_state(chain),
		factors = cluster_factors(p100);
	return Array.from({ length: trials }, () => {
		const theta = sample_pose(p100, factors, random);
		const rootRotation = random_rotation(random),
			rootPosition = [gauss(random) * 100, 90, gauss(random) * 100];
		chain_fk(chain, state, rootRotation, rootPosition, theta);
		return {
			rootRotation,
			rootPosition,
			targets: effector_positions(chain, state, new Float64Array(15)),
			truth: theta,
		};
	});
}

describe('reachable targets', () => {
	const problems = reachable(21, 100);
	it.each([
		['JDLS', new JDLSSolver(chain)],
		['MGIK-10', new MGIKSolver(chain, p10)],
		['MGIK-100', new MGIKSolver(chain, p100)],
	] as const)(
		'%s reaches FK targets of 100 random training-like poses to ≤ 1 mm from the mean pose',
		(_, solver) => {
			const out = new Float64Array(60);
			let worst = 0,
				unconverged = 0;
			for (const [i, p] of problems.entries()) {
				// every pinned subset occurs; most trials pin all five
				const mask = i % 4 === 0 ? 1 + (i % 31) : FULL_MASK;
				const stats = solver.solve({ theta: mean_theta(), ...p, mask }, out, { maxIterations: 50 });
				worst = Math.max(worst, stats.targetErrorCm);
				if (!stats.converged) unconverged++;
			}
			expect(unconverged).toBe(0);
			expect(worst).toBeLessThanOrEqual(0.1);
		},
		60_000,
	); // every pinned subset's α and covariance tables are built on first use

	const missing = archive_missing();
	if (missing) console.log(`MGIK vs JDLS on real validation poses skipped: ${missing}`);
	it.skipIf(missing !== null)(
		'MGIK keeps the pose closer to the ground truth than JDLS (the point of the prior), on real poses the prior never saw',
		() => {
			// The truth: 18 frames of three validation clips (the priors are fitted to the training split) named in
			// tests/fixtures/fk_golden.json and read from the dataset archive now (its frames are never committed), each
			// posed under a random root; both solvers start from the training-mean pose.
			const { files, remove } = unpack_clips(golden_fk.validation_clips.map((c) => c.file));
			let truths: Float64Array[];
			try {
				truths = golden_fk.validation_clips.flatMap((c, i) => {
					const [poses] = encode(dataset.spec, ...bvh_to_local(parse_bvh(readFileSync(files[i], 'utf8'), c.file)));
					return c.frames.map((f) => poses.slice(f * dataset.spec.dim + ROOT_FEATURES, (f + 1) * dataset.spec.dim));
				});
			} finally {
				remove();
			}
			expect(truths).toHaveLength(18);
			const random = rng(5),
				state = chain_state(chain);
			const jdls = new JDLSSolver(chain),
				mgik = new MGIKSolver(chain, p100),
				a = new Float64Array(60),
				b = new Float64Array(60);
			let ej = 0,
				em = 0;
			for (const truth of truths) {
				const rootRotation = random_rotation(random),
					rootPosition = [gauss(random) * 100, 90, gauss(random) * 100];
				chain_fk(chain, state, rootRotation, rootPosition, truth);
				const p = { rootRotation, rootPosition, targets: effector_positions(chain, state, new Float64Array(15)) };
				expect(jdls.solve({ theta: mean_theta(), ...p, mask: FULL_MASK }, a).converged).toBe(true);
				expect(mgik.solve({ theta: mean_theta(), ...p, mask: FULL_MASK }, b).converged).toBe(true);
				for (let k = 0; k < 60; k++) {
					ej += (a[k] - truth[k]) ** 2;
					em += (b[k] - truth[k]) ** 2;
				}
			}
			console.log(
				`joint MSE to the validation poses: JDLS ${(ej / (60 * truths.length)).toFixed(4)}, MGIK-100 ${(em / (60 * truths.length)).toFixed(4)} rad² (${(em / ej).toFixed(2)}×)`,
			);
			expect(em).toBeLessThan(0.6 * ej);
		},
		120_000,
	); // unpacking reads the whole archive (~15–30 s)

	it("GP alone returns training's μ* (tests/fixtures/ik_gp_golden.json) without iterating, whatever the root; nothing pinned leaves the pose unchanged", () => {
		const random = rng(2),
			out = new Float64Array(60);
		const gp = { 'gp-10': new GPSolver(chain, p10), 'gp-100': new GPSolver(chain, p100) };
		const cases = golden_gp.cases.filter((c) => c.mask !== 0);
		expect(cases.length).toBeGreaterThan(10);
		for (const c of cases) {
			// the golden target is in the Hips frame: put it in the world under a random root, world = R t + p
			const rootRotation = random_rotation(random),
				rootPosition = [gauss(random) * 100, 90, gauss(random) * 100];
			const targets = new Float64Array(15);
			for (let i = 0; i < 5; i++) {
				quat_rotate(targets, rootRotation, c.target, 3 * i, 0, 3 * i);
				for (let k = 0; k < 3; k++) targets[3 * i + k] += rootPosition[k];
			}
			const stats = gp[c.prior as keyof typeof gp].solve(
				{ theta: mean_theta(), rootRotation, rootPosition, targets, mask: c.mask },
				out,
			);
			expect(stats.iterations).toBe(0);
			let worst = 0;
			for (let k = 0; k < 60; k++) worst = Math.max(worst, Math.abs(out[k] - c.mean[k]));
			expect(worst).toBeLessThanOrEqual(1e-6);
		}
		const [p] = reachable(2, 1);
		for (const solver of all()) {
			const theta = mean_theta();
			const s = solver.solve({ theta, ...p, mask: 0 }, out);
			expect(s.iterations).toBe(0);
			for (let k = 0; k < 60; k++) expect(Math.abs(out[k] - theta[k])).toBeLessThan(1e-12);
		}
	});

	it('solve_pose keeps the root features and writes θ into pose[7:67]', () => {
		const [p] = reachable(3, 1),
			pose = dataset.meanPose.slice(),
			out = new Float64Array(67);
		const stats = solve_pose(new JDLSSolver(chain), pose, p.rootRotation, p.rootPosition, p.targets, FULL_MASK, out);
		expect(stats.converged).toBe(true);
		expect(Array.from(out.subarray(0, 7))).toEqual(Array.from(pose.subarray(0, 7)));
	});
});

describe('bad input', () => {
	const [p] = reachable(4, 1);

	it.each([Number.NaN, Number.POSITIVE_INFINITY, Number.NEGATIVE_INFINITY])(
		'rejects a pinned target of %s with a message naming the effector',
		(bad) => {
			for (const solver of all()) {
				const targets = Float64Array.from(p.targets);
				targets[4] = bad; // Hand_L y
				expect(() =>
					solver.solve({ theta: mean_theta(), ...p, targets, mask: FULL_MASK }, new Float64Array(60)),
				).toThrow(IKInputError);
				expect(() =>
					solver.solve({ theta: mean_theta(), ...p, targets, mask: FULL_MASK }, new Float64Array(60)),
				).toThrow(/Hand_L/);
				// an unpinned effector's target is not read
				const stats = solver.solve(
					{ theta: mean_theta(), ...p, targets, mask: FULL_MASK & ~0b10 },
					new Float64Array(60),
				);
				expect(Number.isFinite(stats.targetErrorCm)).toBe(true);
			}
		},
	);

	it('rejects a non-finite start pose, root or mask', () => {
		const solver = new MGIKSolver(chain, p10),
			out = new Float64Array(60);
		const theta = mean_theta();
		theta[5] = Number.NaN;
		expect(() => solver.solve({ theta, ...p, mask: FULL_MASK }, out)).toThrow(/theta\[5\]/);
		expect(() =>
			solver.solve({ theta: mean_theta(), ...p, rootPosition: [0, Number.NaN, 0], mask: FULL_MASK }, out),
		).toThrow(/root position/);
		expect(() => solver.solve({ theta: mean_theta(), ...p, mask: 32 }, out)).toThrow(/mask/);
	});

	it('unreachable targets: every solver settles towards the closest reach, no blow-up', () => {
		// Hand_L pinned 3 m out from the shoulder, along the current shoulder→hand line
		const state = chain_state(chain),
			theta = mean_theta(),
			off = dataset.spec.skeleton.offsets;
		chain_fk(chain, state, p.rootRotation, p.rootPosition, theta);
		const s = idx('Shoulder_L'),
			hand = idx('Hand_L');
		const dir = [0, 1, 2].map((c) => state.worldPos[3 * hand + c] - state.worldPos[3 * s + c]);
		const n = Math.hypot(...dir);
		const bone = (j: number): number => Math.hypot(off[3 * j], off[3 * j + 1], off[3 * j + 2]);
		const arm = bone(idx('UpperArm_L')) + bone(idx('LowerArm_L')) + bone(hand); // shoulder → hand, fully straight
		const targets = effector_positions(chain, state, new Float64Array(15));
		for (let c = 0; c < 3; c++) targets[3 + c] = state.worldPos[3 * s + c] + (300 * dir[c]) / n;
		for (const solver of all()) {
			const errors = [5, 20, 60].map((maxIterations) => {
				const out = new Float64Array(60);
				const stats = solver.solve({ theta, ...p, targets, mask: 0b00010 }, out, { maxIterations });
				expect(finite(out)).toBe(true);
				expect(stats.iterations).toBeLessThanOrEqual(maxIterations);
				expect(stats.converged).toBe(false);
				for (let k = 0; k < 60; k++) expect(Math.abs(out[k])).toBeLessThan(2 * Math.PI); // no blow-up
				return stats.targetErrorCm;
			});
			if (solver.name.startsWith('GP')) continue; // no iteration: it does not try to reach
			expect(errors[2]).toBeLessThan(300 - arm); // at least the whole arm stretched towards it
			if (solver.name !== 'CCD') {
				// residual never increases (rejected steps are undone)
				expect(errors[1]).toBeLessThanOrEqual(errors[0] + 1e-9);
				expect(errors[2]).toBeLessThanOrEqual(errors[1] + 1e-9);
			}
		}
	});

	it('a degenerate pose (straight leg, target along it: J loses rank) stays finite, even undamped', () => {
		// LowerLeg_L rotated so the foot lies on the thigh's line: the along-the-leg direction has no Jacobian
		const theta = mean_theta(),
			state = chain_state(chain);
		const knee = idx('LowerLeg_L'),
			foot = idx('Foot_L'),
			off = dataset.spec.skeleton.offsets;
		const a = [off[3 * knee], off[3 * knee + 1], off[3 * knee + 2]],
			b = [off[3 * foot], off[3 * foot + 1], off[3 * foot + 2]];
		// q maps b's direction onto a's (in the thigh frame): local = ref ⊗ exp(r) = q
		const na = Math.hypot(...a),
			nb = Math.hypot(...b);
		const axis = [b[1] * a[2] - b[2] * a[1], b[2] * a[0] - b[0] * a[2], b[0] * a[1] - b[1] * a[0]];
		const sin = Math.hypot(...axis) / (na * nb),
			cos = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (na * nb);
		const half = Math.atan2(sin, cos) / 2,
			an = Math.hypot(...axis);
		const q = [Math.cos(half), ...axis.map((v) => (Math.sin(half) * v) / an)];
		const ref = dataset.spec.reference.subarray(4 * knee, 4 * knee + 4);
		const rel = quat_mul(new Float64Array(4), quat_inv(new Float64Array(4), ref), q);
		quat_log(theta, rel, 3 * (knee - H - 1));
		chain_fk(chain, state, p.rootRotation, p.rootPosition, theta);
		const hip = idx('UpperLeg_L');
		const d = [0, 1, 2].map((c) => state.worldPos[3 * foot + c] - state.worldPos[3 * hip + c]);
		const v = quat_rotate(new Float64Array(3), state.worldRot, b, 0, 4 * knee);
		const cosLeg = (d[0] * v[0] + d[1] * v[1] + d[2] * v[2]) / (Math.hypot(...d) * Math.hypot(...v));
		expect(cosLeg).toBeGreaterThan(0.999999); // the leg really is straight
		const targets = effector_positions(chain, state, new Float64Array(15));
		const len = Math.hypot(...d);
		for (let c = 0; c < 3; c++) targets[9 + c] += (10 * d[c]) / len; // 10 cm further along the leg
		const solvers = [...all(), new JDLSSolver(chain, { damping: 0 })];
		for (const solver of solvers) {
			const out = new Float64Array(60);
			const stats = solver.solve({ theta, ...p, targets, mask: 0b01000 }, out);
			expect(finite(out)).toBe(true);
			expect(Number.isFinite(stats.targetErrorCm)).toBe(true);
			expect(stats.iterations).toBeLessThanOrEqual(20);
		}
	});
});

describe('three.js CCDIKSolver wrapper', () => {
	it('round-trips θ through three.js bones (w,x,y,z ↔ x,y,z,w) when no iteration runs', () => {
		const [p] = reachable(9, 1),
			random = rng(9);
		const theta = Float64Array.from({ length: 60 }, () => 0.5 * gauss(random)),
			out = new Float64Array(60);
		new CCDSolver(chain).solve({ theta, ...p, mask: FULL_MASK }, out, { maxIterations: 0 });
		for (let k = 0; k < 60; k++) expect(Math.abs(out[k] - theta[k])).toBeLessThan(1e-9);
	});

	it('moves the effectors towards reachable targets', () => {
		const problems = reachable(10, 20),
			solver = new CCDSolver(chain),
			out = new Float64Array(60),
			state = chain_state(chain);
		for (const p of problems) {
			chain_fk(chain, state, p.rootRotation, p.rootPosition, mean_theta());
			const before = effector_positions(chain, state, new Float64Array(15));
			let start = 0;
			for (let r = 0; r < 15; r++) start = Math.max(start, Math.abs(before[r] - p.targets[r]));
			const stats = solver.solve({ theta: mean_theta(), ...p, mask: FULL_MASK }, out);
			expect(stats.targetErrorCm).toBeLessThan(Math.max(1.0, 0.2 * Math.sqrt(3) * start));
		}
	});
});

describe('property: random inputs', () => {
	it('10,000 random inputs over every solver: never NaN/Inf, every solve within its iteration cap', () => {
		const report = property_check(10_000, 1);
		expect(report.failures).toEqual([]);
		expect(Object.keys(report.perSolver).length).toBe(5);
	}, 120_000);
});
