/**
 * A model's latent atlas (training/export/onnx.py write_atlas): `<id>.atlas.json`, a header
 * with clip labels, code statistics, a PCA basis and the Gaussian fitted to training
 * codes, and `<id>.atlas.bin`, the codes themselves as little-endian float16:
 *
 *   {
 *     "format": "motion-lab-atlas", "version": 1, "model": "asae-delta",
 *     "code_layout": {"content": [0, 50], "style_code": [50, 52]},   // style_code: DASAE only
 *     "code_dim": 52, "window": 51,
 *     "binary": {"file": "….atlas.bin", "sha256": "…", "dtype": "float16", "byte_order": "little",
 *                "blocks": [{"name": "central", "rows": N}, {"name": "strided", "rows": M}]},
 *     "clips": [{"name", "content", "style", "split"}, …],        // N clips (train + val)
 *     "central_offsets": [N], "strided_clip": [M], "strided_offset": [M],
 *     "stats": {"mean", "std", "min", "max"},                       // [code_dim] each, over central codes
 *     "pca": {"mean": [Z], "components": [P][Z], "variance": [P], "explained": [P]},   // content codes
 *     "code_gaussian": {"mean": [Z], "cholesky": [Z][Z]}            // SAE's prior (thesis §8.1.2)
 *   }
 *
 * Codes are rows of code_dim numbers: content code first (Z = latent_dim), then the DASAE
 * style code (k). The central block holds one code per clip (its central window), the
 * strided block a code every 15 frames (for scatter plots).
 */
import { JsonObject } from '../fields';
import { type FileRef, fetch_verified, read_file_ref } from '../io/fetch_verified';

export const ATLAS_FORMAT = 'motion-lab-atlas';
export const ATLAS_VERSION = 1;

export interface AtlasClip {
	name: string;
	content: string;
	style: string;
}

export interface Atlas {
	model: string;
	codeDim: number; // Z + k
	contentDim: number; // Z
	styleCodeDim: number; // k (0 unless DASAE)
	window: number;
	clips: AtlasClip[];
	central: Float32Array; // [N * codeDim], row i = clip i
	strided: Float32Array; // [M * codeDim]
	stridedClip: Int32Array; // [M] clip of each strided row
	stats: { mean: Float64Array; std: Float64Array; min: Float64Array; max: Float64Array }; // [codeDim]
	pca: { mean: Float64Array; components: Float64Array; variance: Float64Array; explained: Float64Array; count: number };
	codeGaussian: { mean: Float64Array; cholesky: Float64Array }; // [Z], [Z * Z] lower triangular
}

/** What the binary must hold, read from the header. */
export interface AtlasHeader extends Omit<Atlas, 'central' | 'strided'> {
	binary: FileRef;
	rows: { central: number; strided: number };
}

const HALF_TABLE = (() => {
	const table = new Float32Array(65536);
	for (let h = 0; h < 65536; h++) {
		const sign = h & 0x8000 ? -1 : 1,
			exponent = (h >> 10) & 0x1f,
			fraction = h & 0x3ff;
		if (exponent === 0) table[h] = sign * 2 ** -14 * (fraction / 1024);
		else if (exponent === 31) table[h] = fraction === 0 ? sign * Infinity : NaN;
		else table[h] = sign * 2 ** (exponent - 15) * (1 + fraction / 1024);
	}
	return table;
})();

/** Little-endian IEEE float16 values → float32. */
export function float16_to_float32(
	bytes: ArrayBuffer,
	offset = 0,
	count = (bytes.byteLength - offset) / 2,
): Float32Array {
	const view = new DataView(bytes, offset, count * 2);
	const out = new Float32Array(count);
	for (let i = 0; i < count; i++) out[i] = HALF_TABLE[view.getUint16(2 * i, true)];
	return out;
}

function range(doc: JsonObject, key: string): [number, number] {
	const [a, b] = doc.numbers(key, 2);
	if (!(Number.isInteger(a) && Number.isInteger(b) && b > a && a >= 0))
		throw doc.error(key, `must be [start, end) indices, found [${a}, ${b}]`);
	return [a, b];
}

/**
 * Validates an atlas header for the model `expect` (its id, latent_dim and style_code_dim
 * from the manifest); errors name the file and the field.
 */
