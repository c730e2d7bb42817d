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
 *
 * Every reply carries `live`: ORT tensors created and not yet disposed (0 between runs).
 * While 'init' downloads the WASM runtime (when the service is given a `progress` callback:
 * the worker), it also posts `{ progress: { loaded, total } }` messages, no id.
 *
 *   const service = new OnnxService(ort, crossOriginIsolated);
 *   const reply = await service.reply(request);           // never rejects: errors become { ok: false, error }
 */
import { clip_from_poses } from '../skeleton/clip';
import { without_travel } from '../skeleton/pose';
import type { DatasetSkeleton } from '../skeleton/skeleton_file';
import {
	configure_runtime,
	create_session,
	type Feeds,
	type OrtModule,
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
	| { id: number; type: 'load'; key: string; name: string; bytes: ArrayBuffer; inputs: string[]; outputs: string[] }
	| { id: number; type: 'run'; key: string; feeds: Feeds }
	| { id: number; type: 'release'; key: string }
	| { id: number; type: 'dataset'; dataset: DatasetSkeleton }
	| { id: number; type: 'decodeClips'; key: string; feeds: Feeds; views: ClipRequest[] };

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
 * The WASM runtime's bytes, fetched here rather than by onnxruntime-web so the download can be
 * reported; `total` when the response does not say (it is compressed: Content-Length counts
 * the compressed bytes). ORT then compiles them from env.wasm.wasmBinary.
 */
export async function fetch_runtime(
	url: string,
	total: number,
	progress: (p: RuntimeProgress) => void,
): Promise<Uint8Array> {
	const response = await fetch(url);
	if (!response.ok || response.body === null)
		throw new Error(`${url}: HTTP ${response.status}; the WASM runtime is missing`);
	const length =
		response.headers.get('Content-Encoding') === null ? Number(response.headers.get('Content-Length')) : NaN;
	const expected = length > 0 ? length : total;
	const chunks: Uint8Array[] = [];
	let loaded = 0,
		reported = 0;
	const reader = response.body.getReader();
	for (let read = await reader.read(); !read.done; read = await reader.read()) {
		chunks.push(read.value);
		loaded += read.value.length;
		if (loaded - reported >= PROGRESS_STEP) {
			reported = loaded;
			progress({ loaded, total: Math.max(expected, loaded) });
		}
	}
	const bytes = new Uint8Array(loaded);
	let at = 0;
	for (const chunk of chunks) {
		bytes.set(chunk, at);
		at += chunk.length;
	}
	progress({ loaded, total: loaded });
	return bytes;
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

export class OnnxService {
	private readonly sessions = new Map<string, Session>();
	private dataset: DatasetSkeleton | null = null;
	private readonly ledger = new TensorLedger();

	/** `runtime`: the worker's — the runtime's expected size and where to report its download; Node's tests pass none (ORT loads itself). */
	constructor(
		private readonly ort: OrtModule,
		private readonly isolated: boolean,
		private readonly runtime: { bytes: number; progress: (p: RuntimeProgress) => void } | null = null,
	) {}

	/** The reply to one request (transferable buffers listed for postMessage). */
	async reply(request: WorkerRequest): Promise<[WorkerReply, Transferable[]]> {
		try {
			const [result, transfer] = await this.handle(request);
			return [{ id: request.id, ok: true, result, live: this.ledger.live, sessions: this.sessions.size }, transfer];
		} catch (error) {
			const message = error instanceof Error ? error.message : String(error);
			return [{ id: request.id, ok: false, error: message, live: this.ledger.live, sessions: this.sessions.size }, []];
		}
	}

	private session(key: string): Session {
		const session = this.sessions.get(key);
		if (session === undefined) throw new Error(`no session ${key} is loaded`);
		return session;
	}

	private async handle(request: WorkerRequest): Promise<[unknown, Transferable[]]> {
		const { ort, ledger } = this;
		switch (request.type) {
			case 'init': {
				const threads = this.isolated ? request.threads : 1;
				configure_runtime(ort, { wasmBase: request.wasmBase, threads });
				if (this.runtime !== null) {
					ort.env.wasm.wasmBinary = await fetch_runtime(
						new URL(ORT_WASM_FILE, request.wasmBase).href,
						this.runtime.bytes,
						this.runtime.progress,
					);
				}
				const warmup = await create_session(
					ort,
					Uint8Array.from(atob(WARMUP_MODEL), (c) => c.charCodeAt(0)),
					'warm-up model',
					['x'],
					['y'],
				);
				await warmup.release();
				return [{ threads, isolated: this.isolated }, []];
			}
			case 'load': {
				const previous = this.sessions.get(request.key);
				const session = await create_session(
					ort,
					new Uint8Array(request.bytes),
					request.name,
					request.inputs,
					request.outputs,
				);
				this.sessions.set(request.key, session);
				if (previous !== undefined) await previous.release();
				return [null, []];
			}
			case 'run': {
				const result = await run_session(ort, this.session(request.key), request.feeds, ledger);
				return [result, Object.values(result.outputs).map((t) => t.data.buffer as ArrayBuffer)];
			}
			case 'dataset': {
				this.dataset = request.dataset;
				return [null, []];
			}
			case 'decodeClips': {
				const handled = epoch_ms();
				const session = this.session(request.key);
				if (this.dataset === null) throw new Error('the dataset skeleton has not been sent');
				const { outputs, ms } = await run_session(ort, session, request.feeds, ledger);
				const start = performance.now();
				const clips = decoded_clips(outputs.pose, request.views, this.dataset, request.key);
				const transfer = clips.flatMap((c) => [c.poses.buffer, c.positions.buffer, c.sites.buffer] as ArrayBuffer[]);
				return [{ ms, fkMs: performance.now() - start, clips, handled, replied: epoch_ms() }, transfer];
			}
			case 'release': {
				const session = this.sessions.get(request.key);
				this.sessions.delete(request.key);
				if (session !== undefined) await session.release();
				return [null, []];
			}
		}
	}
}
