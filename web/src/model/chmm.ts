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

/** A model with what scoring needs precomputed: L⁻¹ and log|Σ| per state, every (content, style)'s means. */
export interface PreparedChmm {
	model: ChmmModel;
	cholInv: Float64Array; // [C·M·d·d], Σ⁻¹ = L⁻ᵀL⁻¹
	logDet: Float64Array; // [C·M]
	projectedMeans: Float64Array; // [C·S·M·d], L⁻¹μ_csj with μ_csj = μ̄ⱼ + Wⱼθ_s (eq. 4.1)
}

export function prepare_chmm(model: ChmmModel): PreparedChmm {
	const { states: m, dim: d, thetaDim: k } = model;
	const c = model.contents.length;
	const s = model.styles.length;
	const cholInv = new Float64Array(c * m * d * d);
	const logDet = new Float64Array(c * m);
	const projectedMeans = new Float64Array(c * s * m * d);
	const mean = new Float64Array(d);
	for (let ci = 0; ci < c; ci++) {
		for (let j = 0; j < m; j++) {
			const state = ci * m + j;
			const l = cholesky(model.cov, d, state * d * d);
			cholInv.set(lower_inverse(l, d), state * d * d);
			logDet[state] = cholesky_log_det(l, d);
			for (let si = 0; si < s; si++) {
				for (let r = 0; r < d; r++) {
					let v = model.offset[state * d + r];
					for (let q = 0; q < k; q++) v += model.weights[(state * d + r) * k + q] * model.theta[si * k + q];
					mean[r] = v;
				}
				const out = ((ci * s + si) * m + j) * d;
				for (let r = 0; r < d; r++) {
					let v = 0;
					for (let q = 0; q <= r; q++) v += cholInv[state * d * d + r * d + q] * mean[q];
					projectedMeans[out + r] = v;
				}
			}
		}
	}
	return { model, cholInv, logDet, projectedMeans };
}

/**
 * Pose vectors [frames·poseDim] → model frames [⌈frames / step⌉·d]: every step-th frame, its
 * angle columns, PCA-projected and whitened. Throws, saying why, for a clip too short to score
 * or with a frame that is not finite (every frame is checked, also those the step skips).
 */
export function chmm_features(model: ChmmModel, poses: ArrayLike<number>, frames: number, poseDim: number): Float64Array {
	if (frames < model.minPoseFrames) {
		throw new Error(`the clip has ${frames} frame(s); the CHMMs need at least ${model.minPoseFrames}`);
	}
	for (let i = 0; i < frames * poseDim; i++) {
		if (!Number.isFinite(poses[i])) throw new Error(`frame ${Math.floor(i / poseDim)} of the clip is not finite (NaN or inf)`);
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
			for (let a = 0; a < angles; a++) v += (poses[base + lo + a] - model.pcaMean[a]) * model.pcaComponents[r * angles + a];
			out[t * d + r] = v / model.pcaScale[r];
		}
	}
	return out;
}

/** log p(x | content c, θ_s) [C·S] for model frames x [T·d]: the forward pass in log space. */
export function score_features(prepared: PreparedChmm, features: Float64Array): Float64Array {
	const { model, logDet, projectedMeans } = prepared;
	const { states: m, dim: d } = model;
	const c = model.contents.length;
	const s = model.styles.length;
	const steps = features.length / d;
	const out = new Float64Array(c * s);
	const logB = new Float64Array(steps * m);
	let alpha = new Float64Array(m);
	let next = new Float64Array(m);
	const scaled = new Float64Array(m);
	for (let ci = 0; ci < c; ci++) {
		const projected = project_frames(prepared, ci, features); // L⁻¹x per state, shared by the styles
		for (let si = 0; si < s; si++) {
			for (let t = 0; t < steps; t++) {
				for (let j = 0; j < m; j++) {
					const mu = ((ci * s + si) * m + j) * d;
					let sq = 0;
					for (let r = 0; r < d; r++) {
						const z = projected[(t * m + j) * d + r] - projectedMeans[mu + r];
						sq += z * z;
					}
					logB[t * m + j] = -0.5 * (sq + logDet[ci * m + j] + d * LOG_2PI);
				}
			}
			for (let j = 0; j < m; j++) alpha[j] = Math.log(model.start[ci * m + j]) + logB[j];
			for (let t = 1; t < steps; t++) {
				log_step(alpha, model.trans, ci * m * m, m, scaled, next);
				for (let j = 0; j < m; j++) next[j] += logB[t * m + j];
				[alpha, next] = [next, alpha];
			}
			out[ci * s + si] = log_sum_exp(alpha, 0, m);
		}
	}
	return out;
}

