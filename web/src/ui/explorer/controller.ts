/**
 * The explorer's engine: it reads the manifest's models, loads a model's decoder (into the
 * worker) and atlas when one is selected, decodes whatever the state asks for with
 * latest-request-wins scheduling, encodes dropped BVH files with the exported encoder (and
 * measures how familiar each is to the model, model/familiarity.ts), and runs the style
 * classifier on the motion shown. It only reports results through actions.
 *
 *   const controller = new ExplorerController(store, manifestPromise, { preferred: 'asae-delta', threads: 2 });
 *   controller.encodeBvh(text, 'walk.bvh', 'style');   // a DASAE style source
 *   controller.dispose();
 */
import { type BackendChoice, type BackendRequest, probe_cases, wasm_choice } from '../../model/backend';
import { load_atlas } from '../../model/atlas';
import { measure_familiarity } from '../../model/familiarity';
import { fetch_verified } from '../../io/fetch_verified';
import type { JsonObject } from '../../fields';
import type { Manifest } from '../../model/manifest';
import { KINDS } from '../../model/model_kinds';
import { OnnxClient, LatestOnly } from '../../model/onnx_client';
import {
	type ClassifierInfo,
	type ClassifierLabel,
	type ModelInfo,
	type OnnxFile,
	read_classifier,
	read_model_entry,
} from '../../model/onnx_models';
import type { Feeds } from '../../model/onnx_runtime';
import type { BatchDecode } from '../../ik/latent';
import { held_code_decoder, one_hot } from '../../model/latent';
import { resample_poses } from '../../skeleton/resample';
import { BvhError, parse_bvh } from '../../skeleton/bvh';
import { clip_from_poses } from '../../skeleton/clip';
import { Lifecycle } from '../lifecycle';
import type { AppState } from '../state';
import type { Store } from '../store';
import type { CodeSource, ExplorerState } from './explorer_state';
import { explorer_model } from './explorer_state';
import { clip_requests, decode_batch, scene_from_clips } from './scene';
import { saved_mapping } from '../mapping/mapping_state';
import { load_own_motion } from '../../retarget/own_motion';
import { Settle } from '../settle';

export interface ControllerOptions {
	preferred: string | null; // model to select first (?explore=<id>)
	threads: number; // ORT WASM threads (1 without cross-origin isolation)
	wasmBase: string; // same-origin folder of the ORT runtime
	backend: BackendRequest; // ?backend=: 'auto' probes WebGPU after the first motion (model/backend.ts)
}

/** How long the explorer's motion stays unchanged before WebGPU is probed: the probe's timed runs then wait for nobody. */
export const BACKEND_SETTLE_MS = 1000;

export type EncodePurpose = 'current' | 'content' | 'style' | 'a' | 'b';

/** The worker's session name of a model's decoder or encoder. */
export const session_key = (id: string, part: 'decoder' | 'encoder'): string => `${id}/${part}`;
const CLASSIFIER_KEYS: Record<ClassifierLabel, string> = { style: 'style-classifier', content: 'content-classifier' };
/** A classifier's reading of a window: its most probable label, and every label's probability. */
interface Reading {
	label: string;
	probability: number;
	probabilities: Record<string, number>;
}

/** The explorer inputs a decode depends on; a change of any (by identity) asks for a new decode. */
function decode_inputs(state: AppState): unknown[] {
	const e = state.explorer;
	return [
		e.active,
		e.modelId,
		e.loading,
		e.atlas,
		e.code,
		e.styleCode,
		e.style,
		e.frames,
		e.mode,
		e.grid,
		e.interp,
		e.transfer,
		e.anchor,
		e.residual,
		state.dataset,
	];
}

function error_text(error: unknown): string {
	return error instanceof Error ? error.message : String(error);
}

export class ExplorerController {
	readonly client: OnnxClient;
	private readonly life = new Lifecycle();
	private readonly decodeLane = new LatestOnly<void>();
	private readonly classifyLane = new LatestOnly<void>();
	private readonly classifySettle = this.life.own(new Settle()); // the classifier waits for the scene to settle (ui/settle.ts)
	private readonly backendSettle = this.life.own(new Settle(BACKEND_SETTLE_MS)); // and the WebGPU probe, longer
	private started = false;
	private warming = false; // warm() has started the runtime and the default model
	private runtime: Promise<{ threads: number; isolated: boolean }> | null = null;
	private readonly loads = new Map<string, Promise<unknown>>(); // what has been (or is being) loaded once: sessions, atlases
	private lastInputs: unknown[] = [];
	private requests = 0;
	private decoded = 0;
	private workerThreads = 1;

