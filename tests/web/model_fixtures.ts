/**
 * The model parity fixtures training writes (tests/fixtures/models/<id>.json, `python -m
 * training fixtures`): PyTorch's outputs for inputs that are not stored but generated, the
 * same way in both languages, from a seed (web/src/math/random.ts: mulberry32 uniforms,
 * Box–Muller normals; tests/fixtures/random_golden.json pins both to the same numbers).
 *
 *   {"model": "<id>", "generator": "mulberry32+box-muller",
 *    "decoder": [{"seed": 11, "batch": 2, "frames": 30, "inputs": {"latent": {"dims": [2, 30, 50], "kind": "normal"}, …},
 *                 "output": {"name": "pose", "dims": [B, T, D], "sample_every": 10, "sampled": […], "frame_sums": […], "frame_abs_sums": […]}},
 *                {"seed": 12, "batch": 25, "frames": 120, …}],
 *    "encoder": {"seed": 13, "batch": 4, "frames": 51, "inputs": {"pose": {"dims": [4, 51, 67], "kind": "pose"}, …},
 *                "mean": [D], "std": [D], "outputs": {"latent": {"dims": [4, 50], "data": […]}}}}
 *
 * Inputs: one generator per input tensor, seeded with the case's seed + the input's index
 * (in the manifest's input order, which is the fixture's key order), filled in C order:
 * "normal" standard normal; "one_hot" [B, T, S] one style per batch item, floor(u · S),
 * held for every frame; "pose" mean[d] + std[d] · normal. Decoder outputs are summarised:
 * every value of the frames t % sample_every = 0 of batch items b % 5 = 0 (b, t, d order),
 * and per (b, t) the sum and the sum of magnitudes over d. Used by explorer_parity.test.ts
 * (Node) and, through Vite's module runner, by tests/e2e/explorer.mjs (Chromium).
 */
import { normal, rng } from '../../web/src/math/random';

export const GENERATOR = 'mulberry32+box-muller';
export const BATCH_STRIDE = 5; // summaries keep batch items b % 5 = 0
export const TOLERANCE = 1e-4; // on a value; frame sums get TOLERANCE × D

export type InputKind = 'normal' | 'one_hot' | 'pose';

export interface InputSpec {
	dims: number[];
	kind: InputKind;
}

export interface OutputSummary {
	name: string;
	dims: number[]; // [B, T, D]
	sample_every: number;
	sampled: number[];
	frame_sums: number[]; // [B * T]
	frame_abs_sums: number[];
}

export interface DecoderCase {
	seed: number;
	batch: number;
	frames: number;
	inputs: Record<string, InputSpec>;
	output: OutputSummary;
}

export interface EncoderCase {
	seed: number;
	batch: number;
	frames: number;
	inputs: Record<string, InputSpec>;
	mean: number[]; // [D] the pose inputs' per-dimension mean and spread
	std: number[];
	outputs: Record<string, { dims: number[]; data: number[] }>;
}

export interface ModelFixture {
	model: string;
	generator: string;
	decoder: DecoderCase[];
	encoder: EncoderCase;
}

export interface Tensor {
	data: Float32Array;
	dims: number[];
}

/** Checks the fixture's shape of record; the message names the model and what is wrong. */
export function check_fixture(fixture: ModelFixture, id: string): void {
	const problem = (what: string) =>
		new Error(`tests/fixtures/models/${id}.json: ${what} (re-run \`python -m training fixtures\`)`);
	if (fixture.model !== id) throw problem(`"model" is ${JSON.stringify(fixture.model)}`);
	if (fixture.generator !== GENERATOR)
		throw problem(`"generator" is ${JSON.stringify(fixture.generator)}, not "${GENERATOR}"`);
	if (!Array.isArray(fixture.decoder) || fixture.decoder.length === 0) throw problem('no "decoder" cases');
	if (typeof fixture.encoder !== 'object' || fixture.encoder === null) throw problem('no "encoder" case');
}

