/** The Analyse panel's actions (ui/analyse/analyse_actions.ts): a model that failed to load keeps Analyse off. */
import { describe, expect, it } from 'vitest';
import { actions } from '../../web/src/ui/actions';
import { initial_state } from '../../web/src/ui/state';

describe('Analyse actions', () => {
	it('opens and closes once the CHMMs are ready', () => {
		const ready = actions.analyseModel(initial_state(), { status: 'ready', id: 'chmm-d2', reason: '' });
		const open = actions.toggleAnalyse(ready);
		expect(open.analyse.open).toBe(true);
		expect(actions.toggleAnalyse(open).analyse.open).toBe(false);
	});

	it('a missing or corrupt CHMM file closes Analyse and keeps it closed, with the reason', () => {
		const open = actions.toggleAnalyse(initial_state());
		const broken = actions.analyseModel(open, { status: 'unavailable', id: null, reason: 'chmm-d2.json: HTTP 404' });
		expect(broken.analyse.open).toBe(false);
		expect(broken.analyse.model.reason).toBe('chmm-d2.json: HTTP 404');
		expect(actions.toggleAnalyse(broken)).toBe(broken);
	});

	it('a result replaces the previous error and an error the previous result', () => {
		const result = { clip: 'a.bvh', modelId: 'chmm-d2', contents: [], bestPerFrame: -1, threshold: -2, outOfSet: false, theta: [0, 0], styleThetas: [], nearestStyle: 'normal', ms: 1 };
		const failed = actions.analyseResult(initial_state(), { result: null, error: 'cannot analyse b.bvh: too short' });
		const scored = actions.analyseResult(failed, { result, error: null });
		expect(scored.analyse.error).toBeNull();
		expect(scored.analyse.result).toBe(result);
	});
});