	constructor(
		private readonly store: Store,
		private readonly manifestPromise: Promise<Manifest>,
		private readonly options: ControllerOptions,
	) {
		this.client = this.life.own(
			new OnnxClient(() => new Worker(new URL('../../model/decoder_worker.ts', import.meta.url), { type: 'module' })),
		);
		this.client.onProgress = ({ loaded, total }) =>
			this.store.dispatch('explorerRuntime', { loaded, total, ready: false });
		const requested = options.backend;
		this.store.dispatch('explorerBackend', {
			status:
				requested === 'wasm' ? { phase: 'chosen', choice: wasm_choice(requested) } : { phase: 'pending', requested },
		});
		this.life.follow(store, (state, previous) => this.onChange(state, previous));
	}

	dispose(): void {
		this.life.dispose();
	}

	/** `model`'s decoder (loaded while the explorer shows it) through the worker, as latent-space IK decodes. */
	batch_decode(model: ModelInfo): BatchDecode {
		const key = session_key(model.id, 'decoder');
		return held_code_decoder(model, async (feeds) => (await this.client.run(key, feeds)).outputs);
	}

	/** Parses, checks, resamples and encodes a dropped BVH; the code becomes the current one, a transfer source, or an interpolation end. */
	async encodeBvh(text: string, name: string, purpose: EncodePurpose): Promise<void> {
		try {
			const source = await this.encodeText(text, name);
			if (source === null) return;
			if (purpose === 'content' || purpose === 'style')
				this.store.dispatch('setTransferSource', { slot: purpose, from: { source } });
			else if (purpose === 'current') this.store.dispatch('useEncoded', { source });
			else {
				this.store.dispatch('useEncoded', { source });
				this.store.dispatch('setInterpolationEnd', { end: purpose, from: 'current' });
			}
		} catch (error) {
			this.report(error instanceof BvhError ? error.message : `${name}: ${error_text(error)}`);
		}
	}

	/** No decode, classification or WebGPU probe is running or waiting. */
	get idle(): boolean {
		const probing = this.backendSettle.pending || this.store.getState().explorer.backend.phase === 'measuring';
		return !this.decodeLane.busy && !this.classifyLane.busy && !this.classifySettle.pending && !probing;
	}

	/** Decodes finished so far. */
	get decodes(): number {
		return this.decoded;
	}

	/** onnxruntime-web's WASM threads in the worker (1 until the runtime has started). */
	get threads(): number {
		return this.workerThreads;
	}

	/**
	 * Loads an ONNX file (a decoder, an encoder, the style classifier) into the worker as
	 * session `key`, once: later calls wait for the same load; a failed load is forgotten,
	 * so a later call tries again (the file fixed). The runtime starts (fetching and
	 * compiling its WASM) while the file downloads.
	 */
	loadSession(key: string, file: OnnxFile): Promise<void> {
		return this.once(`session ${key}`, async () => {
			const [, bytes] = await Promise.all([this.ensureRuntime(), fetch_verified(file.ref)]);
			// session_key's: only decoders may move to WebGPU, and not when ?backend=wasm rules it out
			const accelerable = key.endsWith('/decoder') && this.options.backend !== 'wasm';
			await this.client.load(key, file.ref.url.pathname, bytes, file.inputs, file.outputs, accelerable);
		});
	}

	/**
	 * Starts what opening the explorer will need, without opening it: the WASM runtime (15 MB)
	 * and the default model's decoder and atlas (the pointer is near Explore, or it has the
	 * focus). Opening then finds them loading or loaded; a failure here is retried and
	 * reported by the real load.
	 */
	warm(): void {
		if (this.started || this.warming) return;
		this.warming = true;
		void this.prefetch().catch(() => undefined);
	}

