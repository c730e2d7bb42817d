/**
 * A user's BVH as the app plays it (the one path in and out: docs/architecture.md, "A dropped
 * BVH"): the dataset's skeleton on any body as it is; any other humanoid retargeted onto the
 * dataset skeleton, so the models, IK and Analyse get pose vectors, while the viewport shows
 * the user's own rig (turned y up, in centimetres); a skeleton that cannot be mapped plays as
 * it is, the notice naming the limbs not found. The plan is kept so that exports can go back
 * onto the user's skeleton, frame rate, units and up axis.
 *
 *   const { clip, retarget } = load_own_motion(parse_bvh(text, 'walk.bvh'), 'walk.bvh', dataset);
 *   own_skeleton_bvh(retarget!, dataset, poses, root0, frameTime);   // an export on the user's rig
 */
import type { Mapping } from './names';
import { make_plan, type Plan, plan_notes, retarget, RetargetError, unretarget } from './transfer';
import { frame_rotation, motion_from_bvh, to_dataset_frame, UNITS } from './source';
import { quat_rotate } from '../math/quat';
import type { Bvh } from '../skeleton/bvh';
import { type Clip, clip_from_bvh } from '../skeleton/clip';
import { NonFiniteError } from '../skeleton/finite';
import { decode, encode, finite_poses, local_to_bvh } from '../skeleton/pose';
import type { DatasetSkeleton } from '../skeleton/skeleton_file';

/** What the app keeps of a retargeted clip: the plan and the words the clip panel shows. */
export interface OwnSkeleton {
	plan: Plan;
	source: string; // the file name
	summary: string; // e.g. 'retargeted from its own skeleton: 21 joints mapped (y up, cm, legs ×0.965); folded in: Spine1, …'
}

/** `mapping`: one the user saved or edited for this skeleton, instead of the automatic one. */
export function load_own_motion(
	bvh: Bvh,
	name: string,
	dataset: DatasetSkeleton | null,
	mapping?: Mapping,
): { clip: Clip; retarget: OwnSkeleton | null } {
	const clip = clip_from_bvh(bvh, name, dataset);
	if (dataset === null) return { clip, retarget: null };
	let plan: Plan;
	try {
		plan = make_plan(bvh, dataset.spec, name, { mapping: clip.mismatch === null ? undefined : mapping });
	} catch (error) {
		if (!(error instanceof RetargetError)) throw error;
		return { clip: { ...clip, mismatch: `${clip.mismatch}; ${error.reason}` }, retarget: null };
	}
	// The dataset's own skeleton in its frame (y up, cm) plays as it is, on its own body; in
	// another (z up, metres) it goes the retarget's way, which turns and scales it.
	if (plan.sameSkeleton && plan.frame.up === 'y' && plan.frame.units === 'cm') return { clip, retarget: null };
	let poses: Float64Array, root0: Float64Array;
	try {
		[poses, root0] = encode(dataset.spec, ...retarget(plan, dataset.spec, bvh));
	} catch (error) {
		// Played on its own rig without pose vectors, the notice naming the number that failed.
		if (!(error instanceof NonFiniteError)) throw error;
		const mismatch = [clip.mismatch, error.message].filter((m) => m !== null).join('; ');
		return { clip: { ...clip, mismatch, body: null, encoded: null }, retarget: null };
	}
	const shown = clip_from_bvh(upright(bvh, plan), name, null);
	const folded = bvh.names.filter((n) => !Object.values(plan.mapping).includes(n));
	const held = dataset.spec.skeleton.names.slice(dataset.spec.hips + 1).filter((n) => !(n in plan.mapping));
	const summary =
		`retargeted from its own skeleton: ${Object.keys(plan.mapping).length} joints mapped ` +
		`(${plan.frame.up} up, ${plan.frame.units}, legs ×${plan.scale.toFixed(3)}, feet kept on their contacts)` +
		(folded.length > 0 ? `; folded into mapped joints: ${folded.join(', ')}` : '') +
		(held.length > 0 ? `; held at the training mean: ${held.join(', ')}` : '') +
		plan_notes(plan, dataset.spec.skeleton)
			.map((note) => `; ${note}`)
			.join('');
	return {
		clip: { ...shown, mismatch: null, body: summary, encoded: { poses, root0, spec: dataset.spec } },
		retarget: { plan, source: name, summary },
	};
}

/** The clip on its own skeleton, turned y up and in centimetres, as the viewport shows it. */
function upright(bvh: Bvh, plan: Plan): Bvh {
	const motion = to_dataset_frame(motion_from_bvh(bvh), plan.frame);
	const c = frame_rotation(plan.frame),
		scale = UNITS[plan.frame.units];
	const endSites = new Map(
		[...bvh.endSites].map(([j, site]) => {
			const out = quat_rotate(new Float64Array(3), c, site);
			return [j, out.map((v) => v * scale)] as [number, Float64Array];
		}),
	);
	return local_to_bvh(
		{ ...bvh, offsets: motion.offsets, endSites },
		motion.rotations,
		motion.translations,
		bvh.frameTime,
	);
}

/** Pose vectors [F * D] of the dataset skeleton, sampled every `frameTime`, as a BVH on the user's own skeleton. */
export function own_skeleton_bvh(
	own: OwnSkeleton,
	dataset: DatasetSkeleton,
	poses: Float64Array,
	root0: ArrayLike<number>,
	frameTime: number,
): Bvh {
	const [rotations, translations] = decode(dataset.spec, poses, root0);
	return unretarget(own.plan, dataset.spec, rotations, translations, frameTime);
}

/**
 * The clip panel's line on pose vectors: "available" only when every number is finite (a
 * model's or an edit's output can hold NaN too), else what failed, naming frame and feature.
 */
export function pose_vectors_note(clip: Clip, retargeted: boolean): { ok: boolean; text: string } {
	const lead = retargeted ? 'Retargeted onto the dataset skeleton' : 'Dataset skeleton';
	if (clip.encoded === null) return { ok: false, text: `${lead}: no pose vectors.` };
	const { spec, poses, root0 } = clip.encoded;
	try {
		finite_poses(spec, poses, root0, clip.name);
	} catch (error) {
		if (!(error instanceof NonFiniteError)) throw error;
		return { ok: false, text: `${lead}, but its pose vectors are not finite: ${error.message}.` };
	}
	return { ok: true, text: `${lead}: pose vectors (${spec.dim}-D) available.` };
}
