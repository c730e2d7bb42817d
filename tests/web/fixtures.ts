/** Paths and loaders for the fixtures training writes (python -m training fixtures). */
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { type Bvh, num_frames } from '../../web/src/skeleton/bvh';
import { bvh_to_local, forward_kinematics } from '../../web/src/skeleton/fk';
import { type DatasetSkeleton, read_skeleton_file } from '../../web/src/skeleton/skeleton_file';
import type { AppState } from '../../web/src/ui/state';
import type { Store } from '../../web/src/ui/store';

export const repo = (path: string): string => fileURLToPath(new URL(`../../${path}`, import.meta.url));

export const readText = (path: string): string => readFileSync(repo(path), 'utf8');

export const readJson = (path: string): unknown => JSON.parse(readText(path));

export const datasetSkeleton = (): DatasetSkeleton =>
	read_skeleton_file(readJson('public/skeleton.json'), 'public/skeleton.json');

/** ‖a − b‖ / ‖b‖: how far a vector is from a reference, relative to the reference's size. */
export function relative_error(a: ArrayLike<number>, b: ArrayLike<number>): number {
	let d = 0,
		n = 0;
	for (let i = 0; i < b.length; i++) {
		d += (a[i] - b[i]) ** 2;
		n += b[i] ** 2;
	}
	return Math.sqrt(d / n);
}

/** World position of the root joint in the last frame minus the first's. */
export function root_travel(bvh: Bvh): number[] {
	const [rotations, translations] = bvh_to_local(bvh);
	const positions = new Float64Array(translations.length);
	forward_kinematics(new Float64Array(rotations.length), positions, bvh.parents, rotations, translations);
	const J = bvh.names.length,
		last = num_frames(bvh) - 1;
	return [0, 1, 2].map((k) => positions[3 * last * J + k] - positions[k]);
}

/**
 * Resolves when the store's state satisfies `predicate` (checked now and after every change).
 * It waits on the state, never on a clock: on a slow or busy machine it is only later, and a
 * state that never comes is caught by vitest's testTimeout (vitest.config.ts), a hang guard.
 */
export function until_state(store: Store, predicate: (state: AppState) => boolean): Promise<void> {
	return new Promise((resolve) => {
		if (predicate(store.getState())) return resolve();
		const unsubscribe = store.subscribe(() => {
			if (!predicate(store.getState())) return;
			unsubscribe();
			resolve();
		});
	});
}
