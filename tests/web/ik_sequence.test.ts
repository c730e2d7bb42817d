/**
 * Clip editing with IK (web/src/ik/sequence.ts, thesis fig. 5.6): blend weights, contact
 * detection on a synthetic trajectory with known contacts, the sequence edit on the
 * dataset-skeleton fixture (tests/fixtures/synthetic.bvh), foot lock on a swaying clip,
 * undo/redo and whole-clip BVH export through the session.
 */
import { describe, expect, it } from 'vitest';
import { IKSession, type SolverName } from '../../web/src/ik/session';
import { FOOT_L, FOOT_R } from '../../web/src/ik/chain';
import {
	blend_weight,
	clip_motion,
	type ClipMotion,
	CONTACT_DEFAULTS,
	detect_contacts,
	foot_lock_plan,
	foot_slide,
	sequence_plan,
	SequenceSolve,
	window_weights,
} from '../../web/src/ik/sequence';
import { JDLSSolver } from '../../web/src/ik/jdls';
import { parse_bvh, write_bvh } from '../../web/src/skeleton/bvh';
import { clip_from_bvh, clip_from_poses } from '../../web/src/skeleton/clip';
import { readText } from './fixtures';
import { chain, dataset, load_prior } from './ik_setup';

const priors = new Map([
	[10, load_prior('gp-10')],
	[100, load_prior('gp-100')],
]);
const HAND = 1;
const synthetic = clip_from_bvh(
	parse_bvh(readText('tests/fixtures/synthetic.bvh'), 'synthetic.bvh'),
	'synthetic.bvh',
	dataset,
);
const dist = (a: ArrayLike<number>, ai: number, b: ArrayLike<number>, bi: number): number =>
	Math.hypot(a[ai] - b[bi], a[ai + 1] - b[bi + 1], a[ai + 2] - b[bi + 2]);

function clip_session(
	poses: Float64Array,
	root0: ArrayLike<number>,
	frame: number,
	solver: SolverName = 'JDLS',
): IKSession {
	const session = new IKSession(dataset);
	session.setPriors(priors);
	session.startClip(poses, root0, frame, 1 / 30);
	session.setSolver(solver);
	return session;
}

/** The mean pose standing still, its Hips swaying sideways: both feet slide along the floor. */
function swaying_clip(frames: number, speed: (t: number) => number): { poses: Float64Array; root0: Float64Array } {
	const dim = dataset.spec.dim,
		poses = new Float64Array(frames * dim);
	for (let t = 0; t < frames; t++) {
		poses.set(dataset.meanPose, t * dim);
		poses[t * dim + 1] = speed(t); // planar velocity, heading frame x (sideways), cm/frame
		poses[t * dim + 2] = 0.0;
		poses[t * dim + 3] = 0.0;
	}
	return { poses, root0: Float64Array.of(0, 0, 0) };
}

describe('blend weights (raised cosine)', () => {
	it('is 1 at the key, 0 from n + 1 frames away, symmetric, decreasing, with flat ends', () => {
		for (const n of [0, 1, 4, 15, 60]) {
			expect(blend_weight(0, n)).toBe(1);
			expect(blend_weight(n + 1, n)).toBe(0);
			expect(blend_weight(n + 7, n)).toBe(0);
			for (let d = 1; d <= n; d++) {
				expect(blend_weight(-d, n)).toBe(blend_weight(d, n));
				expect(blend_weight(d, n)).toBeLessThan(blend_weight(d - 1, n));
				expect(blend_weight(d, n)).toBeGreaterThan(0);
			}
		}
		// C¹: the first and last steps of a long fade are second-order small
		const n = 60;
		expect(1 - blend_weight(1, n)).toBeLessThan(1e-3);
		expect(blend_weight(n, n)).toBeLessThan(1e-3);
		expect(blend_weight((n + 1) / 2, n)).toBeCloseTo(0.5, 12);
	});

	it('a window covers key − before … key + after and is clipped by the clip', () => {
		const w = window_weights(30, 10, 3, 5);
		for (let t = 0; t < 30; t++) expect(w[t] > 0).toBe(t >= 7 && t <= 15);
		expect(w[10]).toBe(1);
		const edge = window_weights(8, 1, 4, 2);
		expect(Array.from(edge).map((x) => x > 0)).toEqual([true, true, true, true, false, false, false, false]);
	});
});

