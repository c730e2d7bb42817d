/**
 * Contextual HMMs in the page (thesis chapter 4; training/chmm/ trains and exports them): one
 * CHMM per content whose state means move with a style vector, μⱼ = μ̄ⱼ + Wⱼθ_s (eq. 4.1).
 * A clip is scored against every (content, style) in log space; its content posterior takes
 * each content's best style (eq. 4.5, the style unknown). Mirrors training/chmm/em.py
 * (`score_all`) and export.py (`clip_features`, `content_posterior`); the parity test is
 * tests/web/chmm.test.ts on tests/fixtures/chmm_golden.json.
 *
 * The file (public/chmm/chmm-d<k>.json) holds its arrays flattened row-major:
 * start [C·M], trans [C·M·M], offset [C·M·d], weights [C·M·d·k], cov [C·M·d·d], theta [S·k].
 */
import { JsonObject } from '../fields';
import { cholesky, cholesky_log_det, lower_inverse } from '../math/cholesky';
import { symmetric_pinv_solve } from '../math/symmetric';

export const CHMM_FORMAT = 'motion-lab-chmm';
export const CHMM_VERSION = 1;
const LOG_2PI = Math.log(2 * Math.PI);

export interface ChmmModel {
	id: string;
	contents: string[];
	styles: string[];
	states: number; // M
	dim: number; // d, PCA features per model frame
	thetaDim: number; // k
	frameStep: number; // every frameStep-th pose frame is a model frame
	minPoseFrames: number;
	poseColumns: [number, number]; // the pose-vector columns the features read
	pcaMean: Float64Array; // [D_angles]
	pcaComponents: Float64Array; // [d·D_angles]
	pcaScale: Float64Array; // [d]
	start: Float64Array; // [C·M]
	trans: Float64Array; // [C·M·M]
	offset: Float64Array; // [C·M·d]
	weights: Float64Array; // [C·M·d·k]
	cov: Float64Array; // [C·M·d·d]
	theta: Float64Array; // [S·k]
	outOfSetThreshold: number; // best log-likelihood per model frame below which a clip is "unlike any trained content"
}

/** Validates a parsed CHMM file; errors name the file and the field. */
export function read_chmm(data: unknown, file: string): ChmmModel {
	const doc = new JsonObject(data, file);
	doc.literal('format', CHMM_FORMAT);
	doc.literal('version', CHMM_VERSION);
	const contents = doc.strings('contents');
	const styles = doc.strings('styles');
	const [c, s] = [contents.length, styles.length];
	const m = doc.number('states');
	const d = doc.number('dim');
	const k = doc.number('theta_dim');
	const features = doc.object('features');
	const columns = features.numbers('pose_columns', 2);
	const angles = columns[1] - columns[0];
	return {
		id: doc.string('id'),
		contents,
		styles,
		states: m,
		dim: d,
		thetaDim: k,
		frameStep: doc.number('frame_step'),
		minPoseFrames: doc.number('min_pose_frames'),
		poseColumns: [columns[0], columns[1]],
		pcaMean: features.numbers('mean', angles),
		pcaComponents: features.numbers('components', d * angles),
		pcaScale: features.numbers('scale', d),
		start: doc.numbers('start', c * m),
		trans: doc.numbers('trans', c * m * m),
		offset: doc.numbers('offset', c * m * d),
		weights: doc.numbers('weights', c * m * d * k),
		cov: doc.numbers('cov', c * m * d * d),
		theta: doc.numbers('theta', s * k),
		outOfSetThreshold: doc.object('out_of_set').number('per_frame_threshold'),
	};
}

/**
 * A model with what scoring needs precomputed, and the scratch its hot loops reuse. The
 * emission of eq. 4.1 under any θ splits into a part computed once per (frame, state) and one
 * of size k per style: with rₜⱼ = L⁻¹(xₜ − μ̄ⱼ) (Σⱼ = LLᵀ),
 *   log N(xₜ; μ̄ⱼ + Wⱼθ, Σⱼ) = normⱼ − ½‖rₜⱼ‖² + θᵀbₜⱼ − ½θᵀGⱼθ,
 *   bₜⱼ = (L⁻¹Wⱼ)ᵀrₜⱼ [k], Gⱼ = WⱼᵀΣⱼ⁻¹Wⱼ [k·k], normⱼ = −½(log|Σⱼ| + d log 2π),
 * so the 70 (content, style) pairs cost 10 projections, not 70, and the θ fit of eq. 4.7
 * reuses bₜⱼ and Gⱼ (its sums are Σγₜⱼbₜⱼ and Σγₜⱼ Gⱼ).
 */
