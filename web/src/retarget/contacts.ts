/**
 * Foot contacts kept through a retarget (training/retarget/contacts.py). Contacts are found
 * by the rule of IK's foot lock (skeleton/foot_contacts.ts: the ankle within 5 cm of its
 * foot's floor, a low percentile of that foot's heights, moving at most 1 cm per frame
 * horizontally, for at least 3 frames, all stated at 30 fps); on the retargeted body each
 * contact's foot is held at its mean horizontal position by an analytic two-bone IK of thigh
 * and shin (the foot keeps its world rotation), faded in and out over a few frames with a
 * raised cosine.
 *
 * Contacts are plain data: { foot: 0 | 1, first: 12, last: 25 } (frames inclusive).
 */
import { quat_between, quat_exp, quat_inv, quat_mul, quat_rotate } from '../math/quat';
import { CONTACT_FPS, contact_runs } from '../skeleton/foot_contacts';
import type { Skeleton } from '../skeleton/skeleton';

const BLEND_FRAMES = 4; // at 30 fps, as IK's LOCK_BLEND_FRAMES

export interface Contact {
	foot: number;
	first: number;
	last: number;
}

/** Ground contacts of each foot from feet [F * 2 * 3] (world, y up, cm). */
export function detect_contacts(feet: Float64Array, frameTime: number): Contact[] {
	const frames = feet.length / 6;
	const contacts = [0, 1].flatMap((foot) =>
		contact_runs(feet, frames, 6, 3 * foot, frameTime).map(([first, last]) => ({ foot, first, last })),
	);
	return contacts.sort((a, b) => a.first - b.first || a.foot - b.foot);
}

/** Joint positions [F*J*3] from world rotations [F*J*4] and the Hips' positions [F*3]. */
export function world_positions(
	skeleton: Skeleton,
	worldRot: Float64Array,
	hipsPos: Float64Array,
	hips: number,
): Float64Array {
	const J = skeleton.names.length,
		frames = worldRot.length / (4 * J);
	const positions = new Float64Array(frames * J * 3);
	for (let f = 0; f < frames; f++) {
		for (let k = 0; k < 3; k++) positions[3 * (f * J + hips) + k] = hipsPos[3 * f + k];
		for (let j = hips + 1; j < J; j++) {
			const p = skeleton.parents[j],
				o = 3 * (f * J + j);
			quat_rotate(positions, worldRot, skeleton.offsets, o, 4 * (f * J + p), 3 * j);
			for (let k = 0; k < 3; k++) positions[o + k] += positions[3 * (f * J + p) + k];
		}
	}
	return positions;
}

const _q = new Float64Array(4);
const _knee = new Float64Array(4);
const _a = new Float64Array(3);
const _b = new Float64Array(3);
const _axis = new Float64Array(3);

/**
 * Holds each contact's foot still on worldRot [F*J*4] (in place); legs = [thigh, shin, foot]
 * per foot; meanRot [J*4] (the mean pose's world rotations) gives straight legs a bend plane.
 */
export function pin_feet(
	skeleton: Skeleton,
	worldRot: Float64Array,
	hipsPos: Float64Array,
	legs: [number, number, number][],
	contacts: readonly Contact[],
	frameTime: number,
	meanRot: Float64Array,
): void {
	const J = skeleton.names.length,
		frames = worldRot.length / (4 * J);
	const positions = world_positions(skeleton, worldRot, hipsPos, skeleton.parents[legs[0][0]]);
	const blend = Math.max(1, Math.round(BLEND_FRAMES / (CONTACT_FPS * frameTime)));
	legs.forEach(([thigh, shin, ankle], foot) => {
		const weight = new Float64Array(frames),
			goal = new Float64Array(frames * 3);
		for (let t = 0; t < frames; t++) for (let k = 0; k < 3; k++) goal[3 * t + k] = positions[3 * (t * J + ankle) + k];
		for (const c of contacts) {
			if (c.foot !== foot) continue;
			let x = 0,
				z = 0;
			for (let t = c.first; t <= c.last; t++) {
				x += positions[3 * (t * J + ankle)];
				z += positions[3 * (t * J + ankle) + 2];
			}
			x /= c.last - c.first + 1;
			z /= c.last - c.first + 1;
			for (let t = Math.max(0, c.first - blend); t < Math.min(frames, c.last + blend + 1); t++) {
				const gap = t < c.first ? c.first - t : t > c.last ? t - c.last : 0;
				const w = 0.5 + 0.5 * Math.cos((Math.PI * gap) / (blend + 1));
				if (w > weight[t]) {
					weight[t] = w;
					goal[3 * t] = x;
					goal[3 * t + 2] = z;
				}
			}
		}
		const bendAxis = mean_bend_axis(skeleton, meanRot, thigh, shin, ankle);
		for (let t = 0; t < frames; t++) {
			if (weight[t] <= 0) continue;
			for (let k = 0; k < 3; k++) {
				const own = positions[3 * (t * J + ankle) + k];
				goal[3 * t + k] = own + weight[t] * (goal[3 * t + k] - own);
			}
			two_bone(worldRot, positions, J, t, thigh, shin, ankle, goal, bendAxis);
		}
	});
}

