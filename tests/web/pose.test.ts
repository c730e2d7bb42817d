import { describe, expect, it } from 'vitest';
import { parse_bvh, write_bvh } from '../../web/src/skeleton/bvh';
import { bvh_to_local, forward_kinematics } from '../../web/src/skeleton/fk';
import { decode, encode, integrate_root, local_to_bvh, residual_edit, wrap_angle } from '../../web/src/skeleton/pose';
import { datasetSkeleton, readJson, readText } from './fixtures';

interface GoldenClip {
	name: string;
	frame_time: number;
	root0: number[];
	poses: number[][];
	local_rotations: number[][][];
	local_translations: number[][][];
	world_positions: number[][][];
}

const golden = readJson('tests/fixtures/fk_golden.json') as {
	representation: string;
	quaternion_order: string;
	clips: GoldenClip[];
	residual_edit: { clip: string; before: string; after: string; edited: number[][] };
};
const dataset = datasetSkeleton();
const { spec } = dataset;
const joints = spec.skeleton.names.length;

function world(rotations: Float64Array, translations: Float64Array): [Float64Array, Float64Array] {
	const worldRot = new Float64Array(rotations.length),
		worldPos = new Float64Array(translations.length);
	forward_kinematics(worldRot, worldPos, spec.skeleton.parents, rotations, translations);
	return [worldRot, worldPos];
}

function maxDiff(a: ArrayLike<number>, b: ArrayLike<number>): number {
	expect(a.length).toBe(b.length);
	let worst = 0;
	for (let i = 0; i < a.length; i++) worst = Math.max(worst, Math.abs(a[i] - b[i]));
	return worst;
}

const flat = (nested: unknown[]): Float64Array => Float64Array.from(nested.flat(2) as number[]);

describe('parity with training/data/pose.py (tests/fixtures/fk_golden.json)', () => {
	it('uses the same representation and quaternion order', () => {
		expect(golden.representation).toBe('bn2-expmap-meanref-v1');
		expect(golden.quaternion_order).toBe('wxyz');
		expect(golden.clips.length).toBeGreaterThanOrEqual(3);
	});

	describe.each(golden.clips.map((c) => [c.name, c] as const))('%s', (_, clip) => {
		const poses = flat(clip.poses);

		it("decode + forward_kinematics give Python's world positions to 1e-4 cm", () => {
			const [rotations, translations] = decode(spec, poses, clip.root0);
			expect(maxDiff(rotations, flat(clip.local_rotations))).toBeLessThan(1e-12);
			expect(maxDiff(translations, flat(clip.local_translations))).toBeLessThan(1e-9);
			const [, positions] = world(rotations, translations);
			expect(maxDiff(positions, flat(clip.world_positions))).toBeLessThanOrEqual(1e-4);
		});

		it('encode of the local transforms gives back the pose vectors', () => {
			const [encoded, root0] = encode(spec, flat(clip.local_rotations), flat(clip.local_translations));
			expect(maxDiff(root0, clip.root0)).toBeLessThan(1e-9);
			const dim = spec.dim,
				frames = clip.poses.length;
			for (let f = 0; f < frames; f++) {
				const o = f * dim;
				expect(Math.abs(encoded[o] - poses[o])).toBeLessThan(1e-9);
				if (f < frames - 1) {
					// The fixture's poses went through float32, so their Hips tilt keeps ~1e-9 rad
					// of heading; re-encoding turns it into the heading and tilts the velocity by
					// that much (training/data/pose.py gives the same 5e-9 cm on the run clip).
					expect(maxDiff(encoded.subarray(o + 1, o + 3), poses.subarray(o + 1, o + 3))).toBeLessThan(1e-8);
					expect(Math.abs(encoded[o + 3] - poses[o + 3])).toBeLessThan(1e-9);
				} else {
					// The last frame has no successor: encode repeats the previous frame's velocity
					// and heading rate there, where the fixture keeps the clip's own.
					expect(maxDiff(encoded.subarray(o + 1, o + 4), encoded.subarray(o - dim + 1, o - dim + 4))).toBe(0);
				}
				expect(maxDiff(encoded.subarray(o + 4, o + dim), poses.subarray(o + 4, o + dim))).toBeLessThan(1e-9);
			}
		});
	});
});

