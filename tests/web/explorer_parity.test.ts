/**
 * Every shipped decoder (at both fixture shapes: [2, 30] and a [25, 120] grid) and every
 * shipped encoder (at the window the app encodes, 51 frames), run by onnxruntime-web's Node
 * build (WASM backend) through the page worker's own request handler (model/onnx_service.ts),
 * against what training computed with PyTorch for the same generated inputs
 * (tests/fixtures/models/<id>.json, read by ./model_fixtures.ts). The same parity runs inside
 * Chromium in tests/e2e/explorer.mjs.
 */
import { existsSync, readFileSync } from 'node:fs';
import { createHash } from 'node:crypto';
import * as ort from 'onnxruntime-web';
import { afterAll, describe, expect, it } from 'vitest';
import { OnnxService, type WorkerRequest } from '../../web/src/model/onnx_service';
import {
	configure_runtime,
	create_session,
	run_session,
	type TensorData,
	TensorLedger,
} from '../../web/src/model/onnx_runtime';
import { read_classifier } from '../../web/src/model/onnx_models';
import { readJson, repo } from './fixtures';
import { MANIFEST_URL, manifest, read_bytes, shipped_models } from './explorer_setup';
import {
	check_fixture,
	compare_output,
	compare_values,
	generate_inputs,
	type ModelFixture,
	TOLERANCE,
} from './model_fixtures';

configure_runtime(ort, { wasmBase: null, threads: 1 });

const models = shipped_models();

describe('shipped models', () => {
	it('the manifest lists at least one model, each with a fixture of the generated-input format', () => {
		expect(models.length).toBeGreaterThan(0);
		for (const model of models) {
			const path = `tests/fixtures/models/${model.id}.json`;
			expect(existsSync(repo(path)), path).toBe(true);
			check_fixture(JSON.parse(readFileSync(repo(path), 'utf8')) as ModelFixture, model.id);
		}
	});

	it.each(models.map((m) => [m.id, m] as const))("%s: the files match the manifest's sha256", (_, model) => {
		for (const ref of [model.decoder.ref, model.encoder.ref, model.atlas]) {
			expect(createHash('sha256').update(read_bytes(ref.url)).digest('hex'), ref.url.pathname).toBe(ref.sha256);
		}
	});
});

type Request = WorkerRequest extends infer R ? (R extends { id: number } ? Omit<R, 'id'> : never) : never;

