/**
 * NaN and infinity are refused, with the place named, wherever motion leaves the app's code:
 * BVH writing, pose encoding, the retargeter's output both ways, and the clip panel's line on
 * pose vectors (the Python side: tests/python/test_finite.py).
 */
import { describe, expect, it } from 'vitest';
import { results_json } from '../../scripts/results_json.mjs';
import { make_plan, retarget, unretarget } from '../../web/src/retarget/transfer';
import { type Bvh, channel_offsets, num_channels, parse_bvh, write_bvh } from '../../web/src/skeleton/bvh';
import { clip_from_poses } from '../../web/src/skeleton/clip';
import { NonFiniteError } from '../../web/src/skeleton/finite';
import { bvh_to_local, fold_root } from '../../web/src/skeleton/fk';
import { encode } from '../../web/src/skeleton/pose';
import { load_own_motion, pose_vectors_note } from '../../web/src/retarget/own_motion';
import { datasetSkeleton, readText } from './fixtures';

const dataset = datasetSkeleton(),
	spec = dataset.spec,
	J = spec.skeleton.names.length;
const synthetic = (): Bvh => parse_bvh(readText('tests/fixtures/synthetic.bvh'), 'walk.bvh');
const mixamo = (): Bvh => parse_bvh(readText('tests/fixtures/retarget/mixamo-tpose.bvh'), 'mixamo-tpose.bvh');

/** Column of `joint`'s channel `name` in a motion row. */
function channel(bvh: Bvh, joint: string, name: string): number {
	const j = bvh.names.indexOf(joint);
	return channel_offsets(bvh)[j] + bvh.channels[j].indexOf(name as never);
}

function refusal(run: () => unknown): string {
	try {
		run();
	} catch (error) {
		expect(error).toBeInstanceOf(NonFiniteError);
		return (error as Error).message;
	}
	throw new Error('expected a NonFiniteError');
}

describe('non-finite numbers are refused with the place named', () => {
	it('write_bvh names the frame (from 1), joint and channel', () => {
		const bvh = synthetic(),
			C = num_channels(bvh);
		bvh.motion[11 * C + channel(bvh, 'Neck', 'Zrotation')] = NaN;
		expect(refusal(() => write_bvh(bvh, undefined, 'walk.bvh'))).toBe(
			'walk.bvh: frame 12, joint Neck (Zrotation) is NaN',
		);
		bvh.motion[11 * C + channel(bvh, 'Neck', 'Zrotation')] = 0;
		bvh.offsets[3 * bvh.names.indexOf('Head') + 1] = -Infinity;
		expect(refusal(() => write_bvh(bvh))).toBe('<bvh>: joint Head (OFFSET y) is -Infinity');
	});

	it('encode names the frame and the pose feature', () => {
		const bvh = synthetic();
		const [rotations, translations] = bvh_to_local(bvh);
		fold_root(bvh.parents, rotations, translations);
		rotations[4 * (4 * J + spec.skeleton.names.indexOf('Neck')) + 2] = NaN;
		expect(refusal(() => encode(spec, rotations, translations))).toBe(
			'pose vectors: frame 5, joint Neck (rotation x) is NaN',
		);
		rotations[4 * (4 * J + spec.skeleton.names.indexOf('Neck')) + 2] = 0;
		translations[3 * (7 * J + spec.hips) + 1] = Infinity;
		expect(refusal(() => encode(spec, rotations, translations))).toBe('pose vectors: frame 8, root height is Infinity');
	});

	it('the retargeter refuses a non-finite result both ways', () => {
		const bvh = mixamo(),
			plan = make_plan(bvh, spec, 'mixamo-tpose.bvh');
		const [rotations, translations] = retarget(plan, spec, bvh);
		const C = num_channels(bvh);
		bvh.motion[5 * C + channel(bvh, 'mixamorig:LeftForeArm', 'Xrotation')] = NaN;
		expect(refusal(() => retarget(plan, spec, bvh))).toMatch(
			/^retargeted clip: frame 6, joint LowerArm_L \(rotation [wxyz]\) is NaN$/,
		);
		rotations.fill(
			NaN,
			4 * (2 * J + spec.skeleton.names.indexOf('Head')),
			4 * (2 * J + spec.skeleton.names.indexOf('Head')) + 4,
		);
		expect(refusal(() => unretarget(plan, spec, rotations, translations, bvh.frameTime))).toMatch(
			/^clip back on the source skeleton: frame 3, joint mixamorig:Head \([XYZ]rotation\) is NaN$/,
		);
	});
});

describe("the clip panel's line on pose vectors", () => {
	it('says "available" for finite pose vectors, and names what failed otherwise', () => {
		const clip = clip_from_poses(dataset, dataset.meanPose.slice(), [0, 0, 0], 'mean.bvh');
		expect(pose_vectors_note(clip, false)).toEqual({
			ok: true,
			text: `Dataset skeleton: pose vectors (${spec.dim}-D) available.`,
		});
		const poses = new Float64Array(3 * spec.dim);
		for (let f = 0; f < 3; f++) poses.set(dataset.meanPose, f * spec.dim);
		poses[spec.dim + 7] = NaN; // frame 2, the first joint below the Hips
		const broken = clip_from_poses(dataset, poses, [0, 0, 0], 'decoded.bvh');
		expect(pose_vectors_note(broken, true)).toEqual({
			ok: false,
			text: `Retargeted onto the dataset skeleton, but its pose vectors are not finite: decoded.bvh: frame 2, joint ${spec.skeleton.names[spec.rotating[0]]} (rotation x) is NaN.`,
		});
	});

	it('a retarget that comes out non-finite plays on its own rig without pose vectors, the notice naming the failure', () => {
		const bvh = mixamo();
		bvh.motion[5 * num_channels(bvh) + channel(bvh, 'mixamorig:LeftForeArm', 'Xrotation')] = NaN;
		const { clip, retarget: own } = load_own_motion(bvh, 'mixamo-tpose.bvh', dataset);
		expect(own).toBeNull();
		expect(clip.encoded).toBeNull();
		expect(clip.mismatch).toMatch(/; retargeted clip: frame 6, joint LowerArm_L \(rotation [wxyz]\) is NaN$/);
		expect(clip.skeleton.names).toEqual(bvh.names);
	});

	it('a results file with a NaN or an infinity is refused, naming the file and the key path', () => {
		expect(results_json({ seq: { p50_ms: 1.5 }, rows: [1, null] }, 'bench/results/decode.json')).toBe(
			'{\n "seq": {\n  "p50_ms": 1.5\n },\n "rows": [\n  1,\n  null\n ]\n}\n',
		);
		expect(() => results_json({ seq: { p50_ms: NaN } }, 'bench/results/decode.json')).toThrow(
			'bench/results/decode.json: seq.p50_ms is NaN',
		);
		expect(() => results_json({ rows: [{ drift_cm: 1 }, { drift_cm: -Infinity }] }, 'r.json')).toThrow(
			'r.json: rows[1].drift_cm is -Infinity',
		);
	});
});
