/**
 * The page's side of the decoder worker: promises for init/load/run, and latest-request-wins
 * scheduling so a slider dragged faster than the model decodes only ever waits for the run
 * in flight and then the newest request; the ones in between are dropped (resolved null).
 *
 *   const client = new OnnxClient(() => new Worker(new URL('./decoder_worker.ts', import.meta.url), { type: 'module' }));
 *   await client.init(new URL('ort/', document.baseURI).href, 2);
 *   await client.load('sae/decoder', 'sae.decoder.onnx', bytes, ['latent'], ['pose']);
 *   const lane = new LatestOnly();
 *   const result = await lane.submit(() => client.run('sae/decoder', feeds));   // null: superseded
 */
import type { BackendChoice, ProbeCase } from './backend';
import type { Feeds, TensorData } from './onnx_runtime';
import type { DatasetSkeleton } from '../skeleton/skeleton_file';
import type { ClipRequest, DecodedClip, RuntimeProgress, WorkerReply, WorkerRequest } from './onnx_service';

/** One decodeClips answer as the page saw it: sent and answered (performance.now()), and the worker's own times. */
export interface DecodeTiming {
	sent: number;
	answered: number;
	ms: number; // session.run
	fkMs: number; // forward kinematics of the decoded clips, in the worker
	toWorkerMs: number; // from the page's postMessage to the worker starting on it: the message and the worker's other work
	fromWorkerMs: number; // from the worker's reply to the page's handler: the message and the page's other work
}

export interface RunResult {
	outputs: Record<string, TensorData>;
	ms: number; // session.run inside the worker
}

type Pending = { resolve(value: unknown): void; reject(error: Error): void };
type Request = WorkerRequest extends infer R ? (R extends { id: number } ? Omit<R, 'id'> : never) : never;

export class OnnxClient {
	private worker: Worker | null = null;
	private nextId = 1;
	private readonly pending = new Map<number, Pending>();
	/** ORT tensors alive in the worker after its last reply (0 between runs). */
	liveTensors = 0;
	sessions = 0;
	runs = 0;
	private dataset: DatasetSkeleton | null = null;
	/** Told of every decodeClips answer: set by the latency benchmark's hook (ui/hooks/latency_hook.ts) while it measures, null otherwise. */
	onDecoded: ((timing: DecodeTiming) => void) | null = null;
	/** Told how far the WASM runtime's download has got while init() runs. */
	onProgress: ((progress: RuntimeProgress) => void) | null = null;

	constructor(private readonly spawn: () => Worker) {}

	init(wasmBase: string, threads: number): Promise<{ threads: number; isolated: boolean }> {
		return this.call({ type: 'init', wasmBase, threads }) as Promise<{ threads: number; isolated: boolean }>;
	}

	/**
	 * Loads (or replaces) the session `key`; the bytes are transferred, not copied.
	 * `accelerable`: the graph may move to WebGPU once a probe has chosen it (the decoders).
	 */
	async load(
		key: string,
		name: string,
		bytes: ArrayBuffer,
		inputs: string[],
		outputs: string[],
		accelerable = false,
	): Promise<void> {
		await this.call({ type: 'load', key, name, bytes, inputs, outputs, accelerable }, [bytes]);
	}

	/** Times the accelerable session `key` on WebGPU against WASM (model/backend.ts); the worker switches when WebGPU wins. */
	probe(key: string, cases: ProbeCase[], requested: 'auto' | 'webgpu'): Promise<BackendChoice> {
		const transfer = cases.flatMap((c) => Object.values(c.feeds).map((t) => t.data.buffer as ArrayBuffer));
		return this.call({ type: 'probe', key, cases, requested }, transfer) as Promise<BackendChoice>;
	}

	async run(key: string, feeds: Feeds): Promise<RunResult> {
		const transfer = Object.values(feeds).map((t) => t.data.buffer as ArrayBuffer);
		const result = (await this.call({ type: 'run', key, feeds }, transfer)) as RunResult;
		this.runs++;
		return result;
	}