/** log Σ_i exp(v_i) over v[from … from + n), shifted by the maximum so nothing underflows. */
function log_sum_exp(v: Float64Array, from: number, n: number): number {
	let shift = -Infinity;
	for (let i = from; i < from + n; i++) shift = Math.max(shift, v[i]);
	let sum = 0;
	for (let i = from; i < from + n; i++) sum += Math.exp(v[i] - shift);
	return shift + Math.log(sum);
}

/**
 * out_j = log Σ_i exp(v_i) A_ij for log values v [M] and the transition matrix A at trans[at …]
 * [M·M], as  shift + log Σ_i exp(v_i − shift) A_ij  (training/chmm/forward_backward.py `_step`):
 * one exp per state, nothing underflows. `scaled` [M] is scratch.
 */
function log_step(v: Float64Array, trans: Float64Array, at: number, m: number, scaled: Float64Array, out: Float64Array): void {
	let shift = -Infinity;
	for (let i = 0; i < m; i++) shift = Math.max(shift, v[i]);
	for (let i = 0; i < m; i++) scaled[i] = Math.exp(v[i] - shift);
	for (let j = 0; j < m; j++) {
		let sum = 0;
		for (let i = 0; i < m; i++) sum += scaled[i] * trans[at + i * m + j];
		out[j] = shift + Math.log(sum);
	}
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

export interface ChmmAnalysis {
	scores: Float64Array; // [C·S] log-likelihoods
	posterior: Float64Array; // [C]
	ranking: number[]; // content indices, most probable first
	bestStyle: number[]; // per content, the style of its best score
	bestPerFrame: number; // the best log-likelihood per model frame
	outOfSet: boolean; // below the exported threshold: unlike any trained content
	modelFrames: number;
	theta: Float64Array; // [k] fitted to the clip under the most probable content, from its best style's θ
}

/** Everything the Analyse panel shows about a clip of pose vectors [frames·poseDim]. */
export function analyse_clip(prepared: PreparedChmm, poses: ArrayLike<number>, frames: number, poseDim: number): ChmmAnalysis {
	const { model } = prepared;
	const c = model.contents.length;
	const s = model.styles.length;
	const features = chmm_features(model, poses, frames, poseDim);
	const scores = score_features(prepared, features);
	const posterior = content_posterior(scores, c, s);
	const bestStyle = Array.from({ length: c }, (_, ci) => {
		const row = Array.from(scores.subarray(ci * s, (ci + 1) * s));
		return row.indexOf(Math.max(...row));
	});
	const modelFrames = features.length / model.dim;
	const bestPerFrame = Math.max(...scores) / modelFrames;
	const ranking = Array.from({ length: c }, (_, i) => i).sort((a, b) => posterior[b] - posterior[a]);
	const top = ranking[0];
	const k = model.thetaDim;
	const start = model.theta.subarray(bestStyle[top] * k, (bestStyle[top] + 1) * k);
	return {
		scores,
		posterior,
		ranking,
		bestStyle,
		bestPerFrame,
		outOfSet: bestPerFrame < model.outOfSetThreshold,
		modelFrames,
		theta: fit_clip_theta(prepared, top, features, start),
	};
}

/** EM steps of eq. 4.7 when fitting θ to one clip (training/chmm/export.py THETA_STEPS). */
export const THETA_STEPS = 5;

/** L⁻¹x [T·M·d] for every model frame and state of content c. */
function project_frames(prepared: PreparedChmm, c: number, features: Float64Array): Float64Array {
	const { states: m, dim: d } = prepared.model;
	const steps = features.length / d;
	const projected = new Float64Array(steps * m * d);
	for (let t = 0; t < steps; t++) {
		for (let j = 0; j < m; j++) {
			const inv = (c * m + j) * d * d;
			for (let r = 0; r < d; r++) {
				let v = 0;
				for (let q = 0; q <= r; q++) v += prepared.cholInv[inv + r * d + q] * features[t * d + q];
				projected[(t * m + j) * d + r] = v;
			}
		}
	}
	return projected;
}

/** State posteriors γ_t(j) [T·M] of one clip under content c with log emissions logB [T·M] (log-space forward–backward). */
function state_posteriors(model: ChmmModel, c: number, logB: Float64Array, steps: number): Float64Array {
	const m = model.states;
	const transposed = new Float64Array(m * m); // Aᵀ, so that the backward step is log_step too
	for (let i = 0; i < m; i++) for (let j = 0; j < m; j++) transposed[j * m + i] = model.trans[c * m * m + i * m + j];
	const alpha = new Float64Array(steps * m);
	const beta = new Float64Array(steps * m); // β_T = 0 (log 1)
	const scaled = new Float64Array(m);
	const row = new Float64Array(m);
	const out = new Float64Array(m);
	for (let j = 0; j < m; j++) alpha[j] = Math.log(model.start[c * m + j]) + logB[j];
	for (let t = 1; t < steps; t++) {
		log_step(alpha.subarray((t - 1) * m, t * m), model.trans, c * m * m, m, scaled, out);
		for (let j = 0; j < m; j++) alpha[t * m + j] = out[j] + logB[t * m + j];
	}
	for (let t = steps - 2; t >= 0; t--) {
		for (let j = 0; j < m; j++) row[j] = logB[(t + 1) * m + j] + beta[(t + 1) * m + j];
		log_step(row, transposed, 0, m, scaled, out);
		beta.set(out, t * m);
	}
	const logLik = log_sum_exp(alpha, (steps - 1) * m, m);
	return alpha.map((a, i) => Math.exp(a + beta[i] - logLik));
}

/** x [k] solving A x = b for a small square A [k·k] (Gaussian elimination, partial pivoting). */
function solve_small(a: Float64Array, b: Float64Array, k: number): Float64Array {
	const m = a.slice();
	const x = b.slice();
	for (let col = 0; col < k; col++) {
		let pivot = col;
		for (let r = col + 1; r < k; r++) if (Math.abs(m[r * k + col]) > Math.abs(m[pivot * k + col])) pivot = r;
		for (let q = 0; q < k; q++) [m[col * k + q], m[pivot * k + q]] = [m[pivot * k + q], m[col * k + q]];
		[x[col], x[pivot]] = [x[pivot], x[col]];
		for (let r = col + 1; r < k; r++) {
			const f = m[r * k + col] / m[col * k + col];
			for (let q = col; q < k; q++) m[r * k + q] -= f * m[col * k + q];
			x[r] -= f * x[col];
		}
	}
	for (let r = k - 1; r >= 0; r--) {
		let v = x[r];
		for (let q = r + 1; q < k; q++) v -= m[r * k + q] * x[q];
		x[r] = v / m[r * k + r];
	}
	return x;
}

/**
 * The θ [k] that best explains one clip under content c's CHMM: THETA_STEPS EM steps of
 * eq. 4.7 on the clip alone, from `start` (training/chmm/train.py fit_clip_theta):
 * θ = [Σ_tj γ_tj WⱼᵀΣⱼ⁻¹Wⱼ]⁻¹ Σ_tj γ_tj WⱼᵀΣⱼ⁻¹(x_t − μ̄ⱼ), with Σ⁻¹ = L⁻ᵀL⁻¹.
 */
export function fit_clip_theta(prepared: PreparedChmm, c: number, features: Float64Array, start: ArrayLike<number>): Float64Array {
	const { model, cholInv, logDet } = prepared;
	const { states: m, dim: d, thetaDim: k } = model;
	const steps = features.length / d;
	const projected = project_frames(prepared, c, features);
	const scaledW = new Float64Array(m * d * k); // L⁻¹Wⱼ
	const scaledOffset = new Float64Array(m * d); // L⁻¹μ̄ⱼ
	for (let j = 0; j < m; j++) {
		const inv = (c * m + j) * d * d;
		for (let r = 0; r < d; r++) {
			for (let q = 0; q <= r; q++) {
				const l = cholInv[inv + r * d + q];
				scaledOffset[j * d + r] += l * model.offset[(c * m + j) * d + q];
				for (let p = 0; p < k; p++) scaledW[(j * d + r) * k + p] += l * model.weights[((c * m + j) * d + q) * k + p];
			}
		}
	}
	let theta: Float64Array = Float64Array.from(start);
	const logB = new Float64Array(steps * m);
	for (let step = 0; step < THETA_STEPS; step++) {
		for (let t = 0; t < steps; t++) {
			for (let j = 0; j < m; j++) {
				let sq = 0;
				for (let r = 0; r < d; r++) {
					let mean = scaledOffset[j * d + r];
					for (let p = 0; p < k; p++) mean += scaledW[(j * d + r) * k + p] * theta[p];
					const z = projected[(t * m + j) * d + r] - mean;
					sq += z * z;
				}
				logB[t * m + j] = -0.5 * (sq + logDet[c * m + j] + d * LOG_2PI);
			}
		}
		const gamma = state_posteriors(model, c, logB, steps);
		const lhs = new Float64Array(k * k);
		const rhs = new Float64Array(k);
		for (let t = 0; t < steps; t++) {
			for (let j = 0; j < m; j++) {
				const g = gamma[t * m + j];
				for (let r = 0; r < d; r++) {
					const residual = projected[(t * m + j) * d + r] - scaledOffset[j * d + r]; // L⁻¹(x − μ̄ⱼ)
					for (let p = 0; p < k; p++) {
						const w = scaledW[(j * d + r) * k + p];
						rhs[p] += g * w * residual;
						for (let q = 0; q < k; q++) lhs[p * k + q] += g * w * scaledW[(j * d + r) * k + q];
					}
				}
			}
		}
		theta = solve_small(lhs, rhs, k);
	}
	return theta;
}
