/**
 * Ground contacts of one foot: the one rule that IK's foot lock (ik/sequence.ts) and the
 * retargeter (retarget/contacts.ts, training/retarget/contacts.py) use. A frame is in
 * contact when the ankle is at most `heightCm` above that foot's own floor and moves at most
 * `speedCm` per frame horizontally (central difference), for at least `minFrames` frames in
 * a row; speed and duration are stated at 30 fps and scaled to the clip's frame time.
 *
 * Each foot gets its own floor, the FLOOR_PERCENTILE-th percentile of its ankle heights, not
 * the lowest ankle of both feet over the clip: on real captures one foot's brief dip (a
 * marker glitch, a toe through the floor, a deeper step) would otherwise lift the whole clip
 * of the other foot, and the rest of its own, out of contact (CMU salsa_01 on its Daz rig:
 * the right ankle dips to −0.2 cm for 9 of 2,243 frames, 5.6 cm below its 1st percentile,
 * and the lowest of both feet found no contact at all). Only horizontal speed counts: a
 * planted foot's ankle still rises and sinks as the heel rolls, and that is no slide to
 * hold against.
 */

export interface ContactOptions {
	heightCm: number; // the ankle at most this far above its foot's floor
	speedCm: number; // and moving at most this far per frame horizontally at 30 fps (central difference)
	minFrames: number; // for at least this many consecutive frames at 30 fps (as long in time at another rate)
}

export const CONTACT_DEFAULTS: ContactOptions = { heightCm: 5.0, speedCm: 1.0, minFrames: 3 };
export const CONTACT_FPS = 30; // the frame rate speed and duration are stated at

/**
 * The percentile of a foot's ankle heights taken as its floor. Low enough to sit inside the
 * stance phases' heights (each foot of a walk stands for a third of the frames or more, a
 * dancer's standing foot longer), high enough that a dip shorter than 5 % of the clip does
 * not lower it.
 */
export const FLOOR_PERCENTILE = 5;

/**
 * The q-th percentile (0–100) of `values`, linear between the two nearest ranks (numpy's
 * default); spelled out here and in contacts.py so both languages round alike.
 */
export function percentile(values: ArrayLike<number>, q: number): number {
	const sorted = Float64Array.from(values).sort();
	const at = (sorted.length - 1) * (q / 100),
		below = Math.floor(at);
	const above = Math.min(below + 1, sorted.length - 1);
	return sorted[below] + (sorted[above] - sorted[below]) * (at - below);
}

/**
 * The runs [first, last] (inclusive) of frames in ground contact of one foot, whose world
 * position (y up, cm) in frame t is positions[stride * t + offset + 0..2].
 */
export function contact_runs(
	positions: Float64Array,
	frames: number,
	stride: number,
	offset: number,
	frameTime: number,
	options: Partial<ContactOptions> = {},
): [number, number][] {
	const { heightCm, speedCm, minFrames } = { ...CONTACT_DEFAULTS, ...options };
	const runs: [number, number][] = [];
	if (frames === 0) return runs;
	const heights = Float64Array.from({ length: frames }, (_, t) => positions[stride * t + offset + 1]);
	const floor = percentile(heights, FLOOR_PERCENTILE);
	const speedLimit = speedCm * CONTACT_FPS * frameTime; // cm per frame of this clip
	const shortest = Math.max(1, Math.round(minFrames / (CONTACT_FPS * frameTime)));
	let run = -1; // first frame of the current run of contact frames
	for (let t = 0; t <= frames; t++) {
		let contact = false;
		if (t < frames) {
			const before = Math.max(0, t - 1),
				after = Math.min(frames - 1, t + 1),
				span = Math.max(after - before, 1);
			const a = stride * before + offset,
				b = stride * after + offset;
			const speed = Math.hypot(positions[b] - positions[a], positions[b + 2] - positions[a + 2]) / span;
			contact = heights[t] - floor <= heightCm && speed <= speedLimit;
		}
		if (contact && run < 0) run = t;
		if (!contact && run >= 0) {
			if (t - run >= shortest) runs.push([run, t - 1]);
			run = -1;
		}
	}
	return runs;
}
