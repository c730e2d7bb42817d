/**
 * The kinematic model the IK solvers share: forward kinematics of θ = pose[7:67] under a
 * given root (Hips) transform, and the exact Jacobian of the effector origins with respect
 * to θ (thesis eq. 5.3–5.4, with the exp-map's own derivative).
 *
 *   joint j below the Hips:  q_j = ref_j ⊗ exp(θ_k),  k = j − hips − 1  (3 numbers per joint)
 *   world:                   W_j = W_parent ⊗ q_j,     p_j = p_parent + W_parent · offset_j
 *   root:                    W_hips, p_hips given (ground truth, or the pose being edited)
 *
 * The same math as training/data/pose.py's decode + forward_kinematics (training/ik/prior.py's
 * effector_positions is the Hips-at-identity case), so positions agree to rounding.
 *
 * Jacobian. Perturbing θ_k by δ turns exp(θ_k) into exp(θ_k + δ) ≈ exp(θ_k) ⊗ Exp(J_r(θ_k) δ)
 * (J_r: the right Jacobian of SO(3)), i.e. joint j rotates by the world-frame angle
 * ω = R(W_j) J_r(θ_k) δ about p_j. Every joint below j moves by ω × (p − p_j), so the
 * 3 × 3 block of effector e and joint j is
 *
 *   ∂p_e / ∂θ_k = −[p_e − p_j]× R(W_j) J_r(θ_k)
 *
 * Eq. 5.4's a_k × (e − d_k) is this block for a single-axis joint; an exp-map joint has
 * three coupled axes, the columns of R(W_j) J_r(θ_k). Blocks are nonzero only for the
 * joints strictly between the Hips and an effector (the effector's own rotation does not
 * move its origin), so J (15 × 60) has 153 nonzeros out of 900; the solvers loop over
 * `links` instead of the dense rows.
 */
import { quat_exp, quat_inv, quat_mul, quat_rotate, quat_to_matrix } from '../math/quat';
import type { PoseSpec } from '../skeleton/pose';
import { chain_length, EFFECTOR_NAMES } from '../skeleton/skeleton';

// The layout every solver, prior table and clip edit shares, derived from the effector names.
export const EFFECTOR_COUNT = EFFECTOR_NAMES.length; // 5: Head, Hand_L, Hand_R, Foot_L, Foot_R
export const TARGET_DIM = 3 * EFFECTOR_COUNT; // 15: x, y, z of each effector (targets, positions, J's rows)
export const FULL_MASK = (1 << EFFECTOR_COUNT) - 1; // every effector pinned
export const FOOT_L = EFFECTOR_NAMES.indexOf('Foot_L'); // effector indices of the feet (foot lock)
export const FOOT_R = EFFECTOR_NAMES.indexOf('Foot_R');

export interface IKChain {
	spec: PoseSpec;
	joints: number; // J, all skeleton joints
	hips: number;
	dim: number; // 60 = 3 × (joints below the Hips)
	rows: number; // TARGET_DIM = 3 × effectors
	parents: Int32Array;
	offsets: Float64Array; // [J * 3]
	reference: Float64Array; // [J * 4]
	effectors: Int32Array; // [5] joint index of each effector (Head, Hand_L, Hand_R, Foot_L, Foot_R)
	links: Int32Array[]; // per effector: θ block index k of every joint that moves it, nearest first
	// [5] per effector: the prior skeleton's Hips → effector length over this body's; the GP
	// prior's inputs are effector positions of the dataset skeleton, so targets of a longer
	// or shorter body are scaled by it before prediction (1 for the dataset's own body).
	priorScale: Float64Array;
}

/** Scratch of one FK + Jacobian evaluation; allocate once per solver. */
export interface ChainState {
	worldRot: Float64Array; // [J * 4]
	worldPos: Float64Array; // [J * 3]
	axes: Float64Array; // [J * 9] R(W_j) J_r(θ_k), row-major 3 × 3 per joint
	q: Float64Array; // [4]
	m: Float64Array; // [9]
	jr: Float64Array; // [9]
}

