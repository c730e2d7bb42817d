/**
 * Joint mapping: which joint of a user's skeleton plays which joint of the dataset's; the
 * same table and rules as training/retarget/names.py, whose docstring lays the table out
 * (Mixamo `mixamorig:*`, CMU / MotionBuilder / HumanIK `LeftUpLeg`…, Poser `lThigh`/`lShldr`…,
 * Character Creator / iClone `CC_Base_L_Thigh`…, Blender / Rigify `thigh.L`…, the dataset's names).
 *
 * A mapping is plain data, dataset joint → source joint:
 *
 *   { Hips: 'mixamorig:Hips', Chest: 'mixamorig:Spine2', UpperArm_L: 'mixamorig:LeftArm', … }
 *
 * Source joints it leaves out are folded into their mapped ancestors by the transfer;
 * dataset joints it leaves out are held at the training mean.
 */

export type Mapping = Record<string, string>;

const CENTRE_WORDS: Record<string, readonly string[]> = {
	Hips: ['hips', 'hip', 'pelvis'],
	Spine: ['spine', 'abdomen', 'spine0', 'spinelower', 'waist'],
	Chest: ['chest', 'spine2', 'spine1', 'upperchest', 'chest1', 'spineupper', 'spine02', 'spine001'],
	Neck: ['neck', 'neck1', 'necktwist01'], // Character Creator's neck is its first twist link
	Head: ['head', 'face'],
};
const SIDED_WORDS: Record<string, readonly string[]> = {
	Shoulder: ['shoulder', 'collar', 'clavicle'],
	UpperArm: ['arm', 'shldr', 'upperarm'],
	LowerArm: ['forearm', 'lowerarm', 'elbow'],
	Hand: ['hand', 'wrist'],
	UpperLeg: ['upleg', 'thigh', 'upperleg'],
	LowerLeg: ['leg', 'shin', 'lowerleg', 'calf', 'knee'],
	Foot: ['foot', 'ankle'],
	Toes: ['toebase', 'toes', 'toe', 'ball'],
};
export const SIDES: Record<string, readonly [string, string]> = { L: ['left', 'l'], R: ['right', 'r'] };
const PREFIXES = ['ccbase']; // Character Creator's, normalised

/** What a humanoid must have, by limb; a list entry of several names needs one of them (the hands not on a rig without hand joints). */
const LIMBS: [string, (string | string[])[]][] = [
	['hips', ['Hips']],
	['spine', [['Spine', 'Chest']]],
	['head', ['Head']],
	['left arm', ['UpperArm_L', 'LowerArm_L', 'Hand_L']],
	['right arm', ['UpperArm_R', 'LowerArm_R', 'Hand_R']],
	['left leg', ['UpperLeg_L', 'LowerLeg_L', 'Foot_L']],
	['right leg', ['UpperLeg_R', 'LowerLeg_R', 'Foot_R']],
];

/** 'mixamorig:LeftUpLeg' → 'leftupleg', 'Armature|Upper_Arm.L' → 'upperarml', 'CC_Base_L_Calf' → 'lcalf'. */
export function normalise_name(name: string): string {
	const parts = name.split(/[:|]/);
	const bare = parts[parts.length - 1].replace(/[\s_.-]/g, '').toLowerCase();
	const prefix = PREFIXES.find((p) => bare.startsWith(p) && bare.length > p.length) ?? '';
	return bare.slice(prefix.length);
}

/** Normalised names that may stand for dataset joint `joint`, most likely first. */
export function candidates(joint: string): string[] {
	if (joint in CENTRE_WORDS) return [...CENTRE_WORDS[joint]];
	const [part, side] = joint.split('_');
	const [long, short] = SIDES[side];
	const words = SIDED_WORDS[part];
	return [
		...words.map((w) => long + w),
		...words.map((w) => w + long),
		...words.map((w) => short + w),
		...words.map((w) => w + short),
	];
}

/** Every joint a mapping may name, in the order the automatic mapping takes them. */
export function dataset_joints(): string[] {
	const sided = Object.keys(SIDES).flatMap((side) => Object.keys(SIDED_WORDS).map((part) => `${part}_${side}`));
	return [...Object.keys(CENTRE_WORDS), ...sided];
}

const DATASET_PARENT: Record<string, string> = { Spine: 'Hips', Chest: 'Spine', Neck: 'Chest', Head: 'Neck' };
for (const s of Object.keys(SIDES)) {
	Object.assign(DATASET_PARENT, {
		[`Shoulder_${s}`]: 'Chest',
		[`UpperArm_${s}`]: `Shoulder_${s}`,
		[`LowerArm_${s}`]: `UpperArm_${s}`,
		[`Hand_${s}`]: `LowerArm_${s}`,
		[`UpperLeg_${s}`]: 'Hips',
		[`LowerLeg_${s}`]: `UpperLeg_${s}`,
		[`Foot_${s}`]: `LowerLeg_${s}`,
		[`Toes_${s}`]: `Foot_${s}`,
	});
}

