/**
 * World-space rotation transfer between a user's skeleton and the dataset's, the arithmetic
 * of training/retarget/transfer.py (its docstring has the derivation):
 *
 *   B_j = S_j ⊗ M_j            bind: the dataset's mean pose M swung onto the source's rest bones
 *   W_j = W_src(j) ⊗ C⁻¹ ⊗ B_j  every frame (C: the yaw turning the source's rest pose to face +z)
 *   W_src(s) = W_j ⊗ B_j⁻¹ ⊗ C  the inverse, extra source joints at rest
 *
 * (a rest pose that does not stand replaced by the clip's first frame that does, a bone of no
 * length turning with its joint towards the next joint elsewhere, a forearm without a hand
 * joint pointing along its End Site: source_bones).
 *
 * A plan is computed once per clip and is plain data (JSON-safe but for typed arrays):
 *
 *   const plan = make_plan(bvh, spec, 'clip.bvh');      // throws RetargetError naming missing limbs
 *   const [rotations, translations] = retarget(plan, spec, bvh);   // dataset skeleton, source frame rate
 *   const back = unretarget(plan, spec, rotations, translations, 1 / 30);  // a Bvh on the user's skeleton
 */
import { quat_between, quat_exp, quat_from_yaw, quat_inv, quat_mul, quat_rotate } from '../math/quat';
import { type Bvh, finite_bvh } from '../skeleton/bvh';
import { finite_local } from '../skeleton/finite';
import { forward_kinematics } from '../skeleton/fk';
import { local_to_bvh, type PoseSpec } from '../skeleton/pose';
import { resample_local } from '../skeleton/resample';
import { HIPS_NAME, type Skeleton } from '../skeleton/skeleton';
import { detect_contacts, pin_feet } from './contacts';
import { auto_mapping, dataset_joints, handless_sides, type Mapping, mapping_problem, SIDES } from './names';
import {
	detect_frame,
	type Frame,
	frame_rotation,
	from_dataset_frame,
	leg_length,
	type Motion,
	motion_from_bvh,
	motion_world,
	reference_pose,
	rerest,
	rest_positions,
	to_dataset_frame,
	UNITS,
} from './source';

/** A skeleton that cannot be retargeted; the message names the file and the limbs not found. */
export class RetargetError extends Error {
	constructor(
		readonly source: string,
		readonly reason: string,
	) {
		super(`${source}: ${reason}`);
		this.name = 'RetargetError';
	}
}

const PRIMARY: Record<string, readonly string[]> = {
	Hips: ['Spine', 'Chest', 'Neck'],
	Spine: ['Chest', 'Neck'],
	Chest: ['Neck', 'Head'],
	Neck: ['Head'],
};
for (const s of Object.keys(SIDES)) {
	for (const [a, b] of [
		['Shoulder', 'UpperArm'],
		['UpperArm', 'LowerArm'],
		['LowerArm', 'Hand'],
		['UpperLeg', 'LowerLeg'],
		['LowerLeg', 'Foot'],
		['Foot', 'Toes'],
	]) {
		PRIMARY[`${a}_${s}`] = [`${b}_${s}`];
	}
}
const ACROSS: Record<string, readonly [string, string]> = {
	Hips: ['UpperLeg_L', 'UpperLeg_R'],
	Chest: ['UpperArm_L', 'UpperArm_R'],
};
const IDENTITY = Float64Array.of(1, 0, 0, 0);
const UP = Float64Array.of(0, 1, 0);
const SHORTEST = 1e-6; // of the source's leg: a bone shorter than this has no direction

/** The source's counterpart of a mapped dataset joint's bone: it ends at a point fixed in a source joint's frame. */
export interface Bone {
	child: string; // the dataset joint whose offset is the bone
	end: number; // the source joint carrying the bone's far end: the next mapped one, or the joint's own
	tip: Float64Array; // [3] the far end in `end`'s frame (zero for a joint)
}

function first_mapped(joints: readonly string[] | undefined, mapping: Mapping): string | undefined {
	return (joints ?? []).find((p) => p in mapping);
}

/**
 * The bone of each mapped dataset joint that has one, from the source's rest pose (`offsets`
 * [Js*3] and `endSites` in one frame), as training/retarget/transfer.py's source_bones: to the
 * source joint of the joint's first mapped PRIMARY joint; where that lies within `shortest` of
 * it, fixed in the joint's own frame towards the next mapped joint down the PRIMARY chain that
 * lies elsewhere; for the forearm of a `handless` side, along its End Site, the wrist.
 */
