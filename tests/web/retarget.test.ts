/**
 * web/src/retarget against training/retarget: the Python side wrote each fixture skeleton's
 * clip (tests/fixtures/retarget/*.bvh) and what it made of it (retarget_golden.json: the
 * mapping, the detected frame, the retargeted rotations and Hips path, and the clip sent back
 * onto its own skeleton); the page must make the same.
 */
import { describe, expect, it } from 'vitest';
import { parse_bvh } from '../../web/src/skeleton/bvh';
import { contact_drift, detect_contacts } from '../../web/src/retarget/contacts';
import { missing_limbs } from '../../web/src/retarget/names';
import { forward_kinematics } from '../../web/src/skeleton/fk';
import { make_plan, retarget, RetargetError, unretarget } from '../../web/src/retarget/transfer';
import { datasetSkeleton, readJson, readText } from './fixtures';

interface Golden {
	mapping: Record<string, string>;
	up: string;
	units: string;
	scale: number;
	frames: number[];
	rotations: number[][][]; // [frames][joints 1..][4]
	hips: number[][]; // [frames][3]
	back_motion: number[][]; // [frames][channels]
}

const golden = readJson('tests/fixtures/retarget_golden.json') as Record<string, Golden>;
const { spec } = datasetSkeleton();
const J = spec.skeleton.names.length;

describe('retargeting matches the Python fixtures', () => {
	for (const [name, expected] of Object.entries(golden)) {
		it(name, () => {
			const bvh = parse_bvh(readText(`tests/fixtures/retarget/${name}.bvh`), `${name}.bvh`);
			const plan = make_plan(bvh, spec, `${name}.bvh`);
			expect(plan.mapping).toEqual(expected.mapping);
			expect([plan.frame.up, plan.frame.units]).toEqual([expected.up, expected.units]);
			expect(plan.scale).toBeCloseTo(expected.scale, 10);
			const [rotations, translations] = retarget(plan, spec, bvh);
			let worstComponent = 0, worstHips = 0, worstBack = 0;
			expected.frames.forEach((f, row) => {
				for (let j = 1; j < J; j++) {
					const q = expected.rotations[row][j - 1], o = 4 * (f * J + j);
					const sign = q[0] * rotations[o] + q[1] * rotations[o + 1] + q[2] * rotations[o + 2] + q[3] * rotations[o + 3] < 0 ? -1 : 1;
					for (let k = 0; k < 4; k++) worstComponent = Math.max(worstComponent, Math.abs(sign * rotations[o + k] - q[k]));
				}
				for (let k = 0; k < 3; k++) worstHips = Math.max(worstHips, Math.abs(translations[3 * (f * J + spec.hips) + k] - expected.hips[row][k]));
			});
			const back = unretarget(plan, spec, rotations, translations, bvh.frameTime);
			const C = back.channels.reduce((n, c) => n + c.length, 0);
			expected.frames.forEach((f, row) => {
				expected.back_motion[row].forEach((v, c) => {
					const d = Math.abs(back.motion[f * C + c] - v) % 360; // an Euler angle may come out a turn apart
					worstBack = Math.max(worstBack, Math.min(d, 360 - d));
				});
			});
			expect(worstComponent).toBeLessThan(1e-8); // the golden rotations are rounded to 1e-10
			expect(worstHips).toBeLessThan(1e-6); // cm
			expect(worstBack).toBeLessThan(2e-6); // file units and degrees, printed to 6 decimals
			expect(back.names).toEqual(bvh.names);
			expect(back.frameTime).toBeCloseTo(bvh.frameTime, 9);
		});
	}

	it('keeps the feet of a swaying stance planted', () => {
		const bvh = parse_bvh(readText('tests/fixtures/retarget/mixamo-sway.bvh'), 'mixamo-sway.bvh');
		const plan = make_plan(bvh, spec, 'mixamo-sway.bvh');
		const feet = (contacts: boolean): Float64Array => {
			const [rotations, translations] = retarget(plan, spec, bvh, contacts);
			const worldRot = new Float64Array(rotations.length), worldPos = new Float64Array(translations.length);
			forward_kinematics(worldRot, worldPos, spec.skeleton.parents, rotations, translations);
			const frames = rotations.length / (4 * J), out = new Float64Array(frames * 6);
			['Foot_L', 'Foot_R'].forEach((n, k) => {
				const j = spec.skeleton.names.indexOf(n);
				for (let f = 0; f < frames; f++) out.set(worldPos.subarray(3 * (f * J + j), 3 * (f * J + j) + 3), 3 * (2 * f + k));
			});
			return out;
		};
		const contacts = detect_contacts(feet(false), bvh.frameTime);
		expect(contacts).toEqual([{ foot: 0, first: 0, last: 23 }, { foot: 1, first: 0, last: 23 }]);
		expect(Math.max(...contact_drift(feet(true), contacts))).toBeLessThan(1e-9);
		expect(Math.min(...contact_drift(feet(false), contacts))).toBeGreaterThan(1); // cm: the pin has work to do
	});

	it('names the limbs a quadruped lacks', () => {
		const joint = (name: string, offset: string) => `JOINT ${name}\n{\nOFFSET ${offset}\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 -50 0\n}\n}`;
		const text = ['HIERARCHY', 'ROOT Body', '{', 'OFFSET 0 60 0', 'CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation',
			joint('FrontLegL', '20 -10 30'), joint('FrontLegR', '-20 -10 30'), joint('Head', '0 10 50'), '}',
			'MOTION', 'Frames: 1', 'Frame Time: 0.0333333', Array(15).fill('0').join(' ')].join('\n') + '\n';
		const dog = parse_bvh(text, 'dog.bvh');
		expect(() => make_plan(dog, spec, 'dog.bvh')).toThrow(RetargetError);
		expect(() => make_plan(dog, spec, 'dog.bvh')).toThrow(/^dog\.bvh: not a humanoid this app can retarget: could not find the hips \(Hips\); spine \(Spine or Chest\); left arm/);
		expect(missing_limbs({ Hips: 'a', Spine: 'b', Head: 'c' })).toEqual([
			'left arm (UpperArm_L, LowerArm_L, Hand_L)', 'right arm (UpperArm_R, LowerArm_R, Hand_R)',
			'left leg (UpperLeg_L, LowerLeg_L, Foot_L)', 'right leg (UpperLeg_R, LowerLeg_R, Foot_R)']);
	});
});
