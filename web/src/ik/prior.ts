/**
 * The learned pose prior's online part (thesis §5.3.2, eq. 5.9), reading the tables that
 * `python -m training ikprior` exports to public/ik/gp-<M>.{json,bin}; training/ik/prior.py's
 * `predict` is the reference, checked by tests/fixtures/ik_gp_golden.json.
 *
 * For effector targets e* in the Hips frame and the pinned subset S (mask bit i ⇔ effector i):
 *
 *   k*_j = amplitude_S² exp(−|e*_S − eʲ_S|² / (2 length_S²))                  [M]
 *   α_S  = (K_S + noise_S² I)⁻¹ [M | I]                                       [M × (60 + M)]
 *   μ*   = α_S[:, :60]ᵀ k*        = k*ᵀ (K + σ²I)⁻¹ M, eq. 5.9 exactly
 *   w    = α_S[:, 60:]ᵀ k*        the smoother weights eq. 5.9 applies to the Σʲ
 *   w̃    = clip(w, 0) normalised, entries < 3 % of the largest dropped, renormalised
 *   Σ*   = Σⱼ w̃ⱼ Σʲ               a convex combination of SPD matrices (each ⪰ 1e-4 I): SPD
 *
 * α for all five effectors ships precomputed; another subset's α is rebuilt here (an
 * M × M Cholesky, ~2 ms at M = 100) the first time that subset is pinned, then cached.
 */
import { JsonObject } from '../fields';
import { fetch_verified, read_file_ref } from '../io/fetch_verified';
import { EFFECTOR_NAMES } from '../skeleton/skeleton';
import { EFFECTOR_COUNT, FULL_MASK, TARGET_DIM } from './chain';
import { cholesky_factor, cholesky_forward, cholesky_logdet, cholesky_solve } from './linalg';
import { MixKernel, trapezoid_size } from './mix_kernel';

export const PRIOR_FORMAT = 'motion-lab-ik-prior';
export const PRIOR_VERSION = 1;
export const WEIGHT_FLOOR = 0.03; // relative to the largest weight (training/ik/prior.py says why)
const MASKS = 1 << EFFECTOR_COUNT;
const LOG_2PI = Math.log(2.0 * Math.PI);

export interface PriorTables {
	id: string;
	clusters: number; // M
	dim: number; // 60
	counts: Float64Array; // [M]
	centroidEffectors: Float64Array; // [M * 15] eʲ, cm, Hips frame
	means: Float64Array; // [M * 60]
	covariancesPacked: Float32Array; // [M * 1830] upper triangles, row by row
	hyper: Float64Array; // [32 * 3] (length, amplitude, noise) per mask
	alphaFull: Float64Array; // [M * (60 + M)]
	weightFloor: number;
}

const TABLES: Record<string, { dtype: 'float32' | 'float64'; shape: (m: number, d: number) => number[] }> = {
	counts: { dtype: 'float64', shape: (m) => [m] },
	centroid_effectors: { dtype: 'float64', shape: (m) => [m, 3 * EFFECTOR_COUNT] },
	means: { dtype: 'float64', shape: (m, d) => [m, d] },
	covariances_packed: { dtype: 'float32', shape: (m, d) => [m, (d * (d + 1)) / 2] },
	hyper: { dtype: 'float64', shape: () => [MASKS, 3] },
	alpha_full: { dtype: 'float64', shape: (m, d) => [m, d + m] },
};

