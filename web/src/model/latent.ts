/**
 * Latent-code arithmetic for the explorer, all pure: sampling the prior, moving along the
 * atlas's principal directions, grids of codes (thesis fig. 8.3), the time-varying code
 * trajectory of algorithm 5, and the decoder's batched input tensors.
 *
 * Codes are Float32Array (what the decoder consumes): content [Z], DASAE style code [k].
 * Decoder inputs are row-major [B, T, C] flattened.
 */
import { rng } from '../math/random';
import type { Atlas } from './atlas';
import { KINDS } from './model_kinds';
import type { ModelInfo } from './onnx_models';
import type { Feeds, TensorData } from './onnx_runtime';

/** Standard normal draws (Box–Muller). */
export function normals(random: () => number, count: number): Float64Array {
	const out = new Float64Array(count);
	for (let i = 0; i < count; i += 2) {
		const u = Math.max(random(), 1e-12),
			v = random();
		const r = Math.sqrt(-2 * Math.log(u));
		out[i] = r * Math.cos(2 * Math.PI * v);
		if (i + 1 < count) out[i + 1] = r * Math.sin(2 * Math.PI * v);
	}
	return out;
}

/** 32-bit string hash (FNV-1a), to seed per model. */
export function hash_string(text: string): number {
	let h = 0x811c9dc5;
	for (let i = 0; i < text.length; i++) h = Math.imul(h ^ text.charCodeAt(i), 0x01000193) >>> 0;
	return h;
}

/**
 * A content code from the model's prior: N(0, I) for adversarially trained models; for SAE
 * (no prior) the Gaussian fitted to training codes, mean + L·ε (thesis §8.1.2).
 */
export function sample_prior(model: ModelInfo, atlas: Atlas, seed: number): Float32Array {
	const z = atlas.contentDim,
		eps = normals(rng(seed), z),
		code = new Float32Array(z);
	if (model.prior === 'standard_normal') {
		code.set(eps);
		return code;
	}
	const { mean, cholesky } = atlas.codeGaussian;
	for (let i = 0; i < z; i++) {
		let v = mean[i];
		for (let j = 0; j <= i; j++) v += cholesky[i * z + j] * eps[j];
		code[i] = v;
	}
	return code;
}

/** A DASAE style code: that of a random atlas window (the style code has no prior of its own). */
export function sample_style_code(atlas: Atlas, seed: number): Float32Array {
	const rows = atlas.stridedClip.length,
		r = Math.floor(rng(seed ^ 0x5bd1e995)() * rows);
	const at = r * atlas.codeDim + atlas.contentDim;
	return atlas.strided.slice(at, at + atlas.styleCodeDim);
}

/** The atlas mean: content part [Z] and style-code part [k]. */
export function mean_code(atlas: Atlas): { code: Float32Array; styleCode: Float32Array } {
	const mean = Float32Array.from(atlas.stats.mean);
	return { code: mean.slice(0, atlas.contentDim), styleCode: mean.slice(atlas.contentDim) };
}

/** Slider range of raw dimension d of the full code (content then style code): mean ± 3σ. */
export function dim_range(atlas: Atlas, d: number, sigmas = 3): [number, number] {
	const m = atlas.stats.mean[d],
		s = Math.max(atlas.stats.std[d], 1e-3);
	return [m - sigmas * s, m + sigmas * s];
}

/** Coordinates [P] of a content code along the atlas's principal directions. */
export function pca_coords(atlas: Atlas, code: ArrayLike<number>): Float64Array {
	const { mean, components, count } = atlas.pca,
		z = atlas.contentDim;
	const out = new Float64Array(count);
	for (let p = 0; p < count; p++) {
		let dot = 0;
		for (let i = 0; i < z; i++) dot += components[p * z + i] * (code[i] - mean[i]);
		out[p] = dot;
	}
	return out;
}

/** ±3 standard deviations along principal direction p. */
export function pca_range(atlas: Atlas, p: number, sigmas = 3): [number, number] {
	const s = Math.sqrt(Math.max(atlas.pca.variance[p], 1e-8));
	return [-sigmas * s, sigmas * s];
}

/** The code moved along principal direction p so that its coordinate there becomes `value`. */
export function with_pca_coord(atlas: Atlas, code: Float32Array, p: number, value: number): Float32Array {
	const z = atlas.contentDim,
		delta = value - pca_coords(atlas, code)[p];
	const out = new Float32Array(code);
	for (let i = 0; i < z; i++) out[i] += delta * atlas.pca.components[p * z + i];
	return out;
}

