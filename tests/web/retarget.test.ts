/**
 * web/src/retarget against training/retarget: the Python side wrote each fixture skeleton's
 * clip (tests/fixtures/retarget/*.bvh) and what it made of it (retarget_golden.json: the
 * mapping, the detected frame, the retargeted rotations and Hips path, and the clip sent back
 * onto its own skeleton); the page must make the same.
 */
import { describe, expect, it } from 'vitest';
import { parse_bvh } from '../../web/src/skeleton/bvh';
import { contact_drift, detect_contacts } from '../../web/src/retarget/contacts';
import {
	auto_mapping,
	handless_sides,
	mapping_problem,
	missing_limbs,
	normalise_name,
} from '../../web/src/retarget/names';
import { quat_inv, quat_mul } from '../../web/src/math/quat';
import { rest_positions } from '../../web/src/retarget/source';
import { forward_kinematics } from '../../web/src/skeleton/fk';
import { make_plan, plan_notes, retarget, RetargetError, unretarget } from '../../web/src/retarget/transfer';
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
			let worstComponent = 0,
				worstHips = 0,
				worstBack = 0;
			expected.frames.forEach((f, row) => {
				for (let j = 1; j < J; j++) {
					const q = expected.rotations[row][j - 1],
						o = 4 * (f * J + j);
					const sign =
						q[0] * rotations[o] + q[1] * rotations[o + 1] + q[2] * rotations[o + 2] + q[3] * rotations[o + 3] < 0
							? -1
							: 1;
					for (let k = 0; k < 4; k++)
						worstComponent = Math.max(worstComponent, Math.abs(sign * rotations[o + k] - q[k]));
				}
				for (let k = 0; k < 3; k++)
					worstHips = Math.max(worstHips, Math.abs(translations[3 * (f * J + spec.hips) + k] - expected.hips[row][k]));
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
			const worldRot = new Float64Array(rotations.length),
				worldPos = new Float64Array(translations.length);
			forward_kinematics(worldRot, worldPos, spec.skeleton.parents, rotations, translations);
			const frames = rotations.length / (4 * J),
				out = new Float64Array(frames * 6);
			['Foot_L', 'Foot_R'].forEach((n, k) => {
				const j = spec.skeleton.names.indexOf(n);
				for (let f = 0; f < frames; f++)
					out.set(worldPos.subarray(3 * (f * J + j), 3 * (f * J + j) + 3), 3 * (2 * f + k));
			});
			return out;
		};
		const contacts = detect_contacts(feet(false), bvh.frameTime);
		expect(contacts).toEqual([
			{ foot: 0, first: 0, last: 23 },
			{ foot: 1, first: 0, last: 23 },
		]);
		expect(Math.max(...contact_drift(feet(true), contacts))).toBeLessThan(1e-9);
		expect(Math.min(...contact_drift(feet(false), contacts))).toBeGreaterThan(1); // cm: the pin has work to do
	});

	it('names the limbs a quadruped lacks', () => {
		const joint = (name: string, offset: string) =>
			`JOINT ${name}\n{\nOFFSET ${offset}\nCHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 -50 0\n}\n}`;
		const text =
			[
				'HIERARCHY',
				'ROOT Body',
				'{',
				'OFFSET 0 60 0',
				'CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation',
				joint('FrontLegL', '20 -10 30'),
				joint('FrontLegR', '-20 -10 30'),
				joint('Head', '0 10 50'),
				'}',
				'MOTION',
				'Frames: 1',
				'Frame Time: 0.0333333',
				Array(15).fill('0').join(' '),
			].join('\n') + '\n';
		const dog = parse_bvh(text, 'dog.bvh');
		expect(() => make_plan(dog, spec, 'dog.bvh')).toThrow(RetargetError);
		expect(() => make_plan(dog, spec, 'dog.bvh')).toThrow(
			/^dog\.bvh: not a humanoid this app can retarget: could not find the hips \(Hips\); spine \(Spine or Chest\); left arm/,
		);
		expect(missing_limbs({ Hips: 'a', Spine: 'b', Head: 'c' })).toEqual([
			'left arm (UpperArm_L, LowerArm_L, Hand_L)',
			'right arm (UpperArm_R, LowerArm_R, Hand_R)',
			'left leg (UpperLeg_L, LowerLeg_L, Foot_L)',
			'right leg (UpperLeg_R, LowerLeg_R, Foot_R)',
		]);
	});
});

const fixture = (name: string) => parse_bvh(readText(`tests/fixtures/retarget/${name}.bvh`), `${name}.bvh`);

/** Largest angle (degrees) of joint j's local rotations q [F*J*4] from the training mean's. */
function off_mean(q: Float64Array, j: number): number {
	const mean = quat_inv(new Float64Array(4), spec.reference, 0, 4 * j),
		d = new Float64Array(4);
	let worst = 0;
	for (let o = 4 * j; o < q.length; o += 4 * J) {
		quat_mul(d, mean, q, 0, 0, o);
		worst = Math.max(worst, (2 * Math.atan2(Math.hypot(d[1], d[2], d[3]), Math.abs(d[0])) * 180) / Math.PI);
	}
	return worst;
}

