/**
 * The browser tests' and benchmarks' view of the app (tests/e2e, bench/decode.mjs,
 * scripts/*_screenshot.mjs), so they can wait for a frame, read an error, or time a decode
 * without scraping the DOM:
 *
 *   window.__motionLab          the app: playback, the shown clip, the last error
 *   window.__motionLabExplorer  the latent explorer (ui/explorer/), raw model runs, decode timing
 *   window.__motionLabIK        the IK mode (ui/ik/)
 *
 * Everything here reads the store and the product objects' read-only getters; what it runs
 * (a raw model run, a timing probe) goes through the explorer controller's worker client,
 * as the app's own decodes do. Nothing in the product calls these.
 */
import { code_prior, LatentIKSolver } from '../../ik/latent';
import type { BackendStatus } from '../../model/backend';
import { Vector3 } from 'three';
import type { FamiliarityReading } from '../../model/familiarity';
import { decoder_macs_per_frame } from '../../model/onnx_models';
import type { Feeds } from '../../model/onnx_runtime';
import type { Viewer } from '../../render/viewer';
import type { Explorer } from '../explorer/explorer';
import { session_key } from '../explorer/controller';
import { explorer_model } from '../explorer/explorer_state';
import { clip_requests, decode_batch, scene_from_clips } from '../explorer/scene';
import type { IK } from '../ik/ik';
import { clip_status } from '../ik/panel';
import { current_frame, shown_clip } from '../state';
import type { Store } from '../store';

type RawTensors = Record<string, { data: number[]; dims: number[] }>;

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
	readonly softwareRendering: boolean; // WebGL on a software rasteriser: drawn without multisampling or shadows (render/stage.ts)
	readonly viewerShadows: boolean; // the renderer draws shadows
}

export interface ExplorerHook {
	readonly active: boolean;
	readonly modelId: string | null;
	readonly models: string[];
	readonly kinds: Record<string, string>;
	readonly idle: boolean; // no decode running or waiting
	readonly unavailable: Record<string, string>;
	readonly loading: boolean;
	readonly ready: boolean; // a model is loaded and a scene decoded
	readonly mode: string;
	readonly frames: number;
	readonly code: number[] | null;
	readonly styleCode: number[] | null;
	readonly style: number;
	readonly sceneRequest: number; // the decode request the shown scene answers
	readonly views: string[];
	readonly notice: string | null;
	readonly recognised: string | null;
	readonly recognisedContent: string | null; // the content classifier's label for the main view
	/** Every label's probability of both classifiers on the main view (content null without a content classifier). */
	readonly recognisedProbabilities: { style: Record<string, number>; content: Record<string, number> | null } | null;
	readonly recognisedRequest: number | null; // the scene request the classifiers' reading is of
	/** The main view's pose vectors [F * D] (a residual view's: the edited clip's). */
	readonly mainPoses: number[] | null;
	/** The pose vectors [F * D] of the dropped clip residual edits start from, at the model's rate, and its encoded window's first frame. */
	anchorPoses(): { poses: number[]; start: number } | null;
	readonly familiarity: FamiliarityReading | null; // the readout of the clip the current code was encoded from
	readonly decodes: number;
	readonly threads: number;
	readonly backend: BackendStatus; // which runtime decodes, and why (model/backend.ts)
	readonly liveTensors: number;
	readonly sessions: number;
	readonly geometries: number;
	readonly textures: number;
	readonly firstFrameMs: number | null;
	readonly isolated: boolean;
	/** World joint positions [F * J * 3] of a view (default: the main one). */
	positions(view?: number): number[];
	/** World joint positions of the clip loaded with Open… (to compare a re-imported export). */
	loadedPositions(): number[] | null;
	/** World joint positions of the dropped clip residual edits start from (ExplorerState.anchor), or null. */
	anchorPositions(): number[] | null;
	exportBvh(): { text: string; name: string } | null;
	codeText(): string;
	scatterMarker(): { x: number; y: number } | null;
	scatterPixel(x: number, y: number): { x: number; y: number };
	/** The current model's decoder or encoder on raw feeds, in the page's worker (the browser parity test). */
	runModel(part: 'decoder' | 'encoder', feeds: RawTensors): Promise<RawTensors>;
	/**
	 * Latent-space IK (ik/latent.ts, default parameters) on the current model through the page's
	 * worker, `steps` tries from `code` (the browser parity test against tests/fixtures/latent_ik_golden.json).
	 */
	latentSolve(problem: {
		code: number[];
		cond: number[] | null;
		pins: { frame: number; effector: number; target: number[]; contact: boolean }[];
		steps: number;
	}): Promise<{ start: number[]; firstStep: number[]; objective: number }>;
	readonly decoderMacsPerFrame: number; // multiply-adds of the current model's decoder per generated frame
	/** Worker-side milliseconds of `reps` runs of any ONNX model (the benchmark's WASM throughput probe). */
	benchOnnx(bytes: number[], inputs: string[], outputs: string[], feeds: RawTensors, reps: number): Promise<number[]>;
	/**
	 * `reps` decodes of the current state's code as the explorer does them, one sequence ('explore')
	 * or the 5 × 5 grid ('grid') of `frames` frames: session.run and FK in the worker, the round
	 * trip (the worker's answer as the page receives it) and the page's scene assembly after it.
	 */
	benchDecode(
		mode: 'explore' | 'grid',
		frames: number,
		reps: number,
	): Promise<{ run: number[]; fk: number[]; roundTrip: number[]; assembly: number[] }>;
}

