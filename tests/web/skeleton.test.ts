import { describe, expect, it } from 'vitest';
import { FieldError } from '../../web/src/fields';
import { parse_bvh } from '../../web/src/skeleton/bvh';
import { bone_links, offset_difference, skeleton_mismatch } from '../../web/src/skeleton/skeleton';
import { read_skeleton_file } from '../../web/src/skeleton/skeleton_file';
import { datasetSkeleton, readJson, readText } from './fixtures';

const text = readText('tests/fixtures/synthetic.bvh');
const { spec, effectors } = datasetSkeleton();
const expected = spec.skeleton;

describe('skeleton_mismatch', () => {
	it('accepts the dataset skeleton, whatever the root offset', () => {
		expect(skeleton_mismatch(expected, parse_bvh(text, 'synthetic.bvh'))).toBeNull();
		const moved = text.replace('OFFSET -17.158300 93.164600 452.980000', 'OFFSET 3.000000 90.000000 -12.000000');
		expect(skeleton_mismatch(expected, parse_bvh(moved, 'moved.bvh'))).toBeNull();
	});

	it('names unknown and missing joints', () => {
		const renamed = parse_bvh(text.replace('JOINT Spine', 'JOINT Spine1'), 'renamed.bvh');
		expect(skeleton_mismatch(expected, renamed)).toBe(
			"other skeleton: unknown joints ['Spine1'], missing joints ['Spine']",
		);
	});

	it('takes other bone lengths as the same skeleton and states the largest difference', () => {
		const longer = parse_bvh(
			text.replace('OFFSET 15.735700 0.000000 0.000000', 'OFFSET 17.735700 0.000000 0.000000'),
			'longer.bvh',
		);
		expect(skeleton_mismatch(expected, longer)).toBeNull();
		expect(offset_difference(expected, longer)).toEqual({ joint: 'Spine', cm: expect.closeTo(2.0, 9) });
		expect(offset_difference(expected, parse_bvh(text, 'synthetic.bvh'))).toBeNull();
	});

	it('takes other rotation orders and a root without position channels, not a joint with two rotation channels', () => {
		const lines = text.split('\n');
		lines[12] = lines[12].replace('Zrotation Xrotation Yrotation', 'Xrotation Yrotation Zrotation');
		lines[8] = lines[8].replace('CHANNELS 6 Xposition Yposition Zposition', 'CHANNELS 3');
		const frames = lines
			.slice(lines.indexOf('MOTION') + 3)
			.filter((l) => l !== '')
			.map((l) => {
				const v = l.split(' ');
				v.splice(6, 3);
				return v.join(' ');
			});
		const mixed = [...lines.slice(0, lines.indexOf('MOTION') + 3), ...frames].join('\n');
		expect(skeleton_mismatch(expected, parse_bvh(mixed, 'mixed.bvh'))).toBeNull();
		const two = text.replace(
			'CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n\t\t\tJOINT Chest',
			'CHANNELS 5 Xposition Yposition Zposition Zrotation Xrotation\n\t\t\tJOINT Chest',
		);
		const lines2 = two.split('\n');
		const rows = lines2
			.slice(lines2.indexOf('MOTION') + 3)
			.filter((l) => l !== '')
			.map((l) => {
				const v = l.split(' ');
				v.splice(17, 1);
				return v.join(' ');
			});
		const twoText = [...lines2.slice(0, lines2.indexOf('MOTION') + 3), ...rows].join('\n');
		expect(skeleton_mismatch(expected, parse_bvh(twoText, 'two.bvh'))).toBe(
			'joint Spine has 2 rotation channels; a rotation needs 0 or 3',
		);
	});

	it('tells another hierarchy from the same joints in another order', () => {
		const other = parse_bvh(text, 'x.bvh');
		const reordered = { ...other, names: [...other.names] };
		[reordered.names[2], reordered.names[3]] = [reordered.names[3], reordered.names[2]];
		expect(skeleton_mismatch(expected, reordered)).toBe('other skeleton: joints in another order');
	});
});

