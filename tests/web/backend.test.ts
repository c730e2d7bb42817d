/**
 * The decoding backend's choice (model/backend.ts) and the worker's probe (model/onnx_service.ts
 * 'probe') in Node: onnxruntime-web's Node build has no WebGPU, so here the probe can only
 * fail, and each failure must leave decoding on WASM working. The probe that really runs
 * WebGPU, and a session that really decodes there, are tested in Chromium with SwiftShader's
 * adapter (tests/e2e/backend.mjs).
 */
import * as ort from 'onnxruntime-web';
import { describe, expect, it, vi } from 'vitest';
import {
	type BackendChoice,
	GRID_ROWS,
	SAME_POSES,
	WEBGPU_MARGIN,
	backend_text,
	probe_cases,
	read_backend_request,
	webgpu_wins,
} from '../../web/src/model/backend';
import { configure_runtime } from '../../web/src/model/onnx_runtime';
import { OnnxService, type WebgpuAccess, type WorkerRequest } from '../../web/src/model/onnx_service';
import { read_bytes, shipped_models } from './explorer_setup';

configure_runtime(ort, { wasmBase: null, threads: 1 });

describe('choosing the backend', () => {
	it('reads ?backend= and takes anything else as auto', () => {
		expect(read_backend_request('webgpu')).toBe('webgpu');
		expect(read_backend_request('wasm')).toBe('wasm');
		expect(read_backend_request(null)).toBe('auto');
		expect(read_backend_request('WebGPU')).toBe('auto');
	});

	it("probes the explorer's two shapes from any batch: its first row alone and repeated for the grid", () => {
		const latent = Float32Array.from({ length: 3 * 4 * 2 }, (_, i) => i); // [3, 4, 2]
		const [sequence, grid] = probe_cases({ latent: { data: latent, dims: [3, 4, 2] } });
		expect(sequence.name).toBe('sequence');
		expect(sequence.feeds.latent.dims).toEqual([1, 4, 2]);
		expect(Array.from(sequence.feeds.latent.data)).toEqual(Array.from(latent.subarray(0, 8)));
		expect(grid.feeds.latent.dims).toEqual([GRID_ROWS, 4, 2]);
		expect(Array.from(grid.feeds.latent.data.subarray(8 * 24))).toEqual(Array.from(latent.subarray(0, 8)));
		expect(() => probe_cases({ latent: { data: latent, dims: [2, 4, 2] } })).toThrow(/24 values for shape \[2, 4, 2\]/);
	});

	it('keeps WebGPU only when it is faster on every shape by the margin and decodes the same poses', () => {
		const fast = [
			{ name: 'sequence' as const, wasmMs: 2, webgpuMs: 2 * WEBGPU_MARGIN },
			{ name: 'grid' as const, wasmMs: 40, webgpuMs: 10 },
		];
		expect(webgpu_wins(fast, 1e-6)).toBe(true);
		expect(webgpu_wins(fast, 2 * SAME_POSES)).toBe(false);
		expect(webgpu_wins(fast, null)).toBe(false);
		expect(webgpu_wins([fast[0], { ...fast[1], webgpuMs: 39 }], 1e-6)).toBe(false); // within the margin: WASM stays
		expect(webgpu_wins([], 0)).toBe(false);
	});

	it("says which backend decodes and why, in the About panel's words", () => {
		const base: BackendChoice = {
			backend: 'wasm',
			requested: 'auto',
			adapter: 'google swiftshader, a software adapter',
			timings: [{ name: 'sequence', wasmMs: 3.8, webgpuMs: 361 }],
			maxDifference: 7.6e-6,
			failure: null,
		};
		expect(backend_text({ phase: 'pending', requested: 'auto' }, 2)).toMatch(
			/^Decoding on WASM \(2 threads\)\. WebGPU is tried/,
		);
		expect(backend_text({ phase: 'measuring', requested: 'auto' }, 1)).toMatch(/WASM \(1 thread\); timing WebGPU/);
		expect(backend_text({ phase: 'chosen', choice: base }, 2)).toBe(
			'Decoding on WASM (2 threads): WebGPU (google swiftshader, a software adapter) is not faster here — ' +
				'a 120-frame sequence took 361 ms on WebGPU against 3.8 ms on WASM, so the grid was not timed. ' +
				'The two decoded poses agree to 7.6e-6.',
		);
		const won = backend_text(
			{
				phase: 'chosen',
				choice: {
					...base,
					backend: 'webgpu',
					timings: [
						{ name: 'sequence', wasmMs: 3.8, webgpuMs: 1.2 },
						{ name: 'grid', wasmMs: 57, webgpuMs: 4 },
					],
				},
			},
			2,
		);
		expect(won).toMatch(
			/^Decoding on WebGPU \(google swiftshader, a software adapter\): a 120-frame sequence took 1\.2 ms/,
		);
		const failed = { ...base, requested: 'webgpu' as const, timings: [], maxDifference: null, failure: 'no GPU' };
		expect(backend_text({ phase: 'chosen', choice: failed }, 2)).toBe(
			'Decoding on WASM (2 threads): WebGPU (asked for by ?backend=webgpu) could not be used — no GPU',
		);
	});
});