/** One tensor of a case, from its own generator (seed = case seed + input index). */
export function generate_input(
	spec: InputSpec,
	seed: number,
	stats?: { mean: ArrayLike<number>; std: ArrayLike<number> },
): Tensor {
	const next = rng(seed),
		dims = spec.dims,
		count = dims.reduce((a, b) => a * b, 1);
	const data = new Float32Array(count);
	if (spec.kind === 'normal') {
		for (let i = 0; i < count; i++) data[i] = normal(next);
	} else if (spec.kind === 'one_hot') {
		const [batch, frames, styles] = dims;
		for (let b = 0; b < batch; b++) {
			const s = Math.floor(next() * styles);
			for (let t = 0; t < frames; t++) data[(b * frames + t) * styles + s] = 1;
		}
	} else if (spec.kind === 'pose') {
		if (stats === undefined) throw new Error('a "pose" input needs the case\'s mean and std');
		const d = dims[dims.length - 1];
		for (let i = 0; i < count; i++) data[i] = stats.mean[i % d] + stats.std[i % d] * normal(next);
	} else {
		throw new Error(`unknown input kind ${JSON.stringify(spec.kind)}`);
	}
	return { data, dims: dims.slice() };
}

/** Every input of a case, keyed as the model names them, in the order `names` (the manifest's) gives. */
export function generate_inputs(c: DecoderCase | EncoderCase, names: readonly string[]): Record<string, Tensor> {
	const keys = Object.keys(c.inputs);
	if (keys.join() !== names.join())
		throw new Error(`fixture inputs ${JSON.stringify(keys)} are not the model's ${JSON.stringify(names)}`);
	const stats = 'mean' in c ? { mean: c.mean, std: c.std } : undefined;
	return Object.fromEntries(names.map((name, i) => [name, generate_input(c.inputs[name], c.seed + i, stats)]));
}

/** The summary of a [B, T, D] output the fixture stores. */
export function summarise(
	data: ArrayLike<number>,
	dims: number[],
	every: number,
): Omit<OutputSummary, 'name' | 'dims' | 'sample_every'> {
	const [batch, frames, d] = dims,
		sampled: number[] = [],
		sums: number[] = [],
		absSums: number[] = [];
	for (let b = 0; b < batch; b++) {
		for (let t = 0; t < frames; t++) {
			let sum = 0,
				abs = 0;
			const base = (b * frames + t) * d;
			for (let k = 0; k < d; k++) {
				sum += data[base + k];
				abs += Math.abs(data[base + k]);
				if (b % BATCH_STRIDE === 0 && t % every === 0) sampled.push(data[base + k]);
			}
			sums.push(sum);
			absSums.push(abs);
		}
	}
	return { sampled, frame_sums: sums, frame_abs_sums: absSums };
}

const worst = (a: ArrayLike<number>, b: ArrayLike<number>): number => {
	if (a.length !== b.length) return Infinity;
	let m = 0;
	for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
	return m;
};

/** Largest differences of an output from the fixture's summary: sampled values, frame sums, frame |·| sums. */
export function compare_output(
	actual: { data: ArrayLike<number>; dims: number[] },
	expected: OutputSummary,
): { dims: boolean; sampled: number; sums: number; absSums: number } {
	const got = summarise(actual.data, actual.dims, expected.sample_every);
	return {
		dims: actual.dims.join() === expected.dims.join(),
		sampled: worst(got.sampled, expected.sampled),
		sums: worst(got.frame_sums, expected.frame_sums),
		absSums: worst(got.frame_abs_sums, expected.frame_abs_sums),
	};
}

/** Largest difference of an encoder output from the fixture's values. */
export function compare_values(
	actual: { data: ArrayLike<number>; dims: number[] },
	expected: { dims: number[]; data: number[] },
): number {
	return actual.dims.join() === expected.dims.join() ? worst(actual.data, expected.data) : Infinity;
}
