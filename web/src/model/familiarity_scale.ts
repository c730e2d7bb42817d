/**
 * A model's `familiarity` manifest entry (training/export/familiarity.py writes it): the test
 * split's per-clip reconstruction errors that familiarity.ts places a clip against, read by
 * the manifest's model reader (onnx_models.ts) and checked against the model's window.
 */
import type { JsonObject } from '../fields';

/** Percentiles of the test split's per-clip values (cm). */
export interface Percentiles {
	p50: number;
	p90: number;
	p99: number;
}

/** A model's `familiarity` manifest entry: what a clip is placed against. */
export interface FamiliarityScale {
	window: number;
	stride: number;
	split: string; // the clips measured: this split of the training data (the test split)
	clips: number;
	windows: number;
	medianWindowCm: Percentiles; // of each test clip's median window
	worstWindowCm: Percentiles; // of each test clip's worst window
}

function percentiles(doc: JsonObject, key: string): Percentiles {
	const p = doc.object(key),
		values = { p50: p.number('p50'), p90: p.number('p90'), p99: p.number('p99') };
	if (!(values.p50 <= values.p90 && values.p90 <= values.p99)) {
		throw doc.error(key, `percentiles must not decrease, found ${JSON.stringify(values)}`);
	}
	return values;
}

/** A model entry's `familiarity`, checked against the model's window. */
export function read_familiarity_scale(doc: JsonObject, window: number): FamiliarityScale {
	doc.literal('window', window);
	const stride = doc.number('stride'),
		clips = doc.object('clips');
	if (!Number.isInteger(stride) || stride < 1) throw doc.error('stride', `must be an integer ≥ 1, found ${stride}`);
	return {
		window,
		stride,
		split: clips.string('split'),
		clips: clips.number('count'),
		windows: clips.number('windows'),
		medianWindowCm: percentiles(doc, 'median_window_cm'),
		worstWindowCm: percentiles(doc, 'worst_window_cm'),
	};
}