describe('residual_edit (a clip changed by what a model changed)', () => {
	const named = (name: string) => flat(golden.clips.find((c) => c.name === name)!.poses);
	const { clip, before, after, edited } = golden.residual_edit;
	const [c, b, a] = [named(clip), named(before), named(after)];
	const dim = spec.dim;

	it("gives pose.py's residual_edit to 1e-12", () => {
		const out = residual_edit(new Float64Array(c.length), dim, c, b, a);
		expect(maxDiff(out, flat(edited))).toBeLessThan(1e-12);
	});

	it('no change leaves the clip as it is, and a clip the model decodes exactly becomes the edit', () => {
		expect(maxDiff(residual_edit(new Float64Array(c.length), dim, c, b, b), c)).toBeLessThan(1e-12);
		expect(maxDiff(residual_edit(new Float64Array(c.length), dim, b, b, a), a)).toBeLessThan(1e-12);
	});

	it('moves the root by the difference and refuses poses of different lengths', () => {
		const out = residual_edit(new Float64Array(c.length), dim, c, b, a);
		for (let k = 0; k < 4; k++) expect(out[k]).toBeCloseTo(c[k] + a[k] - b[k], 12);
		expect(() => residual_edit(new Float64Array(c.length), dim, c, b.subarray(dim), a)).toThrow(/residual_edit/);
	});
});

describe('pose vectors of a BVH clip', () => {
	const bvh = parse_bvh(readText('tests/fixtures/synthetic.bvh'), 'synthetic.bvh');
	const [rotations, translations] = bvh_to_local(bvh);
	const [, expected] = world(rotations, translations);

	it('round trip BVH → pose vectors → local transforms to 1e-9 cm', () => {
		const [poses, root0] = encode(spec, rotations, translations);
		expect(poses).toHaveLength(40 * 67);
		const [decodedRot, decodedTrans] = decode(spec, poses, root0);
		// decode takes bone lengths from skeleton.json, the file's position channels are them
		// printed to 6 decimals; the rotations and the Hips trajectory come back exactly.
		expect(maxDiff(decodedTrans, translations)).toBeLessThan(1e-6);
		const [, got] = world(decodedRot, decodedTrans);
		const [, sameBones] = world(rotations, decodedTrans);
		expect(maxDiff(got, sameBones)).toBeLessThan(1e-9);
		expect(maxDiff(got, expected)).toBeLessThan(1e-5);
	});

	it('round trip BVH → pose vectors → BVH text → positions below 0.01 cm', () => {
		const [poses, root0] = encode(spec, rotations, translations);
		const text = write_bvh(local_to_bvh(spec.skeleton, ...decode(spec, poses, root0), bvh.frameTime));
		const [, reread] = world(...bvh_to_local(parse_bvh(text, 'round-trip.bvh')));
		expect(maxDiff(reread, expected)).toBeLessThan(0.01);
	});

	it('decode fills caller buffers without allocating them', () => {
		const [poses, root0] = encode(spec, rotations, translations);
		const outRot = new Float64Array(rotations.length),
			outTrans = new Float64Array(translations.length);
		const [r, t] = decode(spec, poses, root0, outRot, outTrans);
		expect(r).toBe(outRot);
		expect(t).toBe(outTrans);
	});

	it('root trajectory follows the Hips, heading frame included', () => {
		const [poses, root0] = encode(spec, rotations, translations);
		const [position] = integrate_root(poses, root0, spec.dim);
		const hips = spec.hips;
		for (let f = 0; f < 40; f++) {
			for (let k = 0; k < 3; k++) expect(position[3 * f + k]).toBeCloseTo(translations[3 * (f * joints + hips) + k], 9);
		}
		// The synthetic Hips travel along +Z at 4 cm per frame: forward speed dominates.
		expect(Math.hypot(poses[1], poses[2])).toBeGreaterThan(3.5);
	});

	it('the mean pose decodes to a standing skeleton with its head above its feet', () => {
		const [r, t] = decode(spec, dataset.meanPose, [0, 0, 0]);
		const [, positions] = world(r, t);
		const y = (name: string) => positions[3 * spec.skeleton.names.indexOf(name) + 1];
		expect(y('Head')).toBeGreaterThan(y('Hips'));
		expect(y('Hips')).toBeGreaterThan(y('Foot_L'));
		expect(y('Head') - Math.min(y('Toes_L'), y('Toes_R'))).toBeGreaterThan(120);
	});
});

describe('wrap_angle', () => {
	it("wraps like Python's (a + π) % 2π - π", () => {
		expect(wrap_angle(0.5)).toBeCloseTo(0.5, 15);
		expect(wrap_angle(Math.PI + 0.25)).toBeCloseTo(-Math.PI + 0.25, 12);
		expect(wrap_angle(-Math.PI - 0.25)).toBeCloseTo(Math.PI - 0.25, 12);
		expect(wrap_angle(Math.PI)).toBeCloseTo(-Math.PI, 15);
		expect(wrap_angle(-7 * Math.PI + 0.1)).toBeCloseTo(-Math.PI + 0.1, 12);
	});
});
