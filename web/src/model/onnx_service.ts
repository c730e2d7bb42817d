/**
 * What the decoder worker (model/decoder_worker.ts) does with each request: it owns every
 * onnxruntime-web session (decoders, encoders, the style classifier) and turns decoded poses
 * into clips (forward kinematics off the page's thread). The worker file only passes
 * messages; Node's tests run this same class with onnxruntime-web's Node build.
 *
 * Protocol (onnx_client.ts is the page's side):
 *
 *   → { id, type: 'init', wasmBase, threads }            ← { id, ok, result: { threads, isolated } }
 *   → { id, type: 'load', key, bytes, inputs, outputs }   ← { id, ok }
 *   → { id, type: 'run', key, feeds }                     ← { id, ok, result: { outputs, ms } }
 *   → { id, type: 'release', key }                        ← { id, ok }
 *   → { id, type: 'dataset', dataset }                    ← { id, ok }    (the skeleton for decodeClips)
 *   → { id, type: 'decodeClips', key, feeds, views }      ← { id, ok, result: { ms, fkMs, clips: DecodedClip[], handled, replied } }
 *   → { id, type: 'probe', key, cases, requested }        ← { id, ok, result: BackendChoice }   (model/backend.ts)
 *
 * Requests are handled one at a time, in order — the WASM backend is single-entry per
 * session anyway — except 'probe': it downloads and starts the WebGPU runtime beside them,
 * and takes one turn of the queue per timed run, so a decode asked for meanwhile waits for
 * one run at most (or for as long as the WebGPU session's creation holds the worker's
 * thread). A 'load' marked `accelerable` (the decoders) keeps its bytes, so the
 * probe can open it on WebGPU; once WebGPU has won, accelerable sessions run there.
 *
 * Every reply carries `live`: ORT tensors created and not yet disposed (0 between runs).
 * While 'init' downloads the WASM runtime (when the service is given a `progress` callback:
 * the worker), it also posts `{ progress: { loaded, total } }` messages, no id.
 *
 *   const service = new OnnxService(ort, crossOriginIsolated);
 *   const reply = await service.reply(request);           // never rejects: errors become { ok: false, error }
 */
import { clip_from_poses } from '../skeleton/clip';
import { type BackendChoice, type CaseTiming, type ProbeCase, SAME_POSES, webgpu_wins } from './backend';
import { median } from './familiarity';
import { without_travel } from '../skeleton/pose';
import type { DatasetSkeleton } from '../skeleton/skeleton_file';
import {
	configure_runtime,
	create_session,
	type Feeds,
	type OrtModule,
	type Provider,
	run_session,
	type Session,
	type TensorData,
	TensorLedger,
} from './onnx_runtime';

/**
 * Milliseconds since the Unix epoch, on the clock the page and the worker share: each has its
 * own performance.now() origin, so a time one sends the other is timeOrigin + now().
 */
export function epoch_ms(): number {
	return performance.timeOrigin + performance.now();
}

/** Where one decoded sequence goes: its batch row, where its root starts, whether its planar root motion is removed. */
export interface ClipRequest {
	row: number;
	root0: [number, number, number];
	inPlace: boolean;
}

/** One decoded sequence as pose vectors and world joint positions (skeleton/clip.ts), computed here off the page's thread. */
export interface DecodedClip {
	poses: Float64Array; // [T * D]
	positions: Float64Array; // [T * J * 3]
	sites: Float64Array; // [T * S * 3]
}

export type WorkerRequest =
	| { id: number; type: 'init'; wasmBase: string; threads: number }
	| {
			id: number;
			type: 'load';
			key: string;
			name: string;
			bytes: ArrayBuffer;
			inputs: string[];
			outputs: string[];
			accelerable?: boolean;
	  }
	| { id: number; type: 'run'; key: string; feeds: Feeds }
	| { id: number; type: 'release'; key: string }
	| { id: number; type: 'dataset'; dataset: DatasetSkeleton }
	| { id: number; type: 'decodeClips'; key: string; feeds: Feeds; views: ClipRequest[] }
	| { id: number; type: 'probe'; key: string; cases: ProbeCase[]; requested: 'auto' | 'webgpu' };

