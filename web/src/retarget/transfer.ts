/**
 * World-space rotation transfer between a user's skeleton and the dataset's, the arithmetic
 * of training/retarget/transfer.py (its docstring has the derivation):
 *
 *   B_j = S_j ⊗ M_j            bind: the dataset's mean pose M swung onto the source's rest bones
 *   W_j = W_src(j) ⊗ C⁻¹ ⊗ B_j  every frame (C: the yaw turning the source's rest pose to face +z)
 *   W_src(s) = W_j ⊗ B_j⁻¹ ⊗ C  the inverse, extra source joints at rest
 *
 * A plan is computed once per clip and is plain data (JSON-safe but for typed arrays):
 *
 *   const plan = make_plan(bvh, spec, 'clip.bvh');      // throws RetargetError naming missing limbs
 *   const [rotations, translations] = retarget(plan, spec, bvh);   // dataset skeleton, source frame rate
 *   const back = unretarget(plan, spec, rotations, translations, 1 / 30);  // a Bvh on the user's skeleton
 */
import { quat_between, quat_exp, quat_from_yaw, quat_inv, quat_mul, quat_rotate } from '../math/quat';
import type { Bvh } from '../skeleton/bvh';
import { forward_kinematics } from '../skeleton/fk';
import { local_to_bvh, type PoseSpec } from '../skeleton/pose';
import { resample_local } from '../skeleton/resample';
import { HIPS_NAME, type Skeleton } from '../skeleton/skeleton';
import { detect_contacts, pin_feet } from './contacts';
import { auto_mapping, dataset_joints, type Mapping, mapping_problem, SIDES } from './names';
import { detect_frame, type Frame, from_dataset_frame, leg_length, type Motion, motion_from_bvh, motion_world, rest_positions, to_dataset_frame } from './source';

/** A skeleton that cannot be retargeted; the message names the file and the limbs not found. */
export class RetargetError extends Error {
	constructor(readonly source: string, readonly reason: string) {
		super(`${source}: ${reason}`);
		this.name = 'RetargetError';
	}
}

const PRIMARY: Record<string, readonly string[]> = { Hips: ['Spine', 'Chest', 'Neck'], Spine: ['Chest', 'Neck'], Chest: ['Neck', 'Head'], Neck: ['Head'] };
for (const s of Object.keys(SIDES)) {
	for (const [a, b] of [['Shoulder', 'UpperArm'], ['UpperArm', 'LowerArm'], ['LowerArm', 'Hand'], ['UpperLeg', 'LowerLeg'], ['LowerLeg', 'Foot'], ['Foot', 'Toes']]) {
		PRIMARY[`${a}_${s}`] = [`${b}_${s}`];
	}
}
const ACROSS: Record<string, readonly [string, string]> = { Hips: ['UpperLeg_L', 'UpperLeg_R'], Chest: ['UpperArm_L', 'UpperArm_R'] };
const IDENTITY = Float64Array.of(1, 0, 0, 0);
const UP = Float64Array.of(0, 1, 0);

export interface Plan {
	mapping: Mapping; // dataset joint → source joint
	frame: Frame; // the source file's up axis and units
	source: Skeleton; // the source's hierarchy in its file's units and axes (for writing back)
	sourceOffsets: Float64Array; // [Js*3] y up, cm
	facing: Float64Array; // [4] C
	bind: Float64Array; // [Jt*4] B_j, identity where unmapped
	primary: Int32Array; // [Jt] the child whose bone j is swung onto the source's every frame, or -1
	scale: number; // dataset leg length / source leg length
	origin: Float64Array; // [3] the clip's first Hips position (y up, cm): the trajectory scales about it
	ground: number; // the clip's floor height (y up, cm), kept
	frameTime: number; // the source's
	sameSkeleton: boolean; // the dataset's joints and hierarchy: rotations are copied
}

/** (dataset index, source index) of every mapped joint, in dataset order. */
function mapped_pairs(plan: Plan, target: Skeleton): [number, number][] {
	return target.names.flatMap((n, j) => (n in plan.mapping ? [[j, plan.source.names.indexOf(plan.mapping[n])] as [number, number]] : []));
}

/** World rotations [Jt*4] and positions [Jt*3] of the dataset's mean pose, facing +z at the origin. */
export function mean_pose_world(spec: PoseSpec): [Float64Array, Float64Array] {
	const translations = spec.skeleton.offsets.slice();
	translations.fill(0, 0, 3 * (spec.hips + 1));
	const worldRot = new Float64Array(spec.reference.length), worldPos = new Float64Array(translations.length);
	forward_kinematics(worldRot, worldPos, spec.skeleton.parents, spec.reference, translations);
	return [worldRot, worldPos];
}

function same_hierarchy(a: Skeleton, b: Skeleton): boolean {
	return a.names.length === b.names.length && a.names.every((n, j) => n === b.names[j] && a.parents[j] === b.parents[j]);
}

