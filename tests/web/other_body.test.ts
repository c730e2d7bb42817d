/**
 * Issue 13, part 1 in the page: a clip of the dataset's joints on another body (other bone
 * lengths, motion on joint_Root) gets pose vectors, keeps its own bones for display, IK and
 * export, and IK's prior reads its targets scaled to the dataset's limb lengths.
 */
import { describe, expect, it } from 'vitest';
import { ik_chain, to_hips_frame } from '../../web/src/ik/chain';
import { IKSession } from '../../web/src/ik/session';
import { quat_exp, quat_inv, quat_mul, quat_rotate } from '../../web/src/math/quat';
import { rng } from '../../web/src/math/random';
import { parse_bvh, write_bvh } from '../../web/src/skeleton/bvh';
import { clip_from_bvh } from '../../web/src/skeleton/clip';
import { bvh_to_local, fold_root, forward_kinematics } from '../../web/src/skeleton/fk';
import { local_to_bvh } from '../../web/src/skeleton/pose';
import { datasetSkeleton, readText } from './fixtures';

const dataset = datasetSkeleton();
const text = readText('tests/fixtures/synthetic.bvh');
const plain = parse_bvh(text, 'synthetic.bvh');
const J = plain.names.length;

/** The synthetic clip with the same world motion but a moving joint_Root (the Hips compensate). */
function root_moved(): string {
	const [rotations, translations] = bvh_to_local(plain);
	const random = rng(3),
		q = new Float64Array(4),
		inv = new Float64Array(4),
		axis = new Float64Array(3);
	const frames = rotations.length / (4 * J);
	for (let f = 0; f < frames; f++) {
		for (let k = 0; k < 3; k++) axis[k] = random() - 0.5;
		quat_exp(q, axis);
		quat_inv(inv, q);
		const r = 4 * f * J,
			t = 3 * f * J,
			h = 4 * (f * J + 1),
			p = 3 * (f * J + 1);
		const move = [40 * (random() - 0.5), 20 * random(), 40 * (random() - 0.5)];
		rotations.set(q, r);
		for (let k = 0; k < 3; k++) translations[t + k] = move[k];
		for (let k = 0; k < 3; k++) translations[p + k] -= move[k];
		quat_rotate(translations, inv, translations, p, 0, p);
		quat_mul(rotations, inv, rotations, h, 0, h);
	}
	return write_bvh(local_to_bvh(plain, rotations, translations, plain.frameTime));
}

/** The synthetic clip on a body with every bone below the Hips `scale` times as long. */
function scaled(scale: number): string {
	const bvh = parse_bvh(text, 'x.bvh');
	for (let k = 6; k < bvh.offsets.length; k++) bvh.offsets[k] *= scale;
	const stride = 6 * J,
		frames = bvh.motion.length / stride; // every joint has 6 channels here, positions first
	for (let f = 0; f < frames; f++)
		for (let j = 2; j < J; j++) for (let k = 0; k < 3; k++) bvh.motion[f * stride + 6 * j + k] *= scale;
	return write_bvh(bvh);
}

describe('a clip of the dataset skeleton on another body', () => {
	const reference = clip_from_bvh(plain, 'synthetic.bvh', dataset);

	it('fold_root keeps every joint where it was', () => {
		const moved = parse_bvh(root_moved(), 'moved.bvh');
		const [rotations, translations] = bvh_to_local(moved);
		const before = new Float64Array(translations.length),
			after = new Float64Array(translations.length);
		const worldRot = new Float64Array(rotations.length);
		forward_kinematics(worldRot, before, moved.parents, rotations, translations);
		fold_root(moved.parents, rotations, translations);
		forward_kinematics(worldRot, after, moved.parents, rotations, translations);
		expect(Math.max(...before.map((v, i) => (i % (3 * J) < 3 ? 0 : Math.abs(v - after[i]))))).toBeLessThan(1e-4); // all but the root
		expect(translations.subarray(0, 3)).toEqual(Float64Array.of(0, 0, 0));
	});

	it('a moving joint_Root gives the pose vectors of the same motion on the Hips', () => {
		const clip = clip_from_bvh(parse_bvh(root_moved(), 'moved.bvh'), 'moved.bvh', dataset);
		const a = clip.encoded!.poses,
			b = reference.encoded!.poses;
		expect(Math.max(...a.map((v, i) => Math.abs(v - b[i])))).toBeLessThan(1e-4);
	});

	it("other bone lengths: pose vectors, the clip's own bones, and the difference stated", () => {
		const clip = clip_from_bvh(parse_bvh(scaled(1.05), 'tall.bvh'), 'tall.bvh', dataset);
		expect(clip.mismatch).toBeNull();
		expect(clip.body).toMatch(/^bone lengths differ from the dataset's by up to \d+\.\d cm \(\w+\);.*×0\.95\d/);
		const a = clip.encoded!.poses,
			b = reference.encoded!.poses;
		expect(Math.max(...a.map((v, i) => (i % dataset.spec.dim < 1 ? 0 : Math.abs(v - b[i]))))).toBeLessThan(1e-4);
		expect(clip.encoded!.spec.skeleton.offsets[3 * 5]).toBeCloseTo(1.05 * dataset.spec.skeleton.offsets[3 * 5], 5);
		expect(reference.body).toBeNull();
		expect(reference.encoded!.spec).toBe(dataset.spec);
	});

	it("IK solves on the clip's bones and scales the prior's targets to the dataset's limb lengths", () => {
		const clip = clip_from_bvh(parse_bvh(scaled(1.05), 'tall.bvh'), 'tall.bvh', dataset);
		const chain = ik_chain(clip.encoded!.spec, dataset.effectors, dataset.spec.skeleton.offsets);
		for (const s of chain.priorScale) expect(s).toBeCloseTo(1 / 1.05, 6); // offsets printed to 6 decimals
		expect(ik_chain(dataset.spec, dataset.effectors).priorScale.every((s) => s === 1)).toBe(true);
		const targets = Float64Array.from({ length: 15 }, (_, i) => 10 + i),
			out = new Float64Array(15);
		to_hips_frame(
			Float64Array.of(1, 0, 0, 0),
			Float64Array.of(0, 0, 0),
			targets,
			out,
			new Float64Array(4),
			chain.priorScale,
		);
		expect(out[4]).toBeCloseTo(14 * chain.priorScale[1], 9);
		const session = new IKSession(dataset, clip.encoded!.spec);
		session.startClip(clip.encoded!.poses, clip.encoded!.root0, 0, clip.frameTime);
		const exported = session.clipBvh();
		expect(exported.offsets[3 * 5]).toBeCloseTo(1.05 * dataset.spec.skeleton.offsets[3 * 5], 5);
	});
});
