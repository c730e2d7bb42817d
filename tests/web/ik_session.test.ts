import { describe, expect, it } from 'vitest';
import { IKSession } from '../../web/src/ik/session';
import { parse_bvh, write_bvh } from '../../web/src/skeleton/bvh';
import { bvh_to_local, forward_kinematics } from '../../web/src/skeleton/fk';
import { dataset, load_prior } from './ik_setup';

const priors = new Map([
	[10, load_prior('gp-10')],
	[100, load_prior('gp-100')],
]);
const HAND = 1;

function started(): IKSession {
	const session = new IKSession(dataset);
	session.start(dataset.meanPose, [Math.SQRT1_2, 0, Math.SQRT1_2, 0], [20, 92, -10]);
	return session;
}

/**
 * A session on a 6-frame clip of the mean pose, posed at frame 2, the same clip with an arm
 * turned on every frame (poses "solved elsewhere", by latent-space IK) and their edit record.
 */
function mean_clip() {
	const session = new IKSession(dataset);
	const frames = 6,
		dim = dataset.spec.dim;
	const clip = new Float64Array(frames * dim);
	for (let f = 0; f < frames; f++) clip.set(dataset.meanPose, f * dim);
	session.startClip(clip, [0, 0, 0], 2, 1 / 30);
	const poses = Float64Array.from(clip);
	for (let f = 0; f < frames; f++) poses[f * dim + 7 + 4] += 0.3;
	const edit = {
		kind: 'latent',
		solver: 'DASAE+-d8-Δ',
		frames,
		first: 0,
		last: frames - 1,
		worstErrorCm: 0.5,
		ms: 10,
	} as const;
	return { session, poses, dim, edit };
}

