/**
 * Refusing NaN and infinity where motion leaves the program (training/data/finite.py): the
 * first non-finite number of an array, named by the caller's description of its index,
 * throws a NonFiniteError, e.g. `retargeted clip: frame 12, joint Neck (rotation x) is NaN`
 * (frames counted from 1, as the playback bar counts them).
 */

/** A NaN or infinity where a file or a pose vector needs finite numbers; the message names where. */
export class NonFiniteError extends Error {
	constructor(message: string) {
		super(message);
		this.name = 'NonFiniteError';
	}
}

/** NaN, Infinity or -Infinity, as Python's side spells them too. */
export function non_finite_word(value: number): string {
	return Number.isNaN(value) ? 'NaN' : value > 0 ? 'Infinity' : '-Infinity';
}

/** Throws NonFiniteError for the first non-finite entry of `values`, named by describe(its index). */
export function refuse_non_finite(where: string, values: ArrayLike<number>, describe: (i: number) => string): void {
	for (let i = 0; i < values.length; i++) {
		if (!Number.isFinite(values[i]))
			throw new NonFiniteError(`${where}: ${describe(i)} is ${non_finite_word(values[i])}`);
	}
}

/** Local rotations [F*J*4] (w, x, y, z) and translations [F*J*3], unchanged when every number is finite. */
export function finite_local(
	names: readonly string[],
	rotations: Float64Array,
	translations: Float64Array,
	where: string,
): [Float64Array, Float64Array] {
	const J = names.length;
	refuse_non_finite(
		where,
		rotations,
		(i) => `frame ${Math.floor(i / (4 * J)) + 1}, joint ${names[Math.floor(i / 4) % J]} (rotation ${'wxyz'[i % 4]})`,
	);
	refuse_non_finite(
		where,
		translations,
		(i) => `frame ${Math.floor(i / (3 * J)) + 1}, joint ${names[Math.floor(i / 3) % J]} (translation ${'xyz'[i % 3]})`,
	);
	return [rotations, translations];
}
