/** Manifest model entries read against the ONNX contract of each kind (training/export/graphs.py io_names). */
import { describe, expect, it } from 'vitest';
import { read_manifest } from '../../web/src/model/manifest';
import { KINDS } from '../../web/src/model/model_kinds';
import {
	decoder_macs_per_frame,
	model_label,
	read_model_entry,
	read_classifier,
	recipe_text,
} from '../../web/src/model/onnx_models';
import { JsonObject } from '../../web/src/fields';
import { readJson } from './fixtures';
import { MANIFEST_URL, read_bytes, shipped_models } from './explorer_setup';
import { multiply_adds_per_step, read_onnx_graph } from './onnx_graph';

// biome-ignore lint/suspicious/noExplicitAny: each test corrupts one field deep inside a manifest entry, JSON of no declared type
type RawEntry = Record<string, any>;
const raw = readJson('public/models/manifest.json') as { models: RawEntry[]; style_classifier?: unknown };

function entry_error(edit: (entry: RawEntry) => void): string | null {
	const copy = structuredClone(raw);
	edit(copy.models[0]);
	const manifest = read_manifest(copy, MANIFEST_URL);
	try {
		read_model_entry(manifest.models[0], MANIFEST_URL, manifest.poseDim);
	} catch (error) {
		return (error as Error).message;
	}
	return null;
}

