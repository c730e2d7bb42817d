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

/**
 * The CHMM's verdict on the explorer's main view, shown beside the style classifier's whether
 * or not the Analyse panel is open: does the restyled motion still read as its content, and
 * in which style (eq. 4.5, the style unknown)?
 */
export interface ExplorerVerdict {
	clip: string; // the explorer clip's name
	content: string | null; // the most probable content (null with an error)
	posterior: number;
	style: string | null; // that content's best-fitting style
	outOfSet: boolean; // unlike any trained content
	error: string | null; // why it could not be scored
}

export interface AnalyseState {
	open: boolean;
	model: { status: 'loading' | 'ready' | 'unavailable'; id: string | null; reason: string };
	result: AnalyseResult | null;
	error: string | null; // why the shown clip could not be scored (too short, NaN, not the dataset skeleton)
	explorerVerdict: ExplorerVerdict | null;
}

export function initial_analyse(): AnalyseState {
	return {
		open: false,
		model: { status: 'loading', id: null, reason: '' },
		result: null,
		error: null,
		explorerVerdict: null,
	};
}
