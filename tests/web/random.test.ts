/** The seeded generator the model fixtures' inputs come from, pinned against the Python side's numbers. */
import { describe, expect, it } from 'vitest';
import { normal, rng } from '../../web/src/math/random';
import { readJson } from './fixtures';

describe('the seeded generator (web/src/math/random.ts)', () => {
	it("mulberry32 uniforms and Box–Muller normals equal training's (tests/fixtures/random_golden.json)", () => {
		const golden = readJson('tests/fixtures/random_golden.json') as Record<
			'uniform' | 'normal',
			{ seed: number; values: number[] }
		>;
		expect(golden.uniform.values.length).toBeGreaterThan(0);
		expect(golden.normal.values.length).toBeGreaterThan(0);
		const uniform = rng(golden.uniform.seed),
			gaussian = rng(golden.normal.seed);
		for (const value of golden.uniform.values) expect(uniform()).toBe(value); // k / 2³²: exact in both languages
		for (const value of golden.normal.values) expect(Math.abs(normal(gaussian) - value)).toBeLessThan(1e-12);
	});

	it('uniforms lie in [0, 1); normals have mean 0 and variance 1', () => {
		const next = rng(7),
			n = 100_000;
		let sum = 0,
			squares = 0,
			outside = 0;
		for (let i = 0; i < n; i++) {
			const u = next();
			if (!(u >= 0 && u < 1)) outside++;
			const z = normal(next);
			sum += z;
			squares += z * z;
		}
		expect(outside).toBe(0);
		expect(Math.abs(sum / n)).toBeLessThan(0.02);
		expect(Math.abs(squares / n - 1)).toBeLessThan(0.02);
	});
});