/** Validates a prior's header and slices its tables out of the .bin; errors name the field. */
export function read_ik_prior(header: unknown, bin: ArrayBuffer, file: string): PriorTables {
	const doc = new JsonObject(header, file);
	doc.literal('format', PRIOR_FORMAT);
	doc.literal('version', PRIOR_VERSION);
	doc.literal('byte_order', 'little');
	const clusters = doc.number('clusters');
	if (!(Number.isInteger(clusters) && clusters > 0))
		throw doc.error('clusters', `must be a positive integer, found ${clusters}`);
	const dim = doc.literal('dim', 60);
	const effectors = doc.strings('effectors');
	if (effectors.join() !== EFFECTOR_NAMES.join())
		throw doc.error('effectors', `must be ${JSON.stringify(EFFECTOR_NAMES)}`);
	if (doc.number('bytes') !== bin.byteLength)
		throw doc.error('bytes', `says ${doc.number('bytes')} but the table file holds ${bin.byteLength}`);
	const views: Record<string, Float64Array | Float32Array> = {};
	const tables = doc.objects('tables');
	for (const [name, spec] of Object.entries(TABLES)) {
		const t = tables.find((x) => x.string('name') === name);
		if (!t) throw doc.error('tables', `has no table "${name}"`);
		t.literal('dtype', spec.dtype);
		const shape = t.numbers('shape'),
			want = spec.shape(clusters, dim);
		if (shape.join() !== want.join()) throw t.error('shape', `must be [${want}], found [${shape.join(', ')}]`);
		const count = want.reduce((a, b) => a * b, 1),
			offset = t.number('offset');
		const width = spec.dtype === 'float32' ? 4 : 8;
		if (!(offset >= 0 && offset % width === 0 && offset + count * width <= bin.byteLength)) {
			throw t.error('offset', `${offset} does not fit ${count} ${spec.dtype} values in ${bin.byteLength} bytes`);
		}
		// The file is little-endian, as every platform the app runs on is; slice copies so
		// the tables own aligned buffers.
		views[name] =
			spec.dtype === 'float32'
				? new Float32Array(bin.slice(offset, offset + count * 4))
				: new Float64Array(bin.slice(offset, offset + count * 8));
		for (let i = 0; i < count; i++) {
			if (!Number.isFinite(views[name][i])) throw t.error('name', `table "${name}" holds a non-finite value at ${i}`);
		}
	}
	return {
		id: doc.string('id'),
		clusters,
		dim,
		counts: views.counts as Float64Array,
		centroidEffectors: views.centroid_effectors as Float64Array,
		means: views.means as Float64Array,
		covariancesPacked: views.covariances_packed as Float32Array,
		hyper: views.hyper as Float64Array,
		alphaFull: views.alpha_full as Float64Array,
		weightFloor: doc.has('weight_floor') ? doc.number('weight_floor') : WEIGHT_FLOOR,
	};
}

/** Loads one manifest `ik_priors` entry: header + tables, each checked against its sha256. */
export async function load_ik_prior(entry: JsonObject, manifestUrl: URL): Promise<PriorTables> {
	const files = entry.objects('files').map((f) => read_file_ref(f, manifestUrl));
	const headerRef = files.find((f) => f.url.pathname.endsWith('.json'));
	if (!headerRef) throw entry.error('files', 'names no .json header');
	const header = JSON.parse(new TextDecoder().decode(await fetch_verified(headerRef)));
	const binRef = files.find((f) => f.url.pathname.endsWith(`/${(header as { file?: string }).file}`));
	if (!binRef) throw entry.error('files', `names no table file ${(header as { file?: string }).file}`);
	return read_ik_prior(header, await fetch_verified(binRef), headerRef.url.pathname);
}

/**
 * The cluster covariances restricted to the entries that involve a coordinate set L, for
 * GPPrior.covariance_rows. With the coordinates permuted to L first (perm), each cluster
 * keeps rows 0..l-1 of the permuted matrix's upper triangle, row after row:
 * 60 l − l(l − 1)/2 entries (1,599 of 1,830 with all five effectors pinned, 795 for one hand).
 */
export interface CovarianceRows {
	perm: Int32Array; // [60] the coordinates of L in their order, then the others in ascending order
	l: number; // |L|
	tablesAt: number; // where in the prior's MixKernel memory its tables lie: [M * (60 l − l(l − 1)/2)], the file's float32 values widened (exactly)
}

/** GP prediction and Gaussian arithmetic on one prior; scratch is allocated here, once. */
export class GPPrior {
	readonly tables: PriorTables;
	readonly clusters: number;
	readonly dim: number;
	private readonly kernel: MixKernel; // the mixture sums, and the tables they read (mix_kernel.ts)
	private readonly alphas: number[] = new Array(MASKS).fill(-1); // where α of each pinned subset lies in the kernel's memory, −1 until built
	private readonly packedAt: number; // tables.covariancesPacked widened to doubles, in the kernel's memory
	private readonly layouts = new Map<string, CovarianceRows>(); // covariance_layout's, by the order of L
	private readonly rowStart: Int32Array; // packed index of (i, i)
	private readonly k: Float64Array;
	private readonly raw: Float64Array; // [60 + M] αᵀ k*: μ*, then the smoother weights
	private readonly chol: Float64Array;
	private readonly z: Float64Array;