export interface IKHook {
	readonly active: boolean;
	readonly selected: number;
	readonly mask: number;
	readonly solver: string;
	readonly solves: number;
	readonly stats: { iterations: number; targetErrorCm: number; ms: number } | null;
	readonly logDensity: number | null;
	readonly error: string | null;
	readonly priorsLoaded: boolean;
	readonly choices: { name: string; available: boolean; reason: string }[];
	readonly frame: number; // the frame posed (0 without a clip)
	readonly frames: number; // of the clip being edited (1 without one)
	readonly busy: boolean; // a clip edit is solving
	readonly liveSolving: boolean; // a drag is solving through the model (live), release included
	readonly livePreviews: number; // live drags' decodes shown so far
	/** World joint positions [J * 3] at `frame` of the per-frame edit drawn beside a motion solved through the model (not offset), or null. */
	besideJoints(frame: number): number[] | null;
	readonly lastEdit: Record<string, unknown> | null; // the last clip edit, `contacts` as a count
	readonly clipStatus: string;
	targets(): number[];
	effectors(): number[];
	/** CSS pixels in the canvas of effector i's marker (its target when pinned, else the effector). */
	screenOf(i: number): { x: number; y: number } | null;
	/** World positions [J * 3] of every joint of the app's shown clip at `frame` (what replaced it, after an edit). */
	shownJoints(frame: number): number[];
}

declare global {
	interface Window {
		__motionLab?: MotionLabHook;
		__motionLabExplorer?: ExplorerHook;
		__motionLabIK?: IKHook;
	}
}

const to_feeds = (raw: RawTensors): Feeds =>
	Object.fromEntries(Object.entries(raw).map(([name, t]) => [name, { data: Float32Array.from(t.data), dims: t.dims }]));

/** Installs the three hooks; returns what removes them. */
export function install_test_hooks(store: Store, viewer: Viewer, explorer: Explorer, ik: IK): () => void {
	window.__motionLab = app_hook(store, viewer);
	window.__motionLabExplorer = explorer_hook(store, viewer, explorer);
	window.__motionLabIK = ik_hook(store, viewer, ik);
	return () => {
		delete window.__motionLab;
		delete window.__motionLabExplorer;
		delete window.__motionLabIK;
	};
}

function app_hook(store: Store, viewer: Viewer): MotionLabHook {
	const state = () => store.getState();
	return {
		get frame() {
			return current_frame(state());
		},
		get frames() {
			return shown_clip(state())?.frames ?? 0;
		},
		get playing() {
			return state().playing;
		},
		get clipName() {
			return state().clip?.name ?? null;
		},
		get jointCount() {
			return shown_clip(state())?.skeleton.names.length ?? 0;
		},
		get datasetSkeleton() {
			return state().clip?.mismatch === null;
		},
		get poseDim() {
			const clip = state().clip;
			return clip?.encoded ? clip.encoded.poses.length / clip.frames : 0;
		},
		get referenceShown() {
			return state().clip === null && state().reference !== null;
		},
		get lastError() {
			return state().error;
		},
		get renderedFrames() {
			return viewer.renderedFrames;
		},
		get softwareRendering() {
			return viewer.stage.softwareRendering;
		},
		get viewerShadows() {
			return viewer.stage.renderer.shadowMap.enabled;
		},
	};
}