/** `priorOffsets`: the bone offsets [J * 3] of the skeleton the prior was fitted on, when the body differs. */
export function ik_chain(
	spec: PoseSpec,
	effectors: ArrayLike<number>,
	priorOffsets: Float64Array = spec.skeleton.offsets,
): IKChain {
	const { skeleton, hips, rotating } = spec;
	const joints = skeleton.names.length;
	if (rotating.length !== joints - hips - 1 || rotating.some((j, k) => j !== hips + 1 + k)) {
		throw new Error('ik_chain: the rotating joints must be every joint after the Hips, in order');
	}
	if (effectors.length !== EFFECTOR_COUNT)
		throw new Error(`ik_chain: ${EFFECTOR_COUNT} effectors expected, found ${effectors.length}`);
	const parents = Int32Array.from(skeleton.parents);
	const links = Array.from(effectors, (e) => {
		if (!(e > hips && e < joints))
			throw new Error(`ik_chain: effector ${skeleton.names[e] ?? e} is not below the Hips`);
		const chain: number[] = [];
		for (let j = parents[e]; j > hips; j = parents[j]) chain.push(j - hips - 1);
		return Int32Array.from(chain);
	});
	return {
		spec,
		joints,
		hips,
		dim: 3 * rotating.length,
		rows: TARGET_DIM,
		parents,
		offsets: Float64Array.from(skeleton.offsets),
		reference: Float64Array.from(spec.reference),
		effectors: Int32Array.from(effectors),
		links,
		priorScale: Float64Array.from(effectors, (e) => {
			const own = chain_length(skeleton, hips, e),
				prior = chain_length({ parents, offsets: priorOffsets }, hips, e);
			return own > 0 ? prior / own : 1.0;
		}),
	};
}

export function chain_state(chain: IKChain): ChainState {
	return {
		worldRot: new Float64Array(chain.joints * 4),
		worldPos: new Float64Array(chain.joints * 3),
		axes: new Float64Array(chain.joints * 9),
		q: new Float64Array(4),
		m: new Float64Array(9),
		jr: new Float64Array(9),
	};
}

/** World rotations and positions of the Hips and every joint below them. */
export function chain_fk(
	chain: IKChain,
	state: ChainState,
	rootRot: ArrayLike<number>,
	rootPos: ArrayLike<number>,
	theta: ArrayLike<number>,
): void {
	const { worldRot, worldPos, q } = state;
	const h = chain.hips;
	for (let c = 0; c < 4; c++) worldRot[4 * h + c] = rootRot[c];
	for (let c = 0; c < 3; c++) worldPos[3 * h + c] = rootPos[c];
	for (let j = h + 1; j < chain.joints; j++) {
		const p = chain.parents[j];
		quat_rotate(worldPos, worldRot, chain.offsets, 3 * j, 4 * p, 3 * j);
		worldPos[3 * j] += worldPos[3 * p];
		worldPos[3 * j + 1] += worldPos[3 * p + 1];
		worldPos[3 * j + 2] += worldPos[3 * p + 2];
		quat_exp(q, theta, 0, 3 * (j - h - 1));
		quat_mul(q, chain.reference, q, 0, 4 * j);
		quat_mul(worldRot, worldRot, q, 4 * j, 4 * p);
	}
}

/** Effector origins [15] (world, cm) from the last chain_fk. */
export function effector_positions(chain: IKChain, state: ChainState, out: Float64Array): Float64Array {
	for (let i = 0; i < EFFECTOR_COUNT; i++) {
		const e = 3 * chain.effectors[i];
		out[3 * i] = state.worldPos[e];
		out[3 * i + 1] = state.worldPos[e + 1];
		out[3 * i + 2] = state.worldPos[e + 2];
	}
	return out;
}

/**
 * Right Jacobian of the SO(3) exponential at r (row-major 3 × 3):
 *   J_r(r) = I − (1 − cos φ)/φ² [r]× + (φ − sin φ)/φ³ [r]×²,  φ = |r|,
 * so that Exp(r + δ) ≈ Exp(r) Exp(J_r(r) δ). Series below φ = 1e-4 avoid 0/0.
 */
export function expmap_right_jacobian(out: Float64Array, r: ArrayLike<number>, ri = 0): Float64Array {
	const x = r[ri],
		y = r[ri + 1],
		z = r[ri + 2];
	const t2 = x * x + y * y + z * z,
		t = Math.sqrt(t2);
	let a: number, b: number; // (1 − cos φ)/φ², (φ − sin φ)/φ³
	if (t < 1e-4) {
		a = 0.5 - t2 / 24.0;
		b = 1.0 / 6.0 - t2 / 120.0;
	} else {
		a = (1.0 - Math.cos(t)) / t2;
		b = (t - Math.sin(t)) / (t2 * t);
	}
	// [r]×² = r rᵀ − φ² I
	out[0] = 1.0 + b * (x * x - t2);
	out[1] = a * z + b * x * y;
	out[2] = -a * y + b * x * z;
	out[3] = -a * z + b * x * y;
	out[4] = 1.0 + b * (y * y - t2);
	out[5] = a * x + b * y * z;
	out[6] = a * y + b * x * z;
	out[7] = -a * x + b * y * z;
	out[8] = 1.0 + b * (z * z - t2);
	return out;
}

