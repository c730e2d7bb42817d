import { describe, expect, it } from 'vitest';
import { quat_exp } from '../../web/src/math/quat';
import {
	chain_axes,
	chain_fk,
	chain_state,
	effector_jacobian,
	effector_positions,
	expmap_right_jacobian,
	FULL_MASK,
	theta_to_local,
	to_hips_frame,
} from '../../web/src/ik/chain';
import { forward_kinematics } from '../../web/src/skeleton/fk';
import { decode } from '../../web/src/skeleton/pose';
import { chain, dataset, gauss, random_rotation } from './ik_setup';
import { rng } from '../../web/src/math/random';
import { readJson } from './fixtures';

const { spec } = dataset;
const J = spec.skeleton.names.length,
	H = spec.hips;

describe('IK chain forward kinematics', () => {
	it('has the five effectors, each moved by the joints between it and the Hips', () => {
		expect(Array.from(chain.effectors, (e) => spec.skeleton.names[e])).toEqual([
			'Head',
			'Hand_L',
			'Hand_R',
			'Foot_L',
			'Foot_R',
		]);
		const names = chain.links.map((l) => Array.from(l, (k) => spec.skeleton.names[k + H + 1]));
		expect(names[0]).toEqual(['Neck', 'Chest', 'Spine']);
		expect(names[1]).toEqual(['LowerArm_L', 'UpperArm_L', 'Shoulder_L', 'Chest', 'Spine']);
		expect(names[3]).toEqual(['LowerLeg_L', 'UpperLeg_L']);
		expect(chain.links.reduce((n, l) => n + 9 * l.length, 0)).toBe(153); // nonzeros of J
	});

	it('matches pose.ts decode + forward_kinematics on the Python fixture frames', () => {
		const golden = readJson('tests/fixtures/fk_golden.json') as {
			clips: { poses: number[][]; root0: number[]; world_positions: number[][][] }[];
		};
		const state = chain_state(chain);
		for (const clip of golden.clips) {
			const poses = Float64Array.from(clip.poses.flat());
			const [rotations, translations] = decode(spec, poses, clip.root0);
			for (let f = 0; f < clip.poses.length; f++) {
				const rootRot = rotations.subarray(4 * (f * J + H), 4 * (f * J + H) + 4);
				const rootPos = translations.subarray(3 * (f * J + H), 3 * (f * J + H) + 3);
				chain_fk(chain, state, rootRot, rootPos, poses.subarray(f * 67 + 7, f * 67 + 67));
				for (let j = H; j < J; j++) {
					for (let c = 0; c < 3; c++)
						expect(Math.abs(state.worldPos[3 * j + c] - clip.world_positions[f][j][c])).toBeLessThan(1e-9);
				}
			}
		}
	});

	it('puts the effectors where training/ik/prior.py does (Hips frame, golden fixture)', () => {
		const golden = readJson('tests/fixtures/ik_gp_golden.json') as { cases: { theta?: number[]; target: number[] }[] };
		const first = golden.cases[0];
		const state = chain_state(chain),
			out = new Float64Array(15);
		chain_fk(chain, state, [1, 0, 0, 0], [0, 0, 0], first.theta!);
		effector_positions(chain, state, out);
		for (let r = 0; r < 15; r++) expect(Math.abs(out[r] - first.target[r])).toBeLessThan(1e-9);
	});

	it('theta_to_local + forward_kinematics agree with chain_fk; to_hips_frame inverts the root', () => {
		const random = rng(3),
			state = chain_state(chain);
		const theta = Float64Array.from({ length: 60 }, () => 0.4 * gauss(random));
		const rootRot = random_rotation(random),
			rootPos = [10, 90, -30];
		const rotations = new Float64Array(4 * J),
			translations = new Float64Array(3 * J);
		theta_to_local(chain, theta, rootRot, rootPos, rotations, translations);
		const worldRot = new Float64Array(4 * J),
			worldPos = new Float64Array(3 * J);
		forward_kinematics(worldRot, worldPos, spec.skeleton.parents, rotations, translations);
		chain_fk(chain, state, rootRot, rootPos, theta);
		for (let k = 3 * H; k < 3 * J; k++) expect(Math.abs(worldPos[k] - state.worldPos[k])).toBeLessThan(1e-9);
		const world = effector_positions(chain, state, new Float64Array(15)),
			local = new Float64Array(15);
		to_hips_frame(rootRot, rootPos, world, local, new Float64Array(4));
		chain_fk(chain, state, [1, 0, 0, 0], [0, 0, 0], theta);
		const direct = effector_positions(chain, state, new Float64Array(15));
		for (let r = 0; r < 15; r++) expect(Math.abs(local[r] - direct[r])).toBeLessThan(1e-9);
	});
});