/** Turns thigh and shin of frame t (world rotations, in place) so the ankle reaches goal[3t]. */
function two_bone(
	worldRot: Float64Array,
	positions: Float64Array,
	J: number,
	t: number,
	thigh: number,
	shin: number,
	ankle: number,
	goal: Float64Array,
	bendAxis: Float64Array,
): void {
	const h = 3 * (t * J + thigh),
		k = 3 * (t * J + shin),
		a = 3 * (t * J + ankle),
		g = 3 * t;
	const upper = [positions[k] - positions[h], positions[k + 1] - positions[h + 1], positions[k + 2] - positions[h + 2]];
	const lower = [positions[a] - positions[k], positions[a + 1] - positions[k + 1], positions[a + 2] - positions[k + 2]];
	const l1 = Math.hypot(upper[0], upper[1], upper[2]),
		l2 = Math.hypot(lower[0], lower[1], lower[2]);
	const toGoal = Math.hypot(goal[g] - positions[h], goal[g + 1] - positions[h + 1], goal[g + 2] - positions[h + 2]);
	const reach = Math.min(Math.max(toGoal, Math.abs(l1 - l2) + 1e-6), (l1 + l2) * (1 - 1e-9));
	const clip = (v: number): number => Math.min(Math.max(v, -1.0), 1.0);
	const bendNow = Math.acos(clip((upper[0] * lower[0] + upper[1] * lower[1] + upper[2] * lower[2]) / (l1 * l2)));
	const bendGoal = Math.PI - Math.acos(clip((l1 * l1 + l2 * l2 - reach * reach) / (2 * l1 * l2)));
	_axis[0] = upper[1] * lower[2] - upper[2] * lower[1];
	_axis[1] = upper[2] * lower[0] - upper[0] * lower[2];
	_axis[2] = upper[0] * lower[1] - upper[1] * lower[0];
	if (Math.hypot(_axis[0], _axis[1], _axis[2]) < 1e-6 * l1 * l2)
		quat_rotate(_axis, worldRot, bendAxis, 0, 4 * (t * J + thigh)); // a straight leg: the mean pose's bend plane
	const n = Math.hypot(_axis[0], _axis[1], _axis[2]),
		turn = bendGoal - bendNow;
	for (let c = 0; c < 3; c++) _axis[c] *= turn / n;
	const kneeTurn = quat_exp(_knee, _axis);
	quat_mul(worldRot, kneeTurn, worldRot, 4 * (t * J + shin), 0, 4 * (t * J + shin));
	quat_rotate(_a, kneeTurn, lower);
	for (let c = 0; c < 3; c++) {
		_a[c] += positions[k + c] - positions[h + c]; // the reached ankle, from the hip
		_b[c] = goal[g + c] - positions[h + c];
	}
	quat_between(_q, _a, _b);
	quat_mul(worldRot, _q, worldRot, 4 * (t * J + thigh), 0, 4 * (t * J + thigh));
	quat_mul(worldRot, _q, worldRot, 4 * (t * J + shin), 0, 4 * (t * J + shin));
}

/** The knee's bend axis in the mean pose, in the thigh's frame. */
function mean_bend_axis(
	skeleton: Skeleton,
	meanRot: Float64Array,
	thigh: number,
	shin: number,
	ankle: number,
): Float64Array {
	const upper = quat_rotate(new Float64Array(3), meanRot, skeleton.offsets, 0, 4 * thigh, 3 * shin);
	const lower = quat_rotate(new Float64Array(3), meanRot, skeleton.offsets, 0, 4 * shin, 3 * ankle);
	const cross = Float64Array.of(
		upper[1] * lower[2] - upper[2] * lower[1],
		upper[2] * lower[0] - upper[0] * lower[2],
		upper[0] * lower[1] - upper[1] * lower[0],
	);
	return quat_rotate(cross, quat_inv(new Float64Array(4), meanRot, 0, 4 * thigh), cross);
}

/** Per contact: the largest horizontal distance (cm) of the foot from where the contact began; feet [F*2*3]. */
export function contact_drift(feet: Float64Array, contacts: readonly Contact[]): number[] {
	return contacts.map(({ foot, first, last }) => {
		let worst = 0;
		const s = 3 * (2 * first + foot);
		for (let t = first; t <= last; t++) {
			const o = 3 * (2 * t + foot);
			worst = Math.max(worst, Math.hypot(feet[o] - feet[s], feet[o + 2] - feet[s + 2]));
		}
		return worst;
	});
}
