/**
 * Small dense linear algebra on typed arrays for the IK solvers: symmetric positive
 * definite systems by Cholesky, in place, nothing allocated.
 *
 * Matrices are row-major n × n blocks of a Float64Array: a[i * n + j].
 */

/**
 * In-place Cholesky factorisation A = L Lᵀ of the SPD matrix in a[0 : n*n]; the lower
 * triangle receives L (the upper triangle is left as it was). Returns false when a pivot
 * is not positive (A not positive definite to working precision), so callers can damp
 * more instead of dividing by zero.
 */
export function cholesky_factor(a: Float64Array, n: number): boolean {
	for (let j = 0; j < n; j++) {
		const rj = j * n;
		let d = a[rj + j];
		for (let k = 0; k < j; k++) d -= a[rj + k] * a[rj + k];
		if (!(d > 0)) return false; // also catches NaN
		const l = Math.sqrt(d);
		a[rj + j] = l;
		const inv = 1.0 / l;
		for (let i = j + 1; i < n; i++) {
			const ri = i * n;
			let s = a[ri + j];
			for (let k = 0; k < j; k++) s -= a[ri + k] * a[rj + k];
			a[ri + j] = s * inv;
		}
	}
	return true;
}

/** Solves L Lᵀ x = b with the factor from cholesky_factor; x may alias b. */
export function cholesky_solve(l: Float64Array, n: number, b: ArrayLike<number>, x: Float64Array): Float64Array {
	for (let i = 0; i < n; i++) {
		// L z = b
		const ri = i * n;
		let s = b[i];
		for (let k = 0; k < i; k++) s -= l[ri + k] * x[k];
		x[i] = s / l[ri + i];
	}
	for (let i = n - 1; i >= 0; i--) {
		// Lᵀ x = z
		let s = x[i];
		for (let k = i + 1; k < n; k++) s -= l[k * n + i] * x[k];
		x[i] = s / l[i * n + i];
	}
	return x;
}

/** log det A = 2 Σ log L_ii from a Cholesky factor. */
export function cholesky_logdet(l: Float64Array, n: number): number {
	let s = 0.0;
	for (let i = 0; i < n; i++) s += Math.log(l[i * n + i]);
	return 2.0 * s;
}

/** Solves L z = b (forward substitution only); z may alias b. With A = L Lᵀ, |z|² = bᵀA⁻¹b. */
export function cholesky_forward(l: Float64Array, n: number, b: ArrayLike<number>, z: Float64Array): Float64Array {
	for (let i = 0; i < n; i++) {
		const ri = i * n;
		let s = b[i];
		for (let k = 0; k < i; k++) s -= l[ri + k] * z[k];
		z[i] = s / l[ri + i];
	}
	return z;
}