describe('contact detection', () => {
	/** Feet walking: planted 10 frames at ankle height 8 cm, swinging 6 frames 40 cm forward up to 20 cm high; the right foot half a cycle later. */
	function walking(
		frames: number,
		floor = 8.0,
		fps = 30,
	): { effectors: Float64Array; expected: { foot: number; start: number; end: number }[] } {
		const scale = 30 / fps; // frames of this clip per frame at 30 fps
		const stance = Math.round(10 / scale),
			swing = Math.round(6 / scale),
			cycle = stance + swing;
		const effectors = new Float64Array(frames * 15);
		const expected: { foot: number; start: number; end: number }[] = [];
		for (const [foot, phase] of [
			[FOOT_L, 0],
			[FOOT_R, Math.round(cycle / 2)],
		] as const) {
			for (let t = 0; t < frames; t++) {
				const u = t + phase,
					step = Math.floor(u / cycle),
					s = u % cycle;
				let z = 40 * step,
					y = floor;
				if (s >= stance) {
					const p = (s - stance + 1) / (swing + 1);
					z += 40 * p;
					y += 12 * Math.sin(Math.PI * p);
				}
				effectors[15 * t + 3 * foot] = foot === FOOT_L ? 10 : -10;
				effectors[15 * t + 3 * foot + 1] = y;
				effectors[15 * t + 3 * foot + 2] = z;
			}
			for (let t0 = -phase; t0 < frames; t0 += cycle) {
				// the central difference sees the first swing frame from the last planted one
				// (and the last planted one from the first swing frame), except at the clip's ends
				const start = Math.max(0, t0 === -phase ? 0 : t0 + 1);
				const end = t0 + stance - 1 >= frames - 1 ? frames - 1 : t0 + stance - 2;
				if (end - start + 1 >= CONTACT_DEFAULTS.minFrames * (fps / 30)) expected.push({ foot, start, end });
			}
		}
		expected.sort((a, b) => a.start - b.start || a.foot - b.foot);
		return { effectors, expected };
	}

	it('finds every stance phase of both feet, at the contact-start position', () => {
		for (const floor of [8.0, 11.7, -3.0]) {
			// wherever the clip's floor is
			const { effectors, expected } = walking(90, floor);
			const contacts = detect_contacts(effectors, 90, 1 / 30);
			expect(contacts.map((c) => ({ foot: c.effector, start: c.start, end: c.end }))).toEqual(expected);
			for (const c of contacts) {
				expect(c.position[1]).toBe(floor);
				expect(c.position[2]).toBe(effectors[15 * c.start + 3 * c.effector + 2]);
			}
		}
	});

	it('states its thresholds at 30 fps: the same walk at 60 fps finds the same stances', () => {
		const at60 = walking(180, 8.0, 60);
		const contacts = detect_contacts(at60.effectors, 180, 1 / 60);
		expect(contacts.map((c) => ({ foot: c.effector, start: c.start, end: c.end }))).toEqual(at60.expected);
		const at30 = detect_contacts(walking(90).effectors, 90, 1 / 30);
		expect(contacts.length).toBe(at30.length);
		for (let n = 0; n < contacts.length; n++)
			expect(Math.abs(contacts[n].start / 60 - at30[n].start / 30)).toBeLessThanOrEqual(1 / 30);
	});

	it('a slow foot above the height threshold, a fast foot on the floor and runs shorter than minFrames are not contacts', () => {
		const frames = 30,
			effectors = new Float64Array(frames * 15);
		for (let t = 0; t < frames; t++) {
			effectors[15 * t + 3 * FOOT_R + 1] = 0.0; // the floor, still: one contact
			effectors[15 * t + 3 * FOOT_L + 1] = t < 10 ? CONTACT_DEFAULTS.heightCm + 1 : 0.0; // still but high, then on the floor…
			effectors[15 * t + 3 * FOOT_L + 2] = t < 10 ? 0 : t < 25 ? 3 * (t - 10) : 45 + ((t - 25) % 2 === 0 ? 0 : 0); // …but sliding 3 cm/frame until 25
		}
		const contacts = detect_contacts(effectors, frames, 1 / 30);
		expect(contacts.filter((c) => c.effector === FOOT_R)).toEqual([
			{ effector: FOOT_R, start: 0, end: 29, position: [0, 0, 0] },
		]);
		expect(contacts.filter((c) => c.effector === FOOT_L).map((c) => [c.start, c.end])).toEqual([[26, 29]]);
		expect(detect_contacts(effectors, frames, 1 / 30, { minFrames: 5 }).filter((c) => c.effector === FOOT_L)).toEqual(
			[],
		);
	});
});