type Request = WorkerRequest extends infer R ? (R extends { id: number } ? Omit<R, 'id'> : never) : never;

describe("the worker's probe, where WebGPU cannot run", () => {
	const model = shipped_models()[0];
	const bytes = read_bytes(model.decoder.ref.url);
	const feeds = () =>
		probe_cases(
			Object.fromEntries(
				model.decoder.inputs.map((name) => {
					const width =
						name === 'latent' ? model.latentDim : name === 'style' ? model.styles.length : model.styleCodeDim;
					return [name, { data: new Float32Array(30 * width).fill(0.1), dims: [1, 30, width] }];
				}),
			),
		);

	/** A service with the first shipped decoder loaded as `decoder` (accelerable), asked through its request handler. */
	async function service_with(webgpu: WebgpuAccess | null) {
		const service = new OnnxService(ort, false, null, webgpu);
		let id = 0;
		const ask = async (request: Request) => {
			const [reply] = await service.reply({ id: ++id, ...request } as WorkerRequest);
			if (!reply.ok) throw new Error(reply.error);
			return { result: reply.result, live: reply.live };
		};
		const copy = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength) as ArrayBuffer;
		const { decoder } = model;
		await ask({
			type: 'load',
			key: 'decoder',
			name: 'decoder.onnx',
			bytes: copy,
			inputs: decoder.inputs,
			outputs: decoder.outputs,
			accelerable: true,
		});
		const probe = async (requested: 'auto' | 'webgpu', key = 'decoder') =>
			(await ask({ type: 'probe', key, cases: feeds(), requested })).result as BackendChoice;
		const decodes = async () => {
			const { result, live } = await ask({ type: 'run', key: 'decoder', feeds: feeds()[0].feeds });
			const pose = (result as { outputs: Record<string, { data: Float32Array; dims: number[] }> }).outputs.pose;
			return { finite: pose.data.every(Number.isFinite), dims: pose.dims, live };
		};
		return { probe, decodes, release: () => ask({ type: 'release', key: 'decoder' }) };
	}

	it('without a WebGPU runtime, or without an adapter, stays on WASM and never loads the WebGPU build', async () => {
		const none = await service_with(null);
		expect(await none.probe('auto')).toMatchObject({ backend: 'wasm', failure: 'this page offers no WebGPU runtime' });
		await none.release();
		const load = vi.fn(async () => ort as never);
		const bare = await service_with({ adapter: async () => null, load });
		const c = await bare.probe('auto');
		expect(c).toMatchObject({
			backend: 'wasm',
			adapter: null,
			timings: [],
			failure: 'this browser offers no WebGPU adapter',
		});
		expect(load).not.toHaveBeenCalled();
		expect(await bare.decodes()).toEqual({ finite: true, dims: [1, 30, model.poseDim], live: 0 });
		await bare.release();
	});

	it('a WebGPU that fails to open the decoder is reported by name, and the decoder goes on decoding on WASM', async () => {
		// Node's onnxruntime-web build has no WebGPU provider: asking it for one is a real failure of the kind a browser gives.
		const s = await service_with({ adapter: async () => 'test adapter', load: async () => ort as never });
		const c = await s.probe('webgpu');
		expect(c.backend).toBe('wasm');
		expect(c.adapter).toBe('test adapter');
		expect(c.failure).toMatch(/^decoder\.onnx: onnxruntime-web cannot load it on webgpu/);
		expect(await s.decodes()).toEqual({ finite: true, dims: [1, 30, model.poseDim], live: 0 });
		expect((await s.probe('auto', 'nothing')).failure).toBe('no accelerable session nothing is loaded');
		await s.release();
	});
});