export function source_bones(
	mapping: Mapping,
	names: readonly string[],
	parents: Int32Array,
	offsets: Float64Array,
	endSites: ReadonlyMap<number, Float64Array>,
	handless: readonly string[],
	shortest: number,
): Map<string, Bone> {
	const rest = rest_positions(parents, offsets);
	const index = (joint: string): number => names.indexOf(mapping[joint]);
	const bones = new Map<string, Bone>();
	for (const joint of Object.keys(mapping)) {
		const s = index(joint);
		const child = first_mapped(PRIMARY[joint], mapping);
		let along = child;
		while (along !== undefined && Math.hypot(...sub(rest, index(along), s)) < shortest)
			along = first_mapped(PRIMARY[along], mapping);
		const site = endSites.get(s),
			side = joint.slice(-1);
		if (child !== undefined && along === child)
			bones.set(joint, { child, end: index(child), tip: new Float64Array(3) });
		else if (child !== undefined && along !== undefined)
			bones.set(joint, { child, end: s, tip: sub(rest, index(along), s) });
		else if (
			joint.startsWith('LowerArm_') &&
			handless.includes(side) &&
			site !== undefined &&
			Math.hypot(...site) >= shortest
		) {
			bones.set(joint, { child: `Hand_${side}`, end: s, tip: site.slice() });
		}
	}
	return bones;
}

export interface Plan {
	mapping: Mapping; // dataset joint → source joint
	frame: Frame; // the source file's up axis and units
	source: Skeleton; // the source's hierarchy in its file's units and axes (for writing back)
	sourceOffsets: Float64Array; // [Js*3] y up, cm, turned by `reference`
	facing: Float64Array; // [4] C
	bind: Float64Array; // [Jt*4] B_j, identity where unmapped
	reference: Float64Array | null; // [Js*4] world rotations (y up) of the pose the rig is aligned in, null for its rest pose
	referenceFrame: number; // that pose's frame of the clip, or -1 for the rest pose
	boneChild: Int32Array; // [Jt] the dataset child whose offset is j's bone (source_bones), or -1
	boneEnd: Int32Array; // [Jt] the source joint carrying the far end of the source's bone, or -1
	boneTip: Float64Array; // [Jt*3] that far end in boneEnd's frame (y up, cm): zero, or an End Site
	swung: Uint8Array; // [Jt] 1: j's bone is swung onto the source's every frame
	shortest: number; // cm: a source bone shorter than this has no direction
	handless: string[]; // the sides without hand joints, whose forearm's End Site is the wrist
	scale: number; // dataset leg length / source leg length
	origin: Float64Array; // [3] the clip's first Hips position (y up, cm): the trajectory scales about it
	ground: number; // the clip's floor height (y up, cm), kept
	frameTime: number; // the source's
	sameSkeleton: boolean; // the dataset's joints and hierarchy: rotations are copied
}

/** (dataset index, source index) of every mapped joint, in dataset order. */
function mapped_pairs(plan: Plan, target: Skeleton): [number, number][] {
	return target.names.flatMap((n, j) =>
		n in plan.mapping ? [[j, plan.source.names.indexOf(plan.mapping[n])] as [number, number]] : [],
	);
}

/** World rotations [Jt*4] and positions [Jt*3] of the dataset's mean pose, facing +z at the origin. */
export function mean_pose_world(spec: PoseSpec): [Float64Array, Float64Array] {
	const translations = spec.skeleton.offsets.slice();
	translations.fill(0, 0, 3 * (spec.hips + 1));
	const worldRot = new Float64Array(spec.reference.length),
		worldPos = new Float64Array(translations.length);
	forward_kinematics(worldRot, worldPos, spec.skeleton.parents, spec.reference, translations);
	return [worldRot, worldPos];
}

function same_hierarchy(a: Skeleton, b: Skeleton): boolean {
	return (
		a.names.length === b.names.length && a.names.every((n, j) => n === b.names[j] && a.parents[j] === b.parents[j])
	);
}

function sub(v: Float64Array, i: number, j: number): Float64Array {
	return Float64Array.of(v[3 * i] - v[3 * j], v[3 * i + 1] - v[3 * j + 1], v[3 * i + 2] - v[3 * j + 2]);
}

