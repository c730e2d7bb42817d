/**
 * A skeleton, and the check that a BVH file uses the dataset's (training/data/skeleton.py).
 *
 * "Same skeleton" means the same joint names and hierarchy. Bone lengths may differ (another
 * performer: pose vectors are rotations, so every model applies) and so may the channels
 * (another rotation order per joint, a root without position channels); `offset_difference`
 * states how far the offsets are from the dataset's, so the app can say so instead of
 * refusing. The OFFSET of Hips differs from clip to clip in Bandai-Namco data (its position
 * channels override it), so offsets of `joint_Root` and `Hips` are not compared.
 */
import type { Bvh } from './bvh';

/** The hierarchy part of a Bvh; every Bvh is a Skeleton. */
export type Skeleton = Pick<Bvh, 'names' | 'parents' | 'offsets' | 'channels' | 'endSites'>;

export const ROOT_NAME = 'joint_Root'; // dummy root, zero offset, channels always zero
export const HIPS_NAME = 'Hips'; // the root of the pose: its world position and rotation carry the trajectory
export const EFFECTOR_NAMES = ['Head', 'Hand_L', 'Hand_R', 'Foot_L', 'Foot_R'] as const; // IK's 5 constrained joints
export const ACROSS_JOINTS = ['UpperLeg_L', 'UpperLeg_R'] as const; // the pelvis's left-right axis defines heading
export const OFFSET_TOLERANCE_CM = 1e-3;

/**
 * Why `parents` is not ordered root first (parents[0] = -1, 0 <= parents[j] < j), or null.
 * FK and every loop over joints rely on the order; parse_bvh produces it by construction,
 * files read from elsewhere are checked once on load.
 */
export function root_first_violation(parents: ArrayLike<number>): string | null {
	if (parents.length === 0 || parents[0] !== -1) return 'the first joint must be the root (parent -1)';
	for (let j = 1; j < parents.length; j++) {
		if (!(parents[j] >= 0 && parents[j] < j))
			return `joints must be ordered root first, but joint ${j} has parent ${parents[j]}`;
	}
	return null;
}

export function skeleton_index(skeleton: Pick<Skeleton, 'names'>, name: string): number {
	const index = skeleton.names.indexOf(name);
	if (index < 0) throw new Error(`no joint named ${name}`);
	return index;
}

/** Python's repr of a list of names, truncated like `names[:5]`. */
function name_list(names: string[]): string {
	return `[${names
		.slice(0, 5)
		.map((n) => `'${n}'`)
		.join(', ')}]`;
}

/** Why `bvh` does not use `expected`'s skeleton, or null when it does (whatever its bone lengths and channel orders). */
export function skeleton_mismatch(expected: Skeleton, bvh: Skeleton): string | null {
	const same = bvh.names.length === expected.names.length && bvh.names.every((n, j) => n === expected.names[j]);
	if (!same) {
		const missing = expected.names.filter((n) => !bvh.names.includes(n));
		const extra = bvh.names.filter((n) => !expected.names.includes(n));
		if (missing.length > 0 || extra.length > 0) {
			return `other skeleton: unknown joints ${name_list(extra)}, missing joints ${name_list(missing)}`;
		}
		return 'other skeleton: joints in another order';
	}
	for (let j = 0; j < expected.parents.length; j++) {
		if (bvh.parents[j] !== expected.parents[j]) return `other skeleton: joint ${bvh.names[j]} has another parent`;
	}
	for (let j = 0; j < expected.names.length; j++) {
		const rotations = bvh.channels[j].filter((c) => c.endsWith('rotation')).length;
		if (rotations !== 0 && rotations !== 3)
			return `joint ${expected.names[j]} has ${rotations} rotation channels; a rotation needs 0 or 3`;
	}
	return null;
}

/**
 * The bone offset farthest from `expected`'s, `{ joint: 'LowerLeg_R', cm: 0.0402 }`, or null
 * when all are within OFFSET_TOLERANCE_CM; for skeletons that pass skeleton_mismatch.
 */
export function offset_difference(expected: Skeleton, skeleton: Skeleton): { joint: string; cm: number } | null {
	let worst = -1,
		deviation = 0;
	expected.names.forEach((name, j) => {
		if (name === ROOT_NAME || name === HIPS_NAME) return;
		const o = 3 * j;
		const d = Math.hypot(
			skeleton.offsets[o] - expected.offsets[o],
			skeleton.offsets[o + 1] - expected.offsets[o + 1],
			skeleton.offsets[o + 2] - expected.offsets[o + 2],
		);
		if (d > deviation) [worst, deviation] = [j, d];
	});
	return deviation > OFFSET_TOLERANCE_CM ? { joint: expected.names[worst], cm: deviation } : null;
}

/**
 * Length (file units) of the path of bones from `skeleton`'s joint `end` up to, but not
 * including, `top`: e.g. Hips → Foot_L is hip offset + thigh + shin.
 */
export function chain_length(skeleton: Pick<Skeleton, 'parents' | 'offsets'>, top: number, end: number): number {
	let length = 0.0;
	for (let j = end; j !== top && j > 0; j = skeleton.parents[j]) {
		length += Math.hypot(skeleton.offsets[3 * j], skeleton.offsets[3 * j + 1], skeleton.offsets[3 * j + 2]);
	}
	return length;
}

/**
 * Joints whose link from their parent is a rigid bone to draw, as a flag per joint. A link
 * from the root to a child with position channels carries root motion, not a bone: the
 * dataset's dummy `joint_Root` sits on the floor, and a stick from it to the Hips would
 * follow the character around.
 */
export function bone_links(skeleton: Skeleton): Uint8Array {
	const bones = new Uint8Array(skeleton.names.length);
	for (let j = 1; j < bones.length; j++) {
		const carriesRootMotion =
			skeleton.parents[skeleton.parents[j]] === -1 && skeleton.channels[j].some((c) => c.endsWith('position'));
		bones[j] = carriesRootMotion ? 0 : 1;
	}
	return bones;
}