export type WorkerReply =
	| { id: number; ok: true; result: unknown; live: number; sessions: number }
	| { id: number; ok: false; error: string; live: number; sessions: number };

/** Bytes of the WASM runtime downloaded so far (decompressed) and expected in all. */
export interface RuntimeProgress {
	loaded: number;
	total: number;
}

export const ORT_WASM_FILE = 'ort-wasm-simd-threaded.wasm';
const PROGRESS_STEP = 256 * 1024; // bytes between progress messages

/**
 * A fetch that counts the WASM runtime's bytes as they arrive, so its download can be
 * reported while onnxruntime-web fetches the runtime itself: its loader then compiles it with
 * WebAssembly.instantiateStreaming as the bytes come in. (Given the bytes in
 * env.wasm.wasmBinary, it could only start compiling after the last one had arrived and been
 * copied.) Every other URL goes to `base` unchanged; URLs are compared by origin and path,
 * relative ones resolved against the worker's own. `total` when the response does not say
 * (it is compressed: Content-Length counts the compressed bytes). The runtime's response is
 * labelled application/wasm, which streaming compilation requires, and loses the compressed
 * response's Content-Encoding and Content-Length (its body is the decoded bytes). A failed
 * response throws here and is kept in `failure`: the loader would wrap it in its own abort.
 */
export function runtime_fetch(
	base: typeof fetch,
	runtimeUrl: string,
	total: number,
	progress: (p: RuntimeProgress) => void,
): { fetch: typeof fetch; failure: () => Error | null } {
	const where = (url: string) => {
		const u = new URL(url, globalThis.location?.href ?? runtimeUrl);
		return u.origin + u.pathname;
	};
	const runtime = where(runtimeUrl);
	let failure: Error | null = null;
	const counted: typeof fetch = async (input, init) => {
		const url = typeof input === 'string' ? input : input instanceof URL ? input.href : input.url;
		const response = await base(input, init);
		if (where(url) !== runtime) return response;
		if (!response.ok || response.body === null) {
			failure = new Error(`${runtimeUrl}: HTTP ${response.status}; the WASM runtime is missing`);
			throw failure;
		}
		const length =
			response.headers.get('Content-Encoding') === null ? Number(response.headers.get('Content-Length')) : NaN;
		const expected = length > 0 ? length : total;
		let loaded = 0,
			reported = 0;
		const counter = new TransformStream<Uint8Array, Uint8Array>({
			transform(chunk, controller) {
				loaded += chunk.length;
				if (loaded - reported >= PROGRESS_STEP) {
					reported = loaded;
					progress({ loaded, total: Math.max(expected, loaded) });
				}
				controller.enqueue(chunk);
			},
			flush() {
				progress({ loaded, total: loaded });
			},
		});
		const headers = new Headers(response.headers);
		headers.set('Content-Type', 'application/wasm');
		headers.delete('Content-Encoding');
		headers.delete('Content-Length');
		return new Response(response.body.pipeThrough(counter), {
			status: response.status,
			statusText: response.statusText,
			headers,
		});
	};
	return { fetch: counted, failure: () => failure };
}

/** A one-node ONNX model (Identity, x [1] → y [1]): loading it starts the WASM runtime while the page still fetches models. */
const WARMUP_MODEL = 'CAhCBAoAEBE6PAoQCgF4EgF5IghJZGVudGl0eRIGd2FybXVwWg8KAXgSCgoICAESBAoCCAFiDwoBeRIKCggIARIECgIIAQ==';

