/**
 * onnxruntime-web sessions, shared by the decoder worker (model/onnx_service.ts) and the
 * Node parity tests. The caller passes the ORT module itself: the page's worker imports the
 * WASM build served from the app's own origin, Node imports the package's Node build.
 *
 *   configure_runtime(ort, { wasmBase: 'https://app/ort/', threads: 2 });
 *   const session = await create_session(ort, bytes, 'sae.decoder.onnx', ['latent'], ['pose']);
 *   const ledger = new TensorLedger();
 *   const { outputs } = await run_session(ort, session, { latent: { data, dims: [1, 120, 50] } }, ledger);
 *   ledger.live === 0   // every tensor created for the run has been disposed
 */
import type * as Ort from 'onnxruntime-web';

export type OrtModule = typeof Ort;
export type Session = Ort.InferenceSession;

/** A float32 tensor's values and shape, as it crosses the worker boundary. */
export interface TensorData {
	data: Float32Array;
	dims: number[];
}

export type Feeds = Record<string, TensorData>;

export interface RuntimeOptions {
	wasmBase: string | null; // folder holding ort-wasm-simd-threaded.{wasm,mjs}; null: the module's default
	threads: number; // 1: no worker threads (always without cross-origin isolation)
}

export function configure_runtime(ort: OrtModule, options: RuntimeOptions): void {
	ort.env.logLevel = 'error';
	ort.env.wasm.numThreads = Math.max(1, Math.floor(options.threads));
	ort.env.wasm.simd = true;
	ort.env.wasm.proxy = false; // the app already runs ORT in its own worker
	if (options.wasmBase !== null) ort.env.wasm.wasmPaths = options.wasmBase;
}

/** Counts the ORT tensors this code creates and disposes; `live` must return to 0 after each run. */
export class TensorLedger {
	created = 0;
	disposed = 0;

	get live(): number {
		return this.created - this.disposed;
	}
}

/** Where a session runs: onnxruntime-web's WASM backend, or its WebGPU one (model/backend.ts decides). */
export type Provider = 'wasm' | 'webgpu';

/**
 * A session on `provider` (the ORT module must be a build that has it: onnxruntime-web/wasm
 * has only 'wasm'), with its input and output names checked against `inputs` and `outputs`.
 * Nodes the WebGPU provider has no kernel for run on ORT's CPU kernels inside the same session,
 * with copies between the two at their edges.
 */
export async function create_session(
	ort: OrtModule,
	bytes: Uint8Array,
	name: string,
	inputs: string[],
	outputs: string[],
	provider: Provider = 'wasm',
): Promise<Session> {
	let session: Session;
	try {
		session = await ort.InferenceSession.create(bytes, {
			executionProviders: [provider],
			graphOptimizationLevel: 'all',
			logSeverityLevel: 3, // errors only: WebGPU sessions otherwise warn, on the console, that shape ops stay on the CPU
		});
	} catch (error) {
		const on = provider === 'wasm' ? '' : ` on ${provider}`;
		throw new Error(`${name}: onnxruntime-web cannot load it${on} (${(error as Error).message ?? error})`);
	}
	const same = (a: readonly string[], b: string[]) => a.length === b.length && a.every((n, i) => n === b[i]);
	if (!same(session.inputNames, inputs) || !same(session.outputNames, outputs)) {
		const found = `inputs ${JSON.stringify(session.inputNames)}, outputs ${JSON.stringify(session.outputNames)}`;
		await session.release();
		throw new Error(
			`${name}: the graph has ${found}; the manifest says inputs ${JSON.stringify(inputs)}, outputs ${JSON.stringify(outputs)}`,
		);
	}
	return session;
}

/**
 * Runs `session` on float32 feeds; returns copies-free views of the outputs (ORT hands
 * CPU outputs over as fresh typed arrays) after disposing every tensor it created.
 */
export async function run_session(
	ort: OrtModule,
	session: Session,
	feeds: Feeds,
	ledger: TensorLedger,
): Promise<{ outputs: Record<string, TensorData>; ms: number }> {
	const tensors: Record<string, Ort.Tensor> = {};
	let results: Ort.InferenceSession.OnnxValueMapType | null = null;
	try {
		for (const [name, { data, dims }] of Object.entries(feeds)) {
			const size = dims.reduce((a, b) => a * b, 1);
			if (size !== data.length) throw new Error(`input ${name}: ${data.length} values for shape [${dims.join(', ')}]`);
			tensors[name] = new ort.Tensor('float32', data, dims);
			ledger.created++;
		}
		const start = performance.now();
		results = await session.run(tensors);
		const ms = performance.now() - start;
		ledger.created += Object.keys(results).length;
		const outputs: Record<string, TensorData> = {};
		for (const [name, tensor] of Object.entries(results)) {
			outputs[name] = { data: tensor.data as Float32Array, dims: [...tensor.dims] };
		}
		return { outputs, ms };
	} finally {
		for (const tensor of Object.values(tensors)) {
			tensor.dispose();
			ledger.disposed++;
		}
		if (results !== null) {
			for (const tensor of Object.values(results)) {
				tensor.dispose();
				ledger.disposed++;
			}
		}
	}
}