/** The nearest dataset ancestor of `joint` that the mapping names. */
export function mapped_ancestor(joint: string, mapping: Mapping): string | null {
	let parent = DATASET_PARENT[joint];
	while (parent !== undefined && !(parent in mapping)) parent = DATASET_PARENT[parent];
	return parent ?? null;
}

/** {dataset joint: source joint} from the names: each source joint taken once, and only below the source of its mapped dataset ancestor. */
export function auto_mapping(names: readonly string[], parents: ArrayLike<number>): Mapping {
	const byName = new Map<string, string>();
	for (const n of names) byName.set(normalise_name(n), n);
	const taken = new Set<string>();
	const mapping: Mapping = {};
	for (const joint of dataset_joints()) {
		for (const candidate of candidates(joint)) {
			const source = byName.get(candidate);
			if (source !== undefined && !taken.has(source)) {
				mapping[joint] = source;
				taken.add(source);
				break;
			}
		}
	}
	return drop_out_of_order(mapping, names, parents);
}

function drop_out_of_order(mapping: Mapping, names: readonly string[], parents: ArrayLike<number>): Mapping {
	const below = (child: number, ancestor: number): boolean => {
		let j = parents[child];
		while (j >= 0 && j !== ancestor) j = parents[j];
		return j === ancestor;
	};
	const kept: Mapping = { ...mapping };
	for (const joint of dataset_joints()) {
		if (!(joint in kept) || joint === 'Hips') continue;
		const ancestor = mapped_ancestor(joint, kept);
		if (ancestor !== null && !below(names.indexOf(kept[joint]), names.indexOf(kept[ancestor]))) delete kept[joint];
	}
	return kept;
}

/**
 * The sides whose mapped forearm has no child joint and no hand mapped: a rig without hand
 * joints (Blender's basic ones), whose forearm's End Site is the wrist.
 */
export function handless_sides(mapping: Mapping, names: readonly string[], parents: ArrayLike<number>): string[] {
	const withChildren = new Set(Array.from(parents, (p) => names[p]));
	return Object.keys(SIDES).filter(
		(s) => !(`Hand_${s}` in mapping) && `LowerArm_${s}` in mapping && !withChildren.has(mapping[`LowerArm_${s}`]),
	);
}

/** Limbs the mapping cannot drive, e.g. ['left arm (UpperArm_L, Hand_L)'], not asking for the hands of the `handless` sides; empty for a humanoid. */
export function missing_limbs(mapping: Mapping, handless: readonly string[] = []): string[] {
	const excused = new Set(handless.map((s) => `Hand_${s}`));
	const missing: string[] = [];
	for (const [limb, joints] of LIMBS) {
		const absent = joints.filter((j) =>
			Array.isArray(j) ? j.every((a) => !(a in mapping)) : !excused.has(j) && !(j in mapping),
		);
		if (absent.length > 0)
			missing.push(`${limb} (${absent.map((j) => (Array.isArray(j) ? j.join(' or ') : j)).join(', ')})`);
	}
	return missing;
}

/** Why `mapping` cannot be used on a skeleton with these joint names and parents, or null. */
export function mapping_problem(mapping: Mapping, names: readonly string[], parents: ArrayLike<number>): string | null {
	const known = new Set(dataset_joints());
	const used = new Set<string>();
	for (const [joint, source] of Object.entries(mapping)) {
		if (!known.has(joint)) return `'${joint}' is not a dataset joint`;
		if (!names.includes(source)) return `${joint} maps to '${source}', which is no joint of the skeleton`;
		if (used.has(source)) return `source joint '${source}' is mapped twice`;
		used.add(source);
	}
	const missing = missing_limbs(mapping, handless_sides(mapping, names, parents));
	return missing.length > 0 ? `not a humanoid this app can retarget: could not find the ${missing.join('; ')}` : null;
}

/**
 * A short key for a hierarchy (names and parents), under which a mapping is saved: FNV-1a
 * (32 bits, hex) of lines `name<parent`, as training/retarget/names.py computes it.
 */
export function skeleton_signature(names: readonly string[], parents: ArrayLike<number>): string {
	const text = names.map((n, i) => `${n}<${parents[i]}`).join('\n');
	let hash = 0x811c9dc5;
	for (const byte of new TextEncoder().encode(text)) hash = Math.imul(hash ^ byte, 0x01000193) >>> 0;
	return hash.toString(16).padStart(8, '0');
}
