/**
 * The project's one pose representation, `bn2-expmap-meanref-v1`: the same layout and
 * arithmetic as training/data/pose.py, documented in docs/pose-representation.md.
 *
 * A pose vector has D = 7 + 3 * (J_rot - 1) numbers per frame (67 for the dataset):
 *
 *   [0]      root height: Hips world y, cm
 *   [1, 2]   root planar velocity (x, z) to the next frame, in this frame's heading frame, cm / frame
 *   [3]      heading rate: yaw change to the next frame, rad / frame
 *   [4..6]   Hips rotation with the heading removed, exp-map relative to its reference
 *   [7..D)   the joints below Hips, local rotations as exp-maps relative to their references
 *
 * Poses are Float64Array [F * D]; local transforms are laid out as in fk.ts.
 */
import {
	type EulerOrder,
	quat_exp,
	quat_from_yaw,
	quat_inv,
	quat_log,
	quat_mul,
	quat_rotate,
	quat_to_euler,
} from '../math/quat';
import { vec3_cross, vec3_sub } from '../math/vec3';
import type { Bvh, Channel } from './bvh';
import { refuse_non_finite } from './finite';
import { ACROSS_JOINTS, HIPS_NAME, ROOT_NAME, type Skeleton, skeleton_index } from './skeleton';

export const POSE_REPRESENTATION = 'bn2-expmap-meanref-v1';
export const QUATERNION_ORDER = 'wxyz';
export const ROOT_FEATURES = 7;
const UP = Float64Array.of(0.0, 1.0, 0.0);
const RAD_TO_DEG = 180.0 / Math.PI;

/** Everything needed to map frames of one skeleton to pose vectors and back. */
export interface PoseSpec {
	skeleton: Skeleton;
	reference: Float64Array; // [J * 4] reference rotation per joint (joint_Root: identity)
	root: number; // joint_Root, whose translation decode zeroes
	hips: number;
	rotating: Int32Array; // joints below Hips whose rotations fill pose[7:], in skeleton order
	dim: number;
	across: Float64Array; // [3] offset(UpperLeg_L) - offset(UpperLeg_R), the pelvis's local left-right axis
}

export function pose_spec(skeleton: Skeleton, reference: Float64Array): PoseSpec {
	const joints = skeleton.names.length;
	if (reference.length !== 4 * joints) {
		throw new Error(`pose_spec: reference holds ${reference.length / 4} rotations, skeleton has ${joints} joints`);
	}
	const hips = skeleton_index(skeleton, HIPS_NAME);
	const rotating = new Int32Array(joints - hips - 1).map((_, k) => hips + 1 + k);
	const left = skeleton_index(skeleton, ACROSS_JOINTS[0]),
		right = skeleton_index(skeleton, ACROSS_JOINTS[1]);
	return {
		skeleton,
		reference,
		root: skeleton.names.includes(ROOT_NAME) ? skeleton_index(skeleton, ROOT_NAME) : 0,
		hips,
		rotating,
		dim: ROOT_FEATURES + 3 * rotating.length,
		across: vec3_sub(new Float64Array(3), skeleton.offsets, skeleton.offsets, 0, 3 * left, 3 * right),
	};
}

/** 'ZXY' for channels [..., 'Zrotation', 'Xrotation', 'Yrotation']. */
export function rotation_order(channels: readonly Channel[]): string {
	return channels
		.filter((c) => c.endsWith('rotation'))
		.map((c) => c[0])
		.join('');
}

const _across = new Float64Array(3);
const _forward = new Float64Array(3);

/** Yaw of the pelvis forward axis for the world Hips rotation at hipsWorld[qi]. */
export function heading_of(spec: PoseSpec, hipsWorld: ArrayLike<number>, qi = 0): number {
	quat_rotate(_across, hipsWorld, spec.across, 0, qi);
	vec3_cross(_forward, _across, UP);
	return Math.atan2(_forward[0], _forward[2]);
}

/** Python's (a + π) % 2π - π: the modulo takes the divisor's sign, result in [-π, π). */
export function wrap_angle(a: number): number {
	const tau = 2.0 * Math.PI;
	let r = (a + Math.PI) % tau;
	if (r < 0) r += tau;
	return r - Math.PI;
}

