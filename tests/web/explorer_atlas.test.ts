/** Latent atlases: float16 decoding, the committed atlases of every shipped model, and bad headers named. */
import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { FieldError } from '../../web/src/fields';
import {
	atlas_code,
	atlas_find,
	float16_to_float32,
	read_atlas_binary,
	read_atlas_header,
	style_centroids,
} from '../../web/src/model/atlas';
import { load_atlas_from_disk, local_path, shipped_models } from './explorer_setup';

const models = shipped_models();

describe('float16_to_float32', () => {
	it('reads little-endian halves: normals, subnormals, signed zero, infinities', () => {
		const halves = Uint16Array.of(0x3c00, 0xc000, 0x3555, 0x0001, 0x8000, 0x7bff, 0x7c00, 0xfc00, 0x0400);
		const values = float16_to_float32(halves.buffer);
		expect(Array.from(values)).toEqual([
			1,
			-2,
			Math.fround(0.333251953125),
			2 ** -24,
			-0,
			65504,
			Infinity,
			-Infinity,
			2 ** -14,
		]);
		expect(Number.isNaN(float16_to_float32(Uint16Array.of(0x7e00).buffer)[0])).toBe(true);
	});
});

describe.each(models.map((m) => [m.id, m] as const))('the %s atlas', (_, model) => {
	const atlas = load_atlas_from_disk(model);

	it("has the manifest's dimensions, one code per clip and finite codes", () => {
		expect(atlas.contentDim).toBe(model.latentDim);
		expect(atlas.styleCodeDim).toBe(model.styleCodeDim);
		expect(atlas.codeDim).toBe(model.latentDim + model.styleCodeDim);
		expect(atlas.central.length).toBe(atlas.clips.length * atlas.codeDim);
		expect(atlas.strided.length).toBe(atlas.stridedClip.length * atlas.codeDim);
		expect(atlas.central.every(Number.isFinite) && atlas.strided.every(Number.isFinite)).toBe(true);
		expect(atlas.pca.count).toBeGreaterThan(1);
	});

	it('agrees with its own statistics (the mean of the central codes, to float16 precision)', () => {
		for (const d of [0, atlas.codeDim - 1]) {
			let sum = 0;
			for (let i = 0; i < atlas.clips.length; i++) sum += atlas.central[i * atlas.codeDim + d];
			expect(sum / atlas.clips.length).toBeCloseTo(atlas.stats.mean[d], 2);
		}
	});

	it('has orthonormal principal directions', () => {
		const z = atlas.contentDim,
			c = atlas.pca.components;
		for (const [p, q] of [
			[0, 0],
			[0, 1],
			[1, 1],
		]) {
			let dot = 0;
			for (let i = 0; i < z; i++) dot += c[p * z + i] * c[q * z + i];
			expect(dot).toBeCloseTo(p === q ? 1 : 0, 5);
		}
	});

	it('finds clips by label and reads their codes', () => {
		const clip = atlas.clips[0];
		const found = atlas_find(atlas, clip.content, clip.style);
		expect(found).toContain(0);
		expect(found.every((i) => atlas.clips[i].content === clip.content && atlas.clips[i].style === clip.style)).toBe(
			true,
		);
		expect(Array.from(atlas_code(atlas, 1))).toEqual(
			Array.from(atlas.central.subarray(atlas.codeDim, 2 * atlas.codeDim)),
		);
		if (model.kind === 'dasae') {
			const centroids = style_centroids(atlas, model.styles);
			expect(centroids).toHaveLength(model.styles.length);
			expect(centroids[0]).toHaveLength(model.styleCodeDim);
		}
	});
});

// biome-ignore lint/suspicious/noExplicitAny: each test corrupts one field deep inside the parsed atlas header, JSON of no declared type
type RawHeader = Record<string, any>;

describe('bad atlases are named', () => {
	const model = models[0];
	const header = () => JSON.parse(readFileSync(local_path(model.atlas.url), 'utf8'));
	const fails = (
		edit: (h: RawHeader) => void,
		expected: { id?: string; latentDim?: number; styleCodeDim?: number } = {},
	) => {
		const h = header();
		edit(h);
		try {
			read_atlas_header(h, model.atlas.url, { ...model, ...expected });
		} catch (error) {
			return error as Error;
		}
		return null;
	};

	it('of another model, another version or another latent size', () => {
		expect(fails(() => {}, { id: 'other' })?.message).toBe(
			`${model.atlas.url.pathname}: field "model" must be "other", found "${model.id}"`,
		);
		expect(
			fails((h) => {
				h.version = 2;
			}),
		).toBeInstanceOf(FieldError);
		expect(fails(() => {}, { latentDim: model.latentDim + 1 })?.message).toContain(
			'field "code_layout.content" must be [0, ',
		);
	});

	it('with clip labels or statistics of the wrong length', () => {
		expect(
			fails((h) => {
				h.clips.pop();
			})?.message,
		).toContain('field "clips" must have one entry per central row');
		expect(
			fails((h) => {
				h.stats.std.pop();
			})?.message,
		).toContain('field "stats.std" must have');
	});

	it('whose binary is not the size the header says', () => {
		const h = read_atlas_header(header(), model.atlas.url, model);
		expect(() => read_atlas_binary(h, new ArrayBuffer(10))).toThrow(
			/bytes, the header's \d+ \+ \d+ rows of \d+ float16 need \d+/,
		);
	});
});