describe('bone_links', () => {
	it('leaves out the link from the dummy root to the travelling Hips', () => {
		const bones = bone_links(expected);
		expect(bones[0]).toBe(0);
		expect(bones[spec.hips]).toBe(0);
		expect(Array.from(bones.slice(2)).every((b) => b === 1)).toBe(true);
	});

	it('keeps every link of a skeleton whose root is the Hips', () => {
		const hipsRoot = parse_bvh(
			[
				'HIERARCHY',
				'ROOT Hips',
				'{',
				'\tOFFSET 0 0 0',
				'\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation',
				'\tJOINT Spine',
				'\t{',
				'\t\tOFFSET 0 10 0',
				'\t\tCHANNELS 3 Zrotation Xrotation Yrotation',
				'\t\tEnd Site',
				'\t\t{',
				'\t\t\tOFFSET 0 5 0',
				'\t\t}',
				'\t}',
				'}',
				'MOTION',
				'Frames: 1',
				'Frame Time: 0.04',
				'0 90 0 0 0 0 0 0 0',
			].join('\n'),
			'hips-root.bvh',
		);
		expect(Array.from(bone_links(hipsRoot))).toEqual([0, 1]);
	});
});

describe('public/skeleton.json', () => {
	const document = readJson('public/skeleton.json') as Record<string, unknown>;
	const read = (edit: (doc: Record<string, unknown>) => void): unknown => {
		const copy = structuredClone(document);
		edit(copy);
		try {
			read_skeleton_file(copy, 'skeleton.json');
		} catch (error) {
			return error;
		}
		return null;
	};

	it('describes the dataset skeleton and its pose layout', () => {
		expect(expected.names).toHaveLength(22);
		expect(spec.dim).toBe(67);
		expect(spec.rotating).toHaveLength(20);
		expect(Array.from(effectors, (j) => expected.names[j])).toEqual(['Head', 'Hand_L', 'Hand_R', 'Foot_L', 'Foot_R']);
	});

	it.each([
		[
			'version',
			(d: Record<string, unknown>) => {
				d.version = 2;
			},
			'skeleton.json: field "version" must be 1, found 2',
		],
		[
			'format',
			(d: Record<string, unknown>) => {
				delete d.format;
			},
			'skeleton.json: field "format" is missing',
		],
		[
			'parents',
			(d: Record<string, unknown>) => {
				(d.parents as number[])[3] = 5;
			},
			'skeleton.json: field "parents" joints must be ordered root first, but joint 3 has parent 5',
		],
		[
			'offsets',
			(d: Record<string, unknown>) => {
				(d.offsets as unknown[][])[4][1] = 'x';
			},
			'skeleton.json: field "offsets[4][1]" must be a number, found "x"',
		],
		[
			'reference_rotations',
			(d: Record<string, unknown>) => {
				(d.reference_rotations as number[][])[2] = [2, 0, 0, 0];
			},
			'skeleton.json: field "reference_rotations[2]" must be a unit quaternion',
		],
		[
			'mean_pose',
			(d: Record<string, unknown>) => {
				(d.mean_pose as number[]).pop();
			},
			'skeleton.json: field "mean_pose" must have 67 entries, found 66',
		],
		[
			'units.length',
			(d: Record<string, unknown>) => {
				(d.units as Record<string, string>).length = 'm';
			},
			'skeleton.json: field "units.length" must be "cm", found "m"',
		],
		[
			'pose_layout.hips_rotation',
			(d: Record<string, unknown>) => {
				(d.pose_layout as Record<string, number[]>).hips_rotation = [3, 6];
			},
			'skeleton.json: field "pose_layout.hips_rotation" must be [4, 7], found [3, 6]',
		],
		[
			'end_sites',
			(d: Record<string, unknown>) => {
				(d.end_sites as Record<string, number[]>).Nose = [0, 0, 0];
			},
			'skeleton.json: field "end_sites.Nose" is not a joint name',
		],
	])('a bad %s is named', (_, edit, message) => {
		const error = read(edit);
		expect(error).toBeInstanceOf(FieldError);
		expect((error as Error).message).toBe(message);
	});
});