/** The clips of `views` from a decoded pose tensor [B, T, D]: each its batch row, planar root motion removed when in place. */
export function decoded_clips(
	pose: TensorData,
	views: ClipRequest[],
	dataset: DatasetSkeleton,
	key: string,
): DecodedClip[] {
	const [batch, frames, dim] = pose.dims;
	if (dim !== dataset.spec.dim)
		throw new Error(`${key}: outputs ${dim} numbers per frame, the skeleton's pose vectors have ${dataset.spec.dim}`);
	return views.map(({ row, root0, inPlace }) => {
		if (!(Number.isInteger(row) && row >= 0 && row < batch)) throw new Error(`${key}: no batch row ${row}`);
		const poses = Float64Array.from(pose.data.subarray(row * frames * dim, (row + 1) * frames * dim));
		if (inPlace) without_travel(poses, dim);
		const clip = clip_from_poses(dataset, poses, root0, '');
		return { poses, positions: clip.positions, sites: clip.sites };
	});
}

/**
 * What the worker offers for WebGPU: the adapter the browser gives (described in words; null:
 * none) and the ORT build that has the WebGPU provider, imported only when asked for.
 */
export interface WebgpuAccess {
	adapter(): Promise<string | null>;
	load(): Promise<OrtModule>;
}

/**
 * Timed runs of each probe case on each backend, and the WebGPU time after which the probe
 * stops timing; a case where WebGPU takes HOPELESS × WASM's time ends it (WebGPU cannot win,
 * and on a slow adapter each further run would hold up a decode).
 */
export const PROBE_ROUNDS = 7;
export const PROBE_BUDGET_MS = 1500;
export const HOPELESS = 2;

interface Held {
	session: Session;
	ort: OrtModule;
	provider: Provider;
}

interface Graph {
	bytes: Uint8Array;
	name: string;
	inputs: string[];
	outputs: string[];
}

function max_difference(a: Record<string, TensorData>, b: Record<string, TensorData>): number {
	let max = 0;
	for (const [name, { data }] of Object.entries(a)) {
		const other = b[name]?.data;
		if (other === undefined || other.length !== data.length) return Infinity;
		for (let i = 0; i < data.length; i++) {
			const d = Math.abs(data[i] - other[i]);
			if (!(d <= max)) max = Number.isNaN(d) ? Infinity : d;
		}
	}
	return max;
}

export class OnnxService {
	private readonly sessions = new Map<string, Held>();
	private readonly graphs = new Map<string, Graph>(); // the accelerable sessions' bytes
	private dataset: DatasetSkeleton | null = null;
	private readonly ledger = new TensorLedger();
	private queue: Promise<unknown> = Promise.resolve();
	private wasmBase: string | null = null;
	private threads = 1;
	private webgpuModule: Promise<OrtModule> | null = null;
	private accelerated: OrtModule | null = null; // the WebGPU build, once it has won the probe
	private keepGraphs = true; // false once the probe has settled on WASM

	/**
	 * `runtime`: the worker's — the runtime's expected size and where to report its download;
	 * Node's tests pass none (ORT loads itself). `webgpu`: null where there is none to try.
	 */
	constructor(
		private readonly ort: OrtModule,
		private readonly isolated: boolean,
		private readonly runtime: { bytes: number; progress: (p: RuntimeProgress) => void } | null = null,
		private readonly webgpu: WebgpuAccess | null = null,
	) {}

	/** The reply to one request (transferable buffers listed for postMessage). */
	async reply(request: WorkerRequest): Promise<[WorkerReply, Transferable[]]> {
		try {
			const [result, transfer] =
				request.type === 'probe' ? [await this.probe(request), []] : await this.exclusive(() => this.handle(request));
			return [{ id: request.id, ok: true, result, live: this.ledger.live, sessions: this.sessions.size }, transfer];
		} catch (error) {
			const message = error instanceof Error ? error.message : String(error);
			return [{ id: request.id, ok: false, error: message, live: this.ledger.live, sessions: this.sessions.size }, []];
		}
	}

	/** Runs `job` after every job queued before it, alone. */
	private exclusive<T>(job: () => Promise<T>): Promise<T> {
		const turn = this.queue.then(job);
		this.queue = turn.catch(() => undefined);
		return turn;
	}

