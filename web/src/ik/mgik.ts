/**
 * MGIK: Jacobian IK with the GP-predicted Gaussian pose prior (thesis §5.3.3, eq. 5.13–5.15).
 *
 * Once per solve the prior (prior.ts) turns the pinned targets, moved into the Hips frame,
 * into μ* and Σ* (eq. 5.9; Σ* a clipped-weight mixture of the cluster covariances, SPD by
 * construction). Each iteration then minimises eq. 5.14,
 *
 *   ‖JΔθ − Δe‖² + λ₁ ΔθᵀΣ*⁻¹Δθ + (λ₂/2) (θ + Δθ − μ*)ᵀ Σ*⁻¹ (θ + Δθ − μ*),
 *
 * whose normal equations are eq. 5.15 with its step damping 2λ₁I measured in the prior's
 * metric, 2λ₁Σ*⁻¹ (identical to eq. 5.15 for λ₁ = 0):
 *
 *   (2JᵀJ + (2λ₁ + λ₂) Σ*⁻¹) Δθ = 2JᵀΔe + λ₂ Σ*⁻¹ (μ* − θ).
 *
 * Completing the square with γ = λ₁ + λ₂/2 and m = (λ₂/2γ)(μ* − θ), and applying the
 * Woodbury identity, the 60 × 60 system becomes one of the pinned rows only (≤ 15 × 15),
 * and Σ*⁻¹ is never formed:
 *
 *   Δθ = m + Σ*Jᵀ (JΣ*Jᵀ + γI)⁻¹ (Δe − Jm)
 *
 * (the Gaussian posterior mean of the step given the linearised constraints observed with
 * noise γ). Keeping the damping in the prior's metric is what makes this cheap: a
 * Euclidean 2λ₁I would need a fresh 60 × 60 factorisation per iteration.
 *
 * λ₂ schedule (thesis "dynamically tune λ₂"): λ₂(i) = λ₂_scale · ρⁱ · |Δe(i)| + λ₂_min, with
 * |Δe| the norm of all pinned residuals (cm) and i the iteration within the solve. Far
 * from the targets the prior weighs in strongly; as they are reached it fades. Why ρⁱ as
 * well: a fixed point of eq. 5.15 (Δθ = 0) satisfies 2JᵀΔe = λ₂Σ*⁻¹(θ − μ*); with λ₂
 * exactly ∝ |Δe| both sides scale alike, so the iteration can stall at a residual of a
 * few mm (seen on ~5 % of cold starts at λ₂_scale = 0.1). ρ = 0.8 shrinks the
 * proportionality over a solve so every reachable target is reached; warm-started frames
 * finish in ~2 iterations, where ρⁱ ≈ 1. With λ₁ = 0 the prior keeps choosing the
 * null-space part of the pose however small λ₂ gets (γ → 0 is the pose nearest μ* in Σ*'s
 * metric that meets the targets), so the fading costs no naturalness. λ₂_min > 0 keeps
 * JΣ*Jᵀ + γI positive definite at a singular J. Residual and step clamps as in JDLS.
 * Defaults were tuned on validation clips (bench/ik.ts --split val), not on test clips.
 *
 * Stalls: with λ₁ = 0 every iteration re-derives the null-space part of the pose from
 * μ*, and on a cold start far from the solution that reset can keep the effectors a few
 * mm off (the linearisation of the jump is not exact), or, for a target out of reach,
 * keep pulling the pose back. When an iteration cuts the residual by less than 10 %, half
 * of λ₂/2 moves over to λ₁ (γ = λ₁ + λ₂/2 unchanged, so this is still eq. 5.15, with
 * another split): the pull to μ* becomes a fraction m = f·(λ₂/2γ)(μ* − θ), f halving per
 * stall, and the steps accumulate. Warm-started frames converge in ~2 iterations and
 * never stall.
 *
 * Best-so-far: each iteration re-derives the null-space part from μ*, so late iterations
 * can move the pinned effectors by fractions of a millimetre (or, for an unreachable
 * target, let the reach drift by a few percent); the solve returns the iterate with the
 * smallest residual, so a longer solve is never worse. (JDLS's step rejection does not
 * suit MGIK: a step may rightly trade a little residual for the prior, and rejecting it
 * stalls the iteration.) Warm-started frames end at their last iterate.
 *
 * Cost. Only the coordinates that move a pinned effector (L: 39 of the 60 with all five
 * pinned, 15 for one hand) have Jacobian columns, so per solve only Σ*'s rows L are formed
 * (prior.ts covariance_rows: the mixture over the 1,599 entries of each kept cluster that
 * involve L), and per iteration the m-sized system (m = 3 × pinned ≤ 15) is assembled from
 * them without touching a 60 × 60 matrix:
 *
 *   (JΣ*)[u, r] = Σ_c J[u, c] Σ*[L_r, c]   for the L_r among the links of the pinned rows up to u
 *   A[u, v]     = Σ_c (JΣ*)[u, c] J[v, c]   (v ≤ u; A = JΣ*Jᵀ + γI, symmetric)
 *   Δθ          = m + Σ*[L, :]ᵀ (Jᵀy)[L]
 *
 * L is ordered by first appearance along the pinned effectors (Head, hands, feet), so the
 * lower triangle of A needs (JΣ*)[u, :] only over the links of u's effector and those
 * before it (3,564 multiply-adds instead of 153 · 39 = 5,967 with all five pinned). The
 * rows of J and Σ* are read in register-blocked dot products (three rows of an effector
 * at once) and the step as four-row axpys: hand-written because these loops are the whole
 * per-iteration cost beyond JDLS's. What does not change between iterations (μ*, Σ*[L, :])
 * or between the frames of a drag (L, its order, the repacked covariance tables, α of the
 * pinned subset) is computed once; nothing is allocated per solve or per iteration.
 */