	constructor(tables: PriorTables) {
		this.tables = tables;
		this.clusters = tables.clusters;
		this.dim = tables.dim;
		const n = this.dim;
		this.kernel = new MixKernel(this.clusters, Math.max(n * n, n + this.clusters));
		this.alphas[FULL_MASK] = this.kernel.store(tables.alphaFull);
		this.packedAt = this.kernel.store(tables.covariancesPacked);
		this.rowStart = new Int32Array(n).map((_, i) => i * n - (i * (i - 1)) / 2);
		this.k = new Float64Array(this.clusters);
		this.raw = new Float64Array(this.dim + this.clusters);
		this.chol = new Float64Array(n * n);
		this.z = new Float64Array(n);
	}

	/** (K_S + σ_S² I)⁻¹ [M | I] for the pinned subset `mask`: where it lies in the kernel's memory (built on first use). */
	private alpha(mask: number): number {
		const cached = this.alphas[mask];
		if (cached >= 0) return cached;
		const { clusters: m, dim } = this;
		const { centroidEffectors: e, hyper, means } = this.tables;
		const length = hyper[3 * mask],
			amplitude = hyper[3 * mask + 1],
			noise = hyper[3 * mask + 2];
		const kk = new Float64Array(m * m);
		for (let a = 0; a < m; a++) {
			for (let b = 0; b <= a; b++) {
				let d2 = 0.0;
				for (let i = 0; i < EFFECTOR_COUNT; i++) {
					if (!((mask >> i) & 1)) continue;
					for (let c = 0; c < 3; c++) {
						const d = e[TARGET_DIM * a + 3 * i + c] - e[TARGET_DIM * b + 3 * i + c];
						d2 += d * d;
					}
				}
				const v = amplitude * amplitude * Math.exp((-0.5 * d2) / (length * length));
				kk[a * m + b] = kk[b * m + a] = v;
			}
			kk[a * m + a] += noise * noise;
		}
		if (!cholesky_factor(kk, m))
			throw new Error(`${this.tables.id}: the GP kernel matrix for mask ${mask} is not positive definite`);
		const width = dim + m,
			alpha = new Float64Array(m * width),
			column = new Float64Array(m);
		for (let c = 0; c < width; c++) {
			for (let j = 0; j < m; j++) column[j] = c < dim ? means[j * dim + c] : j === c - dim ? 1.0 : 0.0;
			cholesky_solve(kk, m, column, column);
			for (let j = 0; j < m; j++) alpha[j * width + c] = column[j];
		}
		this.alphas[mask] = this.kernel.store(alpha);
		return this.alphas[mask];
	}

	/**
	 * μ* [60] and the mixture weights w̃ [M] for effector targets [15] in the Hips frame
	 * (rows of unpinned effectors are not read). Allocation-free once alpha(mask) exists.
	 */
	predict(target: ArrayLike<number>, mask: number, mean: Float64Array, weights: Float64Array): void {
		const { clusters: m, dim, k, raw } = this;
		const { centroidEffectors: e, hyper, counts, weightFloor } = this.tables;
		const alphaAt = this.alpha(mask);
		const length = hyper[3 * mask],
			amplitude = hyper[3 * mask + 1];
		const scale = -0.5 / (length * length),
			amp2 = amplitude * amplitude;
		for (let j = 0; j < m; j++) {
			let d2 = 0.0;
			for (let i = 0; i < EFFECTOR_COUNT; i++) {
				if (!((mask >> i) & 1)) continue;
				for (let c = 0; c < 3; c++) {
					const d = e[TARGET_DIM * j + 3 * i + c] - target[3 * i + c];
					d2 += d * d;
				}
			}
			k[j] = amp2 * Math.exp(scale * d2);
		}
		// [μ* | w] = αᵀ k*: the rows of α weighted by k* and summed (α read contiguously); w_j = raw[60 + j]
		this.kernel.mix(k, alphaAt, 1, dim + m, raw);
		for (let a = 0; a < dim; a++) mean[a] = raw[a];
		let total = 0.0;
		// biome-ignore lint/complexity/useMathMinMax: NaN > 0 is false, so a NaN weight counts as 0 here; Math.max would carry the NaN into total
		for (let j = 0; j < m; j++) total += raw[dim + j] > 0.0 ? raw[dim + j] : 0.0;
		const fallback = !(total > 0.0); // k* underflowed: far from every centroid
		if (fallback) {
			total = 0.0;
			for (let j = 0; j < m; j++) total += counts[j];
		}
		let largest = 0.0;
		for (let j = 0; j < m; j++) {
			// biome-ignore lint/complexity/useMathMinMax: as for total above, a NaN weight is 0, not NaN
			weights[j] = (fallback ? counts[j] : raw[dim + j] > 0.0 ? raw[dim + j] : 0.0) / total;
			if (weights[j] > largest) largest = weights[j];
		}
		let kept = 0.0;
		const floor = weightFloor * largest;
		for (let j = 0; j < m; j++) {
			if (weights[j] < floor) weights[j] = 0.0;
			kept += weights[j];
		}
		for (let j = 0; j < m; j++) weights[j] /= kept;
	}

