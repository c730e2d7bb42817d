/**
 * Jacobian damped least squares (thesis eq. 5.5; Buss & Kim 2005), the baseline:
 *
 *   Δθ = Jᵀ (J Jᵀ + λ I)⁻¹ clamp(Δe)
 *
 * Damping λ (cm², since J is in cm/rad) bounds the step where J loses rank — a straight
 * arm, a target behind the body — at the price of slower convergence near those poses;
 * λ = 1 cm² is ~1e-4 of JJᵀ's largest eigenvalues, so away from singularities a step is
 * an almost undamped Gauss-Newton step (the benchmark's < 1 mm stop needs that).
 * Step clamp: each pinned effector's residual is shortened to at most `maxStepCm` (Buss &
 * Kim's target clamping, so a far or unreachable target pulls with bounded force and the
 * iteration cannot oscillate), and Δθ is scaled down so no coordinate moves more than
 * `maxAngleStep` radians per iteration (the linearisation is trusted that far).
 * Step rejection (Levenberg–Marquardt style): a step that increases the summed squared
 * residual is undone and the damping raised ×10 for the next try (lowered ×10 again after
 * each accepted step). Near a singularity — an arm stretched towards a target out of
 * reach — a fixed small λ lets the iteration wobble by centimetres; with rejection the
 * residual never increases, so the solve settles on the closest reach it finds. On the
 * benchmark's warm-started frames no step is ever rejected, so this is eq. 5.5 there.
 * Only the pinned effectors' rows are used; every other row of J is skipped.
 */
export const REJECT_BOOST = 10.0; // cm², the first damping added after a rejected step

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
} from './chain';
import { cholesky_factor, cholesky_solve } from './linalg';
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

export interface JDLSParams {
	damping: number; // λ of eq. 5.5, cm²
	maxStepCm: number; // per-effector residual clamp, cm
	maxAngleStep: number; // largest |Δθ_k| per iteration, rad
}

export const JDLS_DEFAULTS: JDLSParams = { damping: 1.0, maxStepCm: 15.0, maxAngleStep: 0.5 };

/** Compact row indices (into J's 15 rows) of the pinned effectors; returns how many. */
export function pinned_rows(mask: number, rows: Int32Array, pins: Int32Array): number {
	let m = 0,
		p = 0;
	for (let i = 0; i < EFFECTOR_COUNT; i++) {
		if (!((mask >> i) & 1)) continue;
		pins[p++] = i;
		rows[m++] = 3 * i;
		rows[m++] = 3 * i + 1;
		rows[m++] = 3 * i + 2;
	}
	return p;
}

/** Shortens each pinned effector's residual to at most `limit` (in place). */
export function clamp_residual(residual: Float64Array, pins: Int32Array, count: number, limit: number): void {
	for (let p = 0; p < count; p++) {
		const r = 3 * pins[p];
		const n = Math.hypot(residual[r], residual[r + 1], residual[r + 2]);
		if (n > limit) {
			const s = limit / n;
			residual[r] *= s;
			residual[r + 1] *= s;
			residual[r + 2] *= s;
		}
	}
}

/** Scales a step so that no coordinate exceeds `limit`; returns the scale applied. */
export function clamp_step(step: Float64Array, n: number, limit: number): number {
	let worst = 0.0;
	for (let k = 0; k < n; k++) {
		const a = Math.abs(step[k]);
		if (a > worst) worst = a;
	}
	if (!(worst > limit)) return 1.0;
	const s = limit / worst;
	for (let k = 0; k < n; k++) step[k] *= s;
	return s;
}

export class JDLSSolver implements IKSolver {
	readonly name: string;
	readonly chain: IKChain;
	params: JDLSParams;
	private readonly state: ChainState;
	private readonly positions = new Float64Array(TARGET_DIM);
	private readonly residual = new Float64Array(TARGET_DIM);
	private readonly err = new Float64Array(2);
	private readonly jac: Float64Array;
	private readonly a = new Float64Array(TARGET_DIM * TARGET_DIM);
	private readonly y = new Float64Array(TARGET_DIM);
	private readonly rhs = new Float64Array(TARGET_DIM);
	private readonly step: Float64Array;
	private readonly theta: Float64Array;
	private readonly previous: Float64Array;
	private readonly rows = new Int32Array(TARGET_DIM);
	private readonly pins = new Int32Array(EFFECTOR_COUNT);

