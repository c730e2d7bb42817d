/**
 * Resampling a clip's local transforms to another frame rate (a BVH dropped into the
 * explorer may be 60 or 120 fps; the models were trained at 30): rotations by slerp,
 * translations linearly, frame k of the result at time k / fps.
 *
 * Layout as in skeleton/fk.ts: rotations [F*J*4] (w, x, y, z), translations [F*J*3].
 */
import { decode, encode, type PoseSpec } from './pose';

function slerp(out: Float64Array, o: number, q: Float64Array, a: number, b: number, t: number): void {
	let dot = q[a] * q[b] + q[a + 1] * q[b + 1] + q[a + 2] * q[b + 2] + q[a + 3] * q[b + 3];
	const sign = dot < 0 ? -1 : 1; // the shorter way round
	dot *= sign;
	let wa: number, wb: number;
	if (dot > 0.9995) {
		wa = 1 - t;
		wb = t * sign;
	} else {
		const angle = Math.acos(Math.min(1, dot)),
			s = Math.sin(angle);
		wa = Math.sin((1 - t) * angle) / s;
		wb = (Math.sin(t * angle) / s) * sign;
	}
	let n = 0;
	for (let k = 0; k < 4; k++) {
		out[o + k] = wa * q[a + k] + wb * q[b + k];
		n += out[o + k] * out[o + k];
	}
	n = Math.sqrt(n);
	for (let k = 0; k < 4; k++) out[o + k] /= n;
}

/**
 * Local transforms of `joints` joints sampled every `frameTime` seconds → the same motion
 * at `fps`. Returns the inputs themselves when the rate already matches (within 0.1 %).
 */
export function resample_local(
	rotations: Float64Array,
	translations: Float64Array,
	joints: number,
	frameTime: number,
	fps: number,
): [Float64Array, Float64Array] {
	const frames = rotations.length / (4 * joints);
	if (Math.abs(frameTime * fps - 1) < 1e-3 || frames < 2) return [rotations, translations];
	const duration = (frames - 1) * frameTime;
	const out = Math.floor(duration * fps + 1e-3) + 1; // BVH prints frame times to 7 decimals
	const rot = new Float64Array(out * joints * 4),
		pos = new Float64Array(out * joints * 3);
	for (let k = 0; k < out; k++) {
		const x = k / fps / frameTime,
			f = Math.min(frames - 2, Math.floor(x)),
			t = x - f;
		for (let j = 0; j < joints; j++) {
			slerp(rot, 4 * (k * joints + j), rotations, 4 * (f * joints + j), 4 * ((f + 1) * joints + j), t);
			for (let c = 0; c < 3; c++) {
				const a = translations[3 * (f * joints + j) + c],
					b = translations[3 * ((f + 1) * joints + j) + c];
				pos[3 * (k * joints + j) + c] = a + t * (b - a);
			}
		}
	}
	return [rot, pos];
}

/**
 * Pose vectors [F * D] of `spec`'s body starting at root0, sampled every `frameTime` → the
 * same motion at `fps`, as the models (encoders, CHMMs) trained at the dataset's rate read it;
 * the input itself when the rate already matches.
 */
export function resample_poses(
	spec: PoseSpec,
	poses: Float64Array,
	root0: ArrayLike<number>,
	frameTime: number,
	fps: number,
): Float64Array {
	if (Math.abs(frameTime * fps - 1) < 1e-3) return poses;
	const [local, translations] = decode(spec, poses, root0);
	const [rotations, positions] = resample_local(local, translations, spec.skeleton.names.length, frameTime, fps);
	return encode(spec, rotations, positions)[0];
}