	private held(key: string): Held {
		const held = this.sessions.get(key);
		if (held === undefined) throw new Error(`no session ${key} is loaded`);
		return held;
	}

	private async open(graph: Graph, ort: OrtModule, provider: Provider): Promise<Held> {
		const session = await create_session(ort, graph.bytes, graph.name, graph.inputs, graph.outputs, provider);
		return { session, ort, provider };
	}

	private async handle(request: Exclude<WorkerRequest, { type: 'probe' }>): Promise<[unknown, Transferable[]]> {
		const { ort, ledger } = this;
		switch (request.type) {
			case 'init': {
				const threads = this.isolated ? request.threads : 1;
				configure_runtime(ort, { wasmBase: request.wasmBase, threads });
				this.wasmBase = request.wasmBase;
				this.threads = threads;
				const plain = globalThis.fetch;
				const counted =
					this.runtime === null
						? null
						: runtime_fetch(
								plain.bind(globalThis),
								new URL(ORT_WASM_FILE, request.wasmBase).href,
								this.runtime.bytes,
								this.runtime.progress,
							);
				if (counted !== null) globalThis.fetch = counted.fetch;
				try {
					const warmup = await create_session(
						ort,
						Uint8Array.from(atob(WARMUP_MODEL), (c) => c.charCodeAt(0)),
						'warm-up model',
						['x'],
						['y'],
					);
					await warmup.release();
				} catch (error) {
					throw counted?.failure() ?? error; // the runtime's own failure, not the loader's abort wrapping it
				} finally {
					globalThis.fetch = plain; // the runtime is compiled: nothing else fetches it
				}
				return [{ threads, isolated: this.isolated }, []];
			}
			case 'load': {
				const previous = this.sessions.get(request.key);
				const graph = {
					bytes: new Uint8Array(request.bytes),
					name: request.name,
					inputs: request.inputs,
					outputs: request.outputs,
				};
				const accelerate = request.accelerable === true && this.keepGraphs;
				const gpu = accelerate ? this.accelerated : null;
				this.sessions.set(request.key, await (gpu ? this.open(graph, gpu, 'webgpu') : this.open(graph, ort, 'wasm')));
				if (accelerate) this.graphs.set(request.key, graph);
				else this.graphs.delete(request.key);
				if (previous !== undefined) await previous.session.release();
				return [null, []];
			}
			case 'run': {
				const { session, ort } = this.held(request.key);
				const result = await run_session(ort, session, request.feeds, ledger);
				return [result, Object.values(result.outputs).map((t) => t.data.buffer as ArrayBuffer)];
			}
			case 'dataset': {
				this.dataset = request.dataset;
				return [null, []];
			}
			case 'decodeClips': {
				const handled = epoch_ms();
				const { session, ort } = this.held(request.key);
				if (this.dataset === null) throw new Error('the dataset skeleton has not been sent');
				const { outputs, ms } = await run_session(ort, session, request.feeds, ledger);
				const start = performance.now();
				const clips = decoded_clips(outputs.pose, request.views, this.dataset, request.key);
				const transfer = clips.flatMap((c) => [c.poses.buffer, c.positions.buffer, c.sites.buffer] as ArrayBuffer[]);
				return [{ ms, fkMs: performance.now() - start, clips, handled, replied: epoch_ms() }, transfer];
			}
			case 'release': {
				const held = this.sessions.get(request.key);
				this.sessions.delete(request.key);
				this.graphs.delete(request.key);
				if (held !== undefined) await held.session.release();
				return [null, []];
			}
		}
	}

