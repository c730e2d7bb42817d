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
 * Only the coordinates that move a pinned effector (L: 39 of the 60 with all five pinned,
 * 15 for one hand) have Jacobian columns, so only Σ*'s columns L are formed, and each
 * iteration costs JΣ*[:, L] over J's structural nonzeros (153 · 39 multiply-adds), a
 * ≤ 15 × 15 Cholesky and Σ*[:, L] Jᵀy (60 · 39); nothing allocated.
 */
import { chain_axes, chain_fk, chain_state, type ChainState, EFFECTOR_COUNT, effector_jacobian, effector_positions, type IKChain, TARGET_DIM, to_hips_frame } from './chain';
import { clamp_residual, clamp_step, pinned_rows } from './jdls';
import { cholesky_factor, cholesky_solve } from './linalg';
import type { GPPrior } from './prior';
import {
	check_input, DEFAULT_MAX_ITERATIONS, DEFAULT_TOLERANCE_CM, type IKInput, type IKOptions, type IKSolver, type IKStats,
	make_stats, residuals,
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

export const MGIK_DEFAULTS: MGIKParams = { lambda1: 0.0, lambda2Scale: 0.1, lambda2Min: 1e-3, lambda2Decay: 0.8, maxStepCm: 15.0, maxAngleStep: 0.5 };

export class MGIKSolver implements IKSolver {
	readonly name: string;
	readonly chain: IKChain;
	readonly prior: GPPrior;
	params: MGIKParams;
	/** μ* and w̃ of the last solve; Σ*[:, L] of its pinned subset. */
	readonly mean: Float64Array;
	readonly weights: Float64Array;
	private readonly sl: Float64Array; // [60 * l] Σ*[:, L]
	private readonly state: ChainState;
	private readonly hipsTargets = new Float64Array(TARGET_DIM);
	private readonly q = new Float64Array(4);
	private readonly positions = new Float64Array(TARGET_DIM);
	private readonly residual = new Float64Array(TARGET_DIM);
	private readonly err = new Float64Array(2);
	private readonly jac: Float64Array;
	private readonly js: Float64Array; // [15 * l] (J Σ*)[:, L] over the pinned rows
	private readonly jty: Float64Array; // [l] (Jᵀ y)[L]
	private readonly linkedSets: ({ cols: Int32Array; pos: Int32Array } | null)[] = new Array(1 << EFFECTOR_COUNT).fill(null);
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
		if (prior.dim !== chain.dim) throw new Error(`MGIK: prior ${prior.tables.id} has dim ${prior.dim}, the skeleton ${chain.dim}`);
		this.name = name;
		this.chain = chain;
		this.prior = prior;
		this.params = { ...MGIK_DEFAULTS, ...params };
		const n = chain.dim;
		this.state = chain_state(chain);
		this.mean = new Float64Array(n);
		this.weights = new Float64Array(prior.clusters);
		this.sl = new Float64Array(n * n);
		this.jac = new Float64Array(chain.rows * n);
		this.js = new Float64Array(chain.rows * n);
		this.jty = new Float64Array(n);
		this.mstep = new Float64Array(n);
		this.step = new Float64Array(n);
		this.theta = new Float64Array(n);
		this.best = new Float64Array(n);
	}

	/** L: the θ coordinates that move some pinned effector, sorted, and each one's place in L (−1: none). */
	linked(mask: number): { cols: Int32Array; pos: Int32Array } {
		const cached = this.linkedSets[mask];
		if (cached) return cached;
		const pos = new Int32Array(this.chain.dim).fill(-1), cols: number[] = [];
		for (let i = 0; i < EFFECTOR_COUNT; i++) {
			if ((mask >> i) & 1) for (const k of this.chain.links[i]) for (let c = 0; c < 3; c++) pos[3 * k + c] = 0;
		}
		pos.forEach((p, k) => {
			if (p === 0) pos[k] = cols.push(k) - 1;
		});
		const set = { cols: Int32Array.from(cols), pos };
		this.linkedSets[mask] = set;
		return set;
	}

	/** μ* and Σ*[:, L] for the input's targets and pins (the once-per-solve GP part, eq. 5.9). */
	predict(input: IKInput, mask: number): void {
		to_hips_frame(input.rootRotation, input.rootPosition, input.targets, this.hipsTargets, this.q);
		this.prior.predict(this.hipsTargets, mask, this.mean, this.weights);
		this.prior.covariance_columns(this.weights, this.linked(mask).cols, this.sl);
	}

	solve(input: IKInput, out: Float64Array, options: IKOptions = {}): IKStats {
		const mask = check_input(this.chain, input);
		const start = performance.now();
		const maxIterations = options.maxIterations ?? DEFAULT_MAX_ITERATIONS;
		const tolerance = options.toleranceCm ?? DEFAULT_TOLERANCE_CM;
		const { chain, state, positions, residual, err, jac, js, jty, s, y, rhs, mstep, step, theta, best, rows, pins, mean, sl } = this;
		const { lambda1, lambda2Min, lambda2Decay, maxStepCm, maxAngleStep } = this.params;
		let lambda2Scale = this.params.lambda2Scale;
		const n = chain.dim, count = pinned_rows(mask, rows, pins), m = 3 * count;
		for (let k = 0; k < n; k++) theta[k] = input.theta[k];
		if (count > 0) this.predict(input, mask);
		const { pos } = this.linked(mask), l = this.linked(mask).cols.length;
		let it = 0, bestSum = Infinity, bestMax = Infinity, previousSum = Infinity, pull = 1.0;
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
			const gamma = lambda1 + 0.5 * lambda2, beta = (pull * 0.5 * lambda2) / gamma;
			chain_axes(chain, state, theta);
			effector_jacobian(chain, state, mask, jac);
			clamp_residual(residual, pins, count, maxStepCm);
			for (let k = 0; k < n; k++) mstep[k] = beta * (mean[k] - theta[k]);
			// (JΣ*)[:, L] [m × l]: row u sums the rows of Σ*[:, L] at u's structural nonzeros
			for (let u = 0; u < m; u++) {
				const ru = rows[u] * n, ou = u * l, links = chain.links[pins[(u / 3) | 0]];
				js.fill(0.0, ou, ou + l);
				let jm = 0.0;
				for (let b = 0; b < links.length; b++) {
					for (let c = 3 * links[b], end = c + 3; c < end; c++) {
						const coef = jac[ru + c], rowS = c * l;
						jm += coef * mstep[c];
						for (let p = 0; p < l; p++) js[ou + p] += coef * sl[rowS + p];
					}
				}
				rhs[u] = residual[rows[u]] - jm;
			}
			// JΣ*Jᵀ + γI (lower triangle)
			for (let u = 0; u < m; u++) {
				const ru = rows[u] * n, links = chain.links[pins[(u / 3) | 0]];
				for (let v = 0; v <= u; v++) {
					const ov = v * l;
					let acc = 0.0;
					for (let b = 0; b < links.length; b++) {
						const c = 3 * links[b], p = ov + pos[c];
						acc += jac[ru + c] * js[p] + jac[ru + c + 1] * js[p + 1] + jac[ru + c + 2] * js[p + 2];
					}
					s[u * m + v] = acc;
				}
				s[u * m + u] += gamma;
			}
			if (!cholesky_factor(s, m)) break; // cannot happen for γ > 0 and SPD Σ*; stop safely
			cholesky_solve(s, m, rhs, y);
			jty.fill(0.0, 0, l);
			for (let u = 0; u < m; u++) { // (Jᵀy)[L]
				const ru = rows[u] * n, links = chain.links[pins[(u / 3) | 0]], yu = y[u];
				for (let b = 0; b < links.length; b++) {
					const c = 3 * links[b], p = pos[c];
					jty[p] += jac[ru + c] * yu;
					jty[p + 1] += jac[ru + c + 1] * yu;
					jty[p + 2] += jac[ru + c + 2] * yu;
				}
			}
			for (let a = 0; a < n; a++) { // Δθ = m + Σ*[:, L] (Jᵀy)[L]
				let acc = mstep[a];
				for (let p = 0, row = a * l; p < l; p++) acc += sl[row + p] * jty[p];
				step[a] = acc;
			}
			clamp_step(step, n, maxAngleStep);
			for (let k = 0; k < n; k++) theta[k] += step[k];
		}
		if (err[1] > bestSum) { // an earlier iterate came closer
			theta.set(best);
			err[0] = bestMax;
			err[1] = bestSum;
		}
		out.set(theta);
		return make_stats(this.name, it, err, mask, tolerance, start);
	}
}