/** R(W_j) J_r(θ_k) for every joint below the Hips, from the last chain_fk. */
export function chain_axes(chain: IKChain, state: ChainState, theta: ArrayLike<number>): void {
	const { axes, m, jr } = state;
	for (let j = chain.hips + 1; j < chain.joints; j++) {
		quat_to_matrix(m, state.worldRot, 0, 4 * j);
		expmap_right_jacobian(jr, theta, 3 * (j - chain.hips - 1));
		const o = 9 * j;
		for (let r = 0; r < 3; r++) {
			const m0 = m[3 * r],
				m1 = m[3 * r + 1],
				m2 = m[3 * r + 2];
			for (let c = 0; c < 3; c++) axes[o + 3 * r + c] = m0 * jr[c] + m1 * jr[3 + c] + m2 * jr[6 + c];
		}
	}
}

/**
 * Rows 3i..3i+2 of J (row-major [15 * 60]) for every effector i in `mask`, from the last
 * chain_fk and chain_axes. Only the blocks of `links[i]` are written: every other entry
 * of a row is structurally zero, so a J zeroed once at allocation stays correct.
 */
export function effector_jacobian(chain: IKChain, state: ChainState, mask: number, jac: Float64Array): void {
	const { worldPos, axes } = state;
	const dim = chain.dim;
	for (let i = 0; i < EFFECTOR_COUNT; i++) {
		if (!((mask >> i) & 1)) continue;
		const e = 3 * chain.effectors[i];
		const links = chain.links[i];
		const r0 = 3 * i * dim,
			r1 = r0 + dim,
			r2 = r1 + dim;
		for (let l = 0; l < links.length; l++) {
			const k = links[l],
				j = k + chain.hips + 1;
			const dx = worldPos[e] - worldPos[3 * j],
				dy = worldPos[e + 1] - worldPos[3 * j + 1],
				dz = worldPos[e + 2] - worldPos[3 * j + 2];
			for (let c = 0; c < 3; c++) {
				// column c of −[d]× A = A_c × d
				const ax = axes[9 * j + c],
					ay = axes[9 * j + 3 + c],
					az = axes[9 * j + 6 + c];
				const col = 3 * k + c;
				jac[r0 + col] = ay * dz - az * dy;
				jac[r1 + col] = az * dx - ax * dz;
				jac[r2 + col] = ax * dy - ay * dx;
			}
		}
	}
}

/**
 * World targets [15] → the Hips frame the GP prior's inputs live in: s_i W_hips⁻¹ (t_i − p_hips),
 * with s = IKChain.priorScale (the prior's limb lengths over the body's; 1 when omitted).
 */
export function to_hips_frame(
	rootRot: ArrayLike<number>,
	rootPos: ArrayLike<number>,
	targets: ArrayLike<number>,
	out: Float64Array,
	q: Float64Array,
	scale?: ArrayLike<number>,
): Float64Array {
	quat_inv(q, rootRot);
	for (let i = 0; i < EFFECTOR_COUNT; i++) {
		const s = scale === undefined ? 1.0 : scale[i];
		out[3 * i] = targets[3 * i] - rootPos[0];
		out[3 * i + 1] = targets[3 * i + 1] - rootPos[1];
		out[3 * i + 2] = targets[3 * i + 2] - rootPos[2];
		quat_rotate(out, q, out, 3 * i, 0, 3 * i);
		out[3 * i] *= s;
		out[3 * i + 1] *= s;
		out[3 * i + 2] *= s;
	}
	return out;
}

/**
 * Local rotations [J * 4] and translations [J * 3] of one frame from θ and the root
 * (joint_Root identity at the origin, as pose.ts decode writes it), for drawing or BVH export.
 */
export function theta_to_local(
	chain: IKChain,
	theta: ArrayLike<number>,
	rootRot: ArrayLike<number>,
	rootPos: ArrayLike<number>,
	rotations: Float64Array,
	translations: Float64Array,
): void {
	const h = chain.hips;
	translations.set(chain.offsets);
	for (let j = 0; j < h; j++) {
		rotations[4 * j] = 1.0;
		rotations[4 * j + 1] = rotations[4 * j + 2] = rotations[4 * j + 3] = 0.0;
		translations[3 * j] = translations[3 * j + 1] = translations[3 * j + 2] = 0.0;
	}
	for (let c = 0; c < 4; c++) rotations[4 * h + c] = rootRot[c];
	for (let c = 0; c < 3; c++) translations[3 * h + c] = rootPos[c];
	for (let j = h + 1; j < chain.joints; j++) {
		quat_exp(rotations, theta, 4 * j, 3 * (j - h - 1));
		quat_mul(rotations, chain.reference, rotations, 4 * j, 4 * j, 4 * j);
	}
}