describe('the rigs the names and bones must handle', () => {
	it("maps Character Creator's names, never its twist, share, rib or breast bones or its Pelvis", () => {
		const bvh = fixture('cc-twist-bones-60fps');
		const mapping = auto_mapping(bvh.names, bvh.parents);
		expect(mapping).toMatchObject({
			Hips: 'CC_Base_Hip',
			Spine: 'CC_Base_Waist',
			Chest: 'CC_Base_Spine02',
			Neck: 'CC_Base_NeckTwist01',
			Head: 'CC_Base_Head',
			Shoulder_L: 'CC_Base_L_Clavicle',
			UpperArm_L: 'CC_Base_L_Upperarm',
			LowerArm_R: 'CC_Base_R_Forearm',
			Hand_L: 'CC_Base_L_Hand',
			UpperLeg_L: 'CC_Base_L_Thigh',
			LowerLeg_R: 'CC_Base_R_Calf',
			Foot_L: 'CC_Base_L_Foot',
			Toes_R: 'CC_Base_R_ToeBase',
		});
		const extra = bvh.names.filter((n) => /Twist0|ShareBone|RibsTwist|Breast|Pelvis/.test(n));
		expect(extra.filter((n) => Object.values(mapping).includes(n))).toEqual(['CC_Base_NeckTwist01']); // CC has no Neck
		expect([normalise_name('CC_Base_L_Calf'), normalise_name('CC_Base')]).toEqual(['lcalf', 'ccbase']);
	});

	it("maps Blender's names without hands or toes, leaving the pelvis.L leaves out", () => {
		const bvh = fixture('blender-no-hands-zup');
		const mapping = auto_mapping(bvh.names, bvh.parents);
		expect(mapping).toEqual({
			Hips: 'pelvis',
			Spine: 'spine',
			Chest: 'spine.001',
			Neck: 'neck',
			Head: 'face',
			...Object.fromEntries(
				['L', 'R'].flatMap((s) =>
					[
						['Shoulder', 'shoulder'],
						['UpperArm', 'upper_arm'],
						['LowerArm', 'forearm'],
						['UpperLeg', 'thigh'],
						['LowerLeg', 'shin'],
						['Foot', 'foot'],
					].map(([joint, name]) => [`${joint}_${s}`, `${name}.${s}`]),
				),
			),
		});
		expect(handless_sides(mapping, bvh.names, bvh.parents)).toEqual(['L', 'R']);
		expect(missing_limbs(mapping)).toEqual(['left arm (Hand_L)', 'right arm (Hand_R)']);
		expect(mapping_problem(mapping, bvh.names, bvh.parents)).toBeNull();
		const rigify = auto_mapping(fixture('rigify-rotation-root').names, fixture('rigify-rotation-root').parents);
		expect([rigify.Chest, rigify.Hand_L, rigify.Toes_R]).toEqual(['spine.001', 'hand.L', 'toe.R']);
	});

	it("points a forearm without a hand at its End Site, holds the hand at the mean and writes back only the rig's joints", () => {
		const bvh = fixture('blender-no-hands-zup');
		const plan = make_plan(bvh, spec, 'blender.bvh');
		const forearm = spec.skeleton.names.indexOf('LowerArm_L'),
			hand = spec.skeleton.names.indexOf('Hand_L');
		expect(plan.handless).toEqual(['L', 'R']);
		expect([plan.boneEnd[forearm], spec.skeleton.names[plan.boneChild[forearm]]]).toEqual([
			bvh.names.indexOf('forearm.L'),
			'Hand_L',
		]);
		expect(plan_notes(plan, spec.skeleton)).toContain(
			"no hand joints (left and right): the forearm's end site is the wrist, the hand is held at the training mean",
		);
		const [rotations, translations] = retarget(plan, spec, bvh, false);
		expect(off_mean(rotations, hand)).toBeLessThan(1e-6);
		const back = unretarget(plan, spec, rotations, translations, bvh.frameTime);
		expect(back.names).toEqual(bvh.names);
		expect(back.channels).toEqual(bvh.channels);
	});

	it('folds a chain of zero-length bones on to the next joint elsewhere, every number finite', () => {
		const bvh = fixture('blender-no-hands-zup'); // its spine sits on the pelvis; spine.001 on the spine too
		const link = bvh.names.indexOf('spine.001');
		bvh.offsets.fill(0, 3 * link, 3 * link + 3);
		const plan = make_plan(bvh, spec, 'chain.bvh');
		const rest = rest_positions(plan.source.parents, plan.sourceOffsets),
			neck = bvh.names.indexOf('neck');
		for (const joint of ['Hips', 'Spine']) {
			const j = spec.skeleton.names.indexOf(joint),
				s = bvh.names.indexOf(plan.mapping[joint]);
			expect([plan.boneEnd[j], plan.swung[j]]).toEqual([s, 0]); // fixed in the joint's own frame
			[0, 1, 2].forEach((k) => {
				expect(plan.boneTip[3 * j + k]).toBeCloseTo(rest[3 * neck + k] - rest[3 * s + k], 9);
			});
		}
		expect(plan_notes(plan, spec.skeleton)).toContain(
			'bones of no length, turned with their joint towards the next joint elsewhere: Hips (spine on pelvis), Spine (spine.001 on spine)',
		);
		const [rotations, translations] = retarget(plan, spec, bvh);
		const back = unretarget(plan, spec, rotations, translations, bvh.frameTime);
		expect([rotations, translations, back.motion].every((a) => a.every(Number.isFinite))).toBe(true);
	});

	it("aligns a rest pose that does not stand (Character Creator's) in the first frame that does", () => {
		const plan = make_plan(fixture('cc-twist-bones-60fps'), spec, 'cc.bvh');
		expect([plan.referenceFrame, plan.reference?.length]).toEqual([0, 4 * plan.source.names.length]);
		expect(plan_notes(plan, spec.skeleton)[0]).toMatch(/^the rest pose does not stand/);
		expect(make_plan(fixture('mixamo-tpose'), spec, 'm.bvh').reference).toBeNull();
	});
});