export interface PreparedChmm {
	model: ChmmModel;
	cholInv: Float64Array; // [C·M·d·d] L⁻¹ per state (lower triangular)
	logNorm: Float64Array; // [C·M] normⱼ
	scaledOffset: Float64Array; // [C·M·d] L⁻¹μ̄ⱼ
	scaledWeights: Float64Array; // [C·M·d·k] L⁻¹Wⱼ
	gram: Float64Array; // [C·M·k·k] Gⱼ
	styleShift: Float64Array; // [C·S·M] −½θ_sᵀGⱼθ_s
	transRow: Int32Array; // [C·M + 1] A's nonzeros by row (state c·M + i): transCol, transValue [transRow[r] … transRow[r + 1])
	transCol: Int32Array;
	transValue: Float64Array;
	scratch: ChmmScratch;
}

/** Buffers of the hot loops, grown to the longest clip scored and reused: nothing is allocated per frame. */
interface ChmmScratch {
	steps: number; // capacity in model frames
	frames: Float64Array; // [d·T] the model frames, transposed
	residual: Float64Array; // [d·T] rₜⱼ of one state
	base: Float64Array; // [M·T] normⱼ − ½‖rₜⱼ‖²
	linear: Float64Array; // [M·k·T] bₜⱼ
	logB: Float64Array; // [T·M] log bⱼ(xₜ) under one θ
	logAlpha: Float64Array; // [T·M] log αₜ(j)
	logBeta: Float64Array; // [T·M] log βₜ(j)
	gamma: Float64Array; // [T·M] state posteriors γₜⱼ
	alpha: Float64Array; // [M] the scaled forward variables of one frame
	next: Float64Array; // [M] and of the next
	scaled: Float64Array; // [M]
	row: Float64Array; // [M]
	shift: Float64Array; // [M] −½θᵀGⱼθ during the θ fit
	transposed: Float64Array; // [C·M·M] Aᵀ per content, for the backward pass
	lhs: Float64Array; // [k·k]
	rhs: Float64Array; // [k]
	values: Float64Array; // [k]
	vectors: Float64Array; // [k·k]
}

function scratch_for(prepared: PreparedChmm, steps: number): ChmmScratch {
	const scratch = prepared.scratch;
	if (scratch.steps >= steps) return scratch;
	const m = prepared.model.states,
		k = prepared.model.thetaDim;
	const n = Math.max(steps, 2 * scratch.steps);
	scratch.steps = n;
	const d = prepared.model.dim;
	scratch.frames = new Float64Array(d * n);
	scratch.residual = new Float64Array(d * n);
	scratch.base = new Float64Array(n * m);
	scratch.linear = new Float64Array(n * m * k);
	scratch.logB = new Float64Array(n * m);
	scratch.logAlpha = new Float64Array(n * m);
	scratch.logBeta = new Float64Array(n * m);
	scratch.gamma = new Float64Array(n * m);
	return scratch;
}