function explorer_hook(store: Store, viewer: Viewer, explorer: Explorer): ExplorerHook {
	const { controller, panel, view } = explorer,
		stage = viewer.stage;
	const e = () => store.getState().explorer;
	const current = () => {
		const model = explorer_model(e());
		if (model === null || e().loading) throw new Error('no model is loaded');
		return model;
	};
	return {
		get active() {
			return e().active;
		},
		get modelId() {
			return e().modelId;
		},
		get models() {
			return e().models.map((m) => m.id);
		},
		get kinds() {
			return Object.fromEntries(e().models.map((m) => [m.id, m.kind]));
		},
		get idle() {
			return controller.idle;
		},
		get unavailable() {
			return { ...e().unavailable };
		},
		get loading() {
			return e().loading;
		},
		get ready() {
			return e().atlas !== null && e().scene !== null && !e().loading;
		},
		get mode() {
			return e().mode;
		},
		get frames() {
			return e().frames;
		},
		get code() {
			const c = e().code;
			return c === null ? null : Array.from(c);
		},
		get styleCode() {
			const c = e().styleCode;
			return c === null ? null : Array.from(c);
		},
		get style() {
			return e().style;
		},
		get sceneRequest() {
			return e().scene?.request ?? 0;
		},
		get views() {
			return e().scene?.views.map((v) => v.label) ?? [];
		},
		get notice() {
			return e().notice;
		},
		get recognised() {
			const r = e().recognised;
			return r === null ? null : r.style;
		},
		get recognisedContent() {
			return e().recognised?.content?.label ?? null;
		},
		get recognisedProbabilities() {
			return e().recognised?.probabilities ?? null;
		},
		get recognisedRequest() {
			return e().recognised?.request ?? null;
		},
		get mainPoses() {
			const scene = e().scene;
			const poses = scene?.views[scene.main]?.clip.encoded?.poses;
			return poses ? Array.from(poses) : null;
		},
		anchorPoses() {
			const anchor = e().anchor;
			const poses = anchor?.clip?.encoded?.poses;
			return poses ? { poses: Array.from(poses), start: anchor!.clipStart } : null;
		},
		get familiarity() {
			return e().familiarity;
		},
		get decodes() {
			return controller.decodes;
		},
		get threads() {
			return controller.threads;
		},
		get backend() {
			return e().backend;
		},
		get liveTensors() {
			return controller.client.liveTensors;
		},
		get sessions() {
			return controller.client.sessions;
		},
		get geometries() {
			return stage.renderer.info.memory.geometries;
		},
		get textures() {
			return stage.renderer.info.memory.textures;
		},
		get firstFrameMs() {
			return view.firstShownAt;
		},
		get isolated() {
			return crossOriginIsolated;
		},
		positions(index) {
			const scene = e().scene;
			if (scene === null) return [];
			return Array.from(scene.views[index ?? scene.main].clip.positions);
		},
		loadedPositions() {
			const clip = store.getState().clip;
			return clip === null ? null : Array.from(clip.positions);
		},
		anchorPositions() {
			const clip = e().anchor?.clip ?? null;
			return clip === null ? null : Array.from(clip.positions);
		},
		exportBvh: () => panel.exportText(),
		codeText: () => panel.shownCode,
		scatterMarker: () => panel.scatterView.markerAt(),
		scatterPixel: (x, y) => panel.scatterView.toPixel(x, y),
		async runModel(part, feeds) {
			const model = current(),
				key = session_key(model.id, part);
			await controller.loadSession(key, part === 'decoder' ? model.decoder : model.encoder);
			const { outputs } = await controller.client.run(key, to_feeds(feeds));
			return Object.fromEntries(
				Object.entries(outputs).map(([name, t]) => [name, { data: Array.from(t.data), dims: t.dims }]),
			);
		},
		async latentSolve({ code, cond, pins, steps }) {
			const model = current(),
				atlas = e().atlas,
				dataset = store.getState().dataset;
			if (atlas === null || dataset === null) throw new Error('no model is loaded');
			await controller.loadSession(session_key(model.id, 'decoder'), model.decoder);
			const { mean, cholesky } = atlas.codeGaussian;
			const solver = new LatentIKSolver(
				dataset,
				controller.batch_decode(model),
				code_prior(model.prior, mean, cholesky),
			);
			await solver.begin({ code, cond: cond === null ? null : Float32Array.from(cond), pins, inPlace: false });
			const start = Array.from(solver.distances());
			for (let i = 0; i < steps; i++) await solver.step();
			return { start, firstStep: Array.from(solver.firstStep ?? []), objective: solver.objective };
		},
		get decoderMacsPerFrame() {
			const m = explorer_model(e());
			return m === null ? NaN : decoder_macs_per_frame(m);
		},
		async benchOnnx(bytes, inputs, outputs, feeds, reps) {
			current(); // the runtime has started with a model
			const client = controller.client,
				probe = to_feeds(feeds);
			await client.load('bench/probe', 'probe.onnx', Uint8Array.from(bytes).buffer, inputs, outputs);
			const times: number[] = [];
			try {
				for (let r = 0; r < reps; r++) {
					const copy: Feeds = Object.fromEntries(
						Object.entries(probe).map(([name, t]) => [name, { data: t.data.slice(), dims: t.dims }]),
					);
					times.push((await client.run('bench/probe', copy)).ms);
				}
			} finally {
				await client.release('bench/probe');
			}
			return times;
		},
		async benchDecode(mode, frames, reps) {
			const model = current(),
				state = e(),
				dataset = store.getState().dataset,
				key = session_key(model.id, 'decoder');
			if (state.atlas === null || state.code === null || dataset === null) throw new Error('no model is loaded');
			await controller.loadSession(key, model.decoder);
			await controller.client.setDataset(dataset);
			const run: number[] = [],
				fk: number[] = [],
				roundTrip: number[] = [],
				assembly: number[] = [];
			for (let r = 0; r < reps; r++) {
				const batch = decode_batch({ ...state, mode, frames }, model, state.atlas)!;
				const start = performance.now();
				const result = await controller.client.decodeClips(key, batch.feeds, clip_requests(batch));
				const answered = performance.now();
				scene_from_clips(batch, result.clips, dataset, 0);
				assembly.push(performance.now() - answered);
				roundTrip.push(answered - start);
				run.push(result.ms);
				fk.push(result.fkMs);
			}
			return { run, fk, roundTrip, assembly };
		},
	};
}