/** The plan for retargeting `bvh`'s skeleton onto `spec`'s (a mapping, up axis or units may be given). */
export function make_plan(
	bvh: Bvh,
	spec: PoseSpec,
	source: string,
	options: { mapping?: Mapping; up?: string | null; units?: string | null } = {},
): Plan {
	const target = spec.skeleton;
	const same = same_hierarchy(bvh, target);
	const mapping =
		options.mapping ??
		(same
			? Object.fromEntries(
					dataset_joints()
						.filter((n) => target.names.includes(n))
						.map((n) => [n, n]),
				)
			: auto_mapping(bvh.names, bvh.parents));
	const problem = mapping_problem(mapping, bvh.names, bvh.parents);
	if (problem !== null) throw new RetargetError(source, problem);
	const handless = handless_sides(mapping, bvh.names, bvh.parents);
	const raw = motion_from_bvh(bvh);
	let frame: Frame;
	try {
		frame = detect_frame(raw, mapping, options.up ?? null, options.units ?? null);
	} catch (error) {
		throw new RetargetError(source, (error as Error).message);
	}
	const upright = to_dataset_frame(raw, frame);
	const found = same ? null : reference_pose(upright, mapping); // the same skeleton copies rotations: no bind
	const reference = found?.rotations ?? null;
	const motion = reference === null ? upright : rerest(upright, reference);
	const leg = leg_length(motion.names, motion.parents, motion.offsets, mapping);
	const scale = target_leg(spec) / leg;
	const Jt = target.names.length;
	const bind = new Float64Array(4 * Jt).map((_, i) => (i % 4 === 0 ? 1 : 0));
	const c = frame_rotation(frame),
		unit = UNITS[frame.units];
	const sites = new Map(
		[...bvh.endSites].map(([j, site]) => {
			const out = quat_rotate(new Float64Array(3), c, site).map((v) => unit * v);
			return [j, reference === null ? out : quat_rotate(new Float64Array(3), reference, out, 0, 4 * j)] as [
				number,
				Float64Array,
			];
		}),
	);
	const bones = source_bones(mapping, motion.names, motion.parents, motion.offsets, sites, handless, SHORTEST * leg);
	const boneChild = new Int32Array(Jt).fill(-1),
		boneEnd = new Int32Array(Jt).fill(-1),
		boneTip = new Float64Array(3 * Jt);
	for (const [name, bone] of bones) {
		const j = target.names.indexOf(name);
		[boneChild[j], boneEnd[j]] = [target.names.indexOf(bone.child), bone.end];
		boneTip.set(bone.tip, 3 * j);
	}
	const swung = new Uint8Array(Jt);
	const [, worldPos] = motion_world(motion);
	const hips = motion.names.indexOf(mapping[HIPS_NAME]);
	let ground = Infinity;
	for (let i = 1; i < worldPos.length; i += 3) ground = Math.min(ground, worldPos[i]);
	const plan: Plan = {
		mapping,
		frame,
		source: bvh,
		sourceOffsets: motion.offsets,
		facing: IDENTITY.slice(),
		bind,
		reference,
		referenceFrame: found?.frame ?? -1,
		boneChild,
		boneEnd,
		boneTip,
		swung,
		shortest: SHORTEST * leg,
		handless,
		scale,
		origin: worldPos.slice(3 * hips, 3 * hips + 3),
		ground,
		frameTime: bvh.frameTime,
		sameSkeleton: same,
	};
	if (same) return plan;
	const rest = rest_positions(motion.parents, motion.offsets);
	const index = (joint: string): number => motion.names.indexOf(mapping[joint]);
	const across = sub(rest, index('UpperLeg_L'), index('UpperLeg_R'));
	const forward = Float64Array.of(
		across[1] * UP[2] - across[2] * UP[1],
		across[2] * UP[0] - across[0] * UP[2],
		across[0] * UP[1] - across[1] * UP[0],
	);
	quat_from_yaw(plan.facing, -Math.atan2(forward[0], forward[2]));
	const [meanRot, meanPos] = mean_pose_world(spec);
	const swings = new Map<string, Float64Array>();
	target.names.forEach((name, j) => {
		if (!(name in mapping)) return;
		let s: Float64Array;
		if (boneChild[j] < 0) {
			const ancestor = mapped_parent(target, j, mapping);
			s = (ancestor !== null ? swings.get(target.names[ancestor]) : undefined) ?? IDENTITY.slice();
		} else {
			const p = boneChild[j],
				e = boneEnd[j],
				from = index(name);
			const bone = [0, 1, 2].map((k) => rest[3 * e + k] + boneTip[3 * j + k] - rest[3 * from + k]);
			const alongS = quat_rotate(new Float64Array(3), plan.facing, bone);
			s = quat_between(new Float64Array(4), sub(meanPos, p, j), alongS);
			const pair = ACROSS[name];
			if (pair?.every((n) => n in mapping)) {
				const [left, right] = pair.map((n) => target.names.indexOf(n));
				const acrossT = quat_rotate(new Float64Array(3), s, sub(meanPos, left, right));
				const acrossS = quat_rotate(new Float64Array(3), plan.facing, sub(rest, index(pair[0]), index(pair[1])));
				quat_mul(s, turn_about(alongS, acrossT, acrossS), s);
			}
			// A bone to another source joint, crossing extra ones, is swung onto its direction every frame.
			swung[j] = pair === undefined && target.parents[p] === j && e !== from ? 1 : 0;
		}
		swings.set(name, s);
		quat_mul(bind, s, meanRot, 4 * j, 0, 4 * j);
	});
	return plan;
}

