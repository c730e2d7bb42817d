/**
 * A latent code as text, to share and reproduce a result: one line of JSON naming the model,
 * the sequence length and the codes. Numbers are the shortest decimals that read back as the
 * same float32, so a pasted code decodes to exactly the same motion.
 *
 *   {"motion_lab_code":1,"model":"casae-delta","frames":120,"latent":[0.12,-1.4,…],"style":"elderly"}
 *   DASAE: …,"latent":[…],"style_code":[0.3,-0.8]}
 *   a DASAE transfer: …,"style_code":[…],"transfer_strength":0.5}  (style_code is the blended one)
 */
import { FieldError, JsonObject } from '../fields';

export const CODE_FORMAT_VERSION = 1;
const SOURCE = 'latent code';

export interface SharedCode {
	model: string;
	frames: number;
	latent: Float32Array;
	style: string | null; // style label, for models conditioned on one
	styleCode: Float32Array | null; // DASAE
	transferStrength: number | null; // a transfer's strength (its style_code already blended), else null
}

/** The shortest decimal that reads back as the same float32. */
export function float32_text(value: number): string {
	const target = Math.fround(value);
	for (let digits = 1; digits < 9; digits++) {
		const text = target.toPrecision(digits);
		if (Math.fround(Number(text)) === target) return String(Number(text));
	}
	return String(Number(target.toPrecision(9)));
}

const list = (values: Float32Array): string => `[${Array.from(values, float32_text).join(',')}]`;

export function format_code(code: SharedCode): string {
	let text =
		`{"motion_lab_code":${CODE_FORMAT_VERSION},"model":${JSON.stringify(code.model)},"frames":${code.frames},` +
		`"latent":${list(code.latent)}`;
	if (code.style !== null) text += `,"style":${JSON.stringify(code.style)}`;
	if (code.styleCode !== null) text += `,"style_code":${list(code.styleCode)}`;
	if (code.transferStrength !== null) text += `,"transfer_strength":${code.transferStrength}`;
	return `${text}}`;
}

/** Parses pasted text; a FieldError names what is wrong. Dimensions are checked by the caller against the model. */
export function parse_code(text: string): SharedCode {
	let data: unknown;
	try {
		data = JSON.parse(text.trim());
	} catch (error) {
		throw new FieldError(SOURCE, '(top level)', `is not JSON (${(error as Error).message})`);
	}
	const doc = new JsonObject(data, SOURCE);
	doc.literal('motion_lab_code', CODE_FORMAT_VERSION);
	const frames = doc.number('frames');
	if (!Number.isInteger(frames) || frames < 1) throw doc.error('frames', `must be a positive integer, found ${frames}`);
	return {
		model: doc.string('model'),
		frames,
		latent: Float32Array.from(doc.numbers('latent')),
		style: doc.has('style') ? doc.string('style') : null,
		styleCode: doc.has('style_code') ? Float32Array.from(doc.numbers('style_code')) : null,
		transferStrength: doc.has('transfer_strength') ? doc.number('transfer_strength') : null,
	};
}