	private async prefetch(): Promise<void> {
		const runtime = this.ensureRuntime();
		runtime.catch(() => undefined); // reported by start() when the explorer opens
		const manifest = await this.manifestPromise;
		const usable: ModelInfo[] = [];
		for (const entry of manifest.models) {
			try {
				usable.push(read_model_entry(entry, manifest.url, manifest.poseDim));
			} catch {
				// an unusable entry: the explorer reports it when it opens
			}
		}
		const model = usable.find((m) => m.id === this.options.preferred) ?? usable[0];
		if (model === undefined) return;
		await Promise.all([
			this.loadSession(session_key(model.id, 'decoder'), model.decoder),
			this.once(`atlas ${model.id}`, () => load_atlas(model.atlas, model)),
		]);
	}

	private once<T>(key: string, make: () => Promise<T>): Promise<T> {
		let loading = this.loads.get(key) as Promise<T> | undefined;
		if (loading === undefined) {
			loading = make();
			this.loads.set(key, loading);
			loading.catch(() => this.loads.delete(key));
		}
		return loading;
	}

	private report(message: string): void {
		this.store.dispatch('explorerNotice', { message });
		this.store.dispatch('showError', { message });
	}

	private onChange(state: AppState, previous: AppState | null): void {
		const e = state.explorer;
		if (e.active && !this.started) {
			this.started = true;
			void this.start();
		}
		// A file opened onto the page while the explorer shows is what the user wants to see.
		// (Dispatched after this change has reached every listener, not from inside it.)
		if (
			previous !== null &&
			state.clip !== previous.clip &&
			state.clip !== null &&
			e.active &&
			previous.explorer.active
		) {
			queueMicrotask(() => {
				if (this.store.getState().explorer.active) this.store.dispatch('toggleExplorer');
			});
			return;
		}
		if (
			e.active &&
			e.loading &&
			e.modelId !== null &&
			(previous === null || !previous.explorer.loading || previous.explorer.modelId !== e.modelId)
		) {
			void this.loadModel(e.modelId);
		}
		const inputs = decode_inputs(state);
		if (e.active && inputs.some((v, i) => v !== this.lastInputs[i])) {
			this.lastInputs = inputs;
			void this.decodeLane.submit(() => this.decodeNow()).catch((error) => this.report(error_text(error)));
		}
		// Only a scene no newer input waited behind is classified: mid-drag ones would queue a
		// classification in the worker ahead of the next decode.
		if (
			e.active &&
			e.scene !== null &&
			e.backend.phase === 'pending' &&
			(previous === null || e.scene !== previous.explorer.scene)
		)
			this.backendSettle.schedule(() => void this.probeBackend());
		if (
			e.active &&
			e.scene !== null &&
			e.classifier !== null &&
			(previous === null || e.scene !== previous.explorer.scene)
		) {
			if (!e.scene.latest) this.classifySettle.dispose();
			else
				this.classifySettle.schedule(() => {
					void this.classifyLane.submit(() => this.classifyNow()).catch((error) => this.report(error_text(error)));
				});
		}
	}

	private ensureRuntime(): Promise<{ threads: number; isolated: boolean }> {
		this.runtime ??= this.client.init(this.options.wasmBase, this.options.threads).then((info) => {
			this.workerThreads = info.threads;
			const { total } = this.store.getState().explorer.runtime;
			this.store.dispatch('explorerRuntime', { loaded: total, total, ready: true, threads: info.threads });
			return info;
		});
		return this.runtime;
	}

	/** Reads the manifest's model entries; a bad entry makes that model unavailable, not the others. */
	private async start(): Promise<void> {
		void this.ensureRuntime().catch((error) => this.report(error_text(error))); // WASM download and compile overlap the manifest
		let manifest: Manifest;
		try {
			manifest = await this.manifestPromise;
		} catch (error) {
			this.store.dispatch('explorerModels', {
				models: [],
				unavailable: {},
				classifier: null,
				contentClassifier: null,
				manifestError: error_text(error),
				preferred: null,
			});
			return;
		}
		const models: ModelInfo[] = [],
			unavailable: Record<string, string> = {};
		manifest.models.forEach((entry, i) => {
			try {
				models.push(read_model_entry(entry, manifest.url, manifest.poseDim));
			} catch (error) {
				const id =
					entry.has('id') && typeof entry.get('id') === 'string' ? (entry.get('id') as string) : `models[${i}]`;
				unavailable[id] = error_text(error);
			}
		});
		const classifier = this.readClassifier(manifest.styleClassifier, manifest.url, 'style'),
			contentClassifier = this.readClassifier(manifest.contentClassifier, manifest.url, 'content');
		this.store.dispatch('explorerModels', {
			models,
			unavailable,
			classifier,
			contentClassifier,
			manifestError: null,
			preferred: this.options.preferred,
		});
	}

