/**
 * The browser tests' and the benchmark's view of the Analyse panel (tests/e2e/analyse.mjs,
 * bench/chmm.mjs): `window.__motionLabAnalyse`. It reads the store and, for the benchmark,
 * scores a clip with the loaded model the way the controller does. Nothing in the product calls it.
 */
import { analyse_clip, chmm_features, fit_clip_theta, score_features } from '../../model/chmm';
import type { Analyse } from '../analyse/analyse';
import type { AnalyseResult, ExplorerVerdict } from '../analyse/analyse_state';
import { shown_clip } from '../state';
import type { Store } from '../store';

export interface AnalyseHook {
	readonly open: boolean;
	readonly status: string;
	readonly reason: string;
	readonly result: AnalyseResult | null;
	readonly error: string | null;
	readonly buttonDisabled: boolean;
	readonly explorerVerdict: ExplorerVerdict | null; // the explorer panel's CHMM line
	/** The shown clip's pose vectors, for Python to score the same numbers (tests/e2e/analyse.mjs). */
	shownPoses(): { clip: string; frames: number; pose_dim: number; poses: number[] };
	/**
	 * Milliseconds, for the first `frames` frames of the shown clip: `analyse` the whole of
	 * analyse_clip, `score` its log-likelihoods against every (content, style), `theta` its θ fit.
	 */
	timeShownClip(frames: number): { analyse: number; score: number; theta: number };
}

declare global {
	interface Window {
		__motionLabAnalyse?: AnalyseHook;
	}
}

export function install_analyse_hook(store: Store, analyse: Analyse): () => void {
	const hook: AnalyseHook = {
		get open() {
			return store.getState().analyse.open;
		},
		get status() {
			return store.getState().analyse.model.status;
		},
		get reason() {
			return store.getState().analyse.model.reason;
		},
		get result() {
			return store.getState().analyse.result;
		},
		get error() {
			return store.getState().analyse.error;
		},
		get buttonDisabled() {
			return analyse.panel.button.disabled;
		},
		get explorerVerdict() {
			return store.getState().analyse.explorerVerdict;
		},
		shownPoses() {
			const clip = shown_clip(store.getState());
			if (clip?.encoded == null) throw new Error('the shown clip has no pose vectors');
			const poses = Array.from(clip.encoded.poses);
			return { clip: clip.name, frames: clip.frames, pose_dim: poses.length / clip.frames, poses };
		},
		timeShownClip(frames) {
			const prepared = analyse.controller.model;
			const clip = shown_clip(store.getState());
			if (prepared === null) throw new Error('the CHMMs have not loaded');
			if (clip?.encoded == null || clip.frames < frames)
				throw new Error(`the shown clip has no ${frames} frames of pose vectors`);
			const poseDim = clip.encoded.poses.length / clip.frames;
			const t0 = performance.now();
			const a = analyse_clip(prepared, clip.encoded.poses, frames, poseDim);
			const t1 = performance.now();
			const features = chmm_features(prepared.model, clip.encoded.poses, frames, poseDim);
			const t2 = performance.now();
			score_features(prepared, features);
			const t3 = performance.now();
			const k = prepared.model.thetaDim,
				style = a.bestStyle[a.ranking[0]];
			fit_clip_theta(prepared, a.ranking[0], features, prepared.model.theta.subarray(style * k, (style + 1) * k));
			return { analyse: t1 - t0, score: t3 - t2, theta: performance.now() - t3 };
		},
	};
	window.__motionLabAnalyse = hook;
	return () => {
		delete window.__motionLabAnalyse;
	};
}
