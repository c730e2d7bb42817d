/**
 * The one interface every IK solver implements (JDLS, MGIK, GP alone, three.js CCD):
 *
 *   const solver = new MGIKSolver(chain, prior);
 *   const stats = solver.solve({ theta, rootRotation, rootPosition, targets, mask }, out);
 *
 * Input: the current θ = pose[7:67] (the start, and the warm start of a sequence), the root
 * (Hips world rotation w,x,y,z and position, cm) held fixed, world-space targets for the 5
 * effectors (Head, Hand_L, Hand_R, Foot_L, Foot_R; 15 numbers, cm) and the mask of pinned
 * ones (bit i ⇔ effector i; unpinned targets are not read). Output: the new θ in `out`
 * (may be `theta` itself) and stats. `solve_pose` does the same on whole pose vectors.
 *
 * Bad input is rejected before any work with an IKInputError naming the culprit: a pinned
 * target or the root that is NaN/±Infinity, or arrays of the wrong length. Unreachable
 * targets are not an error: the solvers converge to the closest reach they find, with
 * damping keeping steps bounded, and stop at the iteration cap.
 */
import { EFFECTOR_NAMES } from '../skeleton/skeleton';
import { EFFECTOR_COUNT, type IKChain } from './chain';

export interface IKInput {
	theta: ArrayLike<number>; // [60] start pose
	rootRotation: ArrayLike<number>; // [4] Hips world rotation, w x y z
	rootPosition: ArrayLike<number>; // [3] Hips world position, cm
	targets: ArrayLike<number>; // [15] world effector targets, cm
	mask: number; // pinned effectors, bit i ⇔ EFFECTOR_NAMES[i]
}

export interface IKOptions {
	maxIterations?: number; // default 20 (thesis protocol)
	toleranceCm?: number; // stop when every pinned effector is closer than this; default 0.1 (1 mm)
}

export interface IKStats {
	solver: string;
	iterations: number; // updates applied (0 when the start already meets the tolerance)
	converged: boolean; // every pinned effector within the tolerance
	targetErrorCm: number; // largest pinned effector-to-target distance at the end
	rmsErrorCm: number; // RMS over pinned effectors
	ms: number; // wall time of this solve
}

export interface IKSolver {
	readonly name: string;
	readonly chain: IKChain;
	solve(input: IKInput, out: Float64Array, options?: IKOptions): IKStats;
}

export const DEFAULT_MAX_ITERATIONS = 20;
export const DEFAULT_TOLERANCE_CM = 0.1;

export class IKInputError extends Error {
	constructor(message: string) {
		super(message);
		this.name = 'IKInputError';
	}
}

/** Throws an IKInputError for input no solver should start from; returns the mask. */
export function check_input(chain: IKChain, input: IKInput): number {
	const { theta, rootRotation, rootPosition, targets, mask } = input;
	if (!(Number.isInteger(mask) && mask >= 0 && mask < 1 << EFFECTOR_COUNT)) {
		throw new IKInputError(
			`IK: pinned-effector mask must be an integer in [0, ${(1 << EFFECTOR_COUNT) - 1}], found ${mask}`,
		);
	}
	if (theta.length !== chain.dim)
		throw new IKInputError(`IK: theta must hold ${chain.dim} numbers, found ${theta.length}`);
	if (targets.length !== chain.rows)
		throw new IKInputError(`IK: targets must hold ${chain.rows} numbers, found ${targets.length}`);
	for (let i = 0; i < EFFECTOR_COUNT; i++) {
		if (!((mask >> i) & 1)) continue;
		for (let c = 0; c < 3; c++) {
			const v = targets[3 * i + c];
			if (!Number.isFinite(v)) {
				throw new IKInputError(
					`IK: the target of ${EFFECTOR_NAMES[i]} is not a finite position (${'xyz'[c]} = ${v}); drag it back into the scene`,
				);
			}
		}
	}
	for (let c = 0; c < 4; c++)
		if (!Number.isFinite(rootRotation[c]))
			throw new IKInputError(`IK: the root rotation is not finite (${rootRotation[c]})`);
	for (let c = 0; c < 3; c++)
		if (!Number.isFinite(rootPosition[c]))
			throw new IKInputError(`IK: the root position is not finite (${rootPosition[c]})`);
	const n = Math.hypot(rootRotation[0], rootRotation[1], rootRotation[2], rootRotation[3]);
	if (Math.abs(n - 1.0) > 1e-6) throw new IKInputError(`IK: the root rotation must be a unit quaternion (norm ${n})`);
	for (let k = 0; k < chain.dim; k++) {
		if (!Number.isFinite(theta[k]))
			throw new IKInputError(`IK: the start pose is not finite at theta[${k}] (${theta[k]})`);
	}
	return mask;
}

/**
 * Distances of pinned effectors to their targets: fills `residual` [15] with target −
 * position (0 for unpinned rows) and returns [max, sum of squares].
 */
export function residuals(
	positions: ArrayLike<number>,
	targets: ArrayLike<number>,
	mask: number,
	residual: Float64Array,
	out: Float64Array,
): Float64Array {
	let worst = 0.0,
		sum = 0.0;
	for (let i = 0; i < EFFECTOR_COUNT; i++) {
		const r = 3 * i;
		if (!((mask >> i) & 1)) {
			residual[r] = residual[r + 1] = residual[r + 2] = 0.0;
			continue;
		}
		const dx = targets[r] - positions[r],
			dy = targets[r + 1] - positions[r + 1],
			dz = targets[r + 2] - positions[r + 2];
		residual[r] = dx;
		residual[r + 1] = dy;
		residual[r + 2] = dz;
		const d2 = dx * dx + dy * dy + dz * dz;
		sum += d2;
		if (d2 > worst) worst = d2;
	}
	out[0] = Math.sqrt(worst);
	out[1] = sum;
	return out;
}

export function pinned_count(mask: number): number {
	let n = 0;
	for (let i = 0; i < EFFECTOR_COUNT; i++) n += (mask >> i) & 1;
	return n;
}

export function make_stats(
	solver: string,
	iterations: number,
	err: Float64Array,
	mask: number,
	tolerance: number,
	start: number,
): IKStats {
	const n = pinned_count(mask);
	return {
		solver,
		iterations,
		converged: err[0] < tolerance,
		targetErrorCm: err[0],
		rmsErrorCm: n > 0 ? Math.sqrt(err[1] / n) : 0.0,
		ms: performance.now() - start,
	};
}

/**
 * A whole pose vector [67] in and out: θ is solved, the root features pose[0:7] are copied
 * (the root transform itself is the caller's, since a pose vector's heading is relative).
 */
export function solve_pose(
	solver: IKSolver,
	pose: ArrayLike<number>,
	rootRotation: ArrayLike<number>,
	rootPosition: ArrayLike<number>,
	targets: ArrayLike<number>,
	mask: number,
	out: Float64Array,
	options?: IKOptions,
): IKStats {
	const d = solver.chain.dim,
		r = out.length - d;
	if (pose.length !== out.length || r < 0)
		throw new IKInputError(
			`IK: pose and out must be pose vectors of the same length, found ${pose.length} and ${out.length}`,
		);
	const theta = Float64Array.from({ length: d }, (_, k) => pose[r + k]);
	for (let k = 0; k < r; k++) out[k] = pose[k];
	const stats = solver.solve({ theta, rootRotation, rootPosition, targets, mask }, theta, options);
	out.set(theta, r);
	return stats;
}