function sub(v: Float64Array, i: number, j: number): Float64Array {
	return Float64Array.of(v[3 * i] - v[3 * j], v[3 * i + 1] - v[3 * j + 1], v[3 * i + 2] - v[3 * j + 2]);
}

/** The plan for retargeting `bvh`'s skeleton onto `spec`'s (a mapping, up axis or units may be given). */
export function make_plan(
	bvh: Bvh, spec: PoseSpec, source: string,
	options: { mapping?: Mapping; up?: string | null; units?: string | null } = {},
): Plan {
	const target = spec.skeleton;
	const same = same_hierarchy(bvh, target);
	const mapping = options.mapping ?? (same
		? Object.fromEntries(dataset_joints().filter((n) => target.names.includes(n)).map((n) => [n, n]))
		: auto_mapping(bvh.names, bvh.parents));
	const problem = mapping_problem(mapping, bvh.names);
	if (problem !== null) throw new RetargetError(source, problem);
	const raw = motion_from_bvh(bvh);
	let frame: Frame;
	try {
		frame = detect_frame(raw, mapping, options.up ?? null, options.units ?? null);
	} catch (error) {
		throw new RetargetError(source, (error as Error).message);
	}
	const motion = to_dataset_frame(raw, frame);
	const scale = target_leg(spec) / leg_length(motion.names, motion.parents, motion.offsets, mapping);
	const Jt = target.names.length;
	const bind = new Float64Array(4 * Jt).map((_, i) => (i % 4 === 0 ? 1 : 0));
	const primary = new Int32Array(Jt).fill(-1);
	const [, worldPos] = motion_world(motion);
	const hips = motion.names.indexOf(mapping[HIPS_NAME]);
	let ground = Infinity;
	for (let i = 1; i < worldPos.length; i += 3) ground = Math.min(ground, worldPos[i]);
	const plan: Plan = {
		mapping, frame, source: bvh, sourceOffsets: motion.offsets, facing: IDENTITY.slice(), bind, primary, scale,
		origin: worldPos.slice(3 * hips, 3 * hips + 3), ground, frameTime: bvh.frameTime, sameSkeleton: same,
	};
	if (same) return plan;
	const rest = rest_positions(motion.parents, motion.offsets);
	const index = (joint: string): number => motion.names.indexOf(mapping[joint]);
	const across = sub(rest, index('UpperLeg_L'), index('UpperLeg_R'));
	const forward = Float64Array.of(across[1] * UP[2] - across[2] * UP[1], across[2] * UP[0] - across[0] * UP[2], across[0] * UP[1] - across[1] * UP[0]);
	quat_from_yaw(plan.facing, -Math.atan2(forward[0], forward[2]));
	const [meanRot, meanPos] = mean_pose_world(spec);
	const swings = new Map<string, Float64Array>();
	target.names.forEach((name, j) => {
		if (!(name in mapping)) return;
		const child = (PRIMARY[name] ?? []).find((p) => p in mapping);
		let s: Float64Array;
		if (child === undefined) {
			const ancestor = mapped_parent(target, j, mapping);
			s = (ancestor !== null ? swings.get(target.names[ancestor]) : undefined) ?? IDENTITY.slice();
		} else {
			const p = target.names.indexOf(child);
			const alongS = quat_rotate(new Float64Array(3), plan.facing, sub(rest, index(child), index(name)));
			s = quat_between(new Float64Array(4), sub(meanPos, p, j), alongS);
			const pair = ACROSS[name];
			if (pair !== undefined && pair.every((n) => n in mapping)) {
				const [left, right] = pair.map((n) => target.names.indexOf(n));
				const acrossT = quat_rotate(new Float64Array(3), s, sub(meanPos, left, right));
				const acrossS = quat_rotate(new Float64Array(3), plan.facing, sub(rest, index(pair[0]), index(pair[1])));
				quat_mul(s, turn_about(alongS, acrossT, acrossS), s);
			}
			if (pair === undefined && target.parents[p] === j) primary[j] = p; // swung onto the source's bone every frame
		}
		swings.set(name, s);
		quat_mul(bind, s, meanRot, 4 * j, 0, 4 * j);
	});
	return plan;
}

function target_leg(spec: PoseSpec): number {
	const names = spec.skeleton.names;
	return leg_length(names, spec.skeleton.parents, spec.skeleton.offsets, Object.fromEntries(names.map((n) => [n, n])));
}

