/**
 * Small symmetric matrices (row-major): eigen-decomposition by cyclic Jacobi rotations and the
 * pseudo-inverse solve built on it. Pure functions on caller buffers. The CHMM θ fit
 * (model/chmm.ts) needs the pseudo-inverse because training's eq. 4.7 uses one
 * (training/chmm/em.py `theta_step`: numpy.linalg.pinv(…, hermitian=True)): a clip that stays
 * in states whose Wⱼ saw a single style has a singular Σγ WⱼᵀΣⱼ⁻¹Wⱼ, and only the
 * minimum-norm solution is the same in both languages.
 */

/** numpy.linalg.pinv's default cutoff: eigenvalues with |λ| ≤ PINV_RCOND · max|λ| count as 0. */
export const PINV_RCOND = 1e-15;
const SWEEPS = 64; // Jacobi converges quadratically: a 3 × 3 needs ~5 sweeps, an 8 × 8 ~10

/**
 * Eigenvalues `values` [n] and eigenvectors (columns of `vectors` [n·n]) of the symmetric
 * `a` [n·n], which is overwritten (its diagonal ends as the eigenvalues).
 */
export function symmetric_eigen(a: Float64Array, n: number, values: Float64Array, vectors: Float64Array): void {
	vectors.fill(0, 0, n * n);
	for (let i = 0; i < n; i++) vectors[i * n + i] = 1;
	for (let sweep = 0; sweep < SWEEPS; sweep++) {
		let off = 0,
			scale = 0;
		for (let p = 0; p < n; p++) {
			scale += a[p * n + p] * a[p * n + p];
			for (let q = p + 1; q < n; q++) off += a[p * n + q] * a[p * n + q];
		}
		if (off <= 1e-36 * scale || off === 0) break;
		for (let p = 0; p < n; p++) {
			for (let q = p + 1; q < n; q++) {
				const apq = a[p * n + q];
				if (apq === 0) continue;
				// The rotation that zeroes a_pq (Golub & Van Loan, alg. 8.4.1), the smaller angle.
				const tau = (a[q * n + q] - a[p * n + p]) / (2 * apq);
				const t = Math.sign(tau || 1) / (Math.abs(tau) + Math.sqrt(1 + tau * tau));
				const c = 1 / Math.sqrt(1 + t * t),
					s = t * c;
				for (let k = 0; k < n; k++) {
					const akp = a[k * n + p],
						akq = a[k * n + q];
					a[k * n + p] = c * akp - s * akq;
					a[k * n + q] = s * akp + c * akq;
				}
				for (let k = 0; k < n; k++) {
					const apk = a[p * n + k],
						aqk = a[q * n + k];
					a[p * n + k] = c * apk - s * aqk;
					a[q * n + k] = s * apk + c * aqk;
				}
				for (let k = 0; k < n; k++) {
					const vkp = vectors[k * n + p],
						vkq = vectors[k * n + q];
					vectors[k * n + p] = c * vkp - s * vkq;
					vectors[k * n + q] = s * vkp + c * vkq;
				}
			}
		}
	}
	for (let i = 0; i < n; i++) values[i] = a[i * n + i];
}

/**
 * out [n] = A⁺b for the symmetric A [n·n] (overwritten): the minimum-norm least-squares
 * solution, eigenvalues with |λ| ≤ PINV_RCOND · max|λ| dropped as numpy does. `values` [n]
 * and `vectors` [n·n] are scratch.
 */
export function symmetric_pinv_solve(
	a: Float64Array,
	b: ArrayLike<number>,
	n: number,
	out: Float64Array,
	values: Float64Array,
	vectors: Float64Array,
): Float64Array {
	symmetric_eigen(a, n, values, vectors);
	let largest = 0;
	for (let i = 0; i < n; i++) largest = Math.max(largest, Math.abs(values[i]));
	const cutoff = PINV_RCOND * largest;
	out.fill(0, 0, n);
	for (let i = 0; i < n; i++) {
		if (!(Math.abs(values[i]) > cutoff)) continue;
		let projection = 0;
		for (let r = 0; r < n; r++) projection += vectors[r * n + i] * b[r];
		projection /= values[i];
		for (let r = 0; r < n; r++) out[r] += projection * vectors[r * n + i];
	}
	return out;
}
