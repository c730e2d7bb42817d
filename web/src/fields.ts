/**
 * Reading the fields of a parsed JSON file (skeleton.json, the manifest) so that a bad
 * file fails with a message naming the file and the field:
 *
 *   const doc = new JsonObject(JSON.parse(text), 'models/manifest.json');
 *   doc.literal('format', 'motion-lab-manifest');
 *   const fps = doc.number('fps');
 *   const file = doc.object('skeleton').string('file');   // error names "skeleton.file"
 */

export class FieldError extends Error {
	readonly file: string;
	readonly field: string;

	constructor(file: string, field: string, reason: string) {
		super(`${file}: field "${field}" ${reason}`);
		this.name = 'FieldError';
		this.file = file;
		this.field = field;
	}
}

function describe(value: unknown): string {
	if (value === undefined) return 'nothing';
	const text = JSON.stringify(value);
	return text.length > 40 ? `${text.slice(0, 37)}...` : text;
}

export class JsonObject {
	private readonly data: Record<string, unknown>;

	constructor(
		data: unknown,
		readonly file: string,
		readonly path = '',
	) {
		if (typeof data !== 'object' || data === null || Array.isArray(data)) {
			throw new FieldError(
				file,
				path.replace(/\.$/, '') || '(top level)',
				`must be an object, found ${describe(data)}`,
			);
		}
		this.data = data as Record<string, unknown>;
	}

	/** The error for `key`, for checks the typed getters cannot express. */
	error(key: string, reason: string): FieldError {
		return new FieldError(this.file, this.path + key, reason);
	}

	has(key: string): boolean {
		return key in this.data;
	}

	get(key: string): unknown {
		if (!(key in this.data)) throw this.error(key, 'is missing');
		return this.data[key];
	}

	keys(): string[] {
		return Object.keys(this.data);
	}

	object(key: string): JsonObject {
		return new JsonObject(this.get(key), this.file, `${this.path}${key}.`);
	}

	string(key: string): string {
		const value = this.get(key);
		if (typeof value !== 'string') throw this.error(key, `must be a string, found ${describe(value)}`);
		return value;
	}

	number(key: string): number {
		const value = this.get(key);
		if (typeof value !== 'number' || !Number.isFinite(value))
			throw this.error(key, `must be a number, found ${describe(value)}`);
		return value;
	}

	/** A value that must equal `expected` exactly (format names, versions, conventions). */
	literal<T extends string | number>(key: string, expected: T): T {
		const value = this.get(key);
		if (value !== expected) throw this.error(key, `must be ${JSON.stringify(expected)}, found ${describe(value)}`);
		return expected;
	}

	array(key: string, length?: number): unknown[] {
		const value = this.get(key);
		if (!Array.isArray(value)) throw this.error(key, `must be an array, found ${describe(value)}`);
		if (length !== undefined && value.length !== length) {
			throw this.error(key, `must have ${length} entries, found ${value.length}`);
		}
		return value;
	}

	strings(key: string, length?: number): string[] {
		return this.array(key, length).map((v, i) => {
			if (typeof v !== 'string') throw this.error(`${key}[${i}]`, `must be a string, found ${describe(v)}`);
			return v;
		});
	}

	/** Numbers, or rows of `width` numbers flattened, into a Float64Array. */
	numbers(key: string, length?: number, width?: number): Float64Array {
		const rows = this.array(key, length);
		const out = new Float64Array(rows.length * (width ?? 1));
		rows.forEach((row, i) => {
			const values = width === undefined ? [row] : row;
			if (width !== undefined && (!Array.isArray(values) || values.length !== width)) {
				throw this.error(`${key}[${i}]`, `must be ${width} numbers, found ${describe(row)}`);
			}
			(values as unknown[]).forEach((v, k) => {
				if (typeof v !== 'number' || !Number.isFinite(v)) {
					const at = width === undefined ? `${key}[${i}]` : `${key}[${i}][${k}]`;
					throw this.error(at, `must be a number, found ${describe(v)}`);
				}
				out[i * (width ?? 1) + k] = v;
			});
		});
		return out;
	}

	/** Each entry of the array `key` as an object whose errors name `key[i]`. */
	objects(key: string): JsonObject[] {
		return this.array(key).map((v, i) => new JsonObject(v, this.file, `${this.path}${key}[${i}].`));
	}
}