/** What the plan makes of the source beyond the mapping, for the clip panel: training/retarget/transfer.py's plan_notes. */
export function plan_notes(plan: Plan, target: Pick<Skeleton, 'names'>): string[] {
	const notes: string[] = [];
	if (plan.reference !== null) {
		notes.push(
			`the rest pose does not stand (its feet are not below its hips): aligned in frame ${plan.referenceFrame + 1}, the first that does`,
		);
	}
	const folded = target.names.flatMap((n, j) => {
		const child = plan.boneChild[j] >= 0 ? target.names[plan.boneChild[j]] : undefined;
		return child !== undefined && child in plan.mapping && plan.source.names[plan.boneEnd[j]] === plan.mapping[n]
			? [`${n} (${plan.mapping[child]} on ${plan.mapping[n]})`]
			: [];
	});
	if (folded.length > 0)
		notes.push(`bones of no length, turned with their joint towards the next joint elsewhere: ${folded.join(', ')}`);
	if (plan.handless.length > 0) {
		const sides = plan.handless.map((s) => ({ L: 'left', R: 'right' })[s]).join(' and ');
		notes.push(`no hand joints (${sides}): the forearm's end site is the wrist, the hand is held at the training mean`);
	}
	return notes;
}

function target_leg(spec: PoseSpec): number {
	const names = spec.skeleton.names;
	return leg_length(names, spec.skeleton.parents, spec.skeleton.offsets, Object.fromEntries(names.map((n) => [n, n])));
}

/** The rotation about `axis` taking a's component across the axis onto b's. */
function turn_about(axis: Float64Array, a: Float64Array, b: Float64Array): Float64Array {
	const l = Math.hypot(axis[0], axis[1], axis[2]);
	const n = [axis[0] / l, axis[1] / l, axis[2] / l];
	const da = a[0] * n[0] + a[1] * n[1] + a[2] * n[2],
		db = b[0] * n[0] + b[1] * n[1] + b[2] * n[2];
	const u = [a[0] - da * n[0], a[1] - da * n[1], a[2] - da * n[2]],
		v = [b[0] - db * n[0], b[1] - db * n[1], b[2] - db * n[2]];
	const cross = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
	const angle = Math.atan2(
		n[0] * cross[0] + n[1] * cross[1] + n[2] * cross[2],
		u[0] * v[0] + u[1] * v[1] + u[2] * v[2],
	);
	return quat_exp(new Float64Array(4), Float64Array.of(n[0] * angle, n[1] * angle, n[2] * angle));
}

function mapped_parent(target: Skeleton, j: number, mapping: Mapping): number | null {
	let p = target.parents[j];
	while (p >= 0 && !(target.names[p] in mapping)) p = target.parents[p];
	return p >= 0 ? p : null;
}

const _q = new Float64Array(4);
const _v = new Float64Array(3);
const _w = new Float64Array(3);

/** A clip of the plan's source skeleton as the plan reads it: y up, cm, rested in the plan's reference pose. */
export function source_motion(plan: Plan, bvh: Bvh): Motion {
	const motion = to_dataset_frame(motion_from_bvh(bvh), plan.frame);
	return plan.reference === null ? motion : rerest(motion, plan.reference);
}

/**
 * The source's bone of dataset joint j (mapped to source joint s) in frame f, from world
 * rotations [F*Js*4] and positions [F*Js*3] (y up, cm), into `out` [3].
 */
