/**
 * The Analyse panel's part of the app state (`AppState.analyse`), replaced, never mutated,
 * by analyse_actions.ts. The controller (controller.ts) loads the CHMMs and reports each
 * clip's analysis back here; the panel (panel.ts) only reads it.
 */

/** One clip's classification, as the panel shows it (model/chmm.ts `analyse_clip`). */
export interface AnalyseResult {
	clip: string; // the clip's name
	modelId: string; // which exported CHMM scored it (chmm-d2, chmm-d3)
	contents: { name: string; posterior: number; bestStyle: string; logLikelihood: number }[]; // most probable first
	bestPerFrame: number; // the best log-likelihood per model frame
	threshold: number; // below it: unlike any trained content
	outOfSet: boolean;
	theta: number[]; // fitted to the clip under the top content (eq. 4.7)
	styleThetas: { style: string; theta: number[] }[]; // the learned style vectors, to show θ among them
	nearestStyle: string; // the learned style vector nearest the fitted θ
	ms: number; // scoring time
}

export interface AnalyseState {
	open: boolean;
	model: { status: 'loading' | 'ready' | 'unavailable'; id: string | null; reason: string };
	result: AnalyseResult | null;
	error: string | null; // why the shown clip could not be scored (too short, NaN, not the dataset skeleton)
}

export function initial_analyse(): AnalyseState {
	return { open: false, model: { status: 'loading', id: null, reason: '' }, result: null, error: null };
}
