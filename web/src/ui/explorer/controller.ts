/**
 * The explorer's engine: it reads the manifest's models, loads a model's decoder (into the
 * worker) and atlas when one is selected, decodes whatever the state asks for with
 * latest-request-wins scheduling, encodes dropped BVH files with the exported encoder, and
 * runs the style classifier on the motion shown. It only reports results through actions.
 *
 *   const controller = new ExplorerController(store, manifestPromise, { preferred: 'asae-delta', threads: 2 });
 *   controller.encodeBvh(text, 'walk.bvh', 'style');   // a DASAE style source
 *   controller.dispose();
 */
import { type Atlas, load_atlas } from '../../model/atlas';
import { type Manifest, fetch_verified } from '../../model/manifest';
import { OnnxClient, LatestOnly } from '../../model/onnx_client';
import {
	type ModelInfo, read_model_entry, read_style_classifier, type StyleClassifierInfo, takes_style,
} from '../../model/onnx_models';
import type { Feeds } from '../../model/onnx_runtime';
import { one_hot } from '../../model/latent';
import { resample_local } from '../../model/resample';
import { BvhError, parse_bvh } from '../../skeleton/bvh';
import { clip_from_poses } from '../../skeleton/clip';
import { bvh_to_local } from '../../skeleton/fk';
import { encode } from '../../skeleton/pose';
import { skeleton_mismatch } from '../../skeleton/skeleton';
import type { AppState } from '../state';
import type { Store } from '../store';
import type { CodeSource, ExplorerState } from './explorer_state';
import { explorer_model } from './explorer_state';
import { clip_requests, decode_batch, scene_from_clips } from './scene';

export interface ControllerOptions {
	preferred: string | null; // model to select first (?explore=<id>)
	threads: number; // ORT WASM threads (1 without cross-origin isolation)
	wasmBase: string; // same-origin folder of the ORT runtime
}

export type EncodePurpose = 'current' | 'content' | 'style' | 'a' | 'b';

/** The explorer inputs a decode depends on; a change of any (by identity) asks for a new decode. */
function decode_inputs(state: AppState): unknown[] {
	const e = state.explorer;
	return [e.active, e.modelId, e.loading, e.atlas, e.code, e.styleCode, e.style, e.frames, e.mode, e.grid, e.interp, e.transfer, state.dataset];
}

function error_text(error: unknown): string {
	return error instanceof Error ? error.message : String(error);
}

export class ExplorerController {
	readonly client: OnnxClient;
	private readonly decodeLane = new LatestOnly<void>();
	private readonly classifyLane = new LatestOnly<void>();
	private readonly unsubscribe: () => void;
	private started = false;
	private runtime: Promise<{ threads: number; isolated: boolean }> | null = null;
	private readonly loads = new Map<string, Promise<Atlas>>(); // model id → its decoder session loaded, and its atlas
	private readonly encoders = new Map<string, Promise<void>>();
	private classifierLoaded: Promise<void> | null = null;
	private lastInputs: unknown[] = [];
	private requests = 0;
	/** Decodes finished, their worker-side milliseconds, and the runtime's thread count (for the test hook and benchmark). */
	decodes = 0;
	lastDecodeMs = 0;
	threads = 1;

	constructor(private readonly store: Store, private readonly manifestPromise: Promise<Manifest>, private readonly options: ControllerOptions) {
		this.client = new OnnxClient(() => new Worker(new URL('../../model/decoder_worker.ts', import.meta.url), { type: 'module' }));
		this.unsubscribe = store.subscribe((state, previous) => this.onChange(state, previous));
		this.onChange(store.getState(), null);
	}

	dispose(): void {
		this.unsubscribe();
		this.client.dispose();
	}

	/** Parses, checks, resamples and encodes a dropped BVH; the code becomes the current one, a transfer source, or an interpolation end. */
	async encodeBvh(text: string, name: string, purpose: EncodePurpose): Promise<void> {
		try {
			const source = await this.encodeText(text, name);
			if (source === null) return;
			if (purpose === 'content' || purpose === 'style') this.store.dispatch('setTransferSource', { slot: purpose, from: { source } });
			else if (purpose === 'current') this.store.dispatch('useEncoded', { source });
			else {
				this.store.dispatch('useEncoded', { source });
				this.store.dispatch('setInterpolationEnd', { end: purpose, from: 'current' });
			}
		} catch (error) {
			this.report(error instanceof BvhError ? error.message : `${name}: ${error_text(error)}`);
		}
	}

	/** No decode or classification is running or waiting. */
	get idle(): boolean {
		return !this.decodeLane.busy && !this.classifyLane.busy;
	}

	/** Runs the current model's decoder on raw feeds (the browser parity test). */
	async decodeRaw(feeds: Feeds): Promise<Record<string, { data: number[]; dims: number[] }>> {
		const e = this.store.getState().explorer, model = explorer_model(e);
		if (model === null || e.loading) throw new Error('no model is loaded');
		await this.loads.get(model.id);
		const { outputs } = await this.client.run(`${model.id}/decoder`, feeds);
		return Object.fromEntries(Object.entries(outputs).map(([name, t]) => [name, { data: Array.from(t.data), dims: t.dims }]));
	}