/**
 * A smooth, plausible clip: θ eases between the three most populated cluster means of the
 * 10-cluster prior while the character walks forward 1 cm/frame and turns 0.02 rad/frame.
 * (synthetic.bvh bends joints near the exp-map's π shell, far from every training pose: the
 * prior solvers re-pose such a body wholesale, so they are tested on this one.)
 */
function prior_clip(frames: number): { poses: Float64Array; root0: Float64Array } {
	const { counts, means } = priors.get(10)!.tables;
	const top = Array.from(counts, (n, j) => [n, j])
		.sort((a, b) => b[0] - a[0])
		.slice(0, 3)
		.map(([, j]) => j);
	const dim = dataset.spec.dim,
		poses = new Float64Array(frames * dim);
	for (let t = 0; t < frames; t++) {
		const u = (2 * t) / (frames - 1),
			leg = Math.min(1, Math.floor(u)),
			s = 0.5 - 0.5 * Math.cos(Math.PI * (u - leg));
		const a = top[leg],
			b = top[leg + 1];
		poses.set(dataset.meanPose.subarray(0, 7), t * dim);
		poses[t * dim + 1] = 0.0;
		poses[t * dim + 2] = 1.0;
		poses[t * dim + 3] = 0.02;
		for (let k = 0; k < 60; k++) poses[t * dim + 7 + k] = (1 - s) * means[a * 60 + k] + s * means[b * 60 + k];
	}
	return { poses, root0: Float64Array.of(5, -3, 0.4) };
}

