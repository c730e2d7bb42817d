/**
 * The latent explorer's part of the app state (`AppState.explorer`), replaced, never
 * mutated, by explorer_actions.ts. Codes are Float32Array treated as immutable values:
 * an action that changes one makes a new array.
 *
 * "The current code" (code, styleCode, style) is what every mode starts from: Explore shows
 * it, Grid varies two of its components, Styles decodes it with every style, Transfer puts
 * the content clip's code into `code` and the style clip's into `styleCode` (decoded at
 * `transfer.strength` of the way from the content clip's own style code); Interpolate runs
 * from its own code A to code B.
 *
 * Residual editing: when the current code was encoded from a user's clip (`anchor`), Explore,
 * Grid, Styles and Transfer show that clip changed by what the model changes, clip ⊕ (D(z′) ⊖
 * D(z)) (skeleton/pose.ts residual_edit), so the clip's own detail survives every edit, and
 * the plain decode D(z′) beside it; `residual` off shows the plain decode alone.
 */
import type { BackendStatus } from '../../model/backend';
import type { Atlas } from '../../model/atlas';
import type { FamiliarityReading } from '../../model/familiarity';
import { type BlendCurve, trajectory } from '../../model/latent';
import type { ClassifierInfo, ModelInfo } from '../../model/onnx_models';
import type { SharedCode } from '../../model/code_text';
import type { Clip } from '../../skeleton/clip';
import type { OwnSkeleton } from '../../retarget/own_motion';

export const EXPLORER_MODES = ['explore', 'grid', 'interpolate', 'styles', 'transfer'] as const;
export type ExplorerMode = (typeof EXPLORER_MODES)[number];
export type SliderBasis = 'dims' | 'pca';

/** The transfer's strength: 0 decodes the content clip with its own style code, 1 with the style clip's, above 1 past it. */
export const TRANSFER_STRENGTH = { min: 0, max: 1.5, step: 0.05 } as const;

export const MIN_FRAMES = 10;
export const MAX_FRAMES = 600;
export const DEFAULT_FRAMES = 120;

/** A code and where it came from: a prior sample, an atlas clip, a dropped BVH. */
export interface CodeSource {
	label: string;
	code: Float32Array; // [Z]
	styleCode: Float32Array | null; // [k], DASAE
	style: number | null; // the clip's style label (index into the model's styles), if known
	clip: Clip | null; // a dropped BVH's own motion, resampled to the model's fps
	clipStart: number; // the clip's frame where the window the code was encoded from starts (0 without a clip)
	own: OwnSkeleton | null; // the user's skeleton a dropped BVH was retargeted from, for exports back onto it
	familiarity: FamiliarityReading | null; // how well the model reconstructs the encoded clip (every window), else null
}

export interface ExplorerView {
	label: string; // shown above the skeleton ('' for none)
	sideLabel: string; // shown to its left (a grid's row values)
	clip: Clip;
	look: 'main' | 'other';
}

/** What the 3-D view shows: decoded clips in a row or a grid; `main` is played, exported, classified. */
export interface ExplorerScene {
	request: number; // the decode request it answers
	latest: boolean; // no newer input waited while it was decoded: what the verdicts judge (mid-drag scenes are not)
	layout: 'single' | 'row' | 'grid';
	layoutKey: string; // the camera is re-framed when this changes, not on every decode
	views: ExplorerView[];
	main: number;
	columns: number;
}

