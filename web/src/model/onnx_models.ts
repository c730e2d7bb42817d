/**
 * The manifest's model entries (training/export/onnx.py export_model) read into typed records,
 * with the ONNX input/output names checked against their kind's (model_kinds.ts); the style and
 * content classifiers': pose [B,T,D] → style_probabilities [B,S] / content_probabilities [B,C].
 *
 * Nothing about a model (ids, dimensions, styles) is assumed here: it all comes from the entry.
 */
import type { JsonObject } from '../fields';
import { type FileRef, read_file_ref } from '../io/fetch_verified';
import { type FamiliarityScale, read_familiarity_scale } from './familiarity_scale';
import { KINDS, MODEL_KINDS, type ModelKind, type OnnxNames } from './model_kinds';

export interface OnnxFile {
	ref: FileRef;
	inputs: string[];
	outputs: string[];
}

export interface ModelInfo {
	id: string;
	label: string | null; // the entry's own name (DASAE+) for a kind with losses the thesis lacks; null: the thesis's
	kind: ModelKind;
	delta: boolean;
	latentDim: number; // Z (DASAE: the content code)
	styleCodeDim: number; // k, DASAE only (else 0)
	styles: string[];
	contents: string[];
	fps: number;
	window: number; // training window, frames
	poseDim: number;
	prior: 'code_gaussian' | 'standard_normal';
	decoder: OnnxFile;
	encoder: OnnxFile;
	atlas: FileRef;
	familiarity: FamiliarityScale; // the test split's reconstruction errors, that a clip's familiarity is read against
	decoderSizes: number[]; // LSTM widths, for the FLOP count
	recipe: string | null; // how it was trained beyond the architecture, in words (null: the manifest does not say)
	attribution: string;
}

/** A classifier the page reads the motion shown with: its labels in output order. */
export interface ClassifierInfo {
	file: OnnxFile;
	labels: string[];
	window: number;
	valAccuracy: number | null;
}

/** What a classifier tells apart: its manifest key is `<label>_classifier`, its labels `<label>s`. */
export type ClassifierLabel = 'style' | 'content';

function names_equal(doc: JsonObject, key: string, expected: readonly string[]): string[] {
	const names = doc.strings(key);
	if (names.join('\u0000') !== expected.join('\u0000')) {
		throw doc.error(key, `must be ${JSON.stringify(expected)} for this model kind, found ${JSON.stringify(names)}`);
	}
	return names;
}

function onnx_file(doc: JsonObject, base: URL, names: OnnxNames): OnnxFile {
	return {
		ref: read_file_ref(doc, base),
		inputs: names_equal(doc, 'inputs', names.inputs),
		outputs: names_equal(doc, 'outputs', names.outputs),
	};
}

function count(doc: JsonObject, key: string, min: number): number {
	const value = doc.number(key);
	if (!Number.isInteger(value) || value < min) throw doc.error(key, `must be an integer ≥ ${min}, found ${value}`);
	return value;
}

/**
 * The entry's `recipe` (training/export/onnx.py: augmentation, normaliser floor, prior penalty,
 * warm start) in words, e.g. "fine-tuned from earlier weights of this model with mirrored
 * clips, calibration offsets ≤ 15° on 50 % of joints, replay 0.87–1.15 ×, bodies 0.95–1.05 ×,
 * a 5° floor on the normaliser's spreads and an MMD prior penalty (weight 1)"; `id` is the
 * entry's, so a warm start from another model's weights (`checkpoints/<other>/weights.pt`)
 * names that model.
 */
export function recipe_text(recipe: JsonObject, id: string): string {
	const parts: string[] = [];
	if (recipe.get('mirror') === true) parts.push('mirrored clips');
	const offset = recipe.number('offset_max_deg');
	if (offset > 0)
		parts.push(
			`calibration offsets ≤ ${offset}° on ${Math.round(100 * recipe.number('offset_joint_fraction'))} % of joints`,
		);
	const [t0, t1] = recipe.numbers('time_scale', 2),
		[b0, b1] = recipe.numbers('bone_scale', 2);
	if (t0 !== 1 || t1 !== 1) parts.push(`replay ${t0}–${t1} ×`);
	if (b0 !== 1 || b1 !== 1) parts.push(`bodies ${b0}–${b1} ×`);
	const floor = recipe.number('std_floor_deg');
	if (floor > 0) parts.push(`a ${floor}° floor on the normaliser's spreads`);
	const mmd = recipe.number('mmd_weight');
	if (mmd > 0) parts.push(`an MMD prior penalty (weight ${mmd})`);
	// Since the other-people and style-transfer issues; a manifest written before them has none
	const weight = (key: string) => (recipe.has(key) ? recipe.number(key) : 0);
	const people = weight('unlabelled_fraction');
	if (people > 0) parts.push(`other people's motion as ${Math.round(100 * people)} % of each batch (unlabelled)`);
	const adversary = weight('content_adversary_weight');
	if (adversary > 0) parts.push(`a content adversary on the style code (weight ${adversary})`);
	const cycle = weight('cycle_weight');
	if (cycle > 0) parts.push(`cycle consistency (weight ${cycle})`);
	const warm = recipe.has('warm_start') && recipe.string('warm_start') !== '';
	const listed = parts.length <= 1 ? parts.join('') : `${parts.slice(0, -1).join(', ')} and ${parts[parts.length - 1]}`;
	if (warm) {
		const other = /^checkpoints\/([^/]+)\/weights\.pt$/.exec(recipe.string('warm_start'))?.[1];
		const from = other !== undefined && other !== id ? `${other}'s weights` : 'earlier weights of this model';
		return `fine-tuned from ${from}${parts.length ? ` with ${listed}` : ''}`;
	}
	return parts.length ? `trained with ${listed}` : 'the thesis recipe (no augmentation)';
}

