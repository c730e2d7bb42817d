/**
 * public/skeleton.json: the dataset's skeleton and pose representation, as training
 * (training/export/publish.py) exports it. Abridged:
 *
 *   {
 *     "format": "motion-lab-skeleton", "version": 1,
 *     "representation": "bn2-expmap-meanref-v1", "quaternion_order": "wxyz",
 *     "units": {"length": "cm", "angle": "rad"}, "fps": 30,
 *     "names": ["joint_Root", "Hips", …], "parents": [-1, 0, …],
 *     "offsets": [[0, 0, 0], …], "channels": [["Xposition", …], …],
 *     "end_sites": {"Head": [0, 0, 0], …},
 *     "root": "joint_Root", "hips": "Hips", "rotating_joints": ["Spine", …],
 *     "across_joints": ["UpperLeg_L", "UpperLeg_R"], "effectors": ["Head", …],
 *     "reference_rotations": [[w, x, y, z], …],
 *     "pose_layout": {"dim": 67, "root_height": 0, "root_velocity_xz": [1, 2], "heading_rate": 3,
 *                     "hips_rotation": [4, 7], "joint_rotations": [7, 67]},
 *     "mean_pose": [67 numbers], "std_pose": [67 numbers]
 *   }
 *
 * Everything the code assumes about the file is checked here, once, with errors that name
 * the file and the field.
 */
import { JsonObject } from '../fields';
import { type Channel, POSITION_CHANNELS, ROTATION_CHANNELS } from './bvh';
import { POSE_REPRESENTATION, type PoseSpec, QUATERNION_ORDER, ROOT_FEATURES, pose_spec } from './pose';
import { ACROSS_JOINTS, HIPS_NAME, ROOT_NAME, type Skeleton, root_first_violation } from './skeleton';

export const SKELETON_FORMAT = 'motion-lab-skeleton';
export const SKELETON_VERSION = 1;
const CHANNELS: readonly string[] = [...POSITION_CHANNELS, ...ROTATION_CHANNELS];
const UNIT_TOLERANCE = 1e-6;

export interface DatasetSkeleton {
	spec: PoseSpec;
	fps: number;
	effectors: Int32Array; // joints whose origins IK constrains
	meanPose: Float64Array; // [D]
	stdPose: Float64Array; // [D]
}

export function read_skeleton_file(data: unknown, file: string): DatasetSkeleton {
	const doc = new JsonObject(data, file);
	doc.literal('format', SKELETON_FORMAT);
	doc.literal('version', SKELETON_VERSION);
	doc.literal('representation', POSE_REPRESENTATION);
	doc.literal('quaternion_order', QUATERNION_ORDER);
	const units = doc.object('units');
	units.literal('length', 'cm');
	units.literal('angle', 'rad');
	const fps = doc.number('fps');
	if (!(fps > 0)) throw doc.error('fps', `must be positive, found ${fps}`);

	const names = doc.strings('names');
	const joints = names.length;
	names.forEach((name, j) => {
		if (names.indexOf(name) !== j) throw doc.error(`names[${j}]`, `repeats the joint name ${name}`);
	});
	const parentValues = doc.numbers('parents', joints);
	if (!parentValues.every(Number.isInteger)) throw doc.error('parents', 'must be joint indices (integers)');
	const parents = Int32Array.from(parentValues);
	const disorder = root_first_violation(parents);
	if (disorder !== null) throw doc.error('parents', disorder);
	const channels = doc.array('channels', joints).map((list, j) => {
		if (!Array.isArray(list) || !list.every((c) => CHANNELS.includes(c))) {
			throw doc.error(`channels[${j}]`, `must list BVH channels (${CHANNELS.join(', ')})`);
		}
		return list as Channel[];
	});
	const endSiteDoc = doc.object('end_sites');
	const endSites = new Map<number, Float64Array>();
	for (const name of endSiteDoc.keys()) {
		if (!names.includes(name)) throw endSiteDoc.error(name, 'is not a joint name');
		endSites.set(names.indexOf(name), endSiteDoc.numbers(name, 3));
	}
	const skeleton: Skeleton = { names, parents, offsets: doc.numbers('offsets', joints, 3), channels, endSites };

	for (const [key, name] of [
		['root', ROOT_NAME],
		['hips', HIPS_NAME],
	]) {
		doc.literal(key, name);
		if (!names.includes(name)) throw doc.error(key, `names no joint of "names"`);
	}
	const across = doc.strings('across_joints');
	if (across.join() !== ACROSS_JOINTS.join() || !across.every((n) => names.includes(n))) {
		throw doc.error('across_joints', `must be ${JSON.stringify(ACROSS_JOINTS)}, joints of "names"`);
	}
	const reference = doc.numbers('reference_rotations', joints, 4);
	for (let j = 0; j < joints; j++) {
		const [w, x, y, z] = reference.subarray(4 * j, 4 * j + 4);
		if (Math.abs(Math.hypot(w, x, y, z) - 1) > UNIT_TOLERANCE) {
			throw doc.error(`reference_rotations[${j}]`, 'must be a unit quaternion');
		}
	}
	const spec = pose_spec(skeleton, reference);

	const rotating = doc.strings('rotating_joints');
	if (rotating.join() !== Array.from(spec.rotating, (j) => names[j]).join()) {
		throw doc.error('rotating_joints', `must be the joints below ${HIPS_NAME} in skeleton order`);
	}
	const effectors = Int32Array.from(doc.strings('effectors'), (name, i) => {
		if (!names.includes(name)) throw doc.error(`effectors[${i}]`, `names no joint: ${name}`);
		return names.indexOf(name);
	});
	read_pose_layout(doc.object('pose_layout'), spec.dim);
	return {
		spec,
		fps,
		effectors,
		meanPose: doc.numbers('mean_pose', spec.dim),
		stdPose: doc.numbers('std_pose', spec.dim),
	};
}

/** The layout is fixed by the representation; a file that disagrees was written for another. */
function read_pose_layout(layout: JsonObject, dim: number): void {
	layout.literal('dim', dim);
	layout.literal('root_height', 0);
	layout.literal('heading_rate', 3);
	const ranges: [string, number, number][] = [
		['root_velocity_xz', 1, 2],
		['hips_rotation', 4, ROOT_FEATURES],
		['joint_rotations', ROOT_FEATURES, dim],
	];
	for (const [key, start, end] of ranges) {
		const [a, b] = layout.numbers(key, 2);
		if (a !== start || b !== end) throw layout.error(key, `must be [${start}, ${end}], found [${a}, ${b}]`);
	}
}