describe('model entries', () => {
	const models = shipped_models();

	it("every shipped entry follows its kind's contract, with unique ids", () => {
		expect(new Set(models.map((m) => m.id)).size).toBe(models.length);
		for (const model of models) {
			const { decoder, encoder } = KINDS[model.kind];
			expect(model.decoder.inputs).toEqual(decoder.inputs);
			expect(model.encoder.inputs).toEqual(encoder.inputs);
			expect(model.encoder.outputs).toEqual(encoder.outputs);
			expect(model.decoder.ref.url.href).toBe(`http://motion-lab.test/models/${model.id}.decoder.onnx`);
			expect(model.prior).toBe(model.kind === 'sae' ? 'code_gaussian' : 'standard_normal');
			expect(model.styleCodeDim > 0).toBe(model.kind === 'dasae');
			expect(model_label(model)).toMatch(/^(SAE|ASAE|CASAE|ASFSAE|DASAE\+?-d\d+)(-Δ)?$/);
		}
		// An entry's own label (DASAE+) replaces the thesis's name; the style width and Δ still follow it
		const plus = models.find((m) => m.label !== null)!;
		expect(plus.label).toBe('DASAE+');
		expect(model_label(plus)).toBe(`DASAE+-d${plus.styleCodeDim}-Δ`);
	});

	it("names a decoder whose inputs are not its kind's", () => {
		expect(
			entry_error((e) => {
				e.kind = 'casae';
				e.decoder.inputs = ['latent'];
			}),
		).toBe(
			'/models/manifest.json: field "models[0].decoder.inputs" must be ["latent","style"] for this model kind, found ["latent"]',
		);
		expect(
			entry_error((e) => {
				e.kind = 'dasae';
				e.style_code_dim = 2;
			}),
		).toContain('field "models[0].decoder.inputs" must be ["content","style_code"]');
	});

	it("names an unknown kind, a bad sha256, a pose size other than the manifest's", () => {
		expect(
			entry_error((e) => {
				e.kind = 'vae';
			}),
		).toBe('/models/manifest.json: field "models[0].kind" must be one of sae, asae, casae, asfsae, dasae, found "vae"');
		expect(
			entry_error((e) => {
				e.decoder.sha256 = 'abc';
			}),
		).toBe('/models/manifest.json: field "models[0].decoder.sha256" must be 64 lowercase hex digits');
		expect(
			entry_error((e) => {
				e.pose_dim = 60;
			}),
		).toBe('/models/manifest.json: field "models[0].pose_dim" must be 67, found 60');
		expect(
			entry_error((e) => {
				delete e.atlas;
			}),
		).toBe('/models/manifest.json: field "models[0].atlas" is missing');
	});

	it('names a missing familiarity scale, one for another window, and percentiles that decrease', () => {
		expect(
			entry_error((e) => {
				delete e.familiarity;
			}),
		).toBe('/models/manifest.json: field "models[0].familiarity" is missing');
		expect(
			entry_error((e) => {
				e.familiarity.window = 40;
			}),
		).toBe(`/models/manifest.json: field "models[0].familiarity.window" must be ${raw.models[0].window}, found 40`);
		expect(
			entry_error((e) => {
				e.familiarity.worst_window_cm.p99 = 1;
			}),
		).toMatch(
			/^\/models\/manifest\.json: field "models\[0\]\.familiarity\.worst_window_cm" percentiles must not decrease, found \{"p50":/,
		);
	});

	it("says each shipped model's recipe in words, from the manifest's recipe", () => {
		for (const entry of raw.models) {
			expect(entry.recipe, `${entry.id} has no recipe`).toBeDefined();
			const model = models.find((m) => m.id === entry.id)!;
			expect(model.recipe).toBe(recipe_text(new JsonObject(entry.recipe, 'manifest.json'), entry.id));
		}
		const thesis = {
			std_floor_deg: 0,
			mirror: false,
			offset_max_deg: 0,
			offset_joint_fraction: 0.5,
			time_scale: [1, 1],
			bone_scale: [1, 1],
			mmd_weight: 0,
			warm_start: '',
		};
		expect(recipe_text(new JsonObject(thesis, 'm.json'), 'sae')).toBe('the thesis recipe (no augmentation)');
		const tuned = {
			...thesis,
			mirror: true,
			offset_max_deg: 15,
			time_scale: [0.87, 1.15],
			bone_scale: [0.95, 1.05],
			std_floor_deg: 5,
			mmd_weight: 1,
			warm_start: 'checkpoints/asae-delta/weights.pt',
		};
		expect(recipe_text(new JsonObject(tuned, 'm.json'), 'asae-delta')).toBe(
			'fine-tuned from earlier weights of this model with mirrored clips, calibration offsets ≤ 15° on 50 % of joints, ' +
				"replay 0.87–1.15 ×, bodies 0.95–1.05 ×, a 5° floor on the normaliser's spreads and an MMD prior penalty (weight 1)",
		);
		expect(recipe_text(new JsonObject({ ...thesis, mirror: true }, 'm.json'), 'sae')).toBe(
			'trained with mirrored clips',
		);
		const release = { ...thesis, unlabelled_fraction: 0.1, content_adversary_weight: 0.05, cycle_weight: 0 };
		expect(recipe_text(new JsonObject(release, 'm.json'), 'dasae-plus-d8-delta')).toBe(
			"trained with other people's motion as 10 % of each batch (unlabelled) and a content adversary on the style code (weight 0.05)",
		);
		const plus = { ...release, warm_start: 'checkpoints/dasae-d8-delta/weights.pt' };
		expect(recipe_text(new JsonObject(plus, 'm.json'), 'dasae-plus-d8-delta')).toMatch(
			/^fine-tuned from dasae-d8-delta's weights with other people's motion/,
		);
		expect(() => recipe_text(new JsonObject({ ...thesis, time_scale: [1] }, 'm.json'), 'sae')).toThrow(/time_scale/);
	});

	it.each(models.map((m) => [m.id, m] as const))(
		"%s: the decoder's multiply-adds per frame (from the manifest's sizes) are what its ONNX graph computes",
		(_, model) => {
			const graph = read_onnx_graph(read_bytes(model.decoder.ref.url));
			const { total, counted } = multiply_adds_per_step(graph);
			expect(counted).toEqual({ LSTM: 2 * model.decoderSizes.length, MatMul: 1 }); // W and R of each layer, the output layer
			expect(decoder_macs_per_frame(model)).toBe(total);
		},
	);

	it.each(['style', 'content'] as const)('reads the %s classifier entry training exported', (label) => {
		const manifest = read_manifest(raw, MANIFEST_URL);
		const entry = label === 'style' ? manifest.styleClassifier : manifest.contentClassifier;
		expect(entry, `the manifest has no ${label}_classifier entry`).not.toBeNull();
		const classifier = read_classifier(entry!, MANIFEST_URL, label);
		expect(classifier.file.inputs).toEqual(['pose']);
		expect(classifier.file.outputs).toEqual([`${label}_probabilities`]);
		expect(classifier.labels.length).toBeGreaterThan(1);
		expect(() => read_classifier(entry!, MANIFEST_URL, label === 'style' ? 'content' : 'style')).toThrow(
			/outputs|styles|contents/,
		);
	});
});