	/** Worker-side milliseconds of `reps` runs of any ONNX model (the benchmark's WASM throughput probe); the session is released after. */
	async benchOnnx(bytes: Uint8Array, inputs: string[], outputs: string[], feeds: Feeds, reps: number): Promise<number[]> {
		await this.ensureRuntime();
		await this.client.load('bench/probe', 'probe.onnx', bytes.slice().buffer, inputs, outputs);
		const times: number[] = [];
		try {
			for (let r = 0; r < reps; r++) {
				const copy: Feeds = Object.fromEntries(Object.entries(feeds).map(([name, t]) => [name, { data: t.data.slice(), dims: t.dims }]));
				times.push((await this.client.run('bench/probe', copy)).ms);
			}
		} finally {
			await this.client.release('bench/probe');
		}
		return times;
	}

	/** Worker-side and round-trip milliseconds of `reps` decodes of a [batch, frames] constant code with the current model. */
	async benchDecode(batch: number, frames: number, reps: number): Promise<{ worker: number[]; roundTrip: number[] }> {
		const e = this.store.getState().explorer, model = explorer_model(e);
		if (model === null || e.atlas === null || e.code === null) throw new Error('no model is loaded');
		await this.loads.get(model.id);
		const worker: number[] = [], roundTrip: number[] = [];
		for (let r = 0; r < reps; r++) {
			const probe = decode_batch({ ...e, mode: 'explore', frames }, model, e.atlas)!;
			const feeds: Feeds = {};
			for (const [name, t] of Object.entries(probe.feeds)) {
				const data = new Float32Array(batch * t.data.length);
				for (let b = 0; b < batch; b++) data.set(t.data, b * t.data.length);
				feeds[name] = { data, dims: [batch, ...t.dims.slice(1)] };
			}
			const start = performance.now();
			const result = await this.client.run(`${model.id}/decoder`, feeds);
			roundTrip.push(performance.now() - start);
			worker.push(result.ms);
		}
		return { worker, roundTrip };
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
		if (previous !== null && state.clip !== previous.clip && state.clip !== null && e.active && previous.explorer.active) {
			queueMicrotask(() => {
				if (this.store.getState().explorer.active) this.store.dispatch('toggleExplorer');
			});
			return;
		}
		if (e.active && e.loading && e.modelId !== null && (previous === null || !previous.explorer.loading || previous.explorer.modelId !== e.modelId)) {
			void this.loadModel(e.modelId);
		}
		const inputs = decode_inputs(state);
		if (e.active && inputs.some((v, i) => v !== this.lastInputs[i])) {
			this.lastInputs = inputs;
			void this.decodeLane.submit(() => this.decodeNow()).catch((error) => this.report(error_text(error)));
		}
		if (e.active && e.scene !== null && e.classifier !== null && (previous === null || e.scene !== previous.explorer.scene)) {
			void this.classifyLane.submit(() => this.classifyNow()).catch((error) => this.report(error_text(error)));
		}
	}