	/**
	 * Σ* = Σⱼ w̃ⱼ Σʲ into out [60 * 60] (row-major, symmetric): the mixture over the packed
	 * upper triangles (1,830 multiply-adds per cluster with a nonzero weight), unpacked once.
	 */
	covariance(weights: ArrayLike<number>, out: Float64Array): Float64Array {
		const n = this.dim;
		this.kernel.mix(weights, this.packedAt, n, n, out);
		for (let r = 1; r < n; r++) for (let c = 0; c < r; c++) out[r * n + c] = out[c * n + r];
		return out;
	}

	/**
	 * Rows L of Σ* = Σⱼ w̃ⱼ Σʲ, permuted, into out [l * 60]: out[r * 60 + s] = Σ*[perm[r], perm[s]].
	 * All MGIK needs, since only the coordinates that move a pinned effector have Jacobian
	 * columns (JΣ*Jᵀ reads Σ*[L, L], the step Σ*Jᵀy reads Σ*[:, L] = Σ*[L, :]ᵀ). The mixture
	 * runs over the layout's tables, the entries that involve L once each; its rows are
	 * copied into place and the lower triangle of the L × L block mirrored. Equal to
	 * covariance()'s entries bit for bit.
	 */
	covariance_rows(weights: ArrayLike<number>, layout: CovarianceRows, out: Float64Array): Float64Array {
		const n = this.dim,
			{ l } = layout;
		this.kernel.mix(weights, layout.tablesAt, l, n, out);
		for (let r = 1; r < l; r++) for (let c = 0; c < r; c++) out[r * n + c] = out[c * n + r];
		return out;
	}

	/**
	 * The tables covariance_rows needs for the coordinate set `order` (L, its rows in that
	 * order), built once per order: they live in the kernel's memory, which never shrinks, and
	 * every solver on this prior (a fresh one each time IK mode opens) shares them.
	 */
	covariance_layout(order: Int32Array): CovarianceRows {
		const key = order.join(),
			cached = this.layouts.get(key);
		if (cached) return cached;
		const { clusters: m, dim: n, rowStart, kernel } = this;
		const l = order.length,
			full = trapezoid_size(n, n);
		const perm = new Int32Array(n),
			inL = new Uint8Array(n);
		order.forEach((c, r) => {
			perm[r] = c;
			inL[c] = 1;
		});
		for (let c = 0, r = l; c < n; c++) if (!inL[c]) perm[r++] = c;
		const size = trapezoid_size(l, n),
			source = new Int32Array(size);
		for (let r = 0, p = 0; r < l; r++) {
			for (let c = r; c < n; c++) {
				const a = Math.min(perm[r], perm[c]),
					b = Math.max(perm[r], perm[c]);
				source[p++] = rowStart[a] + b - a;
			}
		}
		const tablesAt = kernel.alloc(m * size),
			memory = kernel.f64(),
			packed = this.packedAt;
		for (let j = 0; j < m; j++)
			for (let p = 0; p < size; p++) memory[tablesAt + j * size + p] = memory[packed + j * full + source[p]];
		const layout = { perm, l, tablesAt };
		this.layouts.set(key, layout);
		return layout;
	}

	/** log N(θ | μ*, Σ*) for a covariance from `covariance` (one 60 × 60 Cholesky). */
	log_density(theta: ArrayLike<number>, mean: ArrayLike<number>, cov: Float64Array): number {
		const { dim: n, chol, z } = this;
		chol.set(cov.subarray(0, n * n));
		if (!cholesky_factor(chol, n)) return -Infinity;
		for (let a = 0; a < n; a++) z[a] = theta[a] - mean[a];
		cholesky_forward(chol, n, z, z);
		let q = 0.0;
		for (let a = 0; a < n; a++) q += z[a] * z[a];
		return -0.5 * q - 0.5 * cholesky_logdet(chol, n) - 0.5 * n * LOG_2PI;
	}
}
