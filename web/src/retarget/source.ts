/**
 * A user's clip in the dataset's frame, y up and centimetres (training/retarget/source.py).
 * "Up" is the signed axis closest to feet → head averaged over the frames (not the rest
 * pose: the dataset's own lies along x); the unit is the one that makes the leg (hip →
 * knee → ankle at rest) closest to an adult's. Both can be overridden.
 *
 * A motion is plain data, transforms laid out as in skeleton/fk.ts:
 *
 *   { names, parents: Int32Array [J], offsets: Float64Array [J*3],
 *     rotations: Float64Array [F*J*4], translations: Float64Array [F*J*3], frameTime }
 *
 * A change of basis by rotation c and scale s keeps the motion: offsets and translations
 * become s c·t, local rotations c q c⁻¹, so world positions become s c·p.
 *
 * A rig whose rest pose does not stand (Character Creator's: every bone along +y) is aligned
 * in its clip's first frame that does (`reference_pose`), read as the rest pose of a skeleton
 * whose joint frames are turned by that frame's world rotations (`rerest`).
 */
import { quat_between, quat_inv, quat_mul, quat_rotate } from '../math/quat';
import type { Bvh } from '../skeleton/bvh';
import { bvh_to_local, forward_kinematics } from '../skeleton/fk';
import { type Mapping, SIDES } from './names';

export const UNITS: Record<string, number> = { cm: 1.0, m: 100.0, mm: 0.1, in: 2.54 }; // centimetres per file unit
export const UP_AXES: Record<string, readonly [number, number, number]> = {
	y: [0, 1, 0],
	z: [0, 0, 1],
	x: [1, 0, 0],
	'-y': [0, -1, 0],
	'-z': [0, 0, -1],
	'-x': [-1, 0, 0],
};
const ADULT_LEG_CM = 80.0; // hip → ankle of the dataset's performers (80.1 cm)
const Y = Float64Array.of(0, 1, 0);

export interface Motion {
	names: string[];
	parents: Int32Array;
	offsets: Float64Array;
	rotations: Float64Array;
	translations: Float64Array;
	frameTime: number;
}

/** How a file's space maps to the dataset's: x_dataset = scale · c · x_file. */
export interface Frame {
	up: string; // a key of UP_AXES
	units: string; // a key of UNITS
}

export function motion_from_bvh(bvh: Bvh): Motion {
	const [rotations, translations] = bvh_to_local(bvh);
	return {
		names: [...bvh.names],
		parents: bvh.parents,
		offsets: bvh.offsets,
		rotations,
		translations,
		frameTime: bvh.frameTime,
	};
}

export function frame_count(motion: Pick<Motion, 'names' | 'rotations'>): number {
	return motion.rotations.length / (4 * motion.names.length);
}

/** World rotations [F*J*4] and positions [F*J*3]. */
export function motion_world(motion: Motion): [Float64Array, Float64Array] {
	const worldRot = new Float64Array(motion.rotations.length),
		worldPos = new Float64Array(motion.translations.length);
	forward_kinematics(worldRot, worldPos, motion.parents, motion.rotations, motion.translations);
	return [worldRot, worldPos];
}

/** World positions [J*3] of the rest pose: every rotation identity, the offsets. */
export function rest_positions(parents: Int32Array, offsets: Float64Array): Float64Array {
	const identity = new Float64Array(4 * parents.length).map((_, i) => (i % 4 === 0 ? 1 : 0));
	const worldRot = new Float64Array(identity.length),
		worldPos = new Float64Array(offsets.length);
	forward_kinematics(worldRot, worldPos, parents, identity, offsets);
	return worldPos;
}

export function frame_rotation(frame: Frame): Float64Array {
	return quat_between(new Float64Array(4), UP_AXES[frame.up], Y);
}

/** Hip → knee → ankle at rest (file units), the mean of both legs, through any extra joints. */
export function leg_length(
	names: readonly string[],
	parents: Int32Array,
	offsets: Float64Array,
	mapping: Mapping,
): number {
	const rest = rest_positions(parents, offsets);
	let total = 0;
	for (const side of Object.keys(SIDES)) {
		const top = names.indexOf(mapping[`UpperLeg_${side}`]);
		for (let j = names.indexOf(mapping[`Foot_${side}`]); j !== top && j > 0; j = parents[j]) {
			const p = parents[j];
			total += Math.hypot(
				rest[3 * j] - rest[3 * p],
				rest[3 * j + 1] - rest[3 * p + 1],
				rest[3 * j + 2] - rest[3 * p + 2],
			);
		}
	}
	return total / Object.keys(SIDES).length;
}

export function detect_units(motion: Motion, mapping: Mapping): string {
	const leg = leg_length(motion.names, motion.parents, motion.offsets, mapping);
	let best = 'cm';
	for (const u of Object.keys(UNITS)) {
		if (Math.abs(Math.log((leg * UNITS[u]) / ADULT_LEG_CM)) < Math.abs(Math.log((leg * UNITS[best]) / ADULT_LEG_CM)))
			best = u;
	}
	return best;
}

