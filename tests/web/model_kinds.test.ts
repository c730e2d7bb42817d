/**
 * The record of each model kind (web/src/model/model_kinds.ts) against what training shipped:
 * the ONNX graphs themselves (not the manifest's copy of their names) and the parity fixtures'
 * generated inputs, which training writes from its own idea of each kind's style input.
 */
import { describe, expect, it } from 'vitest';
import { KINDS, MODEL_KINDS } from '../../web/src/model/model_kinds';
import { readJson } from './fixtures';
import { read_bytes, shipped_models } from './explorer_setup';
import type { ModelFixture } from './model_fixtures';
import { read_onnx_graph } from './onnx_graph';

const models = shipped_models();

describe('model kinds', () => {
	it('the shipped models cover every kind, so every record is checked below', () => {
		expect(new Set(models.map((m) => m.kind))).toEqual(new Set(MODEL_KINDS));
	});

	it.each(models.map((m) => [m.id, m] as const))(
		"%s: its ONNX graphs take and give what its kind's record names",
		(_, model) => {
			const { decoder, encoder } = KINDS[model.kind];
			const names = (url: URL) => {
				const { inputs, outputs } = read_onnx_graph(read_bytes(url));
				return { inputs, outputs };
			};
			expect(names(model.decoder.ref.url)).toEqual(decoder);
			expect(names(model.encoder.ref.url)).toEqual(encoder);
		},
	);

	it.each(models.map((m) => [m.id, m] as const))(
		"%s: training feeds its decoder the style its kind's record says",
		(id, model) => {
			const { style, decoder, encoder } = KINDS[model.kind];
			const fixture = readJson(`tests/fixtures/models/${id}.json`) as ModelFixture;
			const styleInput = Object.entries(fixture.decoder[0].inputs)[1]; // after the content code
			const width = styleInput?.[1].dims[2];
			if (style === 'none') expect(styleInput).toBeUndefined();
			if (style === 'one-hot')
				expect([styleInput?.[0], styleInput?.[1].kind, width]).toEqual([
					decoder.inputs[1],
					'one_hot',
					model.styles.length,
				]);
			if (style === 'code') expect([styleInput?.[0], width]).toEqual([encoder.outputs[1], model.styleCodeDim]); // the encoder's style code, fed back
		},
	);
});
