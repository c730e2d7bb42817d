/**
 * The pose prior's mixture sums (prior.ts: αᵀk* in the GP prediction, Σ* = Σⱼ w̃ⱼ Σʲ and its
 * rows Σ*[L, :]) in WebAssembly SIMD (mix.wat). They are MGIK's per-frame cost: 1,599
 * multiply-adds per kept cluster for Σ*[L, :] with all five effectors pinned (~3 clusters
 * at M = 10, ~27 at M = 100) and M × (60 + M) for αᵀk*. A hand-unrolled JavaScript loop
 * ran them at about one multiply-add per nanosecond here; f64x2 lanes, without JavaScript's
 * typed-array checks, run them several times faster, bit for bit the same sums
 * (tests/web/mix_kernel.test.ts).
 *
 * Each GPPrior owns one kernel: its tables live in the kernel's memory (a bump allocator;
 * tables are cached for the prior's lifetime, never freed), the inputs are copied in and
 * the result copied out, so callers keep plain Float64Arrays. The bytes are embedded
 * (mix_wasm.ts), so instantiation is synchronous: under 1 kB, within every browser's limit
 * for compiling on the main thread. onnxruntime-web's own runtime needs WebAssembly SIMD
 * too, so no browser that runs the app lacks it.
 */
import { MIX_WASM_BASE64 } from './mix_wasm';

const PAGE = 65536;
let compiled: WebAssembly.Module | null = null;

function mix_module(): WebAssembly.Module {
	if (compiled) return compiled;
	const bytes = Uint8Array.from(atob(MIX_WASM_BASE64), (c) => c.charCodeAt(0));
	if (!WebAssembly.validate(bytes))
		throw new Error(
			'this browser cannot run WebAssembly SIMD, which the IK pose prior needs (Chrome 91, Firefox 89, Safari 16.4 or later)',
		);
	compiled = new WebAssembly.Module(bytes);
	return compiled;
}

type MixExport = (
	weights: number,
	active: number,
	count: number,
	tables: number,
	size: number,
	segments: number,
	width: number,
	out: number,
) => void;

/** Entries of a `segments`-row upper trapezoid of `width` columns (mix's table row length). */
export function trapezoid_size(segments: number, width: number): number {
	return segments * width - (segments * (segments - 1)) / 2;
}

export class MixKernel {
	private readonly memory: WebAssembly.Memory;
	private readonly run: MixExport;
	private top = 0; // bytes in use
	private doubles: Float64Array;
	private ints: Int32Array;
	private readonly weightsAt: number; // [rows] f64
	private readonly activeAt: number; // [rows] i32
	private readonly outAt: number; // [outSize] f64
	private readonly rows: number;
	private readonly outSize: number;

	/** A kernel for tables of `rows` rows (M) and results of at most `outSize` entries. */
	constructor(rows: number, outSize: number) {
		const instance = new WebAssembly.Instance(mix_module(), {});
		this.memory = instance.exports.memory as WebAssembly.Memory;
		this.run = instance.exports.mix as MixExport;
		this.doubles = new Float64Array(this.memory.buffer);
		this.ints = new Int32Array(this.memory.buffer);
		this.rows = rows;
		this.outSize = outSize;
		this.weightsAt = this.alloc(rows);
		this.activeAt = this.alloc(Math.ceil(rows / 2)); // rows i32 indices, two to a double
		this.outAt = this.alloc(outSize);
	}

	/** Reserves `count` doubles (16-byte aligned); returns their index in f64(). */
	alloc(count: number): number {
		const at = this.top;
		this.top += Math.ceil((8 * count) / 16) * 16;
		const pages = Math.ceil(this.top / PAGE) - this.memory.buffer.byteLength / PAGE;
		if (pages > 0) this.memory.grow(pages);
		return at / 8;
	}

	/** The memory as doubles; a fresh view after the memory grew (an old one is detached). */
	f64(): Float64Array {
		if (this.doubles.buffer !== this.memory.buffer) {
			this.doubles = new Float64Array(this.memory.buffer);
			this.ints = new Int32Array(this.memory.buffer);
		}
		return this.doubles;
	}

	/** Copies `values` into newly reserved memory; returns their index in f64(). */
	store(values: ArrayLike<number>): number {
		const at = this.alloc(values.length);
		this.f64().set(values, at);
		return at;
	}

	/**
	 * out[r · (width + 1) + c] = Σⱼ weights[j] tables[j][q] over the rows j with a nonzero
	 * weight, in ascending j, for segment r < segments and c < width − r, q counting the
	 * entries segment after segment (the upper trapezoid, mix.wat); tables
	 * at index `tablesAt` of f64(), row j at tablesAt + j · trapezoid_size(segments, width).
	 * The `segments` × `width` block of out is written; entries left of the trapezoid hold
	 * whatever was left there (callers mirror them). Allocation-free.
	 */
	mix(weights: ArrayLike<number>, tablesAt: number, segments: number, width: number, out: Float64Array): void {
		const rows = this.rows,
			f64 = this.f64(),
			ints = this.ints,
			w = this.weightsAt,
			a = 2 * this.activeAt;
		if (segments * width > this.outSize) throw new Error(`mix: ${segments} × ${width} exceeds ${this.outSize} entries`);
		let count = 0;
		for (let j = 0; j < rows; j++) {
			const v = weights[j];
			f64[w + j] = v;
			if (v !== 0.0) ints[a + count++] = j;
		}
		this.run(8 * w, 4 * a, count, 8 * tablesAt, trapezoid_size(segments, width), segments, width, 8 * this.outAt);
		out.set(f64.subarray(this.outAt, this.outAt + segments * width));
	}
}