	/** A classifier's manifest entry read, or null (a bad entry reported: the page works without it). */
	private readClassifier(entry: JsonObject | null, base: URL, label: ClassifierLabel): ClassifierInfo | null {
		if (entry === null) return null;
		try {
			return read_classifier(entry, base, label);
		} catch (error) {
			this.report(error_text(error));
			return null;
		}
	}

	private async loadModel(id: string): Promise<void> {
		const model = this.store.getState().explorer.models.find((m) => m.id === id);
		if (model === undefined) return;
		try {
			const [, atlas] = await Promise.all([
				this.loadSession(session_key(id, 'decoder'), model.decoder),
				this.once(`atlas ${id}`, () => load_atlas(model.atlas, model)),
			]);
			this.store.dispatch('modelLoaded', { id, atlas });
		} catch (error) {
			const message = error_text(error);
			this.store.dispatch('modelFailed', { id, message });
			this.store.dispatch('showError', { message });
		}
	}

	private async decodeNow(): Promise<void> {
		const state = this.store.getState(),
			e = state.explorer,
			model = explorer_model(e);
		if (!e.active || model === null || e.atlas === null || e.loading || state.dataset === null) return;
		const batch = decode_batch(e, model, e.atlas);
		if (batch === null) return;
		const request = ++this.requests,
			inputs = this.lastInputs;
		await this.client.setDataset(state.dataset);
		const result = await this.client.decodeClips(session_key(model.id, 'decoder'), batch.feeds, clip_requests(batch));
		const scene = scene_from_clips(batch, result.clips, state.dataset, request, inputs === this.lastInputs);
		this.decoded++;
		if (this.store.getState().explorer.modelId === model.id) this.store.dispatch('explorerDecoded', { scene });
	}

	/**
	 * Times the shown model's decoder on WebGPU against WASM, once, on the explorer's two
	 * shapes built from what it shows (model/backend.ts); the worker switches the decoders
	 * when WebGPU wins. A decoder with another shape than the probed one's would be timed
	 * alike: every shipped decoder is the same two LSTM layers.
	 */
	private async probeBackend(): Promise<void> {
		const e = this.store.getState().explorer,
			model = explorer_model(e);
		if (e.backend.phase !== 'pending' || model === null || e.atlas === null || e.loading) return;
		const batch = decode_batch(e, model, e.atlas);
		if (batch === null) return;
		const { requested } = e.backend,
			mode = requested === 'webgpu' ? 'webgpu' : 'auto';
		this.store.dispatch('explorerBackend', { status: { phase: 'measuring', requested } });
		let choice: BackendChoice;
		try {
			choice = await this.client.probe(session_key(model.id, 'decoder'), probe_cases(batch.feeds), mode);
		} catch (error) {
			const failure = error_text(error); // the worker itself failed; decoding goes on as before
			choice = wasm_choice(requested, failure);
		}
		this.store.dispatch('explorerBackend', { status: { phase: 'chosen', choice } });
	}

	/** The style classifier's reading of the main view, with the content classifier's when there is one. */
	private async classifyNow(): Promise<void> {
		const state = this.store.getState(),
			e = state.explorer;
		if (e.classifier === null || e.scene === null || state.dataset === null) return;
		const { request } = e.scene,
			poses = e.scene.views[e.scene.main].clip.encoded!.poses;
		const style = await this.classify(e.classifier, 'style', poses, state.dataset.spec.dim);
		if (style === null) return;
		let content: Reading | null = null;
		if (e.contentClassifier !== null) {
			try {
				content = await this.classify(e.contentClassifier, 'content', poses, state.dataset.spec.dim);
			} catch (error) {
				this.report(error_text(error)); // the style reading still shows
			}
		}
		this.store.dispatch('explorerRecognised', {
			recognised: {
				style: style.label,
				probability: style.probability,
				content: content && { label: content.label, probability: content.probability },
				probabilities: { style: style.probabilities, content: content?.probabilities ?? null },
				request,
			},
		});
	}

