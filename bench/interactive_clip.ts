/**
 * bench/interactive.mjs's long clip: decoded pose vectors [F * D] as a BVH of the dataset
 * skeleton (pose.ts decode → local_to_bvh → write_bvh, as the explorer's Export BVH does),
 * so the benchmark opens it the way a user opens a file.
 */
import { write_bvh } from '../web/src/skeleton/bvh';
import { decode, local_to_bvh } from '../web/src/skeleton/pose';
import { read_skeleton_file } from '../web/src/skeleton/skeleton_file';

export function poses_to_bvh(skeletonJson: unknown, poses: ArrayLike<number>): string {
	const dataset = read_skeleton_file(skeletonJson, 'skeleton.json');
	const [rotations, translations] = decode(dataset.spec, Float64Array.from(poses), [0, 0, 0]);
	return write_bvh(local_to_bvh(dataset.spec.skeleton, rotations, translations, 1 / dataset.fps));
}