describe('sequence edit (thesis fig. 5.6)', () => {
	const { poses, root0 } = synthetic.encoded!; // the cases below that take no clip of their own
	const key = 20,
		before = 6,
		after = 8;
	const cases = [
		['synthetic.bvh', synthetic.encoded!, [6, -12, 5], 'JDLS'],
		['synthetic.bvh', synthetic.encoded!, [6, -12, 5], 'CCD'],
		...(['JDLS', 'MGIK-10', 'MGIK-100', 'GP', 'CCD'] as const).map(
			(solver) => ['a prior clip', prior_clip(40), [-8, 9, 6], solver] as const,
		),
	] as const;

	for (const [name, clip, offset, solver] of cases) {
		it(`${name}, ${solver}: the key frame's hand reaches the dragged target, frames outside the window are unchanged, the edit fades smoothly`, () => {
			const { poses, root0 } = clip;
			const session = clip_session(poses, root0, key, solver);
			session.setPinned(FOOT_L, true); // a pinned foot keeps its own trajectory
			const original = clip_motion(chain, poses, root0);
			const hand0 = Array.from(session.effectors.subarray(3, 6));
			const target = hand0.map((v, c) => v + offset[c]);
			session.beginDrag(HAND);
			for (let s = 1; s <= 5; s++)
				session.drag(
					HAND,
					hand0.map((v, c) => v + (s / 5) * offset[c]),
				);
			session.endDrag();
			const job = session.editClip(before, after);
			expect(job.total).toBe(before + after + 1);
			let steps = 0;
			while (!job.step(0)) steps++; // one frame per step, as the panel's chunks at worst
			expect(steps).toBe(job.total - 1);
			session.commitClip(job);
			const edited = session.motion!;
			const dim = dataset.spec.dim;
			// the key frame: the hand on the target (≤ 1 mm), whatever the solver reached while dragging
			expect(dist(edited.effectors, 15 * key + 3, target, 0)).toBeLessThanOrEqual(0.1);
			// outside the window: the poses unchanged
			for (let t = 0; t < edited.frames; t++) {
				if (t >= key - before && t <= key + after) continue;
				let worst = 0;
				for (let k = 0; k < dim; k++) worst = Math.max(worst, Math.abs(edited.poses[t * dim + k] - poses[t * dim + k]));
				expect(worst, `frame ${t}`).toBeLessThanOrEqual(1e-6);
				for (let c = 0; c < 15; c++)
					expect(Math.abs(edited.effectors[15 * t + c] - original.effectors[15 * t + c])).toBeLessThanOrEqual(1e-6);
			}
			// inside: the hand moves by the weighted offset, the pinned foot stays on its trajectory
			const weights = window_weights(edited.frames, key, before, after);
			for (let t = key - before; t <= key + after; t++) {
				expect(
					dist(edited.effectors, 15 * t + 3 * FOOT_L, original.effectors, 15 * t + 3 * FOOT_L),
					`foot at ${t}`,
				).toBeLessThanOrEqual(0.1);
				const moved = dist(edited.effectors, 15 * t + 3, original.effectors, 15 * t + 3);
				const wanted = weights[t] * Math.hypot(...offset); // turned with the heading, the offset keeps its length
				expect(Math.abs(moved - wanted), `hand at ${t}`).toBeLessThanOrEqual(0.1);
			}
			// the edit fades in and out: joint positions' displacement changes between frames by
			// no more than a share of the key frame's (a pop at an edge would be the whole of it)
			const p0 = clip_from_poses(dataset, poses, root0, 'original').positions,
				p1 = clip_from_poses(dataset, edited.poses, root0, 'edited').positions;
			const joints = dataset.spec.skeleton.names.length;
			const shift = (t: number, j: number, c: number): number =>
				p1[3 * (t * joints + j) + c] - p0[3 * (t * joints + j) + c];
			let keyShift = 0;
			for (let j = 0; j < joints; j++)
				keyShift = Math.max(keyShift, Math.hypot(shift(key, j, 0), shift(key, j, 1), shift(key, j, 2)));
			let worstStep = 0;
			for (let t = key - before - 1; t <= key + after; t++) {
				for (let j = 0; j < joints; j++) {
					worstStep = Math.max(worstStep, Math.hypot(...[0, 1, 2].map((c) => shift(t + 1, j, c) - shift(t, j, c))));
				}
			}
			expect(worstStep).toBeLessThanOrEqual(0.3 * keyShift + 0.5);
		});
	}

	it('offsets live in the heading frame: a character that turned gets the offset turned with it', () => {
		const frames = 3;
		const motion: ClipMotion = {
			frames,
			poses: new Float64Array(frames * dataset.spec.dim),
			root0: new Float64Array(3),
			rootRotations: new Float64Array(4 * frames),
			rootPositions: new Float64Array(3 * frames),
			headings: Float64Array.of(0, Math.PI / 2, Math.PI),
			effectors: new Float64Array(15 * frames),
		};
		const targets = new Float64Array(15);
		targets.set([0, 2, 10], 3); // hand: 10 cm forward (+z at heading 0), 2 cm up
		const plan = sequence_plan(motion, { key: 0, before: 0, after: 5, mask: 1 << HAND, targets });
		expect(Array.from(plan.full.subarray(15 + 3, 15 + 6)).map((v) => Number(v.toFixed(9)))).toEqual([10, 2, 0]); // yaw π/2 faces +x
		expect(Array.from(plan.full.subarray(30 + 3, 30 + 6)).map((v) => Number(v.toFixed(9)))).toEqual([0, 2, -10]);
		expect(plan.blended[30 + 4]).toBeCloseTo(2 * blend_weight(2, 5), 12);
		expect(Array.from(plan.order)).toEqual([0, 1, 2]);
		expect(Array.from(plan.from)).toEqual([-1, 0, 1]);
	});

	it('undo restores the previous clip and frame, redo the edit; the pose posed off the clip is undoable after a frame change', () => {
		const session = clip_session(poses, root0, key);
		const hand0 = Array.from(session.effectors.subarray(3, 6));
		session.beginDrag(HAND);
		session.drag(HAND, [hand0[0], hand0[1] + 12, hand0[2]]);
		session.endDrag();
		const posed = Array.from(session.theta);
		const before0 = session.motion!;
		session.commitClip(session.editClip(5, 5));
		const edited = session.motion!;
		expect(edited).not.toBe(before0);
		const version = session.clipVersion;
		expect(session.lastEdit).toMatchObject({ kind: 'sequence', frames: 11, first: key - 5, last: key + 5 });
		session.setFrame(3);
		expect(session.undo()).toBe(true); // back to before the apply: the old clip, the posed hand, frame 20
		expect(session.motion).toBe(before0);
		expect(session.frame).toBe(key);
		expect(Array.from(session.theta)).toEqual(posed);
		expect(session.clipVersion).toBeGreaterThan(version);
		expect(session.redo()).toBe(true);
		expect(session.motion).toBe(edited);

		// a pose posed and not applied, then the playhead moves: undo brings it back, at its frame
		session.setFrame(30);
		const foot0 = Array.from(session.effectors.subarray(9, 12));
		session.beginDrag(FOOT_L);
		session.drag(FOOT_L, [foot0[0] + 3, foot0[1] + 4, foot0[2]]);
		session.endDrag();
		const lifted = Array.from(session.theta);
		session.setFrame(31);
		expect(session.pinned(FOOT_L)).toBe(true);
		expect(dist(session.targets, 9, session.effectors, 9)).toBe(0); // the pinned foot's target follows the clip
		expect(session.undo()).toBe(true);
		expect(session.frame).toBe(30);
		expect(Array.from(session.theta)).toEqual(lifted);
	});

	it('refuses to edit without a clip or without pins', () => {
		const single = new IKSession(dataset);
		single.start(dataset.meanPose, [1, 0, 0, 0], [0, 92, 0]);
		expect(() => single.editClip(5, 5)).toThrow(/no clip/);
		const session = clip_session(poses, root0, key);
		expect(() => session.editClip(5, 5)).toThrow(/pin or drag/);
	});

	it('exports the whole edited clip as BVH; it re-imports with the same joint positions (≤ 0.01 cm)', () => {
		const session = clip_session(poses, root0, key, 'MGIK-100');
		const hand0 = Array.from(session.effectors.subarray(3, 6));
		session.beginDrag(HAND);
		session.drag(HAND, [hand0[0] - 6, hand0[1] + 9, hand0[2] + 4]);
		session.endDrag();
		session.commitClip(session.editClip(10, 10));
		const text = write_bvh(session.clipBvh(), 'Edited in Motion Lab (IK)');
		const reimported = clip_from_bvh(parse_bvh(text, 'ik-clip.bvh'), 'ik-clip.bvh', dataset);
		const edited = clip_from_poses(dataset, session.clipPoses()!, root0, 'edited');
		expect(reimported.frames).toBe(synthetic.frames);
		expect(reimported.mismatch).toBeNull();
		let worst = 0;
		for (let i = 0; i < edited.positions.length; i++)
			worst = Math.max(worst, Math.abs(reimported.positions[i] - edited.positions[i]));
		expect(worst).toBeLessThanOrEqual(0.01);
	});
});