	/** The skeleton the worker turns decoded poses into joint positions with (sent once per skeleton). */
	async setDataset(dataset: DatasetSkeleton): Promise<void> {
		if (dataset === this.dataset) return;
		this.dataset = dataset;
		await this.call({ type: 'dataset', dataset });
	}

	/** Decodes and runs forward kinematics in the worker: the page only assembles the clips. */
	async decodeClips(
		key: string,
		feeds: Feeds,
		views: ClipRequest[],
	): Promise<{ ms: number; fkMs: number; clips: DecodedClip[] }> {
		const transfer = Object.values(feeds).map((t) => t.data.buffer as ArrayBuffer);
		const sent = this.onDecoded === null ? 0 : performance.now();
		const result = (await this.call({ type: 'decodeClips', key, feeds, views }, transfer)) as {
			ms: number;
			fkMs: number;
			clips: DecodedClip[];
			handled: number;
			replied: number;
		};
		this.runs++;
		if (this.onDecoded !== null) {
			const answered = performance.now(),
				origin = performance.timeOrigin;
			this.onDecoded({
				sent,
				answered,
				ms: result.ms,
				fkMs: result.fkMs,
				toWorkerMs: result.handled - (origin + sent),
				fromWorkerMs: origin + answered - result.replied,
			});
		}
		return result;
	}

	async release(key: string): Promise<void> {
		await this.call({ type: 'release', key });
	}

	dispose(): void {
		this.worker?.terminate();
		this.worker = null;
		this.dataset = null;
		for (const { reject } of this.pending.values()) reject(new Error('the decoder worker was stopped'));
		this.pending.clear();
	}

	private call(request: Request, transfer: Transferable[] = []): Promise<unknown> {
		const worker = this.ensureWorker();
		const id = this.nextId++;
		return new Promise((resolve, reject) => {
			this.pending.set(id, { resolve, reject });
			worker.postMessage({ ...request, id }, transfer);
		});
	}

	private ensureWorker(): Worker {
		if (this.worker !== null) return this.worker;
		const worker = this.spawn();
		worker.addEventListener('message', (event: MessageEvent<WorkerReply | { progress: RuntimeProgress }>) => {
			if ('progress' in event.data) {
				this.onProgress?.(event.data.progress);
				return;
			}
			const reply = event.data,
				waiting = this.pending.get(reply.id);
			this.liveTensors = reply.live;
			this.sessions = reply.sessions;
			if (waiting === undefined) return;
			this.pending.delete(reply.id);
			if (reply.ok) waiting.resolve(reply.result);
			else waiting.reject(new Error(reply.error));
		});
		worker.addEventListener('error', (event) => {
			const error = new Error(`decoder worker failed: ${event.message || 'could not start'}`);
			for (const { reject } of this.pending.values()) reject(error);
			this.pending.clear();
		});
		this.worker = worker;
		return worker;
	}
}

/**
 * At most one job runs; while it does, a newer submit replaces any waiting one (which
 * resolves null at once). So the result that comes back is always the newest asked for.
 */
export class LatestOnly<T> {
	private running = false;
	private waiting: { job: () => Promise<T>; resolve(value: T | null): void; reject(error: unknown): void } | null =
		null;
	/** Jobs dropped because a newer one arrived while they waited. */
	dropped = 0;

	submit(job: () => Promise<T>): Promise<T | null> {
		return new Promise<T | null>((resolve, reject) => {
			if (this.waiting !== null) {
				this.waiting.resolve(null);
				this.dropped++;
			}
			this.waiting = { job, resolve, reject };
			if (!this.running) void this.drain();
		});
	}

	get busy(): boolean {
		return this.running;
	}

	private async drain(): Promise<void> {
		this.running = true;
		while (this.waiting !== null) {
			const { job, resolve, reject } = this.waiting;
			this.waiting = null;
			try {
				resolve(await job());
			} catch (error) {
				reject(error);
			}
		}
		this.running = false;
	}
}
