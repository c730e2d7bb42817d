/**
 * A clip ready to play: a skeleton, and the world position of every joint in every frame,
 * computed once on load so that playback and scrubbing only read:
 *
 *   {
 *     name: 'dataset-2_walk_normal_001.bvh',
 *     skeleton: { names, parents, offsets, channels, endSites },
 *     frames: 402, frameTime: 0.0333333,
 *     positions: Float64Array [F * J * 3],   // world joint positions
 *     siteJoints: Int32Array [S],            // joints with an End Site of nonzero length
 *     sites: Float64Array [F * S * 3],       // world End Site positions
 *     bones: Uint8Array [J],                 // 1 where the link from the parent is a bone to draw
 *     pathJoint: 1,                          // the joint whose ground track is the root path
 *     mismatch: null,                        // or why this is not the dataset skeleton
 *     body: 'bone lengths differ from the dataset's by up to 2.0 cm (Spine)' | null,
 *     encoded: { poses: Float64Array [F * 67], root0: [x, z, heading], spec } | null,
 *   }                                        // pose vectors (pose.ts), dataset skeleton only
 *
 * `encoded.spec` is the pose spec of the clip's own body: the dataset's joints and reference
 * rotations with the clip's bone offsets, so decoding (IK, export) keeps the body it came with.
 */
import { quat_rotate } from '../math/quat';
import { type Bvh, num_frames } from './bvh';
import { bvh_to_local, fold_root, forward_kinematics } from './fk';
import { decode, encode, pose_spec, type PoseSpec } from './pose';
import { bone_links, chain_length, offset_difference, type Skeleton, skeleton_mismatch } from './skeleton';
import type { DatasetSkeleton } from './skeleton_file';

export interface Clip {
	name: string;
	skeleton: Skeleton;
	frames: number;
	frameTime: number;
	positions: Float64Array;
	siteJoints: Int32Array;
	sites: Float64Array;
	bones: Uint8Array;
	pathJoint: number;
	mismatch: string | null;
	body: string | null;
	encoded: { poses: Float64Array; root0: Float64Array; spec: PoseSpec } | null;
}

/** The top of the drawn skeleton: the first joint that starts a bone. */
function path_joint(skeleton: Skeleton, bones: Uint8Array): number {
	for (let j = 1; j < bones.length; j++) if (bones[j]) return skeleton.parents[j];
	return 0;
}

type World = Pick<Clip, 'positions' | 'siteJoints' | 'sites'>;

function world(skeleton: Skeleton, rotations: Float64Array, translations: Float64Array): World {
	const joints = skeleton.names.length,
		frames = rotations.length / (4 * joints);
	const worldRot = new Float64Array(rotations.length),
		positions = new Float64Array(translations.length);
	forward_kinematics(worldRot, positions, skeleton.parents, rotations, translations);
	const drawn = [...skeleton.endSites].filter(([, site]) => Math.hypot(site[0], site[1], site[2]) > 0); // the dataset's are all zero
	const siteJoints = Int32Array.from(drawn, ([j]) => j);
	const sites = new Float64Array(frames * siteJoints.length * 3);
	for (let f = 0; f < frames; f++) {
		for (let s = 0; s < siteJoints.length; s++) {
			const j = siteJoints[s],
				at = 3 * (f * siteJoints.length + s);
			quat_rotate(sites, worldRot, drawn[s][1], at, 4 * (f * joints + j));
			for (let k = 0; k < 3; k++) sites[at + k] += positions[3 * (f * joints + j) + k];
		}
	}
	return { positions, siteJoints, sites };
}

function encoded(
	dataset: DatasetSkeleton,
	bvh: Bvh,
	rotations: Float64Array,
	translations: Float64Array,
): Clip['encoded'] {
	const folded = [rotations.slice(), translations.slice()] as const; // the display keeps the file's own transforms
	fold_root(bvh.parents, folded[0], folded[1]);
	const [poses, root0] = encode(dataset.spec, folded[0], folded[1]);
	const same = offset_difference(dataset.spec.skeleton, bvh) === null;
	return { poses, root0, spec: same ? dataset.spec : pose_spec(bvh, dataset.spec.reference) };
}

/** What the clip's body has that the dataset's has not, in words, or null when nothing. */
function body_note(dataset: DatasetSkeleton, skeleton: Skeleton): string | null {
	const expected = dataset.spec.skeleton,
		difference = offset_difference(expected, skeleton);
	if (difference === null) return null;
	const hips = dataset.spec.hips;
	const ratios = Array.from(
		dataset.effectors,
		(e) => chain_length(expected, hips, e) / chain_length(skeleton, hips, e),
	);
	const [low, high] = [Math.min(...ratios), Math.max(...ratios)].map((r) => `×${r.toFixed(3)}`);
	return (
		`bone lengths differ from the dataset's by up to ${difference.cm.toFixed(difference.cm < 0.1 ? 4 : 1)} cm ` +
		`(${difference.joint}); shown, edited and exported with the clip's own; IK's learned prior reads the targets ` +
		`scaled to the dataset's limb lengths (${low === high ? low : `${low} to ${high}`})`
	);
}

/**
 * Any BVH plays; `dataset` (null while skeleton.json is not loaded) decides whether the
 * clip also gets pose vectors.
 */
export function clip_from_bvh(bvh: Bvh, name: string, dataset: DatasetSkeleton | null): Clip {
	const [rotations, translations] = bvh_to_local(bvh);
	const mismatch =
		dataset === null ? 'the dataset skeleton is not loaded' : skeleton_mismatch(dataset.spec.skeleton, bvh);
	const bones = bone_links(bvh);
	return {
		name,
		skeleton: bvh,
		frames: num_frames(bvh),
		frameTime: bvh.frameTime,
		...world(bvh, rotations, translations),
		bones,
		pathJoint: path_joint(bvh, bones),
		mismatch,
		body: dataset !== null && mismatch === null ? body_note(dataset, bvh) : null,
		encoded: dataset !== null && mismatch === null ? encoded(dataset, bvh, rotations, translations) : null,
	};
}

/**
 * Pose vectors [F * D] as a clip starting at root0 = (x, z, heading), on the dataset skeleton
 * or on `spec`'s body (a clip's own, see Clip.encoded.spec).
 */
export function clip_from_poses(
	dataset: DatasetSkeleton,
	poses: Float64Array,
	root0: ArrayLike<number>,
	name: string,
	spec = dataset.spec,
): Clip {
	const { skeleton } = spec;
	const bones = bone_links(skeleton);
	const [rotations, translations] = decode(spec, poses, root0);
	return {
		name,
		skeleton,
		frames: poses.length / dataset.spec.dim,
		frameTime: 1 / dataset.fps,
		...world(skeleton, rotations, translations),
		bones,
		pathJoint: path_joint(skeleton, bones),
		mismatch: null,
		body: body_note(dataset, skeleton),
		encoded: { poses, root0: Float64Array.from(root0), spec },
	};
}