export function detect_up(motion: Motion, mapping: Mapping): string {
	const [, positions] = motion_world(motion);
	const J = motion.names.length,
		frames = frame_count(motion);
	const head = motion.names.indexOf(mapping.Head),
		left = motion.names.indexOf(mapping.Foot_L),
		right = motion.names.indexOf(mapping.Foot_R);
	const rise = [0, 0, 0];
	for (let f = 0; f < frames; f++) {
		for (let k = 0; k < 3; k++) {
			const feet = 0.5 * (positions[3 * (f * J + left) + k] + positions[3 * (f * J + right) + k]);
			rise[k] += (positions[3 * (f * J + head) + k] - feet) / frames;
		}
	}
	let best = 'y',
		score = -Infinity;
	for (const [key, axis] of Object.entries(UP_AXES)) {
		const dot = axis[0] * rise[0] + axis[1] * rise[1] + axis[2] * rise[2];
		if (dot > score) [best, score] = [key, dot];
	}
	return best;
}

/** The file's frame, detected where not given; throws naming a bad override. */
export function detect_frame(
	motion: Motion,
	mapping: Mapping,
	up: string | null = null,
	units: string | null = null,
): Frame {
	if (up !== null && !(up in UP_AXES))
		throw new Error(`up axis '${up}': expected one of ${Object.keys(UP_AXES).join(', ')}`);
	if (units !== null && !(units in UNITS))
		throw new Error(`units '${units}': expected one of ${Object.keys(UNITS).join(', ')}`);
	return { up: up ?? detect_up(motion, mapping), units: units ?? detect_units(motion, mapping) };
}

export function to_dataset_frame(motion: Motion, frame: Frame): Motion {
	return change_basis(motion, frame_rotation(frame), UNITS[frame.units]);
}

export function from_dataset_frame(motion: Motion, frame: Frame): Motion {
	const c = frame_rotation(frame);
	return change_basis(motion, quat_inv(c, c), 1.0 / UNITS[frame.units]);
}

function change_basis(motion: Motion, c: Float64Array, scale: number): Motion {
	const cInv = quat_inv(new Float64Array(4), c);
	const scaled = (v: Float64Array): Float64Array => {
		const out = new Float64Array(v.length);
		for (let i = 0; i < v.length; i += 3) {
			quat_rotate(out, c, v, i, 0, i);
			out[i] *= scale;
			out[i + 1] *= scale;
			out[i + 2] *= scale;
		}
		return out;
	};
	const rotations = new Float64Array(motion.rotations.length);
	for (let i = 0; i < rotations.length; i += 4) {
		quat_mul(rotations, c, motion.rotations, i, 0, i);
		quat_mul(rotations, rotations, cInv, i, i, 0);
	}
	return {
		...motion,
		names: [...motion.names],
		offsets: scaled(motion.offsets),
		rotations,
		translations: scaled(motion.translations),
	};
}

/** Whether the pose `positions` [J*3] (y up) stands: each ankle at least half its leg (hip → knee → ankle) below its hip. */
export function stands(positions: ArrayLike<number>, names: readonly string[], mapping: Mapping, o = 0): boolean {
	return Object.keys(SIDES).every((side) => {
		const [hip, knee, ankle] = ['UpperLeg', 'LowerLeg', 'Foot'].map(
			(part) => o + 3 * names.indexOf(mapping[`${part}_${side}`]),
		);
		const length = (a: number, b: number): number =>
			Math.hypot(positions[a] - positions[b], positions[a + 1] - positions[b + 1], positions[a + 2] - positions[b + 2]);
		return positions[hip + 1] - positions[ankle + 1] >= 0.5 * (length(knee, hip) + length(ankle, knee));
	});
}

/**
 * The frame (its index and world rotations [J*4]) to align a rig in (y up): null while the
 * rest pose stands, else the clip's first frame that does (null when none does).
 */
export function reference_pose(motion: Motion, mapping: Mapping): { frame: number; rotations: Float64Array } | null {
	if (stands(rest_positions(motion.parents, motion.offsets), motion.names, mapping)) return null;
	const [worldRot, worldPos] = motion_world(motion);
	const J = motion.names.length;
	for (let f = 0; f < frame_count(motion); f++) {
		if (stands(worldPos, motion.names, mapping, 3 * f * J))
			return { frame: f, rotations: worldRot.slice(4 * f * J, 4 * (f + 1) * J) };
	}
	return null;
}

/**
 * The same motion on a skeleton whose rest pose is `reference` (world rotations [J*4]): each
 * joint's frame turned by its R, so offsets and translations become R_parent·t and local
 * rotations R_parent q R⁻¹, world positions staying put. rerest by the inverse rotations undoes it.
 */
export function rerest(motion: Motion, reference: Float64Array): Motion {
	const J = motion.names.length,
		frames = frame_count(motion);
	const parent = new Float64Array(4 * J);
	motion.parents.forEach((p, j) => {
		parent.set(p >= 0 ? reference.subarray(4 * p, 4 * p + 4) : Float64Array.of(1, 0, 0, 0), 4 * j);
	});
	const offsets = new Float64Array(motion.offsets.length);
	for (let j = 0; j < J; j++) quat_rotate(offsets, parent, motion.offsets, 3 * j, 4 * j, 3 * j);
	const rotations = new Float64Array(motion.rotations.length),
		translations = new Float64Array(motion.translations.length);
	const inverse = new Float64Array(4);
	for (let f = 0; f < frames; f++) {
		for (let j = 0; j < J; j++) {
			const q = 4 * (f * J + j);
			quat_mul(rotations, parent, motion.rotations, q, 4 * j, q);
			quat_mul(rotations, rotations, quat_inv(inverse, reference, 0, 4 * j), q, q, 0);
			quat_rotate(translations, parent, motion.translations, 3 * (f * J + j), 4 * j, 3 * (f * J + j));
		}
	}
	return { ...motion, names: [...motion.names], offsets, rotations, translations };
}
