/**
 * Local joint transforms of any BVH, and forward kinematics (training/data/pose.py's
 * bvh_to_local and forward_kinematics).
 *
 * Transforms are struct-of-arrays over frames and joints, frame-major:
 *   rotations    Float64Array [F * J * 4]  (w, x, y, z)
 *   translations Float64Array [F * J * 3]
 * so joint j of frame f starts at 4 * (f * J + j) and 3 * (f * J + j).
 */
import { AXIS_INDEX, quat_from_axis_angle, quat_mul, quat_rotate } from '../math/quat';
import { type Bvh, channel_offsets, num_channels, num_frames } from './bvh';

const DEG_TO_RAD = Math.PI / 180.0;
const _axisQuat = new Float64Array(4);
const IDENTITY = Float64Array.of(1.0, 0.0, 0.0, 0.0);

/**
 * Local rotations [F*J*4] and translations [F*J*3] of any BVH: position channels replace
 * the OFFSET where present (as three.js's BVHLoader and Blender do), rotation channels
 * compose in the order listed, R = R_first · R_second · R_third.
 */
export function bvh_to_local(bvh: Bvh): [Float64Array, Float64Array] {
	const frames = num_frames(bvh),
		joints = bvh.names.length,
		stride = num_channels(bvh);
	const rotations = new Float64Array(frames * joints * 4);
	const translations = new Float64Array(frames * joints * 3);
	const start = channel_offsets(bvh);
	for (let j = 0; j < joints; j++) {
		const channels = bvh.channels[j];
		for (let f = 0; f < frames; f++) {
			const t = 3 * (f * joints + j),
				q = 4 * (f * joints + j),
				row = f * stride + start[j];
			translations[t] = bvh.offsets[3 * j];
			translations[t + 1] = bvh.offsets[3 * j + 1];
			translations[t + 2] = bvh.offsets[3 * j + 2];
			rotations[q] = 1.0;
			for (let k = 0; k < channels.length; k++) {
				const axis = AXIS_INDEX[channels[k][0]];
				if (channels[k].endsWith('position')) {
					translations[t + axis] = bvh.motion[row + k];
				} else {
					quat_from_axis_angle(_axisQuat, axis, bvh.motion[row + k] * DEG_TO_RAD);
					quat_mul(rotations, rotations, _axisQuat, q, q);
				}
			}
		}
	}
	return [rotations, translations];
}

/**
 * World rotations and positions from local ones, for every frame the inputs hold:
 * rotations [F*J*4] and translations [F*J*3] in, worldRot [F*J*4] and worldPos [F*J*3]
 * out (preallocated by the caller; nothing is allocated here). `parents` must be root
 * first (parents[j] < j), which parse_bvh and the skeleton loader guarantee.
 */
export function forward_kinematics(
	worldRot: Float64Array,
	worldPos: Float64Array,
	parents: Int32Array,
	rotations: Float64Array,
	translations: Float64Array,
): void {
	const joints = parents.length,
		frames = rotations.length / (4 * joints);
	for (let f = 0; f < frames; f++) {
		const base = f * joints;
		for (let k = 0; k < 4; k++) worldRot[4 * base + k] = rotations[4 * base + k];
		for (let k = 0; k < 3; k++) worldPos[3 * base + k] = translations[3 * base + k];
		for (let j = 1; j < joints; j++) {
			const p = base + parents[j],
				c = base + j;
			quat_rotate(worldPos, worldRot, translations, 3 * c, 4 * p, 3 * c);
			worldPos[3 * c] += worldPos[3 * p];
			worldPos[3 * c + 1] += worldPos[3 * p + 1];
			worldPos[3 * c + 2] += worldPos[3 * p + 2];
			quat_mul(worldRot, worldRot, rotations, 4 * c, 4 * p, 4 * c);
		}
	}
}

/**
 * The root's motion composed into its children, the root left at identity and the origin
 * (in place, every frame; training/data/pose.py's fold_root). The pose representation reads
 * the Hips as world transforms (joint_Root is a dummy), so a file that moves joint_Root
 * keeps its world motion this way.
 */
export function fold_root(parents: Int32Array, rotations: Float64Array, translations: Float64Array): void {
	const joints = parents.length,
		frames = rotations.length / (4 * joints);
	for (let f = 0; f < frames; f++) {
		const r = 4 * f * joints,
			t = 3 * f * joints;
		for (let c = 1; c < joints; c++) {
			if (parents[c] !== 0) continue;
			const q = 4 * (f * joints + c),
				p = 3 * (f * joints + c);
			quat_rotate(translations, rotations, translations, p, r, p);
			for (let k = 0; k < 3; k++) translations[p + k] += translations[t + k];
			quat_mul(rotations, rotations, rotations, q, r, q);
		}
		rotations.set(IDENTITY, r);
		translations.fill(0.0, t, t + 3);
	}
}