describe("IK session (the browser mode's model)", () => {
	it('without prior tables, MGIK and GP are disabled and say why; JDLS and CCD work', () => {
		const session = started();
		session.setPriors(new Map(), 'no IK prior tables in the manifest');
		const choices = session.choices();
		for (const c of choices) {
			expect(c.available).toBe(c.name === 'JDLS' || c.name === 'CCD');
			if (!c.available) expect(c.reason).toMatch(/no IK prior tables/);
		}
		session.setSolver('MGIK-10');
		expect(session.solver).toBe('JDLS');
		expect(session.logDensity).toBeNull();
	});

	it('a drag pins the hand, every move solves from the current pose, the hand follows', () => {
		for (const solver of ['JDLS', 'MGIK-10', 'MGIK-100', 'CCD'] as const) {
			const session = started();
			session.setPriors(priors);
			session.setSolver(solver);
			expect(session.solver).toBe(solver);
			const start = Array.from(session.effectors.subarray(3, 6));
			session.beginDrag(HAND);
			expect(session.pinned(HAND)).toBe(true);
			for (let s = 1; s <= 10; s++) session.drag(HAND, [start[0] + 2 * s, start[1] + 1.5 * s, start[2] - s]);
			session.endDrag();
			expect(session.solves).toBe(10);
			const gap = Math.hypot(...[0, 1, 2].map((c) => session.effectors[3 + c] - session.targets[3 + c]));
			expect(gap).toBeLessThan(solver === 'CCD' ? 1.0 : 0.1);
			expect(session.stats?.solver).toBe(solver);
			expect(Number.isFinite(session.logDensity)).toBe(true);
		}
	});

	it('poses solved elsewhere (latent-space IK) become the clip as one undo step; a stale solve is refused', () => {
		const { session, poses: solved, dim, edit } = mean_clip();
		const motion = session.motion!;
		expect(() => session.commitPoses(solved.subarray(dim), motion, edit)).toThrow(/5 frames, the clip 6/);
		session.commitPoses(solved, motion, edit);
		expect(session.motion).not.toBe(motion);
		expect(Array.from(session.clipPoses()!)).toEqual(Array.from(solved));
		expect(session.lastEdit?.kind).toBe('latent');
		expect(() => session.commitPoses(solved, motion, edit)).toThrow(/the clip changed while the edit was solving/);
		session.undo();
		expect(session.motion).toBe(motion);
		session.redo();
		expect(Array.from(session.clipPoses()!)).toEqual(Array.from(solved));
	});

	it('a live drag (latent-space IK) shows its decodes with the target where the drag holds it, and undoes as one step', () => {
		const { session, poses: decoded, dim, edit } = mean_clip();
		const motion = session.motion!,
			hand0 = Array.from(session.effectors.subarray(3, 6));
		session.beginDrag(HAND);
		const target = [hand0[0] + 12, hand0[1] + 5, hand0[2]];
		session.moveTarget(HAND, target);
		expect(session.solves).toBe(0); // nothing solved frame by frame
		session.previewPoses(decoded);
		session.previewPoses(decoded.slice()); // a second decode of the drag: still no undo step of its own
		expect(Array.from(session.targets.subarray(3, 6))).toEqual(target);
		expect(Array.from(session.theta)).toEqual(Array.from(decoded.subarray(2 * dim + 7, 3 * dim)));
		expect(() => session.previewPoses(decoded.subarray(dim))).toThrow(/5 frames, the clip 6/);
		session.finishPreview(edit);
		expect(session.lastEdit).toBe(edit);
		// released: the target onto the hand the decode reaches
		expect(Array.from(session.targets.subarray(3, 6))).toEqual(Array.from(session.effectors.subarray(3, 6)));
		expect(session.undo()).toBe(true);
		expect(session.motion).toBe(motion);
		expect(session.pinned(HAND)).toBe(false);
		expect(session.canUndo).toBe(false);
	});

	it('undo/redo step through whole drags and pin changes', () => {
		const session = started();
		session.setPriors(priors);
		const theta0 = Array.from(session.theta),
			hand0 = Array.from(session.targets.subarray(3, 6));
		session.beginDrag(HAND);
		session.drag(HAND, [hand0[0] + 10, hand0[1] + 10, hand0[2]]);
		session.endDrag();
		const theta1 = Array.from(session.theta);
		session.setPinned(3, true); // left foot
		expect(session.mask).toBe(0b01010);
		expect(session.undo()).toBe(true);
		expect(session.mask).toBe(0b00010);
		expect(session.undo()).toBe(true);
		expect(session.mask).toBe(0);
		expect(Array.from(session.theta)).toEqual(theta0);
		expect(session.canUndo).toBe(false);
		expect(session.redo()).toBe(true);
		expect(Array.from(session.theta)).toEqual(theta1);
		expect(session.canRedo).toBe(true);
	});

	it('a NaN target is reported, not solved; the pose stays as it was', () => {
		const session = started();
		const theta = Array.from(session.theta);
		session.beginDrag(HAND);
		expect(session.drag(HAND, [Number.NaN, 0, 0])).toBeNull();
		expect(session.error).toMatch(/Hand_L/);
		expect(Array.from(session.theta)).toEqual(theta);
	});

	it('exports a BVH whose hand lands where the session put it', () => {
		const session = started();
		session.setPriors(priors);
		session.setSolver('MGIK-100');
		const hand0 = Array.from(session.targets.subarray(3, 6));
		session.beginDrag(HAND);
		session.drag(HAND, [hand0[0] + 8, hand0[1] + 12, hand0[2] + 5]);
		const bvh = parse_bvh(write_bvh(session.toBvh()), 'ik-pose.bvh');
		const [rotations, translations] = bvh_to_local(bvh);
		const worldRot = new Float64Array(rotations.length),
			worldPos = new Float64Array(translations.length);
		forward_kinematics(worldRot, worldPos, bvh.parents, rotations, translations);
		const hand = dataset.effectors[HAND];
		for (let c = 0; c < 3; c++) expect(Math.abs(worldPos[3 * hand + c] - session.effectors[3 + c])).toBeLessThan(0.01);
	});
});