const _yaw = new Float64Array(4);
const _q = new Float64Array(4);
const _step = new Float64Array(3);

/**
 * Local rotations [F*J*4] and translations [F*J*3] → pose vectors [F*D] and the first
 * frame's root transform [3] = (x, z, heading).
 */
export function encode(
	spec: PoseSpec,
	rotations: Float64Array,
	translations: Float64Array,
): [Float64Array, Float64Array] {
	const joints = spec.skeleton.names.length,
		dim = spec.dim,
		hips = spec.hips;
	const frames = rotations.length / (4 * joints);
	const poses = new Float64Array(frames * dim);
	const heading = new Float64Array(frames);
	// joint_Root is identity, so the Hips' local rotation and translation are world ones.
	for (let f = 0; f < frames; f++) heading[f] = heading_of(spec, rotations, 4 * (f * joints + hips));
	for (let f = 0; f < frames; f++) {
		const o = f * dim,
			hq = 4 * (f * joints + hips),
			hp = 3 * (f * joints + hips);
		poses[o] = translations[hp + 1];
		if (f + 1 < frames) {
			vec3_sub(_step, translations, translations, 0, hp + 3 * joints, hp);
			_step[1] = 0.0;
			quat_rotate(_step, quat_from_yaw(_yaw, -heading[f]), _step);
			poses[o + 1] = _step[0];
			poses[o + 2] = _step[2];
			poses[o + 3] = wrap_angle(heading[f + 1] - heading[f]);
		} else if (frames > 1) {
			poses.copyWithin(o + 1, o - dim + 1, o - dim + 4); // the last frame has no successor; repeat the previous
		}
		quat_mul(_q, quat_from_yaw(_yaw, -heading[f]), rotations, 0, 0, hq); // tilt
		quat_mul(_q, quat_inv(_yaw, spec.reference, 0, 4 * hips), _q);
		quat_log(poses, _q, o + 4);
		for (let k = 0; k < spec.rotating.length; k++) {
			const j = spec.rotating[k];
			quat_inv(_q, spec.reference, 0, 4 * j);
			quat_mul(_q, _q, rotations, 0, 0, 4 * (f * joints + j));
			quat_log(poses, _q, o + ROOT_FEATURES + 3 * k);
		}
	}
	const root0 = Float64Array.of(translations[3 * hips], translations[3 * hips + 2], heading[0]);
	return finite_poses(spec, poses, root0);
}

const _qa = new Float64Array(4);
const _qb = new Float64Array(4);

/** δ = Log(exp(θ_j)⁻¹ exp(θ*_j)) per joint (shortest arc): the local rotation taking pose θ to θ*. */
export function pose_displacement(
	out: Float64Array,
	oi: number,
	theta: ArrayLike<number>,
	ti: number,
	star: ArrayLike<number>,
	si: number,
	dim: number,
): Float64Array {
	for (let k = 0; k < dim; k += 3) {
		quat_exp(_qa, theta, 0, ti + k);
		quat_inv(_qa, _qa);
		quat_exp(_qb, star, 0, si + k);
		quat_mul(_qa, _qa, _qb);
		quat_log(out, _qa, oi + k);
	}
	return out;
}

/** θ ⊕ wδ = Log(exp(θ_j) Exp(w δ_j)) per joint; `out` may not alias `theta` or `delta`. */
export function pose_displace(
	out: Float64Array,
	oi: number,
	theta: ArrayLike<number>,
	ti: number,
	delta: ArrayLike<number>,
	di: number,
	w: number,
	dim: number,
): Float64Array {
	for (let k = 0; k < dim; k += 3) {
		_qb[0] = w * delta[di + k];
		_qb[1] = w * delta[di + k + 1];
		_qb[2] = w * delta[di + k + 2];
		quat_exp(_qa, _qb);
		quat_exp(_qb, theta, 0, ti + k);
		quat_mul(_qa, _qb, _qa);
		quat_log(out, _qa, oi + k);
	}
	return out;
}

