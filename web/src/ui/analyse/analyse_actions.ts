/** The Analyse panel's actions (merged into ui/actions.ts). */
import type { AppState } from '../state';
import type { AnalyseResult, AnalyseState, ExplorerVerdict } from './analyse_state';

const with_analyse = (state: AppState, analyse: Partial<AnalyseState>): AppState => ({
	...state,
	analyse: { ...state.analyse, ...analyse },
});

export const analyse_actions = {
	/** The toolbar toggle; a model that could not load keeps the panel closed (its button says why). */
	toggleAnalyse(state: AppState): AppState {
		if (state.analyse.model.status === 'unavailable') return state;
		return with_analyse(state, { open: !state.analyse.open });
	},

	/** The controller has loaded the CHMMs, or found them missing or corrupt. */
	analyseModel(state: AppState, model: AnalyseState['model']): AppState {
		return with_analyse(state, { model, open: model.status === 'unavailable' ? false : state.analyse.open });
	},

	/** The controller has scored the shown clip (result) or could not (error). */
	analyseResult(state: AppState, { result, error }: { result: AnalyseResult | null; error: string | null }): AppState {
		return with_analyse(state, { result, error });
	},

	/** The controller has classified the explorer's main view (null: the explorer shows none). */
	analyseExplorerVerdict(state: AppState, { verdict }: { verdict: ExplorerVerdict | null }): AppState {
		return with_analyse(state, { explorerVerdict: verdict });
	},
};
