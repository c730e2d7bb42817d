/**
 * The familiarity readout (model/familiarity.ts): the windows a clip is cut into, the verdict,
 * and, for every shipped model, the page's measure against what training computed with PyTorch
 * on the fixture's synthetic clips (tests/fixtures/models/familiarity.json, written by
 * `python -m training familiarity` and by `export`), run by onnxruntime-web's Node build through
 * the worker's request handler as the page runs it.
 */
import * as ort from 'onnxruntime-web';
import { afterAll, describe, expect, it } from 'vitest';
import {
	cut_windows,
	familiarity_reading,
	measure_familiarity,
	median,
	type RunPart,
	window_starts,
} from '../../web/src/model/familiarity';
import type { FamiliarityScale } from '../../web/src/model/familiarity_scale';
import { configure_runtime, type TensorData } from '../../web/src/model/onnx_runtime';
import { OnnxService, type WorkerRequest } from '../../web/src/model/onnx_service';
import { familiarity_text } from '../../web/src/ui/explorer/familiarity_view';
import { datasetSkeleton, readJson } from './fixtures';
import { read_bytes, shipped_models } from './explorer_setup';

configure_runtime(ort, { wasmBase: null, threads: 1 });

interface FixtureReading {
	window_errors_cm: number[];
	median_cm: number;
	worst_cm: number;
	style: string;
}

interface FamiliarityFixture {
	stride: number;
	pose_dim: number;
	clips: { name: string; frames: number; poses: number[] }[];
	models: Record<
		string,
		{ window: number; synthetic: (FixtureReading & { clip: string })[]; test_clip: FixtureReading & { name: string } }
	>;
}

const fixture = readJson('tests/fixtures/models/familiarity.json') as FamiliarityFixture;
const dataset = datasetSkeleton();
const models = shipped_models();
const TOLERANCE_CM = 1e-3; // onnxruntime-web's decodes differ from PyTorch's by ~1e-5 in pose units

const scale = (p90: number, p99: number): FamiliarityScale => ({
	window: 51,
	stride: 25,
	split: 'test',
	clips: 10,
	windows: 40,
	medianWindowCm: { p50: p90 / 2, p90, p99 },
	worstWindowCm: { p50: p90, p90: 2 * p90, p99: 2 * p99 },
});

describe('windows and verdicts', () => {
	it('cuts a window every stride frames from frame 0, the tail past the last full window uncut; a short clip is one window', () => {
		expect(window_starts(101, 51, 25)).toEqual([0, 25, 50]);
		expect(window_starts(100, 51, 25)).toEqual([0, 25]);
		expect(window_starts(51, 51, 25)).toEqual([0]);
		expect(window_starts(40, 51, 25)).toEqual([0]);
	});

	it("repeats a short clip's last frame to a full window and counts its real frames", () => {
		const poses = Float64Array.from({ length: 3 * 2 }, (_, i) => i); // 3 frames of 2 numbers
		const { windows, real } = cut_windows(poses, 2, 5, 25);
		expect(Array.from(windows)).toEqual([0, 1, 2, 3, 4, 5, 4, 5, 4, 5]);
		expect(real).toEqual([3]);
	});

	it('takes the median of an even count as the mean of the middle two, as numpy does', () => {
		expect(median([4, 1, 3, 2])).toBe(2.5);
		expect(median([5, 1, 3])).toBe(3);
	});

	it('reads typical up to the 90th percentile, unusual up to the 99th, far outside beyond; the worse of median and worst window wins', () => {
		const s = scale(3, 5); // median window: p90 3, p99 5; worst window: p90 6, p99 10
		expect(familiarity_reading([2, 3, 2.5], s).verdict).toBe('typical');
		expect(familiarity_reading([3.5, 4, 4.5], s).verdict).toBe('unusual');
		expect(familiarity_reading([6, 5.5, 6], s).verdict).toBe('far-outside');
		expect(familiarity_reading([2, 2, 7], s).verdict).toBe('unusual'); // one bad window
		expect(familiarity_reading([2, 2, 11], s).verdict).toBe('far-outside');
		const reading = familiarity_reading([2, 2, 11], s);
		expect([reading.medianCm, reading.worstCm]).toEqual([2, 11]);
		expect(familiarity_text(reading)).toBe(
			'Reconstruction 2.00 cm per joint (median of 3 windows), worst 11.00 cm: far outside what it learned',
		);
	});
});

describe('the fixture', () => {
	it("covers every shipped model, at its window and the manifest's stride, and names a real test clip", () => {
		expect(fixture.pose_dim).toBe(dataset.spec.dim);
		for (const model of models) {
			const entry = fixture.models[model.id];
			expect(entry, `${model.id} has no familiarity fixture (python -m training familiarity)`).toBeDefined();
			expect(entry.window).toBe(model.window);
			expect(model.familiarity.stride).toBe(fixture.stride);
			expect(entry.test_clip.name).toMatch(/^dataset-2_.*\.bvh$/);
			// The browser test's typical clip reads typical by the manifest's own scale.
			expect(familiarity_reading(entry.test_clip.window_errors_cm, model.familiarity).verdict).toBe('typical');
		}
	});
});

type Request = WorkerRequest extends infer R ? (R extends { id: number } ? Omit<R, 'id'> : never) : never;

describe.each(models.map((m) => [m.id, m] as const))("%s: the page's measure matches PyTorch's", (id, model) => {
	const service = new OnnxService(ort, false);
	let requests = 0;
	const ask = async (request: Request): Promise<unknown> => {
		const [reply] = await service.reply({ id: ++requests, ...request } as WorkerRequest);
		if (!reply.ok) throw new Error(reply.error);
		return reply.result;
	};
	const loaded = new Set<string>();
	const run: RunPart = async (part, feeds) => {
		const file = model[part];
		if (!loaded.has(part)) {
			const bytes = read_bytes(file.ref.url);
			await ask({
				type: 'load',
				key: part,
				name: file.ref.url.pathname,
				inputs: file.inputs,
				outputs: file.outputs,
				bytes: bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength) as ArrayBuffer,
			});
			loaded.add(part);
		}
		return ((await ask({ type: 'run', key: part, feeds })) as { outputs: Record<string, TensorData> }).outputs;
	};
	afterAll(async () => {
		for (const part of loaded) await ask({ type: 'release', key: part });
	});

	it.each(fixture.clips.map((c) => [c.name, c.frames, c] as const))(
		`%s (%i frames): every window's error within ${TOLERANCE_CM} cm`,
		async (name, _frames, clip) => {
			const expected = fixture.models[id].synthetic.find((s) => s.clip === name)!;
			const reading = await measure_familiarity(
				model,
				model.familiarity,
				dataset.spec,
				Float64Array.from(clip.poses),
				model.styles.indexOf(expected.style),
				run,
			);
			expect(reading.windowErrorsCm.length).toBe(expected.window_errors_cm.length);
			const worst = Math.max(...reading.windowErrorsCm.map((e, n) => Math.abs(e - expected.window_errors_cm[n])));
			console.log(
				`familiarity ${id} ${name}: ${reading.windowErrorsCm.map((e) => e.toFixed(3)).join(', ')} cm; max |page − PyTorch| ${worst.toExponential(2)} cm`,
			);
			expect(worst).toBeLessThanOrEqual(TOLERANCE_CM);
			expect(reading.medianCm).toBeCloseTo(expected.median_cm, 3);
			expect(reading.worstCm).toBeCloseTo(expected.worst_cm, 3);
		},
		120_000,
	); // the first clip loads the model's encoder and decoder sessions
});