export function prepare_chmm(model: ChmmModel): PreparedChmm {
	const { states: m, dim: d, thetaDim: k } = model;
	const c = model.contents.length;
	const s = model.styles.length;
	const cholInv = new Float64Array(c * m * d * d);
	const logNorm = new Float64Array(c * m);
	const scaledOffset = new Float64Array(c * m * d);
	const scaledWeights = new Float64Array(c * m * d * k);
	const gram = new Float64Array(c * m * k * k);
	const styleShift = new Float64Array(c * s * m);
	for (let state = 0; state < c * m; state++) {
		const l = cholesky(model.cov, d, state * d * d);
		const inv = lower_inverse(l, d);
		cholInv.set(inv, state * d * d);
		logNorm[state] = -0.5 * (cholesky_log_det(l, d) + d * LOG_2PI);
		for (let r = 0; r < d; r++) {
			for (let q = 0; q <= r; q++) {
				const v = inv[r * d + q];
				scaledOffset[state * d + r] += v * model.offset[state * d + q];
				for (let p = 0; p < k; p++)
					scaledWeights[(state * d + r) * k + p] += v * model.weights[(state * d + q) * k + p];
			}
		}
		for (let p = 0; p < k; p++) {
			for (let q = 0; q < k; q++) {
				let v = 0;
				for (let r = 0; r < d; r++)
					v += scaledWeights[(state * d + r) * k + p] * scaledWeights[(state * d + r) * k + q];
				gram[(state * k + p) * k + q] = v;
			}
		}
	}
	for (let ci = 0; ci < c; ci++) {
		for (let si = 0; si < s; si++) {
			for (let j = 0; j < m; j++)
				styleShift[(ci * s + si) * m + j] = -0.5 * quadratic(gram, (ci * m + j) * k * k, model.theta, si * k, k);
		}
	}
	const transRow = new Int32Array(c * m + 1);
	const nonzero: number[] = [];
	for (let row = 0; row < c * m; row++) {
		for (let j = 0; j < m; j++) if (model.trans[row * m + j] !== 0) nonzero.push(row * m + j);
		transRow[row + 1] = nonzero.length;
	}
	const transCol = Int32Array.from(nonzero, (at) => at % m);
	const transValue = Float64Array.from(nonzero, (at) => model.trans[at]);
	const transposed = new Float64Array(c * m * m);
	for (let ci = 0; ci < c; ci++) {
		for (let i = 0; i < m; i++)
			for (let j = 0; j < m; j++) transposed[(ci * m + j) * m + i] = model.trans[(ci * m + i) * m + j];
	}
	const empty = new Float64Array(0);
	const scratch: ChmmScratch = {
		steps: 0,
		frames: empty,
		residual: empty,
		base: empty,
		linear: empty,
		logB: empty,
		logAlpha: empty,
		logBeta: empty,
		gamma: empty,
		alpha: new Float64Array(m),
		next: new Float64Array(m),
		scaled: new Float64Array(m),
		row: new Float64Array(m),
		shift: new Float64Array(m),
		transposed,
		lhs: new Float64Array(k * k),
		rhs: new Float64Array(k),
		values: new Float64Array(k),
		vectors: new Float64Array(k * k),
	};
	return {
		model,
		cholInv,
		logNorm,
		scaledOffset,
		scaledWeights,
		gram,
		styleShift,
		transRow,
		transCol,
		transValue,
		scratch,
	};
}

/** θᵀGθ for G [k·k] at g[at …] and θ [k] at theta[from …]. */
function quadratic(g: ArrayLike<number>, at: number, theta: ArrayLike<number>, from: number, k: number): number {
	let v = 0;
	for (let p = 0; p < k; p++) {
		let row = 0;
		for (let q = 0; q < k; q++) row += g[at + p * k + q] * theta[from + q];
		v += theta[from + p] * row;
	}
	return v;
}

/**
 * Pose vectors [frames·poseDim] → model frames [⌈frames / step⌉·d]: every step-th frame, its
 * angle columns, PCA-projected and whitened. Throws, saying why, for a clip too short to score
 * or with a frame that is not finite (every frame is checked, also those the step skips).
 */
export function chmm_features(
	model: ChmmModel,
	poses: ArrayLike<number>,
	frames: number,
	poseDim: number,
): Float64Array {
	if (frames < model.minPoseFrames) {
		throw new Error(`the clip has ${frames} frame(s); the CHMMs need at least ${model.minPoseFrames}`);
	}
	for (let i = 0; i < frames * poseDim; i++) {
		if (!Number.isFinite(poses[i]))
			throw new Error(`frame ${Math.floor(i / poseDim)} of the clip is not finite (NaN or inf)`);
	}
	const [lo, hi] = model.poseColumns;
	const angles = hi - lo;
	const d = model.dim;
	const rows = Math.ceil(frames / model.frameStep);
	const out = new Float64Array(rows * d);
	for (let t = 0; t < rows; t++) {
		const base = t * model.frameStep * poseDim;
		for (let r = 0; r < d; r++) {
			let v = 0;
			for (let a = 0; a < angles; a++)
				v += (poses[base + lo + a] - model.pcaMean[a]) * model.pcaComponents[r * angles + a];
			out[t * d + r] = v / model.pcaScale[r];
		}
	}
	return out;
}