import {
	chain_axes,
	chain_fk,
	chain_state,
	type ChainState,
	EFFECTOR_COUNT,
	effector_jacobian,
	effector_positions,
	type IKChain,
	TARGET_DIM,
	to_hips_frame,
} from './chain';
import { clamp_residual, clamp_step, pinned_rows } from './jdls';
import { cholesky_factor, cholesky_solve } from './linalg';
import type { CovarianceRows, GPPrior } from './prior';
import {
	check_input,
	DEFAULT_MAX_ITERATIONS,
	DEFAULT_TOLERANCE_CM,
	type IKInput,
	type IKOptions,
	type IKSolver,
	type IKStats,
	make_stats,
	residuals,
} from './solver';

export interface MGIKParams {
	lambda1: number; // step damping in Σ*⁻¹'s metric, cm²
	lambda2Scale: number; // λ₂ = lambda2Scale · |Δe| + lambda2Min, cm
	lambda2Min: number; // cm²
	lambda2Decay: number; // λ₂'s proportionality shrinks by this factor per iteration of a solve
	maxStepCm: number;
	maxAngleStep: number;
}

const STALL_RATIO = 0.81; // summed squared residual; 0.9² of the distance

export const MGIK_DEFAULTS: MGIKParams = {
	lambda1: 0.0,
	lambda2Scale: 0.1,
	lambda2Min: 1e-3,
	lambda2Decay: 0.8,
	maxStepCm: 15.0,
	maxAngleStep: 0.5,
};

/** What the pinned subset fixes for as long as it stays pinned (a drag, a clip edit). */
export interface PinLayout {
	mask: number;
	rows: CovarianceRows; // the prior's tables for Σ*[L, :]; rows.perm: L (the coordinates that move a pinned effector, by first appearance along the pinned effectors), then the others
	place: Int32Array; // [60] each coordinate's index in rows.perm (< rows.l ⇔ in L)
	reach: Int32Array; // [pinned] |L| once the first q + 1 pinned effectors' links are in
}