	/** The most probable label of `info` on the central window of poses [F·D]; null when its file cannot be loaded (then it is dropped from the state). */
	private async classify(
		info: ClassifierInfo,
		label: ClassifierLabel,
		poses: Float64Array,
		D: number,
	): Promise<Reading | null> {
		const key = CLASSIFIER_KEYS[label];
		try {
			await this.loadSession(key, info.file);
		} catch (error) {
			const e = this.store.getState().explorer;
			this.store.dispatch('explorerModels', {
				...this.modelsPayload(e),
				...(label === 'style' ? { classifier: null } : { contentClassifier: null }),
			});
			throw error;
		}
		const frames = poses.length / D,
			w = Math.min(info.window, frames),
			start = Math.floor((frames - w) / 2);
		const data = Float32Array.from(poses.subarray(start * D, (start + w) * D));
		const p = (await this.client.run(key, { pose: { data, dims: [1, w, D] } })).outputs[info.file.outputs[0]].data;
		const name = (s: number) => info.labels[s] ?? `${label} ${s}`;
		let best = 0;
		for (let s = 1; s < p.length; s++) if (p[s] > p[best]) best = s;
		return {
			label: name(best),
			probability: p[best],
			probabilities: Object.fromEntries(Array.from(p, (v, s) => [name(s), v])),
		};
	}

	private modelsPayload(e: ExplorerState) {
		return {
			models: e.models,
			unavailable: e.unavailable,
			classifier: e.classifier,
			contentClassifier: e.contentClassifier,
			manifestError: e.manifestError,
			preferred: null,
		};
	}

	/** A dropped BVH as a code of the current model, or null (with the problem reported) when it cannot be one. */
	private async encodeText(text: string, name: string): Promise<CodeSource | null> {
		const state = this.store.getState(),
			e = state.explorer,
			model = explorer_model(e),
			dataset = state.dataset;
		if (model === null || e.atlas === null) {
			this.report(`${name}: no model is loaded to encode it with`);
			return null;
		}
		if (dataset === null) {
			this.report(`${name}: the dataset skeleton is not loaded`);
			return null;
		}
		// As the viewer loads it (retarget/own_motion.ts): another humanoid is retargeted, with the mapping kept for its skeleton.
		const bvh = parse_bvh(text, name);
		const { clip: own, retarget } = load_own_motion(bvh, name, dataset, saved_mapping(state.mapping, bvh));
		if (own.encoded === null) {
			this.report(`${name}: ${own.mismatch}; the models need a humanoid skeleton`);
			return null;
		}
		const poses = resample_poses(dataset.spec, own.encoded.poses, own.encoded.root0, bvh.frameTime, model.fps);
		const D = dataset.spec.dim,
			frames = poses.length / D;
		const w = Math.min(model.window, frames),
			start = Math.floor((frames - w) / 2);
		const feeds: Feeds = {
			pose: { data: Float32Array.from(poses.subarray(start * D, (start + w) * D)), dims: [1, w, D] },
		};
		if (model.encoder.inputs.includes('style'))
			feeds.style = { data: one_hot(e.style, model.styles.length, w), dims: [1, w, model.styles.length] };
		const key = session_key(model.id, 'encoder');
		await this.loadSession(key, model.encoder);
		const { outputs } = await this.client.run(key, feeds);
		const [first, second] = model.encoder.outputs;
		// The current code stays the central window's; the readout encodes every window.
		const familiarity = await measure_familiarity(
			model,
			model.familiarity,
			dataset.spec,
			poses,
			e.style,
			async (part, batch) => {
				const session = session_key(model.id, part);
				await this.loadSession(session, model[part]);
				return (await this.client.run(session, batch)).outputs;
			},
		);
		const fps = (1 / bvh.frameTime).toFixed(0);
		return {
			label: `${name}${Math.abs(bvh.frameTime * model.fps - 1) < 1e-3 ? '' : ` (${fps} → ${model.fps} fps)`}`,
			code: outputs[first].data.slice(0, model.latentDim),
			styleCode: second !== undefined ? outputs[second].data.slice(0, model.styleCodeDim) : null,
			style: KINDS[model.kind].style === 'one-hot' ? e.style : null,
			clip: clip_from_poses(dataset, poses, [0, 0, 0], name),
			clipStart: start,
			own: retarget,
			familiarity,
		};
	}
}
