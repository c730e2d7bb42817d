/**
 * How familiar a clip is to a model: every window of the clip encoded and decoded, its
 * reconstruction error in cm per joint (the median and the worst window), placed against the
 * test split's per-clip distribution of the same two numbers that the manifest carries. The
 * measure is training/export/familiarity.py's, step for step (see its docstring); the fixture
 * tests/fixtures/models/familiarity.json holds the two languages to the same numbers.
 *
 *   windows every `stride` frames from frame 0, of the model's window length (a shorter clip:
 *   one window, its last frame repeated); each encoded, its code held over the window and
 *   decoded (thesis algorithm 4); error = mean over joints and real frames of the distance
 *   between decoded and true joint positions, body in place (root height, planar velocity and
 *   heading rate from the clip: root travel not counted).
 *
 *   const reading = await measure_familiarity(model, spec, poses, style, (part, feeds) => run(part, feeds));
 *   reading.verdict   // 'typical' | 'unusual' | 'far-outside'
 */
import { forward_kinematics } from '../skeleton/fk';
import { decode, type PoseSpec } from '../skeleton/pose';
import type { FamiliarityScale, Percentiles } from './familiarity_scale';
import { one_hot, repeat, stack } from './latent';
import { KINDS } from './model_kinds';
import type { ModelInfo } from './onnx_models';
import type { Feeds, TensorData } from './onnx_runtime';

/** typical ≤ the 90th percentile < unusual ≤ the 99th < far outside. */
export type FamiliarityVerdict = 'typical' | 'unusual' | 'far-outside';

export interface FamiliarityReading {
	windowErrorsCm: number[]; // one per window, in window order
	medianCm: number;
	worstCm: number;
	verdict: FamiliarityVerdict; // the further out of the median's and the worst window's
}

/** First frame of every window of a clip of `frames` frames (one, at 0, for a short clip). */
export function window_starts(frames: number, window: number, stride: number): number[] {
	const starts: number[] = [];
	for (let s = 0; s <= Math.max(frames - window, 0); s += stride) starts.push(s);
	return starts;
}

/** The windows [N * W * D] of pose vectors [F * D], the last frame repeated past the clip's end, and each window's real frames. */
export function cut_windows(
	poses: Float64Array,
	dim: number,
	window: number,
	stride: number,
): { windows: Float64Array; real: number[] } {
	const frames = poses.length / dim,
		starts = window_starts(frames, window, stride);
	const windows = new Float64Array(starts.length * window * dim);
	starts.forEach((start, n) => {
		for (let t = 0; t < window; t++) {
			const f = Math.min(start + t, frames - 1);
			windows.set(poses.subarray(f * dim, (f + 1) * dim), (n * window + t) * dim);
		}
	});
	return { windows, real: starts.map((start) => Math.min(window, frames - start)) };
}

/**
 * [N] mean joint distance (cm) of decoded windows `guess` from `truth` (both [N * W * D]) over
 * each window's first real[n] frames, the body in place.
 */
export function window_errors_cm(
	spec: PoseSpec,
	truth: Float64Array,
	guess: ArrayLike<number>,
	window: number,
	real: number[],
): number[] {
	const { dim, skeleton } = spec,
		joints = skeleton.names.length,
		frames = truth.length / dim;
	const placedTruth = Float64Array.from(truth),
		placedGuess = Float64Array.from(guess);
	for (let f = 0; f < frames; f++) {
		placedGuess[f * dim] = truth[f * dim]; // root height from the clip
		for (let k = 1; k < 4; k++) placedTruth[f * dim + k] = placedGuess[f * dim + k] = 0; // no planar travel, no turning
	}
	// Without travel or turning a frame's joint positions depend on that frame alone: every window goes through FK as one sequence.
	const positions = (poses: Float64Array): Float64Array => {
		const [rotations, translations] = decode(spec, poses, [0, 0, 0]);
		const worldRot = new Float64Array(rotations.length),
			worldPos = new Float64Array(translations.length);
		forward_kinematics(worldRot, worldPos, skeleton.parents, rotations, translations);
		return worldPos;
	};
	const a = positions(placedTruth),
		b = positions(placedGuess);
	return real.map((count, n) => {
		let sum = 0;
		for (let t = 0; t < count; t++) {
			for (let j = 0; j < joints; j++) {
				const i = 3 * ((n * window + t) * joints + j);
				sum += Math.hypot(b[i] - a[i], b[i + 1] - a[i + 1], b[i + 2] - a[i + 2]);
			}
		}
		return sum / (count * joints);
	});
}

