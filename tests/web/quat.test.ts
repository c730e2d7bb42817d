import { describe, expect, it } from 'vitest';
import {
	type EulerOrder,
	quat_exp,
	quat_from_euler,
	quat_from_yaw,
	quat_inv,
	quat_log,
	quat_mul,
	quat_normalize,
	quat_rotate,
	quat_to_euler,
	quat_to_matrix,
} from '../../web/src/math/quat';
import { rng as random } from '../../web/src/math/random';

const ORDERS: EulerOrder[] = ['XYZ', 'XZY', 'YXZ', 'YZX', 'ZXY', 'ZYX'];

function gaussian(rand: () => number): number {
	return Math.sqrt(-2 * Math.log(1 - rand())) * Math.cos(2 * Math.PI * rand());
}

function randomQuat(rand: () => number): Float64Array {
	const q = Float64Array.from({ length: 4 }, () => gaussian(rand));
	return quat_normalize(q, q);
}

function matrix(q: ArrayLike<number>): Float64Array {
	return quat_to_matrix(new Float64Array(9), q);
}

function matmul(a: ArrayLike<number>, b: ArrayLike<number>): Float64Array {
	const out = new Float64Array(9);
	for (let r = 0; r < 3; r++)
		for (let c = 0; c < 3; c++) for (let k = 0; k < 3; k++) out[3 * r + c] += a[3 * r + k] * b[3 * k + c];
	return out;
}

function maxDiff(a: ArrayLike<number>, b: ArrayLike<number>): number {
	expect(a.length).toBe(b.length);
	let worst = 0;
	for (let i = 0; i < a.length; i++) worst = Math.max(worst, Math.abs(a[i] - b[i]));
	return worst;
}

function axisMatrix(axis: string, angle: number): number[] {
	const c = Math.cos(angle),
		s = Math.sin(angle);
	if (axis === 'X') return [1, 0, 0, 0, c, -s, 0, s, c];
	if (axis === 'Y') return [c, 0, s, 0, 1, 0, -s, 0, c];
	return [c, -s, 0, s, c, 0, 0, 0, 1];
}

describe('euler angles', () => {
	it.each(ORDERS)('round trip in order %s, gimbal lock included', (order) => {
		const rand = random(ORDERS.indexOf(order) + 1);
		const q = new Float64Array(4),
			back = new Float64Array(4),
			angles = new Float64Array(3),
			euler = new Float64Array(3);
		for (let n = 0; n < 500; n++) {
			for (let k = 0; k < 3; k++) angles[k] = (2 * rand() - 1) * Math.PI;
			if (n < 50)
				angles[1] = Math.PI / 2; // gimbal lock
			else if (n < 100) angles[1] = -Math.PI / 2;
			quat_from_euler(q, angles, order);
			quat_to_euler(euler, q, order);
			if (n >= 100) expect(Math.abs(euler[1])).toBeLessThanOrEqual(Math.PI / 2);
			quat_from_euler(back, euler, order);
			expect(maxDiff(matrix(q), matrix(back))).toBeLessThan(1e-9);
		}
	});

	it.each(ORDERS)('%s composes as R = R_first · R_second · R_third', (order) => {
		const angles = [0.3, -1.1, 2.0];
		const expected = matmul(
			matmul(axisMatrix(order[0], angles[0]), axisMatrix(order[1], angles[1])),
			axisMatrix(order[2], angles[2]),
		);
		expect(maxDiff(matrix(quat_from_euler(new Float64Array(4), angles, order)), expected)).toBeLessThan(1e-12);
	});

	it('recovers the angles themselves away from gimbal lock', () => {
		const euler = quat_to_euler(
			new Float64Array(3),
			quat_from_euler(new Float64Array(4), [0.4, -0.7, 1.9], 'ZXY'),
			'ZXY',
		);
		expect(maxDiff(euler, [0.4, -0.7, 1.9])).toBeLessThan(1e-12);
	});
});

describe('exp and log', () => {
	it('are inverse below π', () => {
		const rand = random(11);
		const r = new Float64Array(3),
			q = new Float64Array(4),
			back = new Float64Array(3);
		for (let n = 0; n < 1000; n++) {
			for (let k = 0; k < 3; k++) r[k] = gaussian(rand);
			const norm = Math.hypot(r[0], r[1], r[2]);
			const scale = (Math.PI - 1e-6) / Math.max(norm, Math.PI);
			for (let k = 0; k < 3; k++) r[k] *= scale;
			quat_log(back, quat_exp(q, r));
			expect(maxDiff(back, r)).toBeLessThan(1e-9);
			expect(Math.hypot(q[0], q[1], q[2], q[3])).toBeCloseTo(1, 12);
		}
	});

	it('keep tiny rotations exact', () => {
		const tiny = [1e-12, -3e-13, 0];
		const back = quat_log(new Float64Array(3), quat_exp(new Float64Array(4), tiny));
		expect(maxDiff(back, tiny)).toBeLessThan(1e-24);
	});

	it('log takes the short way for q and -q', () => {
		const q = quat_exp(new Float64Array(4), [0.2, 0.5, -0.1]);
		const neg = q.map((v) => -v);
		expect(maxDiff(quat_log(new Float64Array(3), neg), [0.2, 0.5, -0.1])).toBeLessThan(1e-12);
	});
});

describe('products and rotation', () => {
	it('quat_rotate matches the matrix and quat_mul composes matrices', () => {
		const rand = random(5);
		for (let n = 0; n < 100; n++) {
			const a = randomQuat(rand),
				b = randomQuat(rand);
			const v = [gaussian(rand), gaussian(rand), gaussian(rand)];
			const m = matrix(a);
			const mv = [0, 1, 2].map((r) => m[3 * r] * v[0] + m[3 * r + 1] * v[1] + m[3 * r + 2] * v[2]);
			expect(maxDiff(quat_rotate(new Float64Array(3), a, v), mv)).toBeLessThan(1e-12);
			expect(maxDiff(matrix(quat_mul(new Float64Array(4), a, b)), matmul(matrix(a), matrix(b)))).toBeLessThan(1e-12);
			const identity = quat_mul(new Float64Array(4), a, quat_inv(new Float64Array(4), a));
			expect(maxDiff(identity, [1, 0, 0, 0])).toBeLessThan(1e-12);
		}
	});

	it('work in place at element offsets of struct-of-arrays buffers', () => {
		const a = quat_exp(new Float64Array(4), [0.1, 0.2, 0.3]),
			b = quat_exp(new Float64Array(4), [-0.4, 0.0, 0.9]);
		const expected = quat_mul(new Float64Array(4), a, b);
		const soa = new Float64Array(12);
		soa.set(a, 4);
		soa.set(b, 8);
		quat_mul(soa, soa, soa, 4, 4, 8); // out aliases the first input
		expect(maxDiff(soa.subarray(4, 8), expected)).toBe(0);
		expect(maxDiff(soa.subarray(0, 4), [0, 0, 0, 0])).toBe(0);
	});

	it('yaw 0 faces +Z and yaw π/2 faces +X', () => {
		const forward = [0, 0, 1];
		expect(
			maxDiff(quat_rotate(new Float64Array(3), quat_from_yaw(new Float64Array(4), 0), forward), [0, 0, 1]),
		).toBeLessThan(1e-15);
		expect(
			maxDiff(quat_rotate(new Float64Array(3), quat_from_yaw(new Float64Array(4), Math.PI / 2), forward), [1, 0, 0]),
		).toBeLessThan(1e-15);
	});
});