/**
 * scratch.base and scratch.linear for content c from the frames in scratch.frames: normⱼ − ½‖rₜⱼ‖²
 * and bₜⱼ = (L⁻¹Wⱼ)ᵀrₜⱼ with rₜⱼ = L⁻¹xₜ − L⁻¹μ̄ⱼ, the part of every emission that the style
 * does not change. The frames are the innermost index (several independent sums in flight),
 * where a dot product per frame would be one dependent chain.
 */
function content_terms(prepared: PreparedChmm, c: number, steps: number, scratch: ChmmScratch): void {
	const { states: m, dim: d, thetaDim: k } = prepared.model;
	const { cholInv, scaledOffset, scaledWeights, logNorm } = prepared;
	const { frames, residual, base, linear } = scratch;
	for (let j = 0; j < m; j++) {
		const state = c * m + j;
		for (let r = 0; r < d; r++) {
			const out = r * steps,
				row = (state * d + r) * d,
				offset = -scaledOffset[state * d + r];
			let t = 0;
			for (; t + 4 <= steps; t += 4) {
				// four frames at once: four running sums held in registers
				let a0 = offset,
					a1 = offset,
					a2 = offset,
					a3 = offset;
				for (let q = 0; q <= r; q++) {
					const l = cholInv[row + q],
						x = q * steps + t;
					a0 += l * frames[x];
					a1 += l * frames[x + 1];
					a2 += l * frames[x + 2];
					a3 += l * frames[x + 3];
				}
				residual[out + t] = a0;
				residual[out + t + 1] = a1;
				residual[out + t + 2] = a2;
				residual[out + t + 3] = a3;
			}
			for (; t < steps; t++) {
				let a = offset;
				for (let q = 0; q <= r; q++) a += cholInv[row + q] * frames[q * steps + t];
				residual[out + t] = a;
			}
		}
		const row = j * steps;
		base.fill(logNorm[state], row, row + steps);
		for (let r = 0; r < d; r++) {
			const from = r * steps;
			for (let t = 0; t < steps; t++) base[row + t] -= 0.5 * residual[from + t] * residual[from + t];
		}
		for (let p = 0; p < k; p++) {
			const out = (j * k + p) * steps;
			linear.fill(0, out, out + steps);
			for (let r = 0; r < d; r++) {
				const w = scaledWeights[(state * d + r) * k + p];
				const from = r * steps;
				for (let t = 0; t < steps; t++) linear[out + t] += w * residual[from + t];
			}
		}
	}
}

/** scratch.frames [d·T]: the model frames x [T·d] transposed, so that content_terms reads rows. */
function load_frames(prepared: PreparedChmm, features: Float64Array, steps: number, scratch: ChmmScratch): void {
	const d = prepared.model.dim;
	for (let t = 0; t < steps; t++) for (let q = 0; q < d; q++) scratch.frames[q * steps + t] = features[t * d + q];
}

/**
 * scratch.logB [T·M]: log bⱼ(xₜ) of the content whose terms are in `scratch`, under
 * θ = theta[from … from + k); shift[at … at + M) holds −½θᵀGⱼθ.
 */
function emissions(
	prepared: PreparedChmm,
	steps: number,
	theta: ArrayLike<number>,
	from: number,
	shift: ArrayLike<number>,
	at: number,
	scratch: ChmmScratch,
): void {
	const { states: m, thetaDim: k } = prepared.model;
	const { base, linear, logB } = scratch;
	for (let j = 0; j < m; j++) {
		const constant = shift[at + j];
		for (let t = 0; t < steps; t++) logB[t * m + j] = base[j * steps + t] + constant;
		for (let p = 0; p < k; p++) {
			const weight = theta[from + p];
			const row = (j * k + p) * steps;
			for (let t = 0; t < steps; t++) logB[t * m + j] += weight * linear[row + t];
		}
	}
}