export function source_bone(
	out: Float64Array,
	plan: Plan,
	srcRot: Float64Array,
	srcPos: Float64Array,
	f: number,
	j: number,
	s: number,
): Float64Array {
	const Js = plan.source.names.length,
		e = f * Js + plan.boneEnd[j];
	quat_rotate(out, srcRot, plan.boneTip, 0, 4 * e, 3 * j);
	for (let k = 0; k < 3; k++) out[k] = srcPos[3 * e + k] + out[k] - srcPos[3 * (f * Js + s) + k];
	return out;
}

/**
 * The source clip on the dataset skeleton: local rotations [F*Jt*4] and translations
 * [F*Jt*3] at the source's frame rate (joint_Root at identity and the origin).
 */
export function retarget(plan: Plan, spec: PoseSpec, bvh: Bvh, contacts = true): [Float64Array, Float64Array] {
	const target = spec.skeleton,
		Jt = target.names.length,
		Js = plan.source.names.length;
	const motion = source_motion(plan, bvh);
	const [srcRot, srcPos] = motion_world(motion);
	const frames = srcRot.length / (4 * Js);
	const pairs = mapped_pairs(plan, target);
	const sourceOf = (j: number): number => plan.source.names.indexOf(plan.mapping[target.names[j]]);
	const facingInv = quat_inv(new Float64Array(4), plan.facing);
	const mapped = new Uint8Array(Jt);
	for (const [j] of pairs) mapped[j] = 1;
	const worldRot = new Float64Array(frames * Jt * 4);
	const hipsPos = new Float64Array(frames * 3);
	const hips = sourceOf(spec.hips);
	for (let f = 0; f < frames; f++) {
		for (const [j, s] of pairs) {
			const o = 4 * (f * Jt + j);
			quat_mul(worldRot, srcRot, facingInv, o, 4 * (f * Js + s), 0);
			quat_mul(worldRot, worldRot, plan.bind, o, o, 4 * j);
			// No swing in a frame where the source's bone has no length, and so no direction.
			if (plan.swung[j] && Math.hypot(...source_bone(_w, plan, srcRot, srcPos, f, j, s)) >= plan.shortest) {
				quat_rotate(_v, worldRot, target.offsets, 0, o, 3 * plan.boneChild[j]);
				quat_mul(worldRot, quat_between(_q, _v, _w), worldRot, o, 0, o);
			}
		}
		worldRot.set(IDENTITY, 4 * f * Jt);
		for (let j = 1; j < Jt; j++) {
			if (!mapped[j])
				quat_mul(worldRot, worldRot, spec.reference, 4 * (f * Jt + j), 4 * (f * Jt + target.parents[j]), 4 * j);
		}
		const h = 3 * (f * Js + hips);
		hipsPos[3 * f] = plan.origin[0] + plan.scale * (srcPos[h] - plan.origin[0]);
		hipsPos[3 * f + 1] = plan.ground + plan.scale * (srcPos[h + 1] - plan.ground);
		hipsPos[3 * f + 2] = plan.origin[2] + plan.scale * (srcPos[h + 2] - plan.origin[2]);
	}
	if (contacts) {
		const feet = new Float64Array(frames * 6);
		const feetSource = ['Foot_L', 'Foot_R'].map((n) => plan.source.names.indexOf(plan.mapping[n]));
		for (let f = 0; f < frames; f++) {
			feetSource.forEach((s, k) => {
				feet.set(srcPos.subarray(3 * (f * Js + s), 3 * (f * Js + s) + 3), 3 * (2 * f + k));
			});
		}
		const legs = Object.keys(SIDES).map(
			(s) =>
				['UpperLeg', 'LowerLeg', 'Foot'].map((part) => target.names.indexOf(`${part}_${s}`)) as [
					number,
					number,
					number,
				],
		);
		pin_feet(
			target,
			worldRot,
			hipsPos,
			legs,
			detect_contacts(feet, motion.frameTime),
			motion.frameTime,
			mean_pose_world(spec)[0],
		);
	}
	return finite_local(target.names, ...to_locals(target, worldRot, hipsPos, spec.hips), 'retargeted clip');
}

/** The inverse of each of the quaternions q [N*4]. */
function inverses(q: Float64Array): Float64Array {
	const out = new Float64Array(q.length);
	for (let i = 0; i < q.length; i += 4) quat_inv(out, q, i, i);
	return out;
}