	constructor(chain: IKChain, params: Partial<JDLSParams> = {}, name = 'JDLS') {
		this.name = name;
		this.chain = chain;
		this.params = { ...JDLS_DEFAULTS, ...params };
		this.state = chain_state(chain);
		this.jac = new Float64Array(chain.rows * chain.dim);
		this.step = new Float64Array(chain.dim);
		this.theta = new Float64Array(chain.dim);
		this.previous = new Float64Array(chain.dim);
	}

	solve(input: IKInput, out: Float64Array, options: IKOptions = {}): IKStats {
		const mask = check_input(this.chain, input);
		const start = performance.now();
		const maxIterations = options.maxIterations ?? DEFAULT_MAX_ITERATIONS;
		const tolerance = options.toleranceCm ?? DEFAULT_TOLERANCE_CM;
		const { chain, state, positions, residual, err, jac, a, y, rhs, step, theta, previous, rows, pins } = this;
		const { damping, maxStepCm, maxAngleStep } = this.params;
		const dim = chain.dim,
			count = pinned_rows(mask, rows, pins),
			m = 3 * count;
		for (let k = 0; k < dim; k++) theta[k] = input.theta[k];
		let it = 0,
			previousSum = Infinity,
			boost = 0.0;
		for (; ; it++) {
			chain_fk(chain, state, input.rootRotation, input.rootPosition, theta);
			residuals(effector_positions(chain, state, positions), input.targets, mask, residual, err);
			if (err[1] > previousSum) {
				// the last step made it worse: undo it and damp harder
				theta.set(previous);
				boost = boost > 0.0 ? 10.0 * boost : REJECT_BOOST;
				chain_fk(chain, state, input.rootRotation, input.rootPosition, theta);
				residuals(effector_positions(chain, state, positions), input.targets, mask, residual, err);
			} else if (boost > 0.0) {
				boost = boost > REJECT_BOOST ? 0.1 * boost : 0.0;
			}
			previousSum = err[1];
			if (err[0] < tolerance || it >= maxIterations || count === 0) break;
			chain_axes(chain, state, theta);
			effector_jacobian(chain, state, mask, jac);
			clamp_residual(residual, pins, count, maxStepCm);
			// A = J Jᵀ + λ I over the pinned rows; row r of J is zero outside links of its effector
			for (let u = 0; u < m; u++) {
				const ru = rows[u] * dim,
					links = chain.links[pins[(u / 3) | 0]];
				for (let v = 0; v <= u; v++) {
					const rv = rows[v] * dim;
					let s = 0.0;
					for (let l = 0; l < links.length; l++) {
						const c = 3 * links[l];
						s += jac[ru + c] * jac[rv + c] + jac[ru + c + 1] * jac[rv + c + 1] + jac[ru + c + 2] * jac[rv + c + 2];
					}
					a[u * m + v] = s;
				}
				a[u * m + u] += damping + boost;
				rhs[u] = residual[rows[u]];
			}
			if (!cholesky_factor(a, m)) break; // only with λ = 0 at a singular pose: stop, keep θ
			cholesky_solve(a, m, rhs, y);
			step.fill(0.0);
			for (let u = 0; u < m; u++) {
				// Δθ = Jᵀ y
				const ru = rows[u] * dim,
					links = chain.links[pins[(u / 3) | 0]],
					yu = y[u];
				for (let l = 0; l < links.length; l++) {
					const c = 3 * links[l];
					step[c] += jac[ru + c] * yu;
					step[c + 1] += jac[ru + c + 1] * yu;
					step[c + 2] += jac[ru + c + 2] * yu;
				}
			}
			clamp_step(step, dim, maxAngleStep);
			previous.set(theta);
			for (let k = 0; k < dim; k++) theta[k] += step[k];
		}
		out.set(theta);
		return make_stats(this.name, it, err, mask, tolerance, start);
	}
}
