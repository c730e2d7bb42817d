/**
 * The explorer's output: the motion on screen as a BVH of the dataset skeleton, and, when
 * it came from a BVH retargeted from the user's own skeleton, on that skeleton too (its
 * frame rate, units and up axis: retarget/own_motion.ts, the same path as IK's export).
 *
 * The file carries no comment lines: Blender's importer requires the first line to be
 * HIERARCHY ("This is not a BVH file") and three.js's BVHLoader misreads anything before
 * it, so the model and the data licence go into the file name instead, e.g.
 * `motion-lab_asae-delta_CC-BY-NC-4.0.bvh` (the panel says so next to the button).
 */
import { write_bvh } from '../../skeleton/bvh';
import type { Clip } from '../../skeleton/clip';
import { decode, local_to_bvh } from '../../skeleton/pose';
import type { DatasetSkeleton } from '../../skeleton/skeleton_file';
import { type OwnSkeleton, own_skeleton_bvh } from '../../retarget/own_motion';

export const LICENCE_TAG = 'CC-BY-NC-4.0';

/** BVH text of a decoded clip, exactly as shown (same root start, same joint positions). */
export function clip_bvh(dataset: DatasetSkeleton, clip: Clip): string {
	if (clip.encoded === null) throw new Error(`${clip.name}: no pose vectors to export`);
	const [rotations, translations] = decode(dataset.spec, clip.encoded.poses, clip.encoded.root0);
	return write_bvh(local_to_bvh(dataset.spec.skeleton, rotations, translations, clip.frameTime));
}

/** The main view's motion on the user's skeleton `own`, at its frame rate, in its units and up axis. */
export function clip_bvh_on_own_skeleton(dataset: DatasetSkeleton, clip: Clip, own: OwnSkeleton): string {
	if (clip.encoded === null) throw new Error(`${clip.name}: no pose vectors to export`);
	return write_bvh(own_skeleton_bvh(own, dataset, clip.encoded.poses, clip.encoded.root0, clip.frameTime));
}

/** `text` as a part of a file name: runs of anything but letters, digits, '.', '_' and '-' become one '-'. */
export const file_safe = (text: string): string => text.replace(/[^A-Za-z0-9._-]+/g, '-').replace(/^-+|-+$/g, '');

/**
 * 'motion-lab_casae-delta_elderly_CC-BY-NC-4.0.bvh': model, an optional tag, the data
 * licence; an export on the user's skeleton adds 'on-<its file>'.
 */
export function export_file_name(modelId: string, tag: string | null, ownSource: string | null = null): string {
	const on = ownSource === null ? [] : [`on-${file_safe(ownSource.replace(/\.bvh$/i, ''))}`];
	return (
		['motion-lab', file_safe(modelId), ...(tag ? [file_safe(tag)] : []), ...on, LICENCE_TAG]
			.filter((p) => p !== '')
			.join('_') + '.bvh'
	);
}