	/**
	 * Times session `key` (an accelerable one, on WASM) against the same graph on WebGPU
	 * for each case; 'auto' keeps WebGPU only when model/backend.ts's webgpu_wins says so,
	 * 'webgpu' whenever it runs and decodes the same poses. Never rejects for WebGPU's
	 * sake: a failure comes back as the choice's `failure`, and decoding stays on WASM.
	 */
	private async probe({ key, cases, requested }: Extract<WorkerRequest, { type: 'probe' }>): Promise<BackendChoice> {
		const timings: CaseTiming[] = [];
		let adapter: string | null = null,
			maxDifference: number | null = null,
			candidate: Held | null = null;
		const choice = (backend: 'wasm' | 'webgpu', failure: string | null = null): BackendChoice => ({
			backend,
			requested,
			adapter,
			timings,
			maxDifference,
			failure,
		});
		try {
			if (this.accelerated !== null) throw new Error('WebGPU is already in use');
			const graph = this.graphs.get(key);
			if (graph === undefined) throw new Error(`no accelerable session ${key} is loaded`);
			if (this.webgpu === null) return choice('wasm', 'this page offers no WebGPU runtime');
			adapter = await this.webgpu.adapter();
			// Asked for by name, WebGPU is tried even without an adapter: ORT's own error then says why it cannot run.
			if (adapter === null && requested === 'auto') return choice('wasm', 'this browser offers no WebGPU adapter');
			this.webgpuModule ??= this.webgpu.load().then((module) => {
				configure_runtime(module, { wasmBase: this.wasmBase, threads: this.threads });
				return module;
			});
			const gpu = await this.webgpuModule;
			candidate = await this.open(graph, gpu, 'webgpu');
			const wasm = this.held(key);
			const run = (held: Held, feeds: Feeds) =>
				this.exclusive(() => run_session(held.ort, held.session, feeds, this.ledger));
			maxDifference = 0;
			let spent = 0;
			for (const { name, feeds } of cases) {
				const a = await run(wasm, feeds),
					b = await run(candidate, feeds); // warm-up, and the poses compared
				maxDifference = Math.max(maxDifference, max_difference(a.outputs, b.outputs));
				const wasmMs: number[] = [],
					webgpuMs: number[] = [];
				let hopeless = false;
				for (let round = 0; round < PROBE_ROUNDS && (round === 0 || spent < PROBE_BUDGET_MS) && !hopeless; round++) {
					wasmMs.push((await run(wasm, feeds)).ms);
					webgpuMs.push((await run(candidate, feeds)).ms);
					spent += webgpuMs[webgpuMs.length - 1];
					hopeless = median(webgpuMs) > HOPELESS * median(wasmMs);
				}
				timings.push({ name, wasmMs: median(wasmMs), webgpuMs: median(webgpuMs) });
				if (hopeless) break;
			}
			if (!(maxDifference <= SAME_POSES))
				throw new Error(`it decodes other poses than WASM (largest difference ${maxDifference.toExponential(1)})`);
			if (requested === 'auto' && !(timings.length === cases.length && webgpu_wins(timings, maxDifference))) {
				await candidate.session.release();
				this.stayOnWasm();
				return choice('wasm');
			}
			const chosen = candidate;
			await this.exclusive(() => this.accelerate(key, chosen));
			candidate = null; // the service's now
			return choice('webgpu');
		} catch (error) {
			await candidate?.session.release().catch(() => undefined);
			if (this.accelerated === null) this.stayOnWasm();
			return choice('wasm', error instanceof Error ? error.message : String(error));
		}
	}

	/** WASM it is, for the page's life: the accelerable graphs' bytes are not needed any more. */
	private stayOnWasm(): void {
		this.graphs.clear();
		this.keepGraphs = false;
	}

	/**
	 * From now on the accelerable sessions run on WebGPU: `key` on the probe's session, the
	 * others reopened there first, so a failure leaves every session as it was.
	 */
	private async accelerate(key: string, probed: Held): Promise<void> {
		const opened = new Map<string, Held>([[key, probed]]);
		try {
			for (const [other, graph] of this.graphs)
				if (other !== key) opened.set(other, await this.open(graph, probed.ort, 'webgpu'));
		} catch (error) {
			for (const [other, held] of opened) if (other !== key) await held.session.release();
			throw error;
		}
		this.accelerated = probed.ort;
		for (const [other, held] of opened) {
			const previous = this.sessions.get(other);
			this.sessions.set(other, held);
			await previous?.session.release();
		}
	}
}