describe('exact Jacobian', () => {
	it('right Jacobian of the exp-map matches finite differences, also near 0 and near π', () => {
		const random = rng(11),
			jr = new Float64Array(9);
		const quatMatrix = (r: number[]): number[] => {
			const [w, x, y, z] = quat_exp(new Float64Array(4), r);
			return [
				1 - 2 * (y * y + z * z),
				2 * (x * y - w * z),
				2 * (x * z + w * y),
				2 * (x * y + w * z),
				1 - 2 * (x * x + z * z),
				2 * (y * z - w * x),
				2 * (x * z - w * y),
				2 * (y * z + w * x),
				1 - 2 * (x * x + y * y),
			];
		};
		for (const scale of [1e-9, 1e-5, 0.3, 1.5, 3.0]) {
			for (let trial = 0; trial < 20; trial++) {
				const r = [gauss(random), gauss(random), gauss(random)];
				const n = Math.hypot(...r);
				for (let c = 0; c < 3; c++) r[c] *= scale / n;
				expmap_right_jacobian(jr, r);
				const R = quatMatrix(r),
					h = 1e-6;
				for (let c = 0; c < 3; c++) {
					const rp = [...r],
						rm = [...r];
					rp[c] += h;
					rm[c] -= h;
					const dR = quatMatrix(rp).map((v, i) => (v - quatMatrix(rm)[i]) / (2 * h));
					// Rᵀ dR = [ω]× with ω = J_r column c
					const w = [0, 0, 0];
					const RtdR = (a: number, b: number) => R[a] * dR[b] + R[3 + a] * dR[3 + b] + R[6 + a] * dR[6 + b];
					w[0] = RtdR(2, 1);
					w[1] = RtdR(0, 2);
					w[2] = RtdR(1, 0);
					for (let k = 0; k < 3; k++) expect(Math.abs(w[k] - jr[3 * k + c])).toBeLessThan(1e-7);
				}
			}
		}
	});

	it('effector Jacobian matches central finite differences on random poses', () => {
		const random = rng(7),
			state = chain_state(chain);
		const jac = new Float64Array(15 * 60),
			plus = new Float64Array(15),
			minus = new Float64Array(15);
		let worst = 0;
		for (let trial = 0; trial < 30; trial++) {
			const scale = trial < 5 ? 1e-7 : trial < 20 ? 0.4 : 1.2; // include the θ ≈ 0 series branch
			const theta = Float64Array.from({ length: 60 }, () => scale * gauss(random));
			const rootRot = random_rotation(random),
				rootPos = [gauss(random) * 50, 90, gauss(random) * 50];
			jac.fill(0);
			chain_fk(chain, state, rootRot, rootPos, theta);
			chain_axes(chain, state, theta);
			effector_jacobian(chain, state, FULL_MASK, jac);
			const h = 1e-6;
			for (let k = 0; k < 60; k++) {
				const t = theta[k];
				theta[k] = t + h;
				chain_fk(chain, state, rootRot, rootPos, theta);
				effector_positions(chain, state, plus);
				theta[k] = t - h;
				chain_fk(chain, state, rootRot, rootPos, theta);
				effector_positions(chain, state, minus);
				theta[k] = t;
				for (let r = 0; r < 15; r++) {
					const fd = (plus[r] - minus[r]) / (2 * h);
					worst = Math.max(worst, Math.abs(fd - jac[r * 60 + k]));
				}
			}
		}
		expect(worst).toBeLessThan(1e-5); // cm/rad; entries are O(10–100)
	});
});