export class MGIKSolver implements IKSolver {
	readonly name: string;
	readonly chain: IKChain;
	readonly prior: GPPrior;
	params: MGIKParams;
	/** μ* and w̃ of the last solve; Σ*[L, :] of its pinned subset (permuted: row r, column s hold Σ*[perm[r], perm[s]]). */
	readonly mean: Float64Array;
	readonly weights: Float64Array;
	readonly sigmaRows: Float64Array; // [60 * 60], the first l rows used
	private readonly layouts: (PinLayout | null)[] = new Array(1 << EFFECTOR_COUNT).fill(null); // per pinned subset, built on first use (≤ 1.3 MB of tables each at M = 100)
	private readonly state: ChainState;
	private readonly hipsTargets = new Float64Array(TARGET_DIM);
	private readonly q = new Float64Array(4);
	private readonly positions = new Float64Array(TARGET_DIM);
	private readonly residual = new Float64Array(TARGET_DIM);
	private readonly err = new Float64Array(2);
	private readonly jac: Float64Array;
	private readonly js: Float64Array; // [15 * 60] (JΣ*)[u, r], row u at u · 60, r < l
	private readonly jty: Float64Array; // [60] (Jᵀy)[L], in L's order
	private readonly permuted: Float64Array; // [60] Δθ in the permuted order
	private readonly s = new Float64Array(TARGET_DIM * TARGET_DIM);
	private readonly y = new Float64Array(TARGET_DIM);
	private readonly rhs = new Float64Array(TARGET_DIM);
	private readonly mstep: Float64Array;
	private readonly step: Float64Array;
	private readonly theta: Float64Array;
	private readonly best: Float64Array;
	private readonly rows = new Int32Array(TARGET_DIM);
	private readonly pins = new Int32Array(EFFECTOR_COUNT);

	constructor(chain: IKChain, prior: GPPrior, params: Partial<MGIKParams> = {}, name = `MGIK-${prior.clusters}`) {
		if (prior.dim !== chain.dim)
			throw new Error(`MGIK: prior ${prior.tables.id} has dim ${prior.dim}, the skeleton ${chain.dim}`);
		this.name = name;
		this.chain = chain;
		this.prior = prior;
		this.params = { ...MGIK_DEFAULTS, ...params };
		const n = chain.dim;
		this.state = chain_state(chain);
		this.mean = new Float64Array(n);
		this.weights = new Float64Array(prior.clusters);
		this.sigmaRows = new Float64Array(n * n);
		this.jac = new Float64Array(chain.rows * n);
		this.js = new Float64Array(chain.rows * n);
		this.jty = new Float64Array(n);
		this.permuted = new Float64Array(n);
		this.mstep = new Float64Array(n);
		this.step = new Float64Array(n);
		this.theta = new Float64Array(n);
		this.best = new Float64Array(n);
	}

	/** L, its order and the covariance tables for the pinned subset `mask` (built the first time it is pinned). */
	layout(mask: number): PinLayout {
		const cached = this.layouts[mask];
		if (cached) return cached;
		const { chain } = this,
			seen = new Uint8Array(chain.joints),
			order: number[] = [],
			reach: number[] = [];
		for (let i = 0; i < EFFECTOR_COUNT; i++) {
			if (!((mask >> i) & 1)) continue;
			for (const k of chain.links[i]) {
				if (seen[k]) continue;
				seen[k] = 1;
				order.push(3 * k, 3 * k + 1, 3 * k + 2);
			}
			reach.push(order.length);
		}
		const rows = this.prior.covariance_layout(Int32Array.from(order)),
			place = new Int32Array(chain.dim);
		rows.perm.forEach((c, r) => {
			place[c] = r;
		});
		const layout = { mask, rows, place, reach: Int32Array.from(reach) };
		this.layouts[mask] = layout;
		return layout;
	}

	/** μ* and Σ*[L, :] for the input's targets and pins (the once-per-solve GP part, eq. 5.9). */
	predict(input: IKInput, mask: number): PinLayout {
		const layout = this.layout(mask);
		to_hips_frame(
			input.rootRotation,
			input.rootPosition,
			input.targets,
			this.hipsTargets,
			this.q,
			this.chain.priorScale,
		);
		this.prior.predict(this.hipsTargets, mask, this.mean, this.weights);
		this.prior.covariance_rows(this.weights, layout.rows, this.sigmaRows);
		return layout;
	}

