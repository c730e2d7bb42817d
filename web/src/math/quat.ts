/**
 * Quaternion helpers on flat number arrays; the same names and formulas as
 * training/data/quat.py, so the two can be read side by side.
 *
 * Convention (docs/pose-representation.md): **w, x, y, z**, Hamilton product, rotating
 * column vectors (v' = q v q*). three.js stores x, y, z, w; only web/src/render converts.
 *
 * Every function writes into `out` and takes an optional element offset per array, so
 * struct-of-arrays buffers ([J*4] rotations, [J*3] positions) are used in place:
 *
 *   quat_mul(worldRot, worldRot, localRot, 4 * j, 4 * parent, 4 * j);
 *
 * Inputs are read before `out` is written, so `out` may alias any input.
 */
import type { NumArray } from './vec3';

export type Axis = 0 | 1 | 2;
export type EulerOrder = 'XYZ' | 'XZY' | 'YXZ' | 'YZX' | 'ZXY' | 'ZYX';

export const AXIS_INDEX: Readonly<Record<string, Axis>> = { X: 0, Y: 1, Z: 2 };

export function quat_mul<T extends NumArray>(
	out: T,
	a: ArrayLike<number>,
	b: ArrayLike<number>,
	o = 0,
	ai = 0,
	bi = 0,
): T {
	const aw = a[ai],
		ax = a[ai + 1],
		ay = a[ai + 2],
		az = a[ai + 3];
	const bw = b[bi],
		bx = b[bi + 1],
		by = b[bi + 2],
		bz = b[bi + 3];
	out[o] = aw * bw - ax * bx - ay * by - az * bz;
	out[o + 1] = aw * bx + ax * bw + ay * bz - az * by;
	out[o + 2] = aw * by - ax * bz + ay * bw + az * bx;
	out[o + 3] = aw * bz + ax * by - ay * bx + az * bw;
	return out;
}

/** Inverse of a unit quaternion (its conjugate). */
export function quat_inv<T extends NumArray>(out: T, q: ArrayLike<number>, o = 0, qi = 0): T {
	out[o] = q[qi];
	out[o + 1] = -q[qi + 1];
	out[o + 2] = -q[qi + 2];
	out[o + 3] = -q[qi + 3];
	return out;
}

export function quat_normalize<T extends NumArray>(out: T, q: ArrayLike<number>, o = 0, qi = 0): T {
	const w = q[qi],
		x = q[qi + 1],
		y = q[qi + 2],
		z = q[qi + 3];
	const n = Math.sqrt(w * w + x * x + y * y + z * z);
	out[o] = w / n;
	out[o + 1] = x / n;
	out[o + 2] = y / n;
	out[o + 3] = z / n;
	return out;
}

/** Rotates the vector v by the unit quaternion q; out is a vector. */
export function quat_rotate<T extends NumArray>(
	out: T,
	q: ArrayLike<number>,
	v: ArrayLike<number>,
	o = 0,
	qi = 0,
	vi = 0,
): T {
	const w = q[qi],
		ux = q[qi + 1],
		uy = q[qi + 2],
		uz = q[qi + 3];
	const vx = v[vi],
		vy = v[vi + 1],
		vz = v[vi + 2];
	// t = 2 u × v; v' = v + w t + u × t (as in quat.py, so results agree to the last bit)
	const tx = 2.0 * (uy * vz - uz * vy);
	const ty = 2.0 * (uz * vx - ux * vz);
	const tz = 2.0 * (ux * vy - uy * vx);
	out[o] = vx + w * tx + (uy * tz - uz * ty);
	out[o + 1] = vy + w * ty + (uz * tx - ux * tz);
	out[o + 2] = vz + w * tz + (ux * ty - uy * tx);
	return out;
}

export function quat_from_axis_angle<T extends NumArray>(out: T, axis: Axis, angle: number, o = 0): T {
	const half = 0.5 * angle;
	out[o] = Math.cos(half);
	out[o + 1] = 0;
	out[o + 2] = 0;
	out[o + 3] = 0;
	out[o + 1 + axis] = Math.sin(half);
	return out;
}

/** Rotation about +Y (up) by `yaw`; yaw 0 faces +Z, yaw π/2 faces +X. */
export function quat_from_yaw<T extends NumArray>(out: T, yaw: number, o = 0): T {
	return quat_from_axis_angle(out, 1, yaw, o);
}

const _axisQuat = new Float64Array(4);

/**
 * `angles` (radians) applied as R = R_order[0](a0) · R_order[1](a1) · R_order[2](a2): the
 * BVH convention for a CHANNELS line listing its rotations in `order` (e.g. "ZXY").
 */
export function quat_from_euler<T extends NumArray>(
	out: T,
	angles: ArrayLike<number>,
	order: EulerOrder,
	o = 0,
	ai = 0,
): T {
	// The first factor goes to the scratch too, so `out` may alias `angles`.
	const a1 = angles[ai + 1],
		a2 = angles[ai + 2];
	quat_from_axis_angle(out, AXIS_INDEX[order[0]], angles[ai], o);
	quat_from_axis_angle(_axisQuat, AXIS_INDEX[order[1]], a1);
	quat_mul(out, out, _axisQuat, o, o);
	quat_from_axis_angle(_axisQuat, AXIS_INDEX[order[2]], a2);
	return quat_mul(out, out, _axisQuat, o, o);
}