const ROTATION_START = ROOT_FEATURES - 3; // pose[4..6], the Hips rotation: the first rotation channel
let _change = new Float64Array(0); // one frame's rotation change, grown to the pose's size

/**
 * A clip's pose vectors [F*D] changed by what a model changed, clip ⊕ (after ⊖ before), as
 * pose.py's residual_edit: each rotation q ⊗ (q_before⁻¹ ⊗ q_after) (pose_displacement, then
 * pose_displace), the root's height, planar velocity and heading rate by their differences.
 * `before` is the model's decode of the clip (its reconstruction), `after` its decode of the
 * edit (another code, a transfer), both [F*D]: the clip keeps all the model cannot represent
 * and takes only the change. With q = ref ⊗ exp(r) the reference cancels, so no skeleton is needed.
 *
 *   residual_edit(out, 67, clip, reconstruction, transfer);   // out [F*D]
 */
export function residual_edit(
	out: Float64Array,
	dim: number,
	clip: ArrayLike<number>,
	before: ArrayLike<number>,
	after: ArrayLike<number>,
): Float64Array {
	if (clip.length !== before.length || clip.length !== after.length || clip.length % dim !== 0)
		throw new Error(
			`residual_edit: clip, before and after of ${clip.length}, ${before.length}, ${after.length} numbers`,
		);
	const rotations = dim - ROTATION_START;
	if (_change.length < rotations) _change = new Float64Array(rotations);
	for (let o = 0; o < clip.length; o += dim) {
		for (let k = 0; k < ROTATION_START; k++) out[o + k] = clip[o + k] + (after[o + k] - before[o + k]);
		pose_displacement(_change, 0, before, o + ROTATION_START, after, o + ROTATION_START, rotations);
		pose_displace(out, o + ROTATION_START, clip, o + ROTATION_START, _change, 0, 1.0, rotations);
	}
	return out;
}

/** Pose vectors [F*D] without root travel, in place: planar velocity and heading rate zeroed (the body stays on its spot). */
export function without_travel(poses: Float64Array, dim: number): Float64Array {
	for (let o = 0; o < poses.length; o += dim) poses[o + 1] = poses[o + 2] = poses[o + 3] = 0;
	return poses;
}

const ROOT_FEATURE_NAMES = ['root height', 'root velocity (x)', 'root velocity (z)', 'heading rate'];

/** What pose-vector number k holds, in words: 'root height', 'joint Neck (rotation z)'. */
export function pose_feature(spec: PoseSpec, k: number): string {
	if (k < ROOT_FEATURE_NAMES.length) return ROOT_FEATURE_NAMES[k];
	const joint = k < ROOT_FEATURES ? spec.hips : spec.rotating[Math.floor((k - ROOT_FEATURES) / 3)];
	return `joint ${spec.skeleton.names[joint]} (rotation ${'xyz'[(k - ROOT_FEATURE_NAMES.length) % 3]})`;
}

/**
 * Pose vectors [F*D] and root0, unchanged when finite; else a NonFiniteError naming the frame
 * (from 1) and the feature: a NaN would flow silently through every model and view.
 */
export function finite_poses(
	spec: PoseSpec,
	poses: Float64Array,
	root0: Float64Array,
	where = 'pose vectors',
): [Float64Array, Float64Array] {
	refuse_non_finite(where, poses, (i) => `frame ${Math.floor(i / spec.dim) + 1}, ${pose_feature(spec, i % spec.dim)}`);
	refuse_non_finite(where, root0, (k) => `the first frame's root ${['x', 'z', 'heading'][k]}`);
	return [poses, root0];
}

/**
 * World Hips positions [F*3] and headings [F] from pose vectors [F*D] and the first
 * frame's (x, z, heading); frame t+1 = frame t + R_yaw(heading_t) · velocity_t.
 */