/** The codes [25] of a 5 × 5 grid: components a (columns) and b (rows) set to mean + t·σ, t ∈ linspace(−range, range, n). */
export function grid_codes(
	atlas: Atlas,
	base: Float32Array,
	axes: [number, number],
	basis: 'dims' | 'pca',
	range: number,
	n = 5,
): { codes: Float32Array[]; values: [number[], number[]] } {
	const steps = Array.from({ length: n }, (_, i) => (n === 1 ? 0 : -range + (2 * range * i) / (n - 1)));
	const value = (axis: number, t: number): number => {
		if (basis === 'pca') return t * Math.sqrt(Math.max(atlas.pca.variance[axis], 1e-8));
		return atlas.stats.mean[axis] + t * atlas.stats.std[axis];
	};
	const values: [number[], number[]] = [steps.map((t) => value(axes[0], t)), steps.map((t) => value(axes[1], t))];
	const codes: Float32Array[] = [];
	for (let row = 0; row < n; row++) {
		for (let column = 0; column < n; column++) {
			let code: Float32Array = new Float32Array(base);
			if (basis === 'pca') {
				code = with_pca_coord(atlas, code, axes[0], values[0][column]);
				code = with_pca_coord(atlas, code, axes[1], values[1][row]);
			} else {
				code[axes[0]] = values[0][column];
				code[axes[1]] = values[1][row];
			}
			codes.push(code);
		}
	}
	return { codes, values };
}

export const BLEND_CURVES = ['linear', 'smooth', 'ease-in', 'ease-out'] as const;
export type BlendCurve = (typeof BLEND_CURVES)[number];

function curve(kind: BlendCurve, s: number): number {
	switch (kind) {
		case 'linear':
			return s;
		case 'smooth':
			return s * s * (3 - 2 * s);
		case 'ease-in':
			return s * s;
		case 'ease-out':
			return 1 - (1 - s) * (1 - s);
	}
}

/**
 * Blend weight of code B in each of `frames` frames: 0 (code A) until the transition,
 * which lasts `duration` frames centred in the sequence, then 1 (code B).
 */
export function blend_weights(frames: number, duration: number, kind: BlendCurve): Float64Array {
	const d = Math.max(1, Math.min(frames, Math.round(duration)));
	const start = Math.floor((frames - d) / 2);
	const out = new Float64Array(frames);
	for (let t = 0; t < frames; t++) {
		const s = d === 1 ? (t >= start ? 1 : 0) : Math.min(1, Math.max(0, (t - start) / (d - 1)));
		out[t] = curve(kind, s);
	}
	return out;
}

/** Algorithm 5's input e = (e_1 … e_T): [T * C], e_t = (1 − w_t)·a + w_t·b. */
export function trajectory(a: Float32Array, b: Float32Array, weights: Float64Array): Float32Array {
	const c = a.length,
		out = new Float32Array(weights.length * c);
	for (let t = 0; t < weights.length; t++) {
		const w = weights[t];
		for (let i = 0; i < c; i++) out[t * c + i] = (1 - w) * a[i] + w * b[i];
	}
	return out;
}

/** A constant code repeated over T frames (algorithm 4): [T * C]. */
export function repeat(code: Float32Array, frames: number): Float32Array {
	const out = new Float32Array(frames * code.length);
	for (let t = 0; t < frames; t++) out.set(code, t * code.length);
	return out;
}

/** One-hot style s over T frames: [T * S]. */
export function one_hot(style: number, styles: number, frames: number): Float32Array {
	const out = new Float32Array(frames * styles);
	for (let t = 0; t < frames; t++) out[t * styles + style] = 1;
	return out;
}

/** Per-sequence [T * C] rows stacked into one [B * T * C] batch. */
export function stack(rows: Float32Array[]): Float32Array {
	const out = new Float32Array(rows.reduce((n, r) => n + r.length, 0));
	let at = 0;
	for (const row of rows) {
		out.set(row, at);
		at += row.length;
	}
	return out;
}

/** Runs a model's decoder on feeds: the page's worker, or onnxruntime-web directly in Node. */
export type RunDecoder = (feeds: Feeds) => Promise<Record<string, TensorData>>;

/**
 * `model`'s decoder on batches of held codes, as latent-space IK decodes (ik/latent.ts
 * BatchDecode): latent [B*T*Z] and the style input [B*T*K or S] (null: none) in, poses
 * [B*T*D] out. The inputs are copied into the feeds, since a worker takes the buffers it is sent.
 */
export function held_code_decoder(
	model: ModelInfo,
	run: RunDecoder,
): (latent: Float32Array, cond: Float32Array | null, batch: number, frames: number) => Promise<Float32Array> {
	const [latentName, condName] = KINDS[model.kind].decoder.inputs;
	return async (latent, cond, batch, frames) => {
		const feeds: Feeds = { [latentName]: { data: latent.slice(), dims: [batch, frames, model.latentDim] } };
		if (condName !== undefined && cond !== null)
			feeds[condName] = { data: cond.slice(), dims: [batch, frames, cond.length / (batch * frames)] };
		return (await run(feeds))[model.decoder.outputs[0]].data;
	};
}