export function median(values: number[]): number {
	const sorted = [...values].sort((x, y) => x - y),
		mid = sorted.length >> 1;
	return sorted.length % 2 === 1 ? sorted[mid] : (sorted[mid - 1] + sorted[mid]) / 2;
}

function place(value: number, p: Percentiles): FamiliarityVerdict {
	return value <= p.p90 ? 'typical' : value <= p.p99 ? 'unusual' : 'far-outside';
}

const ORDER: FamiliarityVerdict[] = ['typical', 'unusual', 'far-outside'];

/** A clip's window errors read against the model's scale. */
export function familiarity_reading(windowErrorsCm: number[], scale: FamiliarityScale): FamiliarityReading {
	const medianCm = median(windowErrorsCm),
		worstCm = Math.max(...windowErrorsCm);
	const verdict =
		ORDER[
			Math.max(ORDER.indexOf(place(medianCm, scale.medianWindowCm)), ORDER.indexOf(place(worstCm, scale.worstWindowCm)))
		];
	return { windowErrorsCm, medianCm, worstCm, verdict };
}

/** Runs the model's encoder or decoder on a batch (the worker, or onnxruntime directly in tests). */
export type RunPart = (part: 'encoder' | 'decoder', feeds: Feeds) => Promise<Record<string, TensorData>>;

/**
 * Every window of a clip's pose vectors [F * D] encoded and decoded in one batch each, and read
 * against `scale`; `style` is the style index conditional models get (CASAE's encoder and
 * decoder, ASFSAE's decoder).
 */
export async function measure_familiarity(
	model: ModelInfo,
	scale: FamiliarityScale,
	spec: PoseSpec,
	poses: Float64Array,
	style: number,
	run: RunPart,
): Promise<FamiliarityReading> {
	const { window, stride } = scale,
		D = spec.dim,
		S = model.styles.length;
	const { windows, real } = cut_windows(poses, D, window, stride),
		N = real.length;
	// A new array per feed: the worker takes the buffers it is sent. [N * W * S]
	const styles = (): TensorData => ({ data: stack(real.map(() => one_hot(style, S, window))), dims: [N, window, S] });
	const encoderFeeds: Feeds = { pose: { data: Float32Array.from(windows), dims: [N, window, D] } };
	if (model.encoder.inputs.includes('style')) encoderFeeds.style = styles();
	const codes = await run('encoder', encoderFeeds);
	// Each window's codes held over its frames (algorithm 4): [N * C] → [N * W * C].
	const held = (code: TensorData): TensorData => {
		const width = code.dims[1];
		return {
			data: stack(real.map((_, n) => repeat(code.data.subarray(n * width, (n + 1) * width), window))),
			dims: [N, window, width],
		};
	};
	const [first, second] = model.encoder.outputs,
		[latent, cond] = model.decoder.inputs;
	const decoderFeeds: Feeds = { [latent]: held(codes[first]) };
	if (cond !== undefined) decoderFeeds[cond] = KINDS[model.kind].style === 'code' ? held(codes[second]) : styles();
	const decoded = await run('decoder', decoderFeeds);
	return familiarity_reading(
		window_errors_cm(spec, windows, decoded[model.decoder.outputs[0]].data, window, real),
		scale,
	);
}