/** The rotation about `axis` taking a's component across the axis onto b's. */
function turn_about(axis: Float64Array, a: Float64Array, b: Float64Array): Float64Array {
	const l = Math.hypot(axis[0], axis[1], axis[2]);
	const n = [axis[0] / l, axis[1] / l, axis[2] / l];
	const da = a[0] * n[0] + a[1] * n[1] + a[2] * n[2], db = b[0] * n[0] + b[1] * n[1] + b[2] * n[2];
	const u = [a[0] - da * n[0], a[1] - da * n[1], a[2] - da * n[2]], v = [b[0] - db * n[0], b[1] - db * n[1], b[2] - db * n[2]];
	const cross = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
	const angle = Math.atan2(n[0] * cross[0] + n[1] * cross[1] + n[2] * cross[2], u[0] * v[0] + u[1] * v[1] + u[2] * v[2]);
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

/**
 * The source clip on the dataset skeleton: local rotations [F*Jt*4] and translations
 * [F*Jt*3] at the source's frame rate (joint_Root at identity and the origin).
 */
export function retarget(plan: Plan, spec: PoseSpec, bvh: Bvh, contacts = true): [Float64Array, Float64Array] {
	const target = spec.skeleton, Jt = target.names.length, Js = plan.source.names.length;
	const motion = to_dataset_frame(motion_from_bvh(bvh), plan.frame);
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
			const p = plan.primary[j];
			if (p >= 0) {
				quat_rotate(_v, worldRot, target.offsets, 0, o, 3 * p);
				const c = 3 * (f * Js + sourceOf(p)), b = 3 * (f * Js + s);
				for (let k = 0; k < 3; k++) _w[k] = srcPos[c + k] - srcPos[b + k];
				quat_mul(worldRot, quat_between(_q, _v, _w), worldRot, o, 0, o);
			}
		}
		worldRot.set(IDENTITY, 4 * f * Jt);
		for (let j = 1; j < Jt; j++) {
			if (!mapped[j]) quat_mul(worldRot, worldRot, spec.reference, 4 * (f * Jt + j), 4 * (f * Jt + target.parents[j]), 4 * j);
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
			feetSource.forEach((s, k) => feet.set(srcPos.subarray(3 * (f * Js + s), 3 * (f * Js + s) + 3), 3 * (2 * f + k)));
		}
		const legs = Object.keys(SIDES).map((s) => ['UpperLeg', 'LowerLeg', 'Foot'].map((part) => target.names.indexOf(`${part}_${s}`)) as [number, number, number]);
		pin_feet(target, worldRot, hipsPos, legs, detect_contacts(feet, motion.frameTime), motion.frameTime, mean_pose_world(spec)[0]);
	}
	return to_locals(target, worldRot, hipsPos, spec.hips);
}

function to_locals(target: Skeleton, worldRot: Float64Array, hipsPos: Float64Array, hips: number): [Float64Array, Float64Array] {
	const J = target.names.length, frames = worldRot.length / (4 * J);
	const rotations = worldRot.slice(), translations = new Float64Array(frames * J * 3);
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
export function unretarget(plan: Plan, spec: PoseSpec, rotations: Float64Array, translations: Float64Array, frameTime: number): Bvh {
	const target = spec.skeleton, Jt = target.names.length, src = plan.source, Js = src.names.length;
	const worldRot = new Float64Array(rotations.length), worldPos = new Float64Array(translations.length);
	forward_kinematics(worldRot, worldPos, target.parents, rotations, translations);
	const frames = worldRot.length / (4 * Jt);
	const bindOf = new Int32Array(Js).fill(-1);
	for (const [j, s] of mapped_pairs(plan, target)) bindOf[s] = j;
	const srcWorld = new Float64Array(frames * Js * 4), local = new Float64Array(frames * Js * 4);
	const trans = new Float64Array(frames * Js * 3);
	const hips = src.names.indexOf(plan.mapping[HIPS_NAME]), parent = src.parents[hips];
	const bindInv = new Float64Array(4), wanted = new Float64Array(4), position = new Float64Array(3);
	for (let f = 0; f < frames; f++) {
		for (let s = 0; s < Js; s++) {
			const o = 4 * (f * Js + s), p = src.parents[s], po = 4 * (f * Js + p);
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
	if (parent >= 0) { // extra joints above the Hips (a dummy root) stay at rest: undo them
		const restRot = new Float64Array(local.length), restPos = new Float64Array(trans.length);
		forward_kinematics(restRot, restPos, src.parents, local, trans);
		for (let f = 0; f < frames; f++) {
			const t = 3 * (f * Js + hips), pp = 3 * (f * Js + parent);
			for (let k = 0; k < 3; k++) _v[k] = trans[t + k] - restPos[pp + k];
			quat_rotate(trans, quat_inv(_q, srcWorld, 0, 4 * (f * Js + parent)), _v, t);
		}
	}
	const motion: Motion = { names: [...src.names], parents: src.parents, offsets: plan.sourceOffsets, rotations: local, translations: trans, frameTime };
	const back = from_dataset_frame(motion, plan.frame);
	const [rot, pos] = resample_local(back.rotations, back.translations, Js, frameTime, 1 / plan.frameTime);
	return local_to_bvh(src, rot, pos, plan.frameTime);
}
