/**
 * Every shipped decoder, run by onnxruntime-web (its Node build, WASM backend) through the
 * same session code the page's worker uses, against the golden fixture that training wrote
 * with PyTorch (tests/fixtures/models/<id>.json). Encoders must load and give codes of the
 * manifest's size. The same parity runs inside Chromium in tests/e2e/explorer.mjs.
 */
import { existsSync } from 'node:fs';
import { createHash } from 'node:crypto';
import * as ort from 'onnxruntime-web';
import { describe, expect, it } from 'vitest';
import { configure_runtime, create_session, run_session, TensorLedger } from '../../web/src/model/onnx_runtime';
import { readJson, repo } from './fixtures';
import { read_style_classifier } from '../../web/src/model/onnx_models';
import { MANIFEST_URL, manifest, read_bytes, shipped_models } from './explorer_setup';

const TOLERANCE = 1e-4;
configure_runtime(ort, { wasmBase: null, threads: 1 });

interface Fixture {
	inputs: Record<string, { dims: number[]; data: number[] }>;
	output: { name: string; dims: number[]; data: number[] };
}

const models = shipped_models();

describe('shipped models', () => {
	it('the manifest lists at least one model, each with a fixture', () => {
		expect(models.length).toBeGreaterThan(0);
		for (const model of models) expect(existsSync(repo(`tests/fixtures/models/${model.id}.json`)), model.id).toBe(true);
	});

	it.each(models.map((m) => [m.id, m] as const))('%s: the files match the manifest\'s sha256', (_, model) => {
		for (const ref of [model.decoder.ref, model.encoder.ref, model.atlas]) {
			expect(createHash('sha256').update(read_bytes(ref.url)).digest('hex'), ref.url.pathname).toBe(ref.sha256);
		}
	});
});

describe.each(models.map((m) => [m.id, m] as const))('%s in onnxruntime-web (Node, WASM)', (id, model) => {
	it(`decodes the fixture's inputs to its output within ${TOLERANCE}`, async () => {
		const fixture = readJson(`tests/fixtures/models/${id}.json`) as Fixture;
		expect(Object.keys(fixture.inputs)).toEqual(model.decoder.inputs);
		const session = await create_session(ort, read_bytes(model.decoder.ref.url), id, model.decoder.inputs, ['pose']);
		const ledger = new TensorLedger();
		const feeds = Object.fromEntries(Object.entries(fixture.inputs).map(([name, t]) => [name, { data: Float32Array.from(t.data), dims: t.dims }]));
		const { outputs } = await run_session(ort, session, feeds, ledger);
		await session.release();
		const pose = outputs.pose;
		expect(pose.dims).toEqual(fixture.output.dims);
		expect(pose.dims[2]).toBe(model.poseDim);
		let worst = 0;
		for (let i = 0; i < pose.data.length; i++) worst = Math.max(worst, Math.abs(pose.data[i] - fixture.output.data[i]));
		console.log(`parity ${id}: max |onnxruntime-web − PyTorch| = ${worst.toExponential(2)} over ${pose.data.length} values`);
		expect(worst).toBeLessThanOrEqual(TOLERANCE);
		expect(ledger.live).toBe(0);
	});

	it('the output depends on the code: a changed input changes the pose', async () => {
		const fixture = readJson(`tests/fixtures/models/${id}.json`) as Fixture;
		const session = await create_session(ort, read_bytes(model.decoder.ref.url), id, model.decoder.inputs, ['pose']);
		const feeds = Object.fromEntries(Object.entries(fixture.inputs).map(([name, t]) => [name, { data: Float32Array.from(t.data), dims: t.dims }]));
		const first = feeds[model.decoder.inputs[0]].data;
		for (let i = 0; i < first.length; i++) first[i] += 0.5;
		const { outputs } = await run_session(ort, session, feeds, new TensorLedger());
		await session.release();
		let worst = 0;
		for (let i = 0; i < outputs.pose.data.length; i++) worst = Math.max(worst, Math.abs(outputs.pose.data[i] - fixture.output.data[i]));
		expect(worst).toBeGreaterThan(1e-3);
	});

	it('the encoder gives codes of the manifest\'s dimensions for any length', async () => {
		const session = await create_session(ort, read_bytes(model.encoder.ref.url), `${id} encoder`, model.encoder.inputs, model.encoder.outputs);
		for (const frames of [7, 51]) {
			const feeds: Record<string, { data: Float32Array; dims: number[] }> = {
				pose: { data: new Float32Array(2 * frames * model.poseDim), dims: [2, frames, model.poseDim] },
			};
			if (model.encoder.inputs.includes('style')) {
				const style = new Float32Array(2 * frames * model.styles.length);
				for (let i = 0; i < 2 * frames; i++) style[i * model.styles.length] = 1;
				feeds.style = { data: style, dims: [2, frames, model.styles.length] };
			}
			const { outputs } = await run_session(ort, session, feeds, new TensorLedger());
			expect(outputs[model.encoder.outputs[0]].dims).toEqual([2, model.latentDim]);
			if (model.kind === 'dasae') expect(outputs.style_code.dims).toEqual([2, model.styleCodeDim]);
		}
		await session.release();
		expect(model.encoder.inputs.includes('style')).toBe(model.kind === 'casae');
	});
});

describe('create_session', () => {
	it('names the file when the graph\'s inputs are not the contract\'s', async () => {
		const model = models[0];
		await expect(create_session(ort, read_bytes(model.decoder.ref.url), 'x.decoder.onnx', ['content', 'style_code'], ['pose']))
			.rejects.toThrow(/^x\.decoder\.onnx: the graph has inputs .*; the manifest says inputs \["content","style_code"\]/);
	});

	it('names the file when the bytes are not a model', async () => {
		await expect(create_session(ort, new TextEncoder().encode('not a model'), 'broken.onnx', ['latent'], ['pose']))
			.rejects.toThrow(/^broken\.onnx: onnxruntime-web cannot load it/);
	});
});

describe('the style classifier', () => {
	const m = manifest();
	it.runIf(m.styleClassifier !== null)('runs in onnxruntime-web and gives a probability per style', async () => {
		const info = read_style_classifier(m.styleClassifier!, MANIFEST_URL);
		const session = await create_session(ort, read_bytes(info.file.ref.url), 'style classifier', info.file.inputs, info.file.outputs);
		const D = m.poseDim ?? 67;
		const { outputs } = await run_session(ort, session, { pose: { data: new Float32Array(2 * info.window * D), dims: [2, info.window, D] } }, new TensorLedger());
		await session.release();
		const p = outputs.style_probabilities;
		expect(p.dims).toEqual([2, info.styles.length]);
		expect(p.data.slice(0, info.styles.length).reduce((a, b) => a + b, 0)).toBeCloseTo(1, 5);
	});
});