describe.each(models.map((m) => [m.id, m] as const))(
	"%s in onnxruntime-web (Node, WASM), through the worker's request handler",
	(id, model) => {
		const fixture = readJson(`tests/fixtures/models/${id}.json`) as ModelFixture;
		const service = new OnnxService(ort, false);
		let requests = 0;
		const ask = async (request: Request): Promise<{ result: unknown; live: number }> => {
			const [reply] = await service.reply({ id: ++requests, ...request } as WorkerRequest);
			if (!reply.ok) throw new Error(reply.error);
			return { result: reply.result, live: reply.live };
		};
		const loads = new Map<string, Promise<unknown>>();
		const load = (key: 'decoder' | 'encoder'): Promise<unknown> => {
			const file = key === 'decoder' ? model.decoder : model.encoder,
				bytes = read_bytes(file.ref.url);
			if (!loads.has(key)) {
				loads.set(
					key,
					ask({
						type: 'load',
						key,
						name: file.ref.url.pathname,
						inputs: file.inputs,
						outputs: file.outputs,
						bytes: bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength) as ArrayBuffer,
					}),
				);
			}
			return loads.get(key)!;
		};
		const run = async (key: 'decoder' | 'encoder', feeds: Record<string, TensorData>) => {
			const { result, live } = await ask({ type: 'run', key, feeds });
			expect(live).toBe(0); // every tensor of the run disposed
			return (result as { outputs: Record<string, TensorData> }).outputs;
		};
		afterAll(async () => {
			await ask({ type: 'release', key: 'decoder' });
			await ask({ type: 'release', key: 'encoder' });
		});

		it.each(fixture.decoder.map((c) => [`[${c.batch}, ${c.frames}]`, c] as const))(
			`decoder at %s: the generated inputs decode to PyTorch's output within ${TOLERANCE} (frame sums within ${TOLERANCE} × D)`,
			async (shape, c) => {
				await load('decoder');
				const feeds = generate_inputs(c, model.decoder.inputs);
				const pose = (await run('decoder', feeds))[c.output.name];
				expect(pose.dims).toEqual([c.batch, c.frames, model.poseDim]);
				const diff = compare_output(pose, c.output);
				console.log(
					`parity ${id} decoder ${shape}: max |onnxruntime-web − PyTorch| ${diff.sampled.toExponential(2)} over ${c.output.sampled.length} sampled values; ` +
						`frame sums ${diff.sums.toExponential(2)}, |·| sums ${diff.absSums.toExponential(2)}`,
				);
				expect(diff.dims).toBe(true);
				expect(diff.sampled).toBeLessThanOrEqual(TOLERANCE);
				expect(diff.sums).toBeLessThanOrEqual(TOLERANCE * model.poseDim);
				expect(diff.absSums).toBeLessThanOrEqual(TOLERANCE * model.poseDim);
			},
		);

		it(`encoder at the app's window: the generated poses encode to PyTorch's codes within ${TOLERANCE}`, async () => {
			const c = fixture.encoder;
			expect(c.frames).toBe(model.window);
			await load('encoder');
			const outputs = await run('encoder', generate_inputs(c, model.encoder.inputs));
			expect(Object.keys(c.outputs)).toEqual(model.encoder.outputs);
			expect(outputs[model.encoder.outputs[0]].dims).toEqual([c.batch, model.latentDim]);
			if (model.kind === 'dasae') expect(outputs.style_code.dims).toEqual([c.batch, model.styleCodeDim]);
			for (const name of model.encoder.outputs) {
				const worst = compare_values(outputs[name], c.outputs[name]);
				console.log(
					`parity ${id} encoder ${name} [${c.batch}, ${c.frames}]: max |onnxruntime-web − PyTorch| ${worst.toExponential(2)}`,
				);
				expect(worst).toBeLessThanOrEqual(TOLERANCE);
			}
		});

		it('the output depends on the code: a changed input changes the pose', async () => {
			const c = fixture.decoder[0];
			await load('decoder');
			const feeds = generate_inputs(c, model.decoder.inputs);
			const first = feeds[model.decoder.inputs[0]].data;
			for (let i = 0; i < first.length; i++) first[i] += 0.5;
			const diff = compare_output((await run('decoder', feeds))[c.output.name], c.output);
			expect(diff.sampled).toBeGreaterThan(1e-3);
		});
	},
);

describe('create_session', () => {
	it("names the file when the graph's inputs are not the contract's", async () => {
		const model = models[0];
		await expect(
			create_session(ort, read_bytes(model.decoder.ref.url), 'x.decoder.onnx', ['content', 'style_code'], ['pose']),
		).rejects.toThrow(
			/^x\.decoder\.onnx: the graph has inputs .*; the manifest says inputs \["content","style_code"\]/,
		);
	});

	it('names the file when the bytes are not a model', async () => {
		await expect(
			create_session(ort, new TextEncoder().encode('not a model'), 'broken.onnx', ['latent'], ['pose']),
		).rejects.toThrow(/^broken\.onnx: onnxruntime-web cannot load it/);
	});
});

describe('the style and content classifiers', () => {
	const m = manifest();
	it.each(['style', 'content'] as const)(
		'the %s classifier ships, runs in onnxruntime-web and gives a probability per label',
		async (label) => {
			const entry = label === 'style' ? m.styleClassifier : m.contentClassifier;
			expect(entry, `the manifest has no ${label}_classifier entry`).not.toBeNull();
			const info = read_classifier(entry!, MANIFEST_URL, label);
			const session = await create_session(
				ort,
				read_bytes(info.file.ref.url),
				`${label} classifier`,
				info.file.inputs,
				info.file.outputs,
			);
			const D = m.poseDim ?? 67;
			const { outputs } = await run_session(
				ort,
				session,
				{ pose: { data: new Float32Array(2 * info.window * D), dims: [2, info.window, D] } },
				new TensorLedger(),
			);
			await session.release();
			const p = outputs[`${label}_probabilities`];
			expect(p.dims).toEqual([2, info.labels.length]);
			expect(p.data.slice(0, info.labels.length).reduce((a, b) => a + b, 0)).toBeCloseTo(1, 5);
		},
	);
});