/** Below this a scaled forward step has lost digits (or all of them): forward_log takes over. */
const SCALED_FLOOR = 1e-250;

/**
 * log p(x | content c) from scratch.logB by the forward pass with scaled α (Rabiner's
 * normalisation: αₜ sums to 1, each frame's emissions are shifted by their maximum, and
 * log p = Σₜ log nₜ + maxⱼ log bⱼ(xₜ)): training's log-space recursion (forward_backward.py)
 * up to rounding, with one exp per emission and one log per frame instead of an exp and a log
 * per state and frame. Should a frame's scaled sum still underflow (its one reachable
 * well-fitting state all but unreachable, the others hundreds of nats worse), the clip is
 * scored in log space instead.
 */
function forward(prepared: PreparedChmm, c: number, steps: number, scratch: ChmmScratch): number {
	const { states: m, start } = prepared.model;
	const { transRow, transCol, transValue } = prepared;
	const { logB, alpha, next } = scratch;
	let logLik = 0;
	for (let t = 0; t < steps; t++) {
		// The predicted mass vⱼ = Σᵢ αᵢ A_ij first (π at t = 0): the transitions are sparse, and the
		// shift must be the best emission of a state the chain can be in, or the sum underflows.
		let top = -Infinity;
		for (let j = 0; j < m; j++) next[j] = t === 0 ? start[c * m + j] : 0;
		// Σᵢ αᵢ A_i· row by row over A's nonzeros: most αᵢ and A_ij are exactly 0 (trained chains are sparse).
		for (let i = 0; t > 0 && i < m; i++) {
			const a = alpha[i];
			if (a === 0) continue;
			for (let n = transRow[c * m + i], end = transRow[c * m + i + 1]; n < end; n++)
				next[transCol[n]] += a * transValue[n];
		}
		for (let j = 0; j < m; j++) if (next[j] > 0) top = Math.max(top, logB[t * m + j]);
		let total = 0;
		for (let j = 0; j < m; j++) if (next[j] > 0) total += next[j] *= Math.exp(logB[t * m + j] - top);
		if (!(total > SCALED_FLOOR)) return forward_log(prepared, c, steps, scratch);
		for (let j = 0; j < m; j++) alpha[j] = next[j] / total;
		logLik += Math.log(total) + top;
	}
	return logLik;
}

/**
 * out_j = log Σᵢ exp(vᵢ) A_ij for log values v [M] at v[from …] and the transition matrix at
 * trans[at …] [M·M], as shift + log Σᵢ exp(vᵢ − shift) A_ij (forward_backward.py `_step`).
 * `scaled` [M] is scratch.
 */
function log_step(
	v: Float64Array,
	from: number,
	trans: Float64Array,
	at: number,
	m: number,
	scaled: Float64Array,
	out: Float64Array,
	to: number,
): void {
	let shift = -Infinity;
	for (let i = 0; i < m; i++) shift = Math.max(shift, v[from + i]);
	for (let i = 0; i < m; i++) scaled[i] = Math.exp(v[from + i] - shift);
	for (let j = 0; j < m; j++) {
		let sum = 0;
		for (let i = 0; i < m; i++) sum += scaled[i] * trans[at + i * m + j];
		out[to + j] = shift + Math.log(sum);
	}
}

/** log Σᵢ exp(vᵢ) over v[from … from + n), shifted by the maximum so that nothing underflows. */
function log_sum_exp(v: Float64Array, from: number, n: number): number {
	let shift = -Infinity;
	for (let i = from; i < from + n; i++) shift = Math.max(shift, v[i]);
	let sum = 0;
	for (let i = from; i < from + n; i++) sum += Math.exp(v[i] - shift);
	return shift + Math.log(sum);
}