/** Row-major 3×3 rotation matrix: out[3 * row + column]. */
export function quat_to_matrix<T extends NumArray>(out: T, q: ArrayLike<number>, o = 0, qi = 0): T {
	const w = q[qi],
		x = q[qi + 1],
		y = q[qi + 2],
		z = q[qi + 3];
	out[o] = 1 - 2 * (y * y + z * z);
	out[o + 1] = 2 * (x * y - w * z);
	out[o + 2] = 2 * (x * z + w * y);
	out[o + 3] = 2 * (x * y + w * z);
	out[o + 4] = 1 - 2 * (x * x + z * z);
	out[o + 5] = 2 * (y * z - w * x);
	out[o + 6] = 2 * (x * z - w * y);
	out[o + 7] = 2 * (y * z + w * x);
	out[o + 8] = 1 - 2 * (x * x + y * y);
	return out;
}

const _matrix = new Float64Array(9);

/**
 * Inverse of quat_from_euler for any Tait-Bryan order; out receives 3 angles (radians).
 * At gimbal lock the third angle is set to 0 and the first absorbs the rotation.
 */
export function quat_to_euler<T extends NumArray>(out: T, q: ArrayLike<number>, order: EulerOrder, o = 0, qi = 0): T {
	const i = AXIS_INDEX[order[0]],
		j = AXIS_INDEX[order[1]],
		k = AXIS_INDEX[order[2]];
	// Cyclic orders (XYZ, YZX, ZXY) have positive parity.
	const sign = (j - i + 3) % 3 === 1 ? 1.0 : -1.0;
	const m = quat_to_matrix(_matrix, q, 0, qi);
	const cosB = Math.hypot(m[3 * i + i], m[3 * i + j]);
	const b = Math.atan2(sign * m[3 * i + k], cosB);
	const locked = cosB < 1e-7;
	const a = locked ? Math.atan2(sign * m[3 * k + j], m[3 * j + j]) : Math.atan2(-sign * m[3 * j + k], m[3 * k + k]);
	const c = locked ? 0.0 : Math.atan2(-sign * m[3 * i + j], m[3 * i + i]);
	out[o] = a;
	out[o + 1] = b;
	out[o + 2] = c;
	return out;
}

/** Rotation vector (axis × angle, radians) of a unit quaternion, angle in [0, π]. */
export function quat_log<T extends NumArray>(out: T, q: ArrayLike<number>, o = 0, qi = 0): T {
	const flip = q[qi] < 0.0 ? -1.0 : 1.0; // q and -q are one rotation; take the short way
	const w = flip * q[qi],
		x = flip * q[qi + 1],
		y = flip * q[qi + 2],
		z = flip * q[qi + 3];
	const s = Math.sqrt(x * x + y * y + z * z);
	const angle = 2.0 * Math.atan2(s, w);
	const scale = s > 1e-12 ? angle / s : 2.0 / Math.max(w, 1e-300);
	out[o] = x * scale;
	out[o + 1] = y * scale;
	out[o + 2] = z * scale;
	return out;
}

/** Unit quaternion of the rotation vector r. */
export function quat_exp<T extends NumArray>(out: T, r: ArrayLike<number>, o = 0, ri = 0): T {
	const x = r[ri],
		y = r[ri + 1],
		z = r[ri + 2];
	const angle = Math.sqrt(x * x + y * y + z * z);
	const half = 0.5 * angle;
	// sin(θ/2)/θ → 1/2 - θ²/48 as θ → 0
	const scale = angle < 1e-8 ? 0.5 - (angle * angle) / 48.0 : Math.sin(half) / angle;
	out[o] = Math.cos(half);
	out[o + 1] = x * scale;
	out[o + 2] = y * scale;
	out[o + 3] = z * scale;
	return out;
}

/**
 * The shortest rotation taking the direction a onto b (any lengths; quat.py's quat_between);
 * for opposite directions, a half turn about an axis perpendicular to a.
 */
export function quat_between<T extends NumArray>(
	out: T,
	a: ArrayLike<number>,
	b: ArrayLike<number>,
	o = 0,
	ai = 0,
	bi = 0,
): T {
	const na = Math.hypot(a[ai], a[ai + 1], a[ai + 2]),
		nb = Math.hypot(b[bi], b[bi + 1], b[bi + 2]);
	const ax = a[ai] / na,
		ay = a[ai + 1] / na,
		az = a[ai + 2] / na;
	const bx = b[bi] / nb,
		by = b[bi + 1] / nb,
		bz = b[bi + 2] / nb;
	let w = 1.0 + ax * bx + ay * by + az * bz;
	let x = ay * bz - az * by,
		y = az * bx - ax * bz,
		z = ax * by - ay * bx;
	if (w < 1e-9) {
		const [hx, hy] = Math.abs(ax) < 0.9 ? [1.0, 0.0] : [0.0, 1.0]; // helper axis, its z is 0
		[w, x, y, z] = [0.0, -az * hy, az * hx, ax * hy - ay * hx];
	}
	out[o] = w;
	out[o + 1] = x;
	out[o + 2] = y;
	out[o + 3] = z;
	return quat_normalize(out, out, o, o);
}
