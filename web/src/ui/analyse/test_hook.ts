/**
 * The browser tests' and the benchmark's view of the Analyse panel (tests/e2e/analyse.mjs,
 * bench/chmm.mjs): `window.__motionLabAnalyse`. It reads the store and, for the benchmark,
 * scores a clip with the loaded model the way the controller does. Nothing in the product calls it.
 */
import { analyse_clip } from '../../model/chmm';
import type { Analyse } from './analyse';
import type { AnalyseResult } from './analyse_state';
import { shown_clip } from '../state';
import type { Store } from '../store';

export interface AnalyseHook {
	readonly open: boolean;
	readonly status: string;
	readonly reason: string;
	readonly result: AnalyseResult | null;
	readonly error: string | null;
	readonly buttonDisabled: boolean;
	/** Milliseconds to score the first `frames` frames of the shown clip against every (content, style). */
	timeShownClip(frames: number): number;
}

declare global {
	interface Window {
		__motionLabAnalyse?: AnalyseHook;
	}
}

export function install_analyse_hook(store: Store, analyse: Analyse): () => void {
	const hook: AnalyseHook = {
		get open() { return store.getState().analyse.open; },
		get status() { return store.getState().analyse.model.status; },
		get reason() { return store.getState().analyse.model.reason; },
		get result() { return store.getState().analyse.result; },
		get error() { return store.getState().analyse.error; },
		get buttonDisabled() { return analyse.panel.button.disabled; },
		timeShownClip(frames) {
			const model = analyse.controller.model;
			const clip = shown_clip(store.getState());
			if (model === null) throw new Error('the CHMMs have not loaded');
			if (clip?.encoded == null || clip.frames < frames) throw new Error(`the shown clip has no ${frames} frames of pose vectors`);
			const poseDim = clip.encoded.poses.length / clip.frames;
			const started = performance.now();
			analyse_clip(model, clip.encoded.poses, frames, poseDim);
			return performance.now() - started;
		},
	};
	window.__motionLabAnalyse = hook;
	return () => {
		delete window.__motionLabAnalyse;
	};
}
