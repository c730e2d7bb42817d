/** Latent arithmetic, the code as text, and resampling a dropped clip. */
import { describe, expect, it } from 'vitest';
import { FieldError } from '../../web/src/fields';
import { float32_text, format_code, parse_code } from '../../web/src/model/code_text';
import {
	blend_weights,
	grid_codes,
	mean_code,
	normals,
	one_hot,
	pca_coords,
	repeat,
	sample_prior,
	stack,
	trajectory,
	with_pca_coord,
} from '../../web/src/model/latent';
import { rng } from '../../web/src/math/random';
import { resample_local } from '../../web/src/skeleton/resample';
import { parse_bvh } from '../../web/src/skeleton/bvh';
import { bvh_to_local, forward_kinematics } from '../../web/src/skeleton/fk';
import { readText } from './fixtures';
import { load_atlas_from_disk, shipped_models } from './explorer_setup';

const models = shipped_models();
const model = models[0];
const atlas = load_atlas_from_disk(model);

describe('the code as text', () => {
	it('round-trips every float32 exactly, in few digits', () => {
		const random = rng(3),
			values = new Float32Array(2000);
		for (let i = 0; i < values.length; i++) values[i] = (random() - 0.5) * 10 ** Math.floor(random() * 8 - 4);
		values.set([0, -0, 1, -1.5, 3.4028234663852886e38, 1.401298464324817e-45], 0);
		for (const v of values) expect(Math.fround(Number(float32_text(v))) === v, `${v}`).toBe(true); // -0 reads back as 0: same decode
		expect(float32_text(Math.fround(0.1))).toBe('0.1');
	});

	it('reads back what it writes: model, length, latent, style and style code', () => {
		const latent = Float32Array.from(normals(rng(1), 50));
		const shared = {
			model: 'casae-delta',
			frames: 90,
			latent,
			style: 'elderly',
			styleCode: Float32Array.of(0.25, -1.125),
			transferStrength: null,
		};
		const text = format_code(shared);
		expect(text).not.toContain('\n');
		const back = parse_code(text);
		expect(back.model).toBe('casae-delta');
		expect(back.frames).toBe(90);
		expect(back.style).toBe('elderly');
		expect(Array.from(back.latent)).toEqual(Array.from(latent));
		expect(Array.from(back.styleCode!)).toEqual([0.25, -1.125]);
		expect(format_code(back)).toBe(text);
		expect(back.transferStrength).toBeNull();
		const transfer = format_code({ ...shared, transferStrength: 0.75 });
		expect(transfer).toMatch(/,"transfer_strength":0\.75}$/);
		expect(parse_code(transfer).transferStrength).toBe(0.75);
	});

	it('names what is wrong with pasted text', () => {
		const fail = (text: string) => {
			try {
				parse_code(text);
			} catch (e) {
				return e as Error;
			}
			return null;
		};
		expect(fail('hello')).toBeInstanceOf(FieldError);
		expect(fail('hello')?.message).toMatch(/^latent code: field "\(top level\)" is not JSON/);
		expect(fail('{"motion_lab_code":2}')?.message).toBe('latent code: field "motion_lab_code" must be 1, found 2');
		expect(fail('{"motion_lab_code":1,"model":"sae","frames":120,"latent":[1,"x"]}')?.message).toBe(
			'latent code: field "latent[1]" must be a number, found "x"',
		);
	});
});

