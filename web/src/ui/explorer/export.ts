/**
 * The explorer's output: the motion on screen as a BVH of the dataset skeleton.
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

export const LICENCE_TAG = 'CC-BY-NC-4.0';

/** BVH text of a decoded clip, exactly as shown (same root start, same joint positions). */
export function clip_bvh(dataset: DatasetSkeleton, clip: Clip): string {
	if (clip.encoded === null) throw new Error(`${clip.name}: no pose vectors to export`);
	const [rotations, translations] = decode(dataset.spec, clip.encoded.poses, clip.encoded.root0);
	return write_bvh(local_to_bvh(dataset.spec.skeleton, rotations, translations, clip.frameTime));
}

/** 'motion-lab_casae-delta_elderly_CC-BY-NC-4.0.bvh': model, an optional tag, the data licence. */
export function export_file_name(modelId: string, tag: string | null): string {
	const safe = (text: string) => text.replace(/[^A-Za-z0-9._-]+/g, '-').replace(/^-+|-+$/g, '');
	return ['motion-lab', safe(modelId), ...(tag ? [safe(tag)] : []), LICENCE_TAG].filter((p) => p !== '').join('_') + '.bvh';
}