export function read_atlas_header(
	data: unknown,
	url: URL,
	expect: { id: string; latentDim: number; styleCodeDim: number },
): AtlasHeader {
	const file = url.pathname;
	const doc = new JsonObject(data, file);
	doc.literal('format', ATLAS_FORMAT);
	doc.literal('version', ATLAS_VERSION);
	doc.literal('model', expect.id);
	const layout = doc.object('code_layout');
	const [c0, c1] = range(layout, 'content');
	if (c0 !== 0 || c1 !== expect.latentDim)
		throw layout.error('content', `must be [0, ${expect.latentDim}] (the manifest's latent_dim), found [${c0}, ${c1}]`);
	const codeDim = doc.number('code_dim');
	if (expect.styleCodeDim > 0) {
		const [s0, s1] = range(layout, 'style_code');
		if (s0 !== c1 || s1 - s0 !== expect.styleCodeDim) {
			throw layout.error(
				'style_code',
				`must be [${c1}, ${c1 + expect.styleCodeDim}] (the manifest's style_code_dim), found [${s0}, ${s1}]`,
			);
		}
	}
	if (codeDim !== c1 + expect.styleCodeDim)
		throw doc.error('code_dim', `must be ${c1 + expect.styleCodeDim}, found ${codeDim}`);
	const window = doc.number('window');

	const binary = doc.object('binary');
	binary.literal('dtype', 'float16');
	binary.literal('byte_order', 'little');
	const blocks = binary.objects('blocks');
	const rows: Record<string, number> = {};
	for (const block of blocks) {
		const rowCount = block.number('rows');
		if (!Number.isInteger(rowCount) || rowCount < 0) throw block.error('rows', `must be a count, found ${rowCount}`);
		rows[block.string('name')] = rowCount;
	}
	if (blocks.length !== 2 || blocks[0].string('name') !== 'central' || blocks[1].string('name') !== 'strided') {
		throw binary.error('blocks', 'must be the blocks "central" then "strided"');
	}
	const binaryRef = read_file_ref(binary, url);

	const clips = doc
		.objects('clips')
		.map((clip) => ({ name: clip.string('name'), content: clip.string('content'), style: clip.string('style') }));
	if (clips.length !== rows.central)
		throw doc.error('clips', `must have one entry per central row (${rows.central}), found ${clips.length}`);
	const stridedClip = Int32Array.from(doc.numbers('strided_clip', rows.strided));
	if (stridedClip.some((c) => c < 0 || c >= clips.length)) throw doc.error('strided_clip', 'must index "clips"');

	const stats = doc.object('stats');
	const pca = doc.object('pca');
	const variance = pca.numbers('variance');
	const count = variance.length;
	const gaussian = doc.object('code_gaussian');
	return {
		model: expect.id,
		codeDim,
		contentDim: c1,
		styleCodeDim: expect.styleCodeDim,
		window,
		clips,
		stridedClip,
		stats: {
			mean: stats.numbers('mean', codeDim),
			std: stats.numbers('std', codeDim),
			min: stats.numbers('min', codeDim),
			max: stats.numbers('max', codeDim),
		},
		pca: {
			mean: pca.numbers('mean', c1),
			components: pca.numbers('components', count, c1),
			variance,
			explained: pca.numbers('explained', count),
			count,
		},
		codeGaussian: { mean: gaussian.numbers('mean', c1), cholesky: gaussian.numbers('cholesky', c1, c1) },
		binary: binaryRef,
		rows: { central: rows.central, strided: rows.strided },
	};
}

/** The header plus its binary's codes; the binary's size must match the header's rows. */
export function read_atlas_binary(header: AtlasHeader, bytes: ArrayBuffer): Atlas {
	const { central, strided } = header.rows;
	const expected = 2 * header.codeDim * (central + strided);
	if (bytes.byteLength !== expected) {
		throw new Error(
			`${header.binary.url.pathname}: ${bytes.byteLength} bytes, the header's ${central} + ${strided} rows ` +
				`of ${header.codeDim} float16 need ${expected}`,
		);
	}
	const codes = float16_to_float32(bytes);
	const { binary: _binary, rows: _rows, ...rest } = header;
	return {
		...rest,
		central: codes.subarray(0, central * header.codeDim),
		strided: codes.subarray(central * header.codeDim),
	};
}

/** Fetches and checks (sha256 of both files, shapes) the atlas a manifest entry names. */
export async function load_atlas(
	ref: FileRef,
	expect: { id: string; latentDim: number; styleCodeDim: number },
): Promise<Atlas> {
	const text = new TextDecoder().decode(await fetch_verified(ref));
	let data: unknown;
	try {
		data = JSON.parse(text);
	} catch (error) {
		throw new Error(`${ref.url.pathname}: not JSON (${(error as Error).message})`);
	}
	const header = read_atlas_header(data, ref.url, expect);
	return read_atlas_binary(header, await fetch_verified(header.binary));
}

/** The code of clip `i` (central block): [codeDim]. */
export function atlas_code(atlas: Atlas, clip: number): Float32Array {
	return atlas.central.slice(clip * atlas.codeDim, (clip + 1) * atlas.codeDim);
}

/** Clips matching a content and/or style label (null: any). */
export function atlas_find(atlas: Atlas, content: string | null, style: string | null): number[] {
	const found: number[] = [];
	atlas.clips.forEach((clip, i) => {
		if ((content === null || clip.content === content) && (style === null || clip.style === style)) found.push(i);
	});
	return found;
}

/** Mean DASAE style code [k] of each style label, over the strided block (styles in `order`). */
export function style_centroids(atlas: Atlas, order: string[]): Float32Array[] {
	const { codeDim, contentDim, styleCodeDim } = atlas;
	const sums = order.map(() => new Float64Array(styleCodeDim)),
		counts = order.map(() => 0);
	for (let r = 0; r < atlas.stridedClip.length; r++) {
		const s = order.indexOf(atlas.clips[atlas.stridedClip[r]].style);
		if (s < 0) continue;
		counts[s]++;
		for (let k = 0; k < styleCodeDim; k++) sums[s][k] += atlas.strided[r * codeDim + contentDim + k];
	}
	return sums.map((sum, s) => Float32Array.from(sum, (v) => (counts[s] > 0 ? v / counts[s] : 0)));
}