	solve(input: IKInput, out: Float64Array, options: IKOptions = {}): IKStats {
		const mask = check_input(this.chain, input);
		const start = performance.now();
		const maxIterations = options.maxIterations ?? DEFAULT_MAX_ITERATIONS;
		const tolerance = options.toleranceCm ?? DEFAULT_TOLERANCE_CM;
		const {
			chain,
			state,
			positions,
			residual,
			err,
			jac,
			js,
			jty,
			permuted,
			s,
			y,
			rhs,
			mstep,
			step,
			theta,
			best,
			rows,
			pins,
			mean,
			sigmaRows: t,
		} = this;
		const { lambda1, lambda2Min, lambda2Decay, maxStepCm, maxAngleStep } = this.params;
		let lambda2Scale = this.params.lambda2Scale;
		const n = chain.dim,
			count = pinned_rows(mask, rows, pins),
			m = 3 * count;
		for (let k = 0; k < n; k++) theta[k] = input.theta[k];
		const {
			place,
			reach,
			rows: { perm, l },
		} = count > 0 ? this.predict(input, mask) : this.layout(mask);
		let it = 0,
			bestSum = Infinity,
			bestMax = Infinity,
			previousSum = Infinity,
			pull = 1.0;
		for (; ; it++) {
			chain_fk(chain, state, input.rootRotation, input.rootPosition, theta);
			residuals(effector_positions(chain, state, positions), input.targets, mask, residual, err);
			if (err[1] < bestSum) {
				bestSum = err[1];
				bestMax = err[0];
				best.set(theta);
			}
			if (err[0] < tolerance || it >= maxIterations || count === 0) break;
			const lambda2 = lambda2Scale * Math.sqrt(err[1]) + lambda2Min;
			lambda2Scale *= lambda2Decay;
			// Stalled (residual down by < 10 %): shift weight from λ₂ to λ₁ (same sum) so steps accumulate
			if (err[1] > STALL_RATIO * previousSum) pull *= 0.5;
			previousSum = err[1];
			const gamma = lambda1 + 0.5 * lambda2,
				beta = (pull * 0.5 * lambda2) / gamma;
			chain_axes(chain, state, theta);
			effector_jacobian(chain, state, mask, jac);
			clamp_residual(residual, pins, count, maxStepCm);
			for (let k = 0; k < n; k++) mstep[k] = beta * (mean[k] - theta[k]);
			prior_rows(chain.links, count, pins, rows, reach, place, t, jac, mstep, residual, n, js, rhs);
			system_matrix(chain.links, count, pins, rows, place, js, jac, gamma, n, s);
			if (!cholesky_factor(s, m)) break; // cannot happen for γ > 0 and SPD Σ*; stop safely
			cholesky_solve(s, m, rhs, y);
			prior_step(chain.links, count, pins, rows, place, perm, y, jac, t, mstep, n, l, jty, permuted, step);
			clamp_step(step, n, maxAngleStep);
			for (let k = 0; k < n; k++) theta[k] += step[k];
		}
		if (err[1] > bestSum) {
			// an earlier iterate came closer
			theta.set(best);
			err[0] = bestMax;
			err[1] = bestSum;
		}
		out.set(theta);
		return make_stats(this.name, it, err, mask, tolerance, start);
	}
}

// The per-iteration kernels of the m-sized system. Pinned effector q owns the rows
// u = 3q, 3q + 1, 3q + 2 of the system and the rows rows[u] of J (its x, y, z), whose
// structural nonzeros are the columns 3k..3k + 2 of its links k; t = Σ*[L, :] permuted
// (row r, column s: Σ*[perm[r], perm[s]]); place = perm⁻¹. Each kernel handles an
// effector's three rows (or a 3 × 3 block of A) at once, so a loaded entry of J or Σ* is
// used three times from registers: hand-written because these loops are what MGIK adds to
// a JDLS iteration.

