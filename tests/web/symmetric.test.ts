/** Small symmetric eigen-decomposition and pseudo-inverse solve (web/src/math/symmetric.ts). */
import { describe, expect, it } from 'vitest';
import { rng, normal } from '../../web/src/math/random';
import { symmetric_eigen, symmetric_pinv_solve } from '../../web/src/math/symmetric';

/** A [n·n] = B Bᵀ for a random B [n·rank]: symmetric, positive semi-definite of that rank. */
function gram(n: number, rank: number, seed: number): Float64Array {
	const next = rng(seed);
	const b = Float64Array.from({ length: n * rank }, () => normal(next));
	const a = new Float64Array(n * n);
	for (let i = 0; i < n; i++)
		for (let j = 0; j < n; j++) for (let r = 0; r < rank; r++) a[i * n + j] += b[i * rank + r] * b[j * rank + r];
	return a;
}

describe('symmetric matrices', () => {
	it.each([2, 3, 8])('eigen-decomposes a %i × %i matrix: A V = V Λ with V orthonormal', (n) => {
		const a = gram(n, n, n),
			work = a.slice(),
			values = new Float64Array(n),
			v = new Float64Array(n * n);
		symmetric_eigen(work, n, values, v);
		for (let i = 0; i < n; i++) {
			for (let col = 0; col < n; col++) {
				let av = 0,
					vtv = 0;
				for (let r = 0; r < n; r++) {
					av += a[i * n + r] * v[r * n + col];
					vtv += v[r * n + i] * v[r * n + col];
				}
				expect(Math.abs(av - values[col] * v[i * n + col])).toBeLessThan(1e-12 * (1 + Math.abs(values[col])));
				expect(Math.abs(vtv - (i === col ? 1 : 0))).toBeLessThan(1e-12);
			}
		}
	});

	it('solves a full-rank system exactly', () => {
		const a = gram(3, 3, 1),
			b = [0.3, -1.2, 2.0],
			x = new Float64Array(3);
		symmetric_pinv_solve(a.slice(), b, 3, x, new Float64Array(3), new Float64Array(9));
		for (let i = 0; i < 3; i++)
			expect(Math.abs(a[i * 3] * x[0] + a[i * 3 + 1] * x[1] + a[i * 3 + 2] * x[2] - b[i])).toBeLessThan(1e-10);
	});

	it('gives the minimum-norm solution of a singular system, as numpy.linalg.pinv does', () => {
		// A = u uᵀ with u = (1, 2): A⁺b = u (uᵀb) / |u|⁴, orthogonal to A's null space (2, −1)
		const a = Float64Array.from([1, 2, 2, 4]),
			b = [1, 1],
			x = new Float64Array(2);
		symmetric_pinv_solve(a, b, 2, x, new Float64Array(2), new Float64Array(4));
		expect(x[0]).toBeCloseTo(3 / 25, 14);
		expect(x[1]).toBeCloseTo(6 / 25, 14);
		const zero = new Float64Array(2);
		symmetric_pinv_solve(new Float64Array(4), b, 2, zero, new Float64Array(2), new Float64Array(4));
		expect(Array.from(zero)).toEqual([0, 0]);
	});
});