describe('foot lock', () => {
	// swaying slowly (feet sliding ≤ 0.8 cm/frame: contacts), with a fast lurch in the middle (no contact)
	const speed = (t: number): number => (t >= 18 && t < 26 ? 3.0 : 0.8 * Math.sin((2 * Math.PI * t) / 16));
	const { poses, root0 } = swaying_clip(44, speed);

	it('detects the contacts of a sliding clip and locks them: foot slide drops, frames away from every contact stay', () => {
		for (const solver of ['JDLS', 'MGIK-100'] as const) {
			const session = clip_session(poses, root0, 0, solver);
			const lock = session.footLock();
			const contacts = lock.contacts;
			expect(contacts.filter((c) => c.effector === FOOT_L).length).toBe(2);
			expect(contacts.filter((c) => c.effector === FOOT_R).length).toBe(2);
			for (const c of contacts) expect(c.end < 18 || c.start >= 26).toBe(true);
			expect(lock.slideBeforeCm).toBeGreaterThan(10);
			lock.job.run();
			session.commitClip(lock.job, lock);
			const edit = session.lastEdit!;
			expect(edit.kind).toBe('foot-lock');
			expect(edit.contacts!.length).toBe(4);
			expect(edit.slideAfterCm!).toBeLessThan(0.05 * edit.slideBeforeCm!);
			expect(edit.worstErrorCm).toBeLessThanOrEqual(0.1);
			// during a contact the foot is where the contact started (≤ 1 mm)
			for (const c of contacts) {
				for (let t = c.start; t <= c.end; t++)
					expect(dist(session.motion!.effectors, 15 * t + 3 * c.effector, c.position, 0)).toBeLessThanOrEqual(0.1);
			}
			// the head and hands keep their trajectories
			const original = clip_motion(chain, poses, root0);
			for (let t = 0; t < 44; t++)
				for (const e of [0, 1, 2])
					expect(
						dist(session.motion!.effectors, 15 * t + 3 * e, original.effectors, 15 * t + 3 * e),
					).toBeLessThanOrEqual(0.1);
		}
	});

	it('after a solve through the model, locks the contacts of the motion it began from, held horizontally where its own feet begin them', () => {
		// the motion solved from: standing still over frames 5–12 and 30–37, lurching between
		const still = (t: number): boolean => (t >= 5 && t <= 12) || (t >= 30 && t <= 37);
		const from = swaying_clip(44, (t) => (still(t) ? 0 : 3.0));
		const solved = swaying_clip(44, () => 1.5); // sliding throughout: none of its own contacts are found
		for (let t = 0; t < 44; t++) solved.poses[t * dataset.spec.dim] += 1.5 * Math.sin(t / 2); // and bobbing: its feet's heights vary
		const session = clip_session(solved.poses, solved.root0, 0);
		expect(session.footLock().contacts).toEqual([]);
		const source = clip_motion(chain, from.poses, from.root0);
		const lock = session.footLock(source);
		const expected = detect_contacts(source.effectors, source.frames, 1 / 30);
		expect(lock.contacts.map(({ effector, start, end }) => ({ effector, start, end }))).toEqual(
			expected.map(({ effector, start, end }) => ({ effector, start, end })),
		);
		const before = session.motion!;
		for (const c of lock.contacts) expect(dist(c.position, 0, before.effectors, 15 * c.start + 3 * c.effector)).toBe(0);
		expect(lock.contacts.length).toBeGreaterThan(0);
		expect(lock.slideBeforeCm).toBeGreaterThan(10);
		lock.job.run();
		session.commitClip(lock.job, lock);
		const edit = session.lastEdit!;
		expect(edit.contactsOfSource).toBe(true);
		expect(edit.slideAfterCm!).toBeLessThan(0.05 * edit.slideBeforeCm!);
		// only the horizontal position is held: the targets' heights are the solved motion's own
		const plan = lock.job.plan;
		for (const c of lock.contacts)
			for (let t = c.start; t <= c.end; t++) {
				const at = 15 * t + 3 * c.effector;
				expect(plan.full[at + 1]).toBe(before.effectors[at + 1]);
				expect(plan.full[at]).toBe(c.position[0]);
				expect(plan.full[at + 2]).toBe(c.position[2]);
			}
		// and its fades span the whole 18-frame gap between the contacts (a clip's foot lock fades over LOCK_BLEND_FRAMES, 4)
		expect(Math.min(...plan.weights)).toBeGreaterThan(0);
		expect(() => session.footLock(clip_motion(chain, poses.subarray(0, 40 * dataset.spec.dim), root0))).toThrow(
			/40 frames, the clip 44/,
		);
	});

	it("fades each lock in and out over a few frames, never overlapping the same foot's next lock", () => {
		const motion = clip_motion(chain, poses, root0);
		const contacts = [
			{ effector: FOOT_L, start: 5, end: 10, position: [0, 0, 0] as [number, number, number] },
			{ effector: FOOT_L, start: 14, end: 20, position: [1, 0, 0] as [number, number, number] },
			{ effector: FOOT_R, start: 30, end: 35, position: [2, 0, 0] as [number, number, number] },
		];
		const plan = foot_lock_plan(motion, contacts, { blendFrames: 4 });
		const w = Array.from(plan.weights);
		expect(w.slice(0, 1)).toEqual([0]); // 5 − 4 = 1 is the first ramp frame
		expect(w[1]).toBeGreaterThan(0);
		for (let t = 5; t <= 10; t++) expect(w[t]).toBe(1);
		expect(w[11]).toBeGreaterThan(0); // gap 11..13: 1 frame each way (half the gap, floored)
		expect(w[12]).toBe(0);
		expect(w[13]).toBeGreaterThan(0);
		expect(w[25]).toBe(0);
		expect(w[26]).toBeGreaterThan(0);
		expect(w[40]).toBe(0);
		expect(Array.from(plan.order)).toEqual(w.map((x, t) => (x > 0 ? t : -1)).filter((t) => t >= 0));
		// blended foot target at a ramp frame: trajectory + w · (lock − trajectory)
		const t = 3,
			k = 15 * t + 3 * FOOT_L;
		for (let c = 0; c < 3; c++)
			expect(plan.blended[k + c]).toBeCloseTo(
				motion.effectors[k + c] + w[t] * (contacts[0].position[c] - motion.effectors[k + c]),
				12,
			);
		expect(plan.blended[15 * 32 + 3 * FOOT_R]).toBe(2);
		expect(plan.blended[15 * 32 + 3 * FOOT_L]).toBe(motion.effectors[15 * 32 + 3 * FOOT_L]); // the other foot follows its trajectory
	});

	it('foot_slide sums the horizontal travel during contacts', () => {
		const effectors = new Float64Array(15 * 4);
		for (let t = 0; t < 4; t++) {
			effectors[15 * t + 3 * FOOT_L] = 3 * t;
			effectors[15 * t + 3 * FOOT_L + 1] = 5 * t; // vertical travel does not count
			effectors[15 * t + 3 * FOOT_L + 2] = 4 * t;
		}
		expect(foot_slide(effectors, [{ effector: FOOT_L, start: 0, end: 3, position: [0, 0, 0] }])).toBeCloseTo(15, 12);
	});

	it('a plan solves with a plain solver too (no session)', () => {
		const motion = clip_motion(chain, poses, root0);
		const contacts = detect_contacts(motion.effectors, motion.frames, 1 / 30);
		const job = new SequenceSolve(chain, motion, foot_lock_plan(motion, contacts), new JDLSSolver(chain));
		const result = job.run();
		expect(result.frames).toBe(job.total);
		expect(result.worstErrorCm).toBeLessThanOrEqual(0.1);
		expect(job.progress).toBe(1);
	});
});
