/**
 * The Web Worker that owns every onnxruntime-web session (decoders, encoders, the style
 * classifier), so inference never blocks the page's rendering. Protocol (onnx_client.ts):
 *
 *   → { id, type: 'init', wasmBase, threads }            ← { id, ok, result: { threads, isolated } }
 *   → { id, type: 'load', key, bytes, inputs, outputs }   ← { id, ok }
 *   → { id, type: 'run', key, feeds }                     ← { id, ok, result: { outputs, ms } }
 *   → { id, type: 'release', key }                        ← { id, ok }
 *   → { id, type: 'dataset', dataset }                    ← { id, ok }    (the skeleton for decodeClips)
 *   → { id, type: 'decodeClips', key, feeds, views }      ← { id, ok, result: { ms, fkMs, clips: DecodedClip[] } }
 *
 * Every reply carries `live`: ORT tensors created and not yet disposed (0 between runs).
 */
import * as ort from 'onnxruntime-web/wasm';
import { clip_from_poses } from '../skeleton/clip';
import type { DatasetSkeleton } from '../skeleton/skeleton_file';
import { configure_runtime, create_session, type Feeds, run_session, type Session, TensorLedger } from './onnx_runtime';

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

/** A one-node ONNX model (Identity, x [1] → y [1]): loading it starts the WASM runtime while the page still fetches models. */
const WARMUP_MODEL = 'CAhCBAoAEBE6PAoQCgF4EgF5IghJZGVudGl0eRIGd2FybXVwWg8KAXgSCgoICAESBAoCCAFiDwoBeRIKCggIARIECgIIAQ==';

const sessions = new Map<string, Session>();
let dataset: DatasetSkeleton | null = null;
const ledger = new TensorLedger();
const scope = self as unknown as { postMessage(message: unknown, transfer?: Transferable[]): void; crossOriginIsolated: boolean };

async function handle(request: WorkerRequest): Promise<[unknown, Transferable[]]> {
	switch (request.type) {
		case 'init': {
			const threads = scope.crossOriginIsolated ? request.threads : 1;
			configure_runtime(ort, { wasmBase: request.wasmBase, threads });
			const warmup = await create_session(ort, Uint8Array.from(atob(WARMUP_MODEL), (c) => c.charCodeAt(0)), 'warm-up model', ['x'], ['y']);
			await warmup.release();
			return [{ threads, isolated: scope.crossOriginIsolated }, []];
		}
		case 'load': {
			const previous = sessions.get(request.key);
			const session = await create_session(ort, new Uint8Array(request.bytes), request.name, request.inputs, request.outputs);
			sessions.set(request.key, session);
			if (previous !== undefined) await previous.release();
			return [null, []];
		}
		case 'run': {
			const session = sessions.get(request.key);
			if (session === undefined) throw new Error(`no session ${request.key} is loaded`);
			const result = await run_session(ort, session, request.feeds, ledger);
			return [result, Object.values(result.outputs).map((t) => t.data.buffer as ArrayBuffer)];
		}
		case 'dataset': {
			dataset = request.dataset;
			return [null, []];
		}
		case 'decodeClips': {
			const session = sessions.get(request.key);
			if (session === undefined) throw new Error(`no session ${request.key} is loaded`);
			if (dataset === null) throw new Error('the dataset skeleton has not been sent');
			const { outputs, ms } = await run_session(ort, session, request.feeds, ledger);
			const pose = outputs.pose, [batch, frames, dim] = pose.dims;
			if (dim !== dataset.spec.dim) throw new Error(`${request.key}: outputs ${dim} numbers per frame, the skeleton's pose vectors have ${dataset.spec.dim}`);
			const start = performance.now();
			const clips: DecodedClip[] = request.views.map(({ row, root0, inPlace }) => {
				if (row < 0 || row >= batch) throw new Error(`${request.key}: no batch row ${row}`);
				const poses = Float64Array.from(pose.data.subarray(row * frames * dim, (row + 1) * frames * dim));
				if (inPlace) for (let t = 0; t < frames; t++) poses[t * dim + 1] = poses[t * dim + 2] = poses[t * dim + 3] = 0;
				const clip = clip_from_poses(dataset!, poses, root0, '');
				return { poses, positions: clip.positions, sites: clip.sites };
			});
			const transfer = clips.flatMap((c) => [c.poses.buffer, c.positions.buffer, c.sites.buffer] as ArrayBuffer[]);
			return [{ ms, fkMs: performance.now() - start, clips }, transfer];
		}
		case 'release': {
			const session = sessions.get(request.key);
			sessions.delete(request.key);
			if (session !== undefined) await session.release();
			return [null, []];
		}
	}
}

// Requests run one at a time, in order: the WASM backend is single-entry per session anyway.
let queue: Promise<void> = Promise.resolve();

self.addEventListener('message', (event: MessageEvent<WorkerRequest>) => {
	const request = event.data;
	queue = queue.then(async () => {
		try {
			const [result, transfer] = await handle(request);
			scope.postMessage({ id: request.id, ok: true, result, live: ledger.live, sessions: sessions.size } satisfies WorkerReply, transfer);
		} catch (error) {
			const message = error instanceof Error ? error.message : String(error);
			scope.postMessage({ id: request.id, ok: false, error: message, live: ledger.live, sessions: sessions.size } satisfies WorkerReply);
		}
	});
});