/** log p(x | content c) from scratch.logB in log space, leaving log αₜ(j) [T·M] in scratch.logAlpha. */
function forward_log(prepared: PreparedChmm, c: number, steps: number, scratch: ChmmScratch): number {
	const { states: m, start, trans } = prepared.model;
	const { logB, logAlpha, scaled } = scratch;
	for (let j = 0; j < m; j++) logAlpha[j] = Math.log(start[c * m + j]) + logB[j];
	for (let t = 1; t < steps; t++) {
		log_step(logAlpha, (t - 1) * m, trans, c * m * m, m, scaled, logAlpha, t * m);
		for (let j = 0; j < m; j++) logAlpha[t * m + j] += logB[t * m + j];
	}
	return log_sum_exp(logAlpha, (steps - 1) * m, m);
}

/** log p(x | content c, θ_s) [C·S] for model frames x [T·d]: eq. 4.1's means, the forward pass. */
export function score_features(prepared: PreparedChmm, features: Float64Array): Float64Array {
	const { model, styleShift } = prepared;
	const { states: m, dim: d, thetaDim: k } = model;
	const c = model.contents.length;
	const s = model.styles.length;
	const steps = features.length / d;
	const scratch = scratch_for(prepared, steps);
	const out = new Float64Array(c * s);
	load_frames(prepared, features, steps, scratch);
	for (let ci = 0; ci < c; ci++) {
		content_terms(prepared, ci, steps, scratch);
		for (let si = 0; si < s; si++) {
			emissions(prepared, steps, model.theta, si * k, styleShift, (ci * s + si) * m, scratch);
			out[ci * s + si] = forward(prepared, ci, steps, scratch);
		}
	}
	return out;
}

/** P(content | x) [C] with the style unknown (eq. 4.5: each content's best style), uniform prior. */
export function content_posterior(scores: Float64Array, contents: number, styles: number): Float64Array {
	const best = new Float64Array(contents);
	for (let ci = 0; ci < contents; ci++) best[ci] = Math.max(...scores.subarray(ci * styles, (ci + 1) * styles));
	const top = Math.max(...best);
	const weights = best.map((b) => Math.exp(b - top));
	const total = weights.reduce((a, b) => a + b, 0);
	return weights.map((w) => w / total);
}

/** A clip's classification with the style unknown (eq. 4.5). */
export interface ChmmClassification {
	scores: Float64Array; // [C·S] log-likelihoods
	posterior: Float64Array; // [C]
	ranking: number[]; // content indices, most probable first
	bestStyle: number[]; // per content, the style of its best score
	bestPerFrame: number; // the best log-likelihood per model frame
	outOfSet: boolean; // below the exported threshold: unlike any trained content
	modelFrames: number;
}

/** A classification and the θ fitted to the clip under its most probable content. */
export interface ChmmAnalysis extends ChmmClassification {
	theta: Float64Array; // [k], eq. 4.7 from the best style's θ
}

/** The content posteriors of a clip of pose vectors [frames·poseDim] and each content's best-fitting style. */
export function classify_clip(
	prepared: PreparedChmm,
	poses: ArrayLike<number>,
	frames: number,
	poseDim: number,
): ChmmClassification {
	return classify_features(prepared, chmm_features(prepared.model, poses, frames, poseDim));
}

function classify_features(prepared: PreparedChmm, features: Float64Array): ChmmClassification {
	const { model } = prepared;
	const c = model.contents.length;
	const s = model.styles.length;
	const scores = score_features(prepared, features);
	const posterior = content_posterior(scores, c, s);
	const bestStyle = Array.from({ length: c }, (_, ci) => {
		const row = Array.from(scores.subarray(ci * s, (ci + 1) * s));
		return row.indexOf(Math.max(...row));
	});
	const modelFrames = features.length / model.dim;
	const bestPerFrame = Math.max(...scores) / modelFrames;
	const ranking = Array.from({ length: c }, (_, i) => i).sort((a, b) => posterior[b] - posterior[a]);
	return {
		scores,
		posterior,
		ranking,
		bestStyle,
		bestPerFrame,
		outOfSet: bestPerFrame < model.outOfSetThreshold,
		modelFrames,
	};
}

