/**
 * Which onnxruntime-web backend runs the decoders. WASM always works and is what the first
 * frame uses; WebGPU is tried only after it, once the explorer has shown a motion and stayed
 * still (ui/explorer/controller.ts), and kept only where it pays: the decoder worker
 * (onnx_service.ts, request 'probe') times the shown model's decoder on both backends for
 * the explorer's two shapes — one 120-frame sequence and the 5 × 5 grid's 25 — and WebGPU
 * wins only when it is faster on both and decodes the same poses.
 *
 * The decoders are two-layer LSTMs: at batch 1 each of the 120 steps is a few small
 * MatMuls that depend on the one before, which a GPU cannot spread out, so WASM usually
 * wins; the probe measures instead of assuming.
 *
 *   const cases = probe_cases(feeds);               // [{ name: 'sequence', … }, { name: 'grid', … }]
 *   webgpu_wins([{ name: 'sequence', wasmMs: 2.4, webgpuMs: 1.9 }, …], 2e-5)   // true: faster on every case, same poses
 *   backend_text({ phase: 'chosen', choice })        // "Decoding on WASM: WebGPU took 41 ms per sequence against WASM's 2.4 ms…"
 *
 * `?backend=wasm` skips the probe; `?backend=webgpu` uses WebGPU whenever it loads and runs
 * (falling back to WASM, with the reason shown, when it does not).
 */
import type { Feeds } from './onnx_runtime';

export type BackendRequest = 'auto' | 'wasm' | 'webgpu';

export const BACKEND_REQUESTS: readonly BackendRequest[] = ['auto', 'wasm', 'webgpu'];

/** WebGPU is kept when each shape's median takes at most this share of WASM's (a tie keeps WASM: it is already running). */
export const WEBGPU_MARGIN = 0.9;
/** Largest |WebGPU − WASM| over the decoded pose vectors (radians and normalised units) that still counts as the same poses. */
export const SAME_POSES = 1e-3;
/** Rows of the grid case: the explorer's 5 × 5 grid. */
export const GRID_ROWS = 25;

export interface ProbeCase {
	name: 'sequence' | 'grid';
	feeds: Feeds;
}

/** One shape's median session.run on each backend (ms). */
export interface CaseTiming {
	name: ProbeCase['name'];
	wasmMs: number;
	webgpuMs: number;
}

export interface BackendChoice {
	backend: 'wasm' | 'webgpu';
	requested: BackendRequest;
	adapter: string | null; // the WebGPU adapter as the browser names it; null: none offered
	timings: CaseTiming[]; // empty when nothing was timed
	maxDifference: number | null; // largest |WebGPU − WASM| of the decoded poses; null: not compared
	failure: string | null; // why WebGPU could not be used, when it could not
}

export type BackendStatus =
	| { phase: 'pending'; requested: BackendRequest } // waiting for the first motion to settle
	| { phase: 'measuring'; requested: BackendRequest }
	| { phase: 'chosen'; choice: BackendChoice };

/** WASM with nothing measured: asked for by ?backend=wasm, or `failure` said why WebGPU was not tried. */
export function wasm_choice(requested: BackendRequest, failure: string | null = null): BackendChoice {
	return { backend: 'wasm', requested, adapter: null, timings: [], maxDifference: null, failure };
}

/** `?backend=` as typed; anything else is 'auto'. */
export function read_backend_request(value: string | null): BackendRequest {
	return (BACKEND_REQUESTS as readonly (string | null)[]).includes(value) ? (value as BackendRequest) : 'auto';
}

/** The two shapes the explorer decodes, from any decoder batch: its first row alone, and that row repeated GRID_ROWS times. */
export function probe_cases(feeds: Feeds): ProbeCase[] {
	const rows = (count: number): Feeds =>
		Object.fromEntries(
			Object.entries(feeds).map(([name, { data, dims }]) => {
				const [batch, ...rest] = dims,
					size = rest.reduce((a, b) => a * b, 1);
				if (!(batch >= 1) || data.length !== batch * size)
					throw new Error(`input ${name}: ${data.length} values for shape [${dims.join(', ')}]`);
				const out = new Float32Array(count * size); // [count, ...rest]
				for (let r = 0; r < count; r++) out.set(data.subarray(0, size), r * size);
				return [name, { data: out, dims: [count, ...rest] }];
			}),
		);
	return [
		{ name: 'sequence', feeds: rows(1) },
		{ name: 'grid', feeds: rows(GRID_ROWS) },
	];
}

/** True when WebGPU was faster on every timed shape by WEBGPU_MARGIN and decoded the same poses. */
export function webgpu_wins(timings: CaseTiming[], maxDifference: number | null): boolean {
	return (
		timings.length > 0 &&
		maxDifference !== null &&
		maxDifference <= SAME_POSES &&
		timings.every((t) => t.webgpuMs <= WEBGPU_MARGIN * t.wasmMs)
	);
}

const ms = (v: number) => `${v < 10 ? v.toFixed(1) : Math.round(v)} ms`;
const SHAPE = { sequence: 'a 120-frame sequence', grid: 'the 25-sequence grid' };

/** What the About panel says about decoding: which backend, and why. */
export function backend_text(status: BackendStatus, threads: number): string {
	const wasm = `WASM (${threads} thread${threads === 1 ? '' : 's'})`;
	if (status.phase === 'pending') {
		return status.requested === 'wasm'
			? `Decoding on ${wasm}, as ?backend=wasm asks.`
			: `Decoding on ${wasm}. WebGPU is tried once the first motion has been shown and left still.`;
	}
	if (status.phase === 'measuring') return `Decoding on ${wasm}; timing WebGPU against it now…`;
	const { choice } = status;
	const on = choice.backend === 'webgpu' ? `WebGPU (${choice.adapter ?? 'adapter unnamed'})` : wasm;
	const timed = choice.timings
		.map((t) => `${SHAPE[t.name]} took ${ms(t.webgpuMs)} on WebGPU against ${ms(t.wasmMs)} on WASM`)
		.join('; ');
	const same =
		choice.maxDifference === null
			? ''
			: ` The two decoded poses ${choice.maxDifference <= SAME_POSES ? 'agree' : 'differ'} to ${choice.maxDifference.toExponential(1)}.`;
	if (choice.requested === 'wasm') return `Decoding on ${wasm}, as ?backend=wasm asks.`;
	if (choice.failure !== null)
		return `Decoding on ${wasm}: WebGPU ${choice.requested === 'webgpu' ? '(asked for by ?backend=webgpu) ' : ''}could not be used — ${choice.failure}`;
	if (choice.requested === 'webgpu')
		return `Decoding on ${on}, as ?backend=webgpu asks${timed ? `: ${timed}.` : '.'}${same}`;
	if (choice.backend === 'webgpu') return `Decoding on ${on}: ${timed}.${same}`;
	const untimed = choice.timings.length === 1 ? ', so the grid was not timed' : '';
	return `Decoding on ${wasm}: WebGPU (${choice.adapter ?? 'adapter unnamed'}) is not faster here — ${timed}${untimed}.${same}`;
}