	private ensureRuntime(): Promise<{ threads: number; isolated: boolean }> {
		this.runtime ??= this.client.init(this.options.wasmBase, this.options.threads).then((info) => {
			this.threads = info.threads;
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
			this.store.dispatch('explorerModels', { models: [], unavailable: {}, classifier: null, manifestError: error_text(error), preferred: null });
			return;
		}
		const models: ModelInfo[] = [], unavailable: Record<string, string> = {};
		manifest.models.forEach((entry, i) => {
			try {
				models.push(read_model_entry(entry, manifest.url, manifest.poseDim));
			} catch (error) {
				const id = entry.has('id') && typeof entry.get('id') === 'string' ? (entry.get('id') as string) : `models[${i}]`;
				unavailable[id] = error_text(error);
			}
		});
		let classifier: StyleClassifierInfo | null = null;
		if (manifest.styleClassifier !== null) {
			try {
				classifier = read_style_classifier(manifest.styleClassifier, manifest.url);
			} catch (error) {
				this.report(error_text(error));
			}
		}
		this.store.dispatch('explorerModels', { models, unavailable, classifier, manifestError: null, preferred: this.options.preferred });
	}

	private async loadModel(id: string): Promise<void> {
		const model = this.store.getState().explorer.models.find((m) => m.id === id);
		if (model === undefined) return;
		let loading = this.loads.get(id);
		if (loading === undefined) {
			loading = (async () => {
				// The runtime starts (fetching and compiling its WASM) while the model's files download.
				const [, bytes, atlas] = await Promise.all([this.ensureRuntime(), fetch_verified(model.decoder.ref), load_atlas(model.atlas, model)]);
				await this.client.load(`${id}/decoder`, model.decoder.ref.url.pathname, bytes, model.decoder.inputs, model.decoder.outputs);
				return atlas;
			})();
			this.loads.set(id, loading);
		}
		try {
			const atlas = await loading;
			this.store.dispatch('modelLoaded', { id, atlas });
		} catch (error) {
			this.loads.delete(id); // a later try (the file fixed) loads again
			const message = error_text(error);
			this.store.dispatch('modelFailed', { id, message });
			this.store.dispatch('showError', { message });
		}
	}

	private async decodeNow(): Promise<void> {
		const state = this.store.getState(), e = state.explorer, model = explorer_model(e);
		if (!e.active || model === null || e.atlas === null || e.loading || state.dataset === null) return;
		const batch = decode_batch(e, model, e.atlas);
		if (batch === null) return;
		const request = ++this.requests;
		await this.client.setDataset(state.dataset);
		const result = await this.client.decodeClips(`${model.id}/decoder`, batch.feeds, clip_requests(batch));
		const scene = scene_from_clips(batch, result.clips, state.dataset, request);
		this.decodes++;
		this.lastDecodeMs = result.ms;
		if (this.store.getState().explorer.modelId === model.id) this.store.dispatch('explorerDecoded', { scene });
	}

	private async classifyNow(): Promise<void> {
		const state = this.store.getState(), e = state.explorer, info = e.classifier;
		if (info === null || e.scene === null || state.dataset === null) return;
		this.classifierLoaded ??= (async () => {
			await this.ensureRuntime();
			const bytes = await fetch_verified(info.file.ref);
			await this.client.load('style-classifier', info.file.ref.url.pathname, bytes, info.file.inputs, info.file.outputs);
		})();
		try {
			await this.classifierLoaded;
		} catch (error) {
			this.store.dispatch('explorerModels', { ...this.modelsPayload(e), classifier: null });
			throw error;
		}
		const clip = e.scene.views[e.scene.main].clip, D = state.dataset.spec.dim;
		const poses = clip.encoded!.poses, frames = poses.length / D;
		const w = Math.min(info.window, frames), start = Math.floor((frames - w) / 2);
		const data = Float32Array.from(poses.subarray(start * D, (start + w) * D));
		const result = await this.client.run('style-classifier', { pose: { data, dims: [1, w, D] } });
		const p = result.outputs[info.file.outputs[0]].data;
		let best = 0;
		for (let s = 1; s < p.length; s++) if (p[s] > p[best]) best = s;
		this.store.dispatch('explorerRecognised', { recognised: { style: info.styles[best] ?? `style ${best}`, probability: p[best] } });
	}

	private modelsPayload(e: ExplorerState) {
		return { models: e.models, unavailable: e.unavailable, classifier: e.classifier, manifestError: e.manifestError, preferred: null };
	}

	/** A dropped BVH as a code of the current model, or null (with the problem reported) when it cannot be one. */
	private async encodeText(text: string, name: string): Promise<CodeSource | null> {
		const state = this.store.getState(), e = state.explorer, model = explorer_model(e), dataset = state.dataset;
		if (model === null || e.atlas === null) {
			this.report(`${name}: no model is loaded to encode it with`);
			return null;
		}
		if (dataset === null) {
			this.report(`${name}: the dataset skeleton is not loaded`);
			return null;
		}
		const bvh = parse_bvh(text, name);
		const mismatch = skeleton_mismatch(dataset.spec.skeleton, bvh);
		if (mismatch !== null) {
			this.report(`${name}: ${mismatch}; the models need the dataset's skeleton`);
			return null;
		}
		const [local, translations] = bvh_to_local(bvh);
		const [rotations, positions] = resample_local(local, translations, bvh.names.length, bvh.frameTime, model.fps);
		const [poses] = encode(dataset.spec, rotations, positions);
		const D = dataset.spec.dim, frames = poses.length / D;
		const w = Math.min(model.window, frames), start = Math.floor((frames - w) / 2);
		const feeds: Feeds = { pose: { data: Float32Array.from(poses.subarray(start * D, (start + w) * D)), dims: [1, w, D] } };
		if (model.encoder.inputs.includes('style')) feeds.style = { data: one_hot(e.style, model.styles.length, w), dims: [1, w, model.styles.length] };
		let encoder = this.encoders.get(model.id);
		if (encoder === undefined) {
			encoder = (async () => {
				await this.ensureRuntime();
				const bytes = await fetch_verified(model.encoder.ref);
				await this.client.load(`${model.id}/encoder`, model.encoder.ref.url.pathname, bytes, model.encoder.inputs, model.encoder.outputs);
			})();
			this.encoders.set(model.id, encoder);
			encoder.catch(() => this.encoders.delete(model.id));
		}
		await encoder;
		const { outputs } = await this.client.run(`${model.id}/encoder`, feeds);
		const [first, second] = model.encoder.outputs;
		const fps = (1 / bvh.frameTime).toFixed(0);
		return {
			label: `${name}${Math.abs(bvh.frameTime * model.fps - 1) < 1e-3 ? '' : ` (${fps} → ${model.fps} fps)`}`,
			code: outputs[first].data.slice(0, model.latentDim),
			styleCode: second !== undefined ? outputs[second].data.slice(0, model.styleCodeDim) : null,
			style: takes_style(model.kind) ? e.style : null,
			clip: clip_from_poses(dataset, poses, [0, 0, 0], name),
		};
	}
}
