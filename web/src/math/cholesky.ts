/**
 * Dense Cholesky factorisation for small symmetric positive-definite matrices (row-major).
 * Pure functions: the CHMM scorer (model/chmm.ts) factors each state's covariance once.
 */

/** Lower-triangular L [n·n] with A = L Lᵀ for A [n·n]; throws when A is not positive definite. */
export function cholesky(a: ArrayLike<number>, n: number, offset = 0): Float64Array {
	const l = new Float64Array(n * n);
	for (let i = 0; i < n; i++) {
		for (let j = 0; j <= i; j++) {
			let sum = a[offset + i * n + j];
			for (let k = 0; k < j; k++) sum -= l[i * n + k] * l[j * n + k];
			if (i === j) {
				if (!(sum > 0)) throw new Error(`matrix is not positive definite (pivot ${i}: ${sum})`);
				l[i * n + i] = Math.sqrt(sum);
			} else {
				l[i * n + j] = sum / l[j * n + j];
			}
		}
	}
	return l;
}

/** L⁻¹ [n·n] of a lower-triangular L [n·n] (itself lower triangular), by forward substitution. */
export function lower_inverse(l: Float64Array, n: number): Float64Array {
	const inv = new Float64Array(n * n);
	for (let col = 0; col < n; col++) {
		for (let i = col; i < n; i++) {
			let sum = i === col ? 1 : 0;
			for (let k = col; k < i; k++) sum -= l[i * n + k] * inv[k * n + col];
			inv[i * n + col] = sum / l[i * n + i];
		}
	}
	return inv;
}

/** log|A| = 2 Σ log L_ii from the factor L [n·n]. */
export function cholesky_log_det(l: Float64Array, n: number): number {
	let sum = 0;
	for (let i = 0; i < n; i++) sum += Math.log(l[i * n + i]);
	return 2 * sum;
}