/** Everything the Analyse panel shows about a clip of pose vectors [frames·poseDim]. */
export function analyse_clip(
	prepared: PreparedChmm,
	poses: ArrayLike<number>,
	frames: number,
	poseDim: number,
): ChmmAnalysis {
	const features = chmm_features(prepared.model, poses, frames, poseDim);
	const classified = classify_features(prepared, features);
	const top = classified.ranking[0];
	const k = prepared.model.thetaDim;
	const start = prepared.model.theta.subarray(classified.bestStyle[top] * k, (classified.bestStyle[top] + 1) * k);
	return { ...classified, theta: fit_clip_theta(prepared, top, features, start) };
}

/** EM steps of eq. 4.7 when fitting θ to one clip (training/chmm/export.py THETA_STEPS). */
export const THETA_STEPS = 5;

/**
 * State posteriors γₜⱼ [T·M] of content c into scratch.gamma from scratch.logB, by log-space
 * forward–backward (training/chmm/forward_backward.py): the θ fit scores one content a few
 * times, so it keeps training's recursion rather than the scaled one of `forward`.
 */
function state_posteriors(prepared: PreparedChmm, c: number, steps: number, scratch: ChmmScratch): void {
	const { states: m } = prepared.model;
	const { logB, logAlpha, logBeta, transposed, scaled, row, gamma } = scratch;
	const logLik = forward_log(prepared, c, steps, scratch);
	logBeta.fill(0, (steps - 1) * m, steps * m); // log β_T = log 1
	for (let t = steps - 2; t >= 0; t--) {
		for (let j = 0; j < m; j++) row[j] = logB[(t + 1) * m + j] + logBeta[(t + 1) * m + j];
		log_step(row, 0, transposed, c * m * m, m, scaled, logBeta, t * m); // Aᵀ: the backward step is a forward one
	}
	for (let i = 0; i < steps * m; i++) gamma[i] = Math.exp(logAlpha[i] + logBeta[i] - logLik);
}

/**
 * The θ [k] that best explains one clip under content c's CHMM: THETA_STEPS EM steps of
 * eq. 4.7 on the clip alone, from `start` (training/chmm/train.py fit_clip_theta):
 * θ = [Σₜⱼ γₜⱼ WⱼᵀΣⱼ⁻¹Wⱼ]⁺ Σₜⱼ γₜⱼ WⱼᵀΣⱼ⁻¹(xₜ − μ̄ⱼ) = [Σⱼ (Σₜ γₜⱼ) Gⱼ]⁺ Σₜⱼ γₜⱼ bₜⱼ, with
 * training's pseudo-inverse (math/symmetric.ts says why it matters).
 */
export function fit_clip_theta(
	prepared: PreparedChmm,
	c: number,
	features: Float64Array,
	start: ArrayLike<number>,
): Float64Array {
	const { model, gram } = prepared;
	const { states: m, dim: d, thetaDim: k } = model;
	const steps = features.length / d;
	const scratch = scratch_for(prepared, steps);
	const { lhs, rhs, values, vectors, gamma, linear, shift } = scratch;
	load_frames(prepared, features, steps, scratch);
	content_terms(prepared, c, steps, scratch);
	const theta = Float64Array.from(start);
	for (let step = 0; step < THETA_STEPS; step++) {
		for (let j = 0; j < m; j++) shift[j] = -0.5 * quadratic(gram, (c * m + j) * k * k, theta, 0, k);
		emissions(prepared, steps, theta, 0, shift, 0, scratch);
		state_posteriors(prepared, c, steps, scratch);
		lhs.fill(0);
		rhs.fill(0);
		for (let j = 0; j < m; j++) {
			let occupancy = 0;
			for (let t = 0; t < steps; t++) {
				const g = gamma[t * m + j];
				occupancy += g;
				for (let p = 0; p < k; p++) rhs[p] += g * linear[(j * k + p) * steps + t];
			}
			for (let pq = 0; pq < k * k; pq++) lhs[pq] += occupancy * gram[(c * m + j) * k * k + pq];
		}
		symmetric_pinv_solve(lhs, rhs, k, theta, values, vectors);
	}
	return theta;
}
