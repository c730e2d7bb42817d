/**
 * Foot contacts by the per-foot floor and horizontal speed (skeleton/foot_contacts.ts), as the
 * retargeter and IK's foot lock find them; the same clips and answers as
 * tests/python/test_contacts.py.
 */
import { describe, expect, it } from 'vitest';
import { FOOT_L, FOOT_R, TARGET_DIM } from '../../web/src/ik/chain';
import { detect_contacts as lock_contacts } from '../../web/src/ik/sequence';
import { detect_contacts } from '../../web/src/retarget/contacts';
import { percentile } from '../../web/src/skeleton/foot_contacts';

const FRAMES = 60,
	FRAME_TIME = 1 / 30;

/** Both feet still, 20 cm apart, at their own heights: feet [F * 2 * 3]. */
function standing(leftY: number, rightY: number): Float64Array {
	const feet = new Float64Array(FRAMES * 6);
	for (let t = 0; t < FRAMES; t++) feet.set([10, leftY, 0, -10, rightY, 0], 6 * t);
	return feet;
}

/** The retargeter's contacts, after checking IK's foot lock finds the same on the same feet. */
function contacts(feet: Float64Array): [number, number, number][] {
	const found = detect_contacts(feet, FRAME_TIME).map((c): [number, number, number] => [c.foot, c.first, c.last]);
	const effectors = new Float64Array(FRAMES * TARGET_DIM);
	for (let t = 0; t < FRAMES; t++) {
		effectors.set(feet.subarray(6 * t, 6 * t + 3), TARGET_DIM * t + 3 * FOOT_L);
		effectors.set(feet.subarray(6 * t + 3, 6 * t + 6), TARGET_DIM * t + 3 * FOOT_R);
	}
	const locked = lock_contacts(effectors, FRAMES, FRAME_TIME).map((c) => [
		c.effector === FOOT_L ? 0 : 1,
		c.start,
		c.end,
	]);
	expect(locked).toEqual(found);
	return found;
}

describe('foot contacts: each foot on its own floor, horizontal speed only', () => {
	it('a foot standing lower than the other lifts neither out of contact', () => {
		// 8 cm apart: the lowest ankle of both feet put the left 3 cm above the 5 cm band
		expect(contacts(standing(12, 4))).toEqual([
			[0, 0, FRAMES - 1],
			[1, 0, FRAMES - 1],
		]);
	});

	it("one foot's brief dip moves neither floor", () => {
		const feet = standing(8, 8);
		for (const t of [20, 21]) feet[6 * t + 4] = -3; // 2 of 60 frames (under the 5th percentile) 11 cm down, straight down and up
		expect(contacts(feet)).toEqual([
			[0, 0, FRAMES - 1],
			[1, 0, FRAMES - 1],
		]);
		for (const t of [22, 23]) feet[6 * t + 4] = -3; // 4 frames: now the right foot's floor, and its stance 11 cm above it
		expect(contacts(feet)).toEqual([
			[0, 0, FRAMES - 1],
			[1, 20, 23],
		]);
	});

	it('only horizontal speed counts', () => {
		const feet = standing(2, 2);
		for (let t = 0; t < FRAMES; t++) {
			feet[6 * t + 1] = 2 + 2 * Math.sin((2 * Math.PI * t) / 8); // up to 1.4 cm/frame, only vertically: planted
			feet[6 * t + 3] = -10 + 1.5 * t; // 1.5 cm/frame along the floor: sliding, never planted
		}
		expect(contacts(feet)).toEqual([[0, 0, FRAMES - 1]]);
	});

	it('the floor percentile interpolates linearly between ranks', () => {
		expect(percentile([3, 1, 2, 4, 5], 0)).toBe(1);
		expect(percentile([3, 1, 2, 4, 5], 100)).toBe(5);
		expect(percentile([3, 1, 2, 4, 5], 5)).toBeCloseTo(1.2, 12);
		expect(percentile([7], 5)).toBe(7);
	});
});