function to_locals(
	target: Skeleton,
	worldRot: Float64Array,
	hipsPos: Float64Array,
	hips: number,
): [Float64Array, Float64Array] {
	const J = target.names.length,
		frames = worldRot.length / (4 * J);
	const rotations = worldRot.slice(),
		translations = new Float64Array(frames * J * 3);
	for (let f = 0; f < frames; f++) {
		for (let j = 1; j < J; j++) {
			quat_inv(_q, worldRot, 0, 4 * (f * J + target.parents[j]));
			quat_mul(rotations, _q, worldRot, 4 * (f * J + j), 0, 4 * (f * J + j));
		}
		translations.set(target.offsets, 3 * f * J);
		translations.fill(0, 3 * f * J, 3 * (f * J + hips));
		translations.set(hipsPos.subarray(3 * f, 3 * f + 3), 3 * (f * J + hips));
	}
	return [rotations, translations];
}

/**
 * Dataset-skeleton motion (local transforms at `frameTime`) back on the source's skeleton,
 * in its units, up axis and frame rate; the trajectory's scaling undone about the same origin and floor.
 */
export function unretarget(
	plan: Plan,
	spec: PoseSpec,
	rotations: Float64Array,
	translations: Float64Array,
	frameTime: number,
): Bvh {
	const target = spec.skeleton,
		Jt = target.names.length,
		src = plan.source,
		Js = src.names.length;
	const worldRot = new Float64Array(rotations.length),
		worldPos = new Float64Array(translations.length);
	forward_kinematics(worldRot, worldPos, target.parents, rotations, translations);
	const frames = worldRot.length / (4 * Jt);
	const bindOf = new Int32Array(Js).fill(-1);
	for (const [j, s] of mapped_pairs(plan, target)) bindOf[s] = j;
	const srcWorld = new Float64Array(frames * Js * 4),
		local = new Float64Array(frames * Js * 4);
	const trans = new Float64Array(frames * Js * 3);
	const hips = src.names.indexOf(plan.mapping[HIPS_NAME]),
		parent = src.parents[hips];
	const bindInv = new Float64Array(4),
		wanted = new Float64Array(4),
		position = new Float64Array(3);
	for (let f = 0; f < frames; f++) {
		for (let s = 0; s < Js; s++) {
			const o = 4 * (f * Js + s),
				p = src.parents[s],
				po = 4 * (f * Js + p);
			const j = bindOf[s];
			if (j >= 0) {
				quat_inv(bindInv, plan.bind, 0, 4 * j);
				quat_mul(wanted, worldRot, bindInv, 0, 4 * (f * Jt + j), 0);
				quat_mul(wanted, wanted, plan.facing);
				if (p >= 0) quat_mul(local, quat_inv(_q, srcWorld, 0, po), wanted, o);
				else local.set(wanted, o);
			} else {
				local.set(IDENTITY, o);
			}
			if (p >= 0) quat_mul(srcWorld, srcWorld, local, o, po, o);
			else srcWorld.set(local.subarray(o, o + 4), o);
		}
		trans.set(plan.sourceOffsets, 3 * f * Js);
		const h = 3 * (f * Jt + spec.hips);
		position[0] = plan.origin[0] + (worldPos[h] - plan.origin[0]) / plan.scale;
		position[1] = plan.ground + (worldPos[h + 1] - plan.ground) / plan.scale;
		position[2] = plan.origin[2] + (worldPos[h + 2] - plan.origin[2]) / plan.scale;
		trans.set(position, 3 * (f * Js + hips));
	}
	if (parent >= 0) {
		// extra joints above the Hips (a dummy root) stay at rest: undo them
		const restRot = new Float64Array(local.length),
			restPos = new Float64Array(trans.length);
		forward_kinematics(restRot, restPos, src.parents, local, trans);
		for (let f = 0; f < frames; f++) {
			const t = 3 * (f * Js + hips),
				pp = 3 * (f * Js + parent);
			for (let k = 0; k < 3; k++) _v[k] = trans[t + k] - restPos[pp + k];
			quat_rotate(trans, quat_inv(_q, srcWorld, 0, 4 * (f * Js + parent)), _v, t);
		}
	}
	const motion: Motion = {
		names: [...src.names],
		parents: src.parents,
		offsets: plan.sourceOffsets,
		rotations: local,
		translations: trans,
		frameTime,
	};
	const back = from_dataset_frame(
		plan.reference === null ? motion : rerest(motion, inverses(plan.reference)),
		plan.frame,
	); // extra joints as in the reference pose
	const [rot, pos] = resample_local(back.rotations, back.translations, Js, frameTime, 1 / plan.frameTime);
	return finite_bvh(local_to_bvh(src, rot, pos, plan.frameTime), 'clip back on the source skeleton');
}
