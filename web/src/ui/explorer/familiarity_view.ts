/**
 * The familiarity readout of an encoded clip (model/familiarity.ts), as the explorer panel
 * shows it beside the clip's name: one line, and what it means on hover.
 */
import type { FamiliarityReading, FamiliarityVerdict } from '../../model/familiarity';
import { type ModelInfo, model_label } from '../../model/onnx_models';

export const VERDICT_TEXT: Record<FamiliarityVerdict, string> = {
	typical: 'typical',
	unusual: 'unusual for this model',
	'far-outside': 'far outside what it learned',
};

const cm = (value: number): string => `${value.toFixed(2)} cm`;

export function familiarity_text(reading: FamiliarityReading): string {
	const windows = reading.windowErrorsCm.length;
	return (
		`Reconstruction ${cm(reading.medianCm)} per joint (median of ${windows} window${windows === 1 ? '' : 's'}), ` +
		`worst ${cm(reading.worstCm)}: ${VERDICT_TEXT[reading.verdict]}`
	);
}

export function familiarity_title(model: ModelInfo): string {
	const f = model.familiarity,
		median = f.medianWindowCm,
		worst = f.worstWindowCm;
	return (
		`How well ${model_label(model)} reconstructs this clip: every ${f.window}-frame window (one every ${f.stride} frames) ` +
		"encoded and decoded, its error the mean distance of the joints from the clip's over the window, with the body in place " +
		'(root travel is not counted). Placed against the same two numbers for the ' +
		`${f.clips} clips of the ${f.split} split, which the model never trained on (python -m training familiarity): ` +
		`typical up to their 90th percentile (median window ${cm(median.p90)}, worst window ${cm(worst.p90)}), ` +
		`unusual up to the 99th (${cm(median.p99)}, ${cm(worst.p99)}), far outside beyond. ` +
		"Far outside, encoding mostly replaces the clip with motion like the training data's."
	);
}

/** Fills `element` with the readout of `reading`, or hides it when there is none. */
export function show_familiarity(element: HTMLElement, reading: FamiliarityReading | null, model: ModelInfo): void {
	element.hidden = reading === null;
	if (reading === null) return;
	element.textContent = familiarity_text(reading);
	element.title = familiarity_title(model);
	element.dataset.verdict = reading.verdict;
}