/** One `models[i]` entry; `base` is the manifest's URL, `poseDim` the manifest's pose_dim (null: take the entry's). */
export function read_model_entry(doc: JsonObject, base: URL, poseDim: number | null): ModelInfo {
	const kindName = doc.string('kind');
	if (!(MODEL_KINDS as readonly string[]).includes(kindName)) {
		throw doc.error('kind', `must be one of ${MODEL_KINDS.join(', ')}, found ${JSON.stringify(kindName)}`);
	}
	const kind = kindName as ModelKind,
		{ style, decoder, encoder } = KINDS[kind];
	const latentDim = count(doc, 'latent_dim', 1);
	const styleCodeDim = style === 'code' ? count(doc, 'style_code_dim', 1) : 0;
	const styles = doc.strings('styles');
	if (style === 'one-hot' && styles.length < 2)
		throw doc.error('styles', 'a conditional model needs at least 2 styles');
	if (poseDim !== null) doc.literal('pose_dim', poseDim);
	const dim = poseDim ?? count(doc, 'pose_dim', 1);
	const prior = doc.string('prior');
	if (prior !== 'code_gaussian' && prior !== 'standard_normal') {
		throw doc.error('prior', `must be "code_gaussian" or "standard_normal", found ${JSON.stringify(prior)}`);
	}
	let decoderSizes: number[] = [];
	if (doc.has('training')) {
		const training = doc.object('training');
		if (training.has('config')) {
			const config = training.object('config');
			if (config.has('decoder_sizes')) decoderSizes = Array.from(config.numbers('decoder_sizes'));
		}
	}
	const window = count(doc, 'window', 1);
	const id = doc.string('id');
	return {
		id,
		label: doc.has('label') ? doc.string('label') : null,
		kind,
		delta: doc.get('delta') === true,
		latentDim,
		styleCodeDim,
		styles,
		contents: doc.strings('contents'),
		fps: doc.number('fps'),
		window,
		poseDim: dim,
		prior,
		decoder: onnx_file(doc.object('decoder'), base, decoder),
		encoder: onnx_file(doc.object('encoder'), base, encoder),
		atlas: read_file_ref(doc.object('atlas'), base),
		familiarity: read_familiarity_scale(doc.object('familiarity'), window),
		decoderSizes,
		recipe: doc.has('recipe') ? recipe_text(doc.object('recipe'), id) : null,
		attribution: doc.string('attribution'),
	};
}

export function read_classifier(doc: JsonObject, base: URL, label: ClassifierLabel): ClassifierInfo {
	return {
		file: onnx_file(doc, base, { inputs: ['pose'], outputs: [`${label}_probabilities`] }),
		labels: doc.strings(`${label}s`),
		window: count(doc, 'window', 1),
		valAccuracy: doc.has('val_accuracy') ? doc.number('val_accuracy') : null,
	};
}

/** 'ASAE-Δ', 'DASAE-d2-Δ', 'SAE': the thesis's names; 'DASAE+-d8-Δ' for an entry labelled DASAE+. */
export function model_label(model: ModelInfo): string {
	const { label, style } = KINDS[model.kind];
	const base = (model.label ?? label) + (style === 'code' ? `-d${model.styleCodeDim}` : '');
	return model.delta ? `${base}-Δ` : base;
}

/**
 * Multiply-adds of the decoder per generated frame: each LSTM layer 4·H·(in + H) (+ biases,
 * activations not counted), then the Dense output H·D. FLOPs are twice this.
 */
export function decoder_macs_per_frame(model: ModelInfo): number {
	const sizes = model.decoderSizes;
	if (sizes.length === 0) return NaN;
	const styleWidth = { none: 0, 'one-hot': model.styles.length, code: model.styleCodeDim }[KINDS[model.kind].style];
	let input = model.latentDim + styleWidth;
	let macs = 0;
	for (const h of sizes) {
		macs += 4 * h * (input + h);
		input = h;
	}
	return macs + input * model.poseDim;
}
