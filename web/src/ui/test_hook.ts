/**
 * `window.__motionLab`: a read-only view of the app for the browser tests (tests/e2e),
 * so they can wait for a frame or read an error without scraping the DOM.
 */
import type { Store } from './store';
import { current_frame, shown_clip } from './state';

export interface MotionLabHook {
	readonly frame: number;
	readonly frames: number;
	readonly playing: boolean;
	readonly clipName: string | null; // the loaded clip; null while the reference pose shows
	readonly jointCount: number;
	readonly datasetSkeleton: boolean; // the loaded clip uses the dataset skeleton
	readonly poseDim: number; // 0 unless pose vectors are available
	readonly referenceShown: boolean;
	readonly lastError: string | null;
	readonly renderedFrames: number;
}

declare global {
	interface Window {
		__motionLab?: MotionLabHook;
	}
}

export function install_test_hook(store: Store, renderedFrames: () => number): void {
	const state = () => store.getState();
	window.__motionLab = {
		get frame() { return current_frame(state()); },
		get frames() { return shown_clip(state())?.frames ?? 0; },
		get playing() { return state().playing; },
		get clipName() { return state().clip?.name ?? null; },
		get jointCount() { return shown_clip(state())?.skeleton.names.length ?? 0; },
		get datasetSkeleton() { return state().clip?.mismatch === null; },
		get poseDim() {
			const clip = state().clip;
			return clip?.encoded ? clip.encoded.poses.length / clip.frames : 0;
		},
		get referenceShown() { return state().clip === null && state().reference !== null; },
		get lastError() { return state().error; },
		get renderedFrames() { return renderedFrames(); },
	};
}