/** (JΣ*)[u, r] for r < reach[q] into js (row u at u · n), and rhs = Δe − J m. */
function prior_rows(
	links: Int32Array[],
	count: number,
	pins: Int32Array,
	rows: Int32Array,
	reach: Int32Array,
	place: Int32Array,
	t: Float64Array,
	jac: Float64Array,
	mstep: Float64Array,
	residual: Float64Array,
	n: number,
	js: Float64Array,
	rhs: Float64Array,
): void {
	for (let q = 0; q < count; q++) {
		const link = links[pins[q]],
			r0 = rows[3 * q] * n,
			r1 = r0 + n,
			r2 = r1 + n;
		const o0 = 3 * q * n,
			o1 = o0 + n,
			o2 = o1 + n;
		for (let r = 0, width = reach[q]; r < width; r++) {
			const tr = r * n;
			let a0 = 0.0,
				a1 = 0.0,
				a2 = 0.0;
			for (let b = 0; b < link.length; b++) {
				const c = 3 * link[b],
					i = tr + place[c],
					s0 = t[i],
					s1 = t[i + 1],
					s2 = t[i + 2];
				a0 += jac[r0 + c] * s0 + jac[r0 + c + 1] * s1 + jac[r0 + c + 2] * s2;
				a1 += jac[r1 + c] * s0 + jac[r1 + c + 1] * s1 + jac[r1 + c + 2] * s2;
				a2 += jac[r2 + c] * s0 + jac[r2 + c + 1] * s1 + jac[r2 + c + 2] * s2;
			}
			js[o0 + r] = a0;
			js[o1 + r] = a1;
			js[o2 + r] = a2;
		}
		let m0 = 0.0,
			m1 = 0.0,
			m2 = 0.0;
		for (let b = 0; b < link.length; b++) {
			const c = 3 * link[b],
				d0 = mstep[c],
				d1 = mstep[c + 1],
				d2 = mstep[c + 2];
			m0 += jac[r0 + c] * d0 + jac[r0 + c + 1] * d1 + jac[r0 + c + 2] * d2;
			m1 += jac[r1 + c] * d0 + jac[r1 + c + 1] * d1 + jac[r1 + c + 2] * d2;
			m2 += jac[r2 + c] * d0 + jac[r2 + c + 1] * d1 + jac[r2 + c + 2] * d2;
		}
		rhs[3 * q] = residual[rows[3 * q]] - m0;
		rhs[3 * q + 1] = residual[rows[3 * q + 1]] - m1;
		rhs[3 * q + 2] = residual[rows[3 * q + 2]] - m2;
	}
}

