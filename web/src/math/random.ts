/**
 * Seeded random numbers: a sample, a test failure or a benchmark input is reproducible from
 * its seed, which Math.random() cannot give. The same two functions generate the inputs of
 * the model fixtures on both sides (training writes tests/fixtures/models/*.json from them;
 * tests/fixtures/random_golden.json pins both languages to the same numbers).
 *
 *   const next = rng(11);
 *   next();          // uniform in [0, 1)
 *   normal(next);    // standard normal, from two uniforms
 */

/** mulberry32: uniform floats in [0, 1), 2³² per seed. */
export function rng(seed: number): () => number {
	let a = seed >>> 0;
	return () => {
		a = (a + 0x6d2b79f5) >>> 0;
		let t = a;
		t = Math.imul(t ^ (t >>> 15), t | 1);
		t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
		return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
	};
}

/** One standard normal value from two uniforms of `next` (Box–Muller, the cosine branch; 1 − u keeps the log finite). */
export function normal(next: () => number): number {
	const u1 = 1 - next(),
		u2 = next();
	return Math.sqrt(-2 * Math.log(u1)) * Math.cos(2 * Math.PI * u2);
}