export function integrate_root(
	poses: Float64Array,
	root0: ArrayLike<number>,
	dim: number,
): [Float64Array, Float64Array] {
	const frames = poses.length / dim;
	const position = new Float64Array(frames * 3);
	const heading = new Float64Array(frames);
	// Sums run from zero and the start is added after, as numpy's cumsum does, so both
	// languages round alike.
	let turned = 0.0,
		dx = 0.0,
		dz = 0.0;
	for (let t = 0; t < frames; t++) {
		heading[t] = root0[2] + turned;
		position[3 * t] = root0[0] + dx;
		position[3 * t + 1] = poses[t * dim];
		position[3 * t + 2] = root0[1] + dz;
		_step[0] = poses[t * dim + 1];
		_step[1] = 0.0;
		_step[2] = poses[t * dim + 2];
		quat_rotate(_step, quat_from_yaw(_yaw, heading[t]), _step);
		turned += poses[t * dim + 3];
		dx += _step[0];
		dz += _step[2];
	}
	return [position, heading];
}

/**
 * Pose vectors [F*D] → local rotations [F*J*4] and translations [F*J*3]. Pass the output
 * buffers to decode without allocating them.
 */
export function decode(
	spec: PoseSpec,
	poses: Float64Array,
	root0: ArrayLike<number>,
	rotations = new Float64Array((poses.length / spec.dim) * spec.skeleton.names.length * 4),
	translations = new Float64Array((poses.length / spec.dim) * spec.skeleton.names.length * 3),
): [Float64Array, Float64Array] {
	const { skeleton, hips, dim } = spec;
	const joints = skeleton.names.length,
		frames = poses.length / dim;
	const [position, heading] = integrate_root(poses, root0, dim);
	const identities = new Float64Array(4 * joints).map((_, i) => (i % 4 === 0 ? 1.0 : 0.0));
	for (let f = 0; f < frames; f++) {
		const o = f * dim,
			base = f * joints;
		rotations.set(identities, 4 * base);
		translations.set(skeleton.offsets, 3 * base);
		quat_exp(_q, poses, 0, o + 4);
		quat_mul(_q, spec.reference, _q, 0, 4 * hips); // tilt
		quat_mul(rotations, quat_from_yaw(_yaw, heading[f]), _q, 4 * (base + hips));
		for (let k = 0; k < spec.rotating.length; k++) {
			const j = spec.rotating[k];
			quat_exp(_q, poses, 0, o + ROOT_FEATURES + 3 * k);
			quat_mul(rotations, spec.reference, _q, 4 * (base + j), 4 * j);
		}
		translations.fill(0.0, 3 * (base + spec.root), 3 * (base + spec.root) + 3);
		for (let k = 0; k < 3; k++) translations[3 * (base + hips) + k] = position[3 * f + k];
	}
	return [rotations, translations];
}

const _euler = new Float64Array(3);

/** Local rotations/translations → a Bvh with the skeleton's channels (Euler angles in their order). */
export function local_to_bvh(
	skeleton: Skeleton,
	rotations: Float64Array,
	translations: Float64Array,
	frameTime: number,
): Bvh {
	const joints = skeleton.names.length,
		frames = rotations.length / (4 * joints);
	const orders = skeleton.channels.map((channels, j) => {
		const order = rotation_order(channels);
		if (order.length !== 0 && order.length !== 3) {
			throw new Error(
				`local_to_bvh: joint ${skeleton.names[j]} has ${order.length} rotation channels; only 0 or 3 can be written`,
			);
		}
		return order;
	});
	const stride = skeleton.channels.reduce((n, c) => n + c.length, 0);
	const motion = new Float64Array(frames * stride); // [F * C]
	for (let f = 0; f < frames; f++) {
		let column = f * stride;
		for (let j = 0; j < joints; j++) {
			const order = orders[j];
			if (order.length === 3) quat_to_euler(_euler, rotations, order as EulerOrder, 0, 4 * (f * joints + j));
			for (const c of skeleton.channels[j]) {
				motion[column++] = c.endsWith('position')
					? translations[3 * (f * joints + j) + 'XYZ'.indexOf(c[0])]
					: _euler[order.indexOf(c[0])] * RAD_TO_DEG;
			}
		}
	}
	return {
		names: [...skeleton.names],
		parents: skeleton.parents.slice(),
		offsets: skeleton.offsets.slice(),
		channels: skeleton.channels.map((c) => [...c]),
		endSites: new Map([...skeleton.endSites].map(([j, site]) => [j, site.slice()])),
		frameTime,
		motion,
	};
}