/** The lower triangle of A = JΣ*Jᵀ + γI [m × m] into s, in 3 × 3 blocks: A[u, v] = (JΣ*)[u, links of v] · J[v, links of v]. */
function system_matrix(
	links: Int32Array[],
	count: number,
	pins: Int32Array,
	rows: Int32Array,
	place: Int32Array,
	js: Float64Array,
	jac: Float64Array,
	gamma: number,
	n: number,
	s: Float64Array,
): void {
	const m = 3 * count;
	for (let q = 0; q < count; q++) {
		const o0 = 3 * q * n,
			o1 = o0 + n,
			o2 = o1 + n;
		for (let p = 0; p <= q; p++) {
			const link = links[pins[p]],
				v0 = rows[3 * p] * n,
				v1 = v0 + n,
				v2 = v1 + n;
			let a00 = 0.0,
				a01 = 0.0,
				a02 = 0.0,
				a10 = 0.0,
				a11 = 0.0,
				a12 = 0.0,
				a20 = 0.0,
				a21 = 0.0,
				a22 = 0.0;
			for (let b = 0; b < link.length; b++) {
				const c = 3 * link[b],
					i = place[c];
				const j00 = jac[v0 + c],
					j01 = jac[v0 + c + 1],
					j02 = jac[v0 + c + 2];
				const j10 = jac[v1 + c],
					j11 = jac[v1 + c + 1],
					j12 = jac[v1 + c + 2];
				const j20 = jac[v2 + c],
					j21 = jac[v2 + c + 1],
					j22 = jac[v2 + c + 2];
				let x0 = js[o0 + i],
					x1 = js[o0 + i + 1],
					x2 = js[o0 + i + 2];
				a00 += x0 * j00 + x1 * j01 + x2 * j02;
				a01 += x0 * j10 + x1 * j11 + x2 * j12;
				a02 += x0 * j20 + x1 * j21 + x2 * j22;
				x0 = js[o1 + i];
				x1 = js[o1 + i + 1];
				x2 = js[o1 + i + 2];
				a10 += x0 * j00 + x1 * j01 + x2 * j02;
				a11 += x0 * j10 + x1 * j11 + x2 * j12;
				a12 += x0 * j20 + x1 * j21 + x2 * j22;
				x0 = js[o2 + i];
				x1 = js[o2 + i + 1];
				x2 = js[o2 + i + 2];
				a20 += x0 * j00 + x1 * j01 + x2 * j02;
				a21 += x0 * j10 + x1 * j11 + x2 * j12;
				a22 += x0 * j20 + x1 * j21 + x2 * j22;
			}
			const u0 = 3 * q * m,
				u1 = u0 + m,
				u2 = u1 + m,
				v = 3 * p;
			s[u0 + v] = a00;
			s[u1 + v] = a10;
			s[u1 + v + 1] = a11;
			s[u2 + v] = a20;
			s[u2 + v + 1] = a21;
			s[u2 + v + 2] = a22;
			if (p < q) {
				// off the diagonal the whole block is below it
				s[u0 + v + 1] = a01;
				s[u0 + v + 2] = a02;
				s[u1 + v + 2] = a12;
			}
		}
	}
	for (let u = 0; u < m; u++) s[u * m + u] += gamma;
}

/** Δθ = m + Σ*[L, :]ᵀ (Jᵀy)[L] into step, four rows of Σ*[L, :] per pass over Δθ (in the permuted order); jty [l] and permuted [n] are scratch. */
function prior_step(
	links: Int32Array[],
	count: number,
	pins: Int32Array,
	rows: Int32Array,
	place: Int32Array,
	perm: Int32Array,
	y: Float64Array,
	jac: Float64Array,
	t: Float64Array,
	mstep: Float64Array,
	n: number,
	l: number,
	jty: Float64Array,
	permuted: Float64Array,
	step: Float64Array,
): void {
	jty.fill(0.0, 0, l);
	for (let q = 0; q < count; q++) {
		// (Jᵀy)[L]
		const link = links[pins[q]],
			r0 = rows[3 * q] * n,
			r1 = r0 + n,
			r2 = r1 + n,
			y0 = y[3 * q],
			y1 = y[3 * q + 1],
			y2 = y[3 * q + 2];
		for (let b = 0; b < link.length; b++) {
			const c = 3 * link[b],
				i = place[c];
			jty[i] += jac[r0 + c] * y0 + jac[r1 + c] * y1 + jac[r2 + c] * y2;
			jty[i + 1] += jac[r0 + c + 1] * y0 + jac[r1 + c + 1] * y1 + jac[r2 + c + 1] * y2;
			jty[i + 2] += jac[r0 + c + 2] * y0 + jac[r1 + c + 2] * y1 + jac[r2 + c + 2] * y2;
		}
	}
	for (let a = 0; a < n; a++) permuted[a] = mstep[perm[a]];
	let r = 0;
	for (; r + 4 <= l; r += 4) {
		const x0 = jty[r],
			x1 = jty[r + 1],
			x2 = jty[r + 2],
			x3 = jty[r + 3],
			t0 = r * n,
			t1 = t0 + n,
			t2 = t1 + n,
			t3 = t2 + n;
		for (let a = 0; a < n; a++) permuted[a] += t[t0 + a] * x0 + t[t1 + a] * x1 + t[t2 + a] * x2 + t[t3 + a] * x3;
	}
	for (; r < l; r++) {
		const x = jty[r],
			tr = r * n;
		for (let a = 0; a < n; a++) permuted[a] += t[tr + a] * x;
	}
	for (let a = 0; a < n; a++) step[perm[a]] = permuted[a];
}