export interface ExplorerState {
	active: boolean; // the panel is open and the 3-D view shows the explorer's motion
	manifestError: string | null; // the manifest could not be read: no models
	models: ModelInfo[]; // valid manifest entries
	unavailable: Record<string, string>; // model id → why it cannot be used (bad entry, missing or corrupt file)
	classifier: ClassifierInfo | null; // the style classifier
	contentClassifier: ClassifierInfo | null;
	modelId: string | null;
	loading: boolean;
	atlas: Atlas | null; // of modelId, once loaded
	mode: ExplorerMode;
	basis: SliderBasis;
	frames: number; // sequence length T
	code: Float32Array | null; // [Z]
	styleCode: Float32Array | null; // [k], DASAE
	style: number; // index into the model's styles (conditional models; DASAE: the centroid picked)
	origin: string; // where the current code came from, shown in the panel
	own: OwnSkeleton | null; // the user's skeleton the current code was encoded from (a retargeted BVH), else null
	familiarity: FamiliarityReading | null; // of the clip the current code was encoded from, else null
	anchor: CodeSource | null; // the user's clip (a dropped BVH) the current code was encoded from, else null
	residual: boolean; // with an anchor, edits show the clip changed by the model's change (scene.ts), not the plain decode
	samples: number; // prior samples drawn so far (the seed of the next one)
	grid: { axes: [number, number]; basis: SliderBasis; range: number; inPlace: boolean };
	interp: { a: CodeSource | null; b: CodeSource | null; duration: number; curve: BlendCurve };
	transfer: { content: CodeSource | null; style: CodeSource | null; strength: number };
	pendingCode: SharedCode | null; // a pasted code for a model still loading
	scene: ExplorerScene | null;
	// the style classifier on the main view, and the content classifier's reading when the manifest has one;
	// `probabilities` every label's, e.g. {style: {neutral: 0.02, elderly: 0.91, …}, content: {walk: 0.97, …}}
	recognised: {
		style: string;
		probability: number;
		content: { label: string; probability: number } | null;
		probabilities: { style: Record<string, number>; content: Record<string, number> | null };
		request: number; // the scene's (ExplorerScene.request) whose main view was read
	} | null;
	notice: string | null; // the panel's last message (a rejected paste, a dropped file of another skeleton)
	runtime: { loaded: number; total: number; ready: boolean; threads: number }; // the WASM runtime's download (bytes), start and threads
	backend: BackendStatus; // which runtime decodes, and why (model/backend.ts)
}

export function initial_explorer(): ExplorerState {
	return {
		active: false,
		manifestError: null,
		models: [],
		unavailable: {},
		classifier: null,
		contentClassifier: null,
		modelId: null,
		loading: false,
		atlas: null,
		mode: 'explore',
		basis: 'dims',
		frames: DEFAULT_FRAMES,
		code: null,
		styleCode: null,
		style: 0,
		origin: '',
		own: null,
		familiarity: null,
		anchor: null,
		residual: true,
		samples: 0,
		grid: { axes: [7, 24], basis: 'dims', range: 2, inPlace: true }, // thesis fig. 8.3: components 8 and 25, −2 … +2
		interp: { a: null, b: null, duration: 60, curve: 'smooth' },
		transfer: { content: null, style: null, strength: 1 },
		pendingCode: null,
		scene: null,
		recognised: null,
		notice: null,
		runtime: { loaded: 0, total: 0, ready: false, threads: 1 },
		backend: { phase: 'pending', requested: 'auto' },
	};
}

export function explorer_model(state: ExplorerState): ModelInfo | null {
	return state.models.find((m) => m.id === state.modelId) ?? null;
}

/**
 * The style code a transfer decodes with: the content clip's own style code moved `strength`
 * of the way to the current (the style clip's) style code, e_s = (1 − s)·own + s·target. The
 * current style code itself at strength 1, or when the content clip's own is not known (the
 * content is the current code).
 */
export function transfer_style_code(state: ExplorerState): Float32Array | null {
	const own = state.transfer.content?.styleCode ?? null,
		target = state.styleCode;
	if (own === null || target === null || state.transfer.strength === 1) return target;
	return trajectory(own, target, Float64Array.of(state.transfer.strength));
}

/** The decoded clip the playback bar plays, when the explorer is showing one. */
export function explorer_main_clip(state: ExplorerState): Clip | null {
	if (!state.active || state.scene === null) return null;
	return state.scene.views[state.scene.main]?.clip ?? null;
}

/**
 * The user's skeleton the main view's motion came from, or null: code A's (else B's) in an
 * interpolation, an unset end being the current code; the current code's otherwise, which in
 * a transfer is the content clip's, and which grids and styles vary without changing whose
 * motion it is.
 */
export function own_skeleton_of(state: ExplorerState): OwnSkeleton | null {
	if (state.mode !== 'interpolate') return state.own;
	const end = (source: CodeSource | null) => (source === null ? state.own : source.own);
	return end(state.interp.a) ?? end(state.interp.b);
}