describe('latent arithmetic', () => {
	it('samples SAE codes from the Gaussian fitted to training codes, others from N(0, I)', () => {
		const n = 400,
			sums = new Float64Array(atlas.contentDim);
		for (let s = 0; s < n; s++)
			sample_prior(model, atlas, s + 1).forEach((v, i) => {
				sums[i] += v / n;
			});
		const expected = model.prior === 'code_gaussian' ? atlas.codeGaussian.mean : new Float64Array(atlas.contentDim);
		const spread = model.prior === 'code_gaussian' ? atlas.stats.std : new Float64Array(atlas.contentDim).fill(1);
		for (let i = 0; i < atlas.contentDim; i++)
			expect(Math.abs(sums[i] - expected[i])).toBeLessThan((4 * spread[i]) / Math.sqrt(n) + 1e-3);
		expect(Array.from(sample_prior(model, atlas, 7))).toEqual(Array.from(sample_prior(model, atlas, 7)));
		expect(Array.from(sample_prior(model, atlas, 7))).not.toEqual(Array.from(sample_prior(model, atlas, 8)));
	});

	it('moves a code along one principal direction only', () => {
		const { code } = mean_code(atlas);
		const before = pca_coords(atlas, code);
		const moved = with_pca_coord(atlas, code, 1, before[1] + 2);
		const after = pca_coords(atlas, moved);
		expect(after[1]).toBeCloseTo(before[1] + 2, 4);
		expect(after[0]).toBeCloseTo(before[0], 4);
		expect(after[2]).toBeCloseTo(before[2], 4);
	});

	it('builds the 5 × 5 grid of fig. 8.3: columns vary axis a, rows axis b, the rest fixed', () => {
		const { code } = mean_code(atlas);
		const { codes, values } = grid_codes(atlas, code, [7, 24], 'dims', 2);
		expect(codes).toHaveLength(25);
		expect(values[0][0]).toBeCloseTo(atlas.stats.mean[7] - 2 * atlas.stats.std[7], 5);
		expect(values[1][4]).toBeCloseTo(atlas.stats.mean[24] + 2 * atlas.stats.std[24], 5);
		expect(codes[3][7]).toBeCloseTo(values[0][3], 5);
		expect(codes[3][24]).toBeCloseTo(values[1][0], 5);
		expect(codes[3 * 5][24]).toBeCloseTo(values[1][3], 5);
		expect(codes[24][0]).toBe(code[0]);
	});

	it('blends from A to B over the transition, centred (algorithm 5)', () => {
		const w = blend_weights(120, 60, 'smooth');
		expect(w[0]).toBe(0);
		expect(w[29]).toBe(0);
		expect(w[30]).toBe(0);
		expect(w[89]).toBe(1);
		expect(w[119]).toBe(1);
		for (let t = 1; t < 120; t++) expect(w[t]).toBeGreaterThanOrEqual(w[t - 1]);
		expect(blend_weights(10, 10, 'linear')[5]).toBeCloseTo(5 / 9, 12);
		const a = Float32Array.of(0, 10),
			b = Float32Array.of(1, 20);
		const e = trajectory(a, b, Float64Array.of(0, 0.5, 1));
		expect(Array.from(e)).toEqual([0, 10, 0.5, 15, 1, 20]);
	});

	it('lays decoder inputs out as [B, T, C]', () => {
		const x = stack([repeat(Float32Array.of(1, 2), 3), repeat(Float32Array.of(3, 4), 3)]);
		expect(Array.from(x)).toEqual([1, 2, 1, 2, 1, 2, 3, 4, 3, 4, 3, 4]);
		expect(Array.from(one_hot(2, 3, 2))).toEqual([0, 0, 1, 0, 0, 1]);
	});
});

describe('resample_local', () => {
	const bvh = parse_bvh(readText('tests/fixtures/synthetic.bvh'), 'synthetic.bvh');
	const joints = bvh.names.length;
	const [rotations, translations] = bvh_to_local(bvh);
	const world = (rot: Float64Array, pos: Float64Array) => {
		const wr = new Float64Array(rot.length),
			wp = new Float64Array(pos.length);
		forward_kinematics(wr, wp, bvh.parents, rot, pos);
		return wp;
	};

	it('leaves a clip at the target rate alone', () => {
		const [r] = resample_local(rotations, translations, joints, 1 / 30, 30);
		expect(r).toBe(rotations);
	});

	it('takes a 60 fps clip to 30 fps: every other frame, the same joint positions', () => {
		// The synthetic clip read as if sampled at 60 fps: frame 2k is the 30 fps frame k.
		const [r, p] = resample_local(rotations, translations, joints, 1 / 60, 30);
		const frames = rotations.length / (4 * joints);
		expect(r.length / (4 * joints)).toBe(Math.floor((frames - 1) / 2) + 1);
		const original = world(rotations, translations),
			resampled = world(r, p);
		for (let k = 0; k < r.length / (4 * joints); k++) {
			for (let i = 0; i < 3 * joints; i++)
				expect(resampled[k * 3 * joints + i]).toBeCloseTo(original[2 * k * 3 * joints + i], 6);
		}
	});

	it('interpolates between frames of a slower clip', () => {
		const [r, p] = resample_local(rotations, translations, joints, 1 / 15, 30);
		expect(r.length / (4 * joints)).toBe(2 * (rotations.length / (4 * joints) - 1) + 1);
		const a = world(rotations, translations),
			b = world(r, p);
		const hips = 1;
		const mid = b[(1 * joints + hips) * 3 + 0],
			ends = (a[(0 * joints + hips) * 3] + a[(1 * joints + hips) * 3]) / 2;
		expect(mid).toBeCloseTo(ends, 6);
		for (let i = 0; i < r.length; i += 4) expect(Math.hypot(r[i], r[i + 1], r[i + 2], r[i + 3])).toBeCloseTo(1, 12);
	});
});
