/**
 * Three-vector helpers in the style of quat.ts: write into `out`, optional element
 * offsets so [J*3] buffers are used in place, `out` may alias an input.
 */

/** A writable flat array of numbers: Float64Array, Float32Array or number[]. */
export type NumArray = { [index: number]: number; readonly length: number };

export function vec3_sub<T extends NumArray>(
	out: T,
	a: ArrayLike<number>,
	b: ArrayLike<number>,
	o = 0,
	ai = 0,
	bi = 0,
): T {
	out[o] = a[ai] - b[bi];
	out[o + 1] = a[ai + 1] - b[bi + 1];
	out[o + 2] = a[ai + 2] - b[bi + 2];
	return out;
}

export function vec3_cross<T extends NumArray>(
	out: T,
	a: ArrayLike<number>,
	b: ArrayLike<number>,
	o = 0,
	ai = 0,
	bi = 0,
): T {
	const ax = a[ai],
		ay = a[ai + 1],
		az = a[ai + 2];
	const bx = b[bi],
		by = b[bi + 1],
		bz = b[bi + 2];
	out[o] = ay * bz - az * by;
	out[o + 1] = az * bx - ax * bz;
	out[o + 2] = ax * by - ay * bx;
	return out;
}