function ik_hook(store: Store, viewer: Viewer, ik: IK): IKHook {
	const state = () => store.getState().ik,
		session = () => ik.controller.session,
		view = () => state().session;
	const point = new Vector3();
	return {
		get active() {
			return state().active;
		},
		get selected() {
			return state().active ? state().selected : -1;
		},
		get mask() {
			return view()?.mask ?? 0;
		},
		get solver() {
			return view()?.solver ?? '';
		},
		get solves() {
			return view()?.solves ?? 0;
		},
		get stats() {
			return view()?.stats ?? null;
		},
		get logDensity() {
			return view()?.logDensity ?? null;
		},
		get error() {
			return view()?.error ?? null;
		},
		get priorsLoaded() {
			return state().priors.loaded;
		},
		get choices() {
			return view()?.choices ?? [];
		},
		get frame() {
			return view()?.frame ?? 0;
		},
		get frames() {
			return view()?.frames ?? 1;
		},
		get busy() {
			return state().job !== null;
		},
		get liveSolving() {
			return ik.controller.liveSolving;
		},
		get livePreviews() {
			return ik.controller.livePreviews;
		},
		besideJoints(frame) {
			const clip = state().compare ? ik.controller.comparison : null;
			if (clip === null) return null;
			const joints = clip.skeleton.names.length;
			return Array.from(clip.positions.subarray(3 * joints * frame, 3 * joints * (frame + 1)));
		},
		get lastEdit() {
			const edit = view()?.lastEdit;
			return edit ? { ...edit, contacts: edit.contacts?.length } : null;
		},
		get clipStatus() {
			return clip_status(state());
		},
		targets: () => Array.from(session()?.targets ?? []),
		effectors: () => Array.from(session()?.effectors ?? []),
		screenOf(i) {
			const s = session();
			if (s === null) return null;
			const from = s.pinned(i) ? s.targets : s.effectors,
				canvas = viewer.stage.renderer.domElement;
			point.set(from[3 * i], from[3 * i + 1], from[3 * i + 2]).project(viewer.stage.camera);
			return { x: ((point.x + 1) / 2) * canvas.clientWidth, y: ((1 - point.y) / 2) * canvas.clientHeight };
		},
		shownJoints(frame) {
			const clip = shown_clip(store.getState());
			if (!clip || frame < 0 || frame >= clip.frames) return [];
			const n = 3 * clip.skeleton.names.length;
			return Array.from(clip.positions.subarray(frame * n, (frame + 1) * n));
		},
	};
}
