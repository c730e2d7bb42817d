/**
 * The pose prior's WebAssembly mixture kernel (web/src/ik/mix_kernel.ts, mix.wat): the
 * committed bytes are mix.wat's, and every entry equals a plain scalar loop's sum over the
 * active rows in ascending order, exactly, for the shapes prior.ts uses and odd ones.
 */
import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { MixKernel, trapezoid_size } from '../../web/src/ik/mix_kernel';
import { mix_wasm_source } from '../../scripts/build_wasm.mjs';

/** The scalar reference: out[r · (width + 1) + c] = Σ_j w_j T_j[q], j ascending over w_j ≠ 0. */
function reference(weights: Float64Array, tables: Float64Array, segments: number, width: number): Float64Array {
	const size = trapezoid_size(segments, width),
		out = new Float64Array(segments * width).fill(Number.NaN);
	for (let r = 0, q = 0; r < segments; r++) {
		for (let c = 0; c < width - r; c++, q++) {
			let acc = 0.0,
				any = false;
			for (let j = 0; j < weights.length; j++) {
				if (weights[j] === 0.0) continue;
				const term = weights[j] * tables[j * size + q];
				acc = any ? acc + term : term;
				any = true;
			}
			out[r * (width + 1) + c] = acc;
		}
	}
	return out;
}

function random(seed: number): () => number {
	let s = seed >>> 0;
	return () => {
		s = (Math.imul(s, 1664525) + 1013904223) >>> 0;
		return s / 2 ** 32;
	};
}

describe('mix kernel', () => {
	it('is the assembly of mix.wat', async () => {
		const committed = readFileSync(new URL('../../web/src/ik/mix_wasm.ts', import.meta.url), 'utf8');
		expect(committed).toBe(await mix_wasm_source());
	});

	// Σ*[L, :] at all five effectors pinned and for one hand, the whole Σ*, αᵀk* at M = 10 and 100, odd widths
	const shapes: [number, number, number][] = [
		[39, 60, 10],
		[15, 60, 100],
		[60, 60, 10],
		[1, 70, 10],
		[1, 160, 100],
		[7, 13, 9],
		[1, 1, 3],
	];
	for (const [segments, width, rows] of shapes) {
		it(`sums ${segments} × ${width} over ${rows} rows exactly as a scalar loop, for 0 to ${rows} active rows`, () => {
			const next = random(segments * 1000 + width * 10 + rows),
				size = trapezoid_size(segments, width);
			const kernel = new MixKernel(rows, segments * width);
			const tables = Float64Array.from(
				{ length: rows * size },
				() => (next() - 0.5) * 10 ** Math.floor(next() * 6 - 3),
			);
			const at = kernel.store(tables);
			const out = new Float64Array(segments * width);
			for (let active = 0; active <= rows; active++) {
				const weights = new Float64Array(rows);
				const order = Array.from({ length: rows }, (_, j) => j).sort(() => next() - 0.5);
				for (const j of order.slice(0, active)) weights[j] = next();
				kernel.mix(weights, at, segments, width, out);
				const want = reference(weights, tables, segments, width);
				if (active === 0) want.fill(0.0); // no active row: every entry of the trapezoid is 0
				for (let r = 0; r < segments; r++) {
					for (let c = 0; c < width - r; c++) {
						const o = r * (width + 1) + c;
						if (out[o] !== want[o])
							throw new Error(`${active} active: entry (${r}, ${r + c}) is ${out[o]}, want ${want[o]}`);
					}
				}
			}
		});
	}

	it('keeps its tables and results right when its memory grows after they were stored', () => {
		const kernel = new MixKernel(4, 60);
		const tables = Float64Array.from({ length: 4 * 60 }, (_, i) => i + 0.5);
		const at = kernel.store(tables);
		kernel.alloc(3 * 65536); // grows the memory: views taken before are detached
		const weights = Float64Array.of(0.25, 0.0, 0.5, 0.25),
			out = new Float64Array(60);
		kernel.mix(weights, at, 1, 60, out);
		expect(Array.from(out)).toEqual(Array.from(reference(weights, tables, 1, 60)));
	});

	it('refuses a result larger than the kernel was made for', () => {
		const kernel = new MixKernel(2, 60);
		expect(() => kernel.mix(new Float64Array(2), kernel.alloc(2 * 120), 1, 120, new Float64Array(120))).toThrow(
			/exceeds 60 entries/,
		);
	});
});
