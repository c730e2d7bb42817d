/**
 * The Analyse panel's actions (ui/analyse/analyse_actions.ts): a model that failed to load keeps
 * Analyse off; the explorer's CHMM verdict (ui/analyse/controller.ts explorer_verdict) and the
 * line the explorer panel shows beside the style classifier's (ui/analyse/explorer_verdict.ts).
 */
import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { prepare_chmm, read_chmm } from '../../web/src/model/chmm';
import type { Clip } from '../../web/src/skeleton/clip';
import { actions } from '../../web/src/ui/actions';
import type { ExplorerVerdict } from '../../web/src/ui/analyse/analyse_state';
import { explorer_verdict } from '../../web/src/ui/analyse/controller';
import { verdict_text } from '../../web/src/ui/analyse/explorer_verdict';
import { initial_state } from '../../web/src/ui/state';
import { readJson, repo } from './fixtures';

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
		const result = {
			clip: 'a.bvh',
			modelId: 'chmm-d2',
			contents: [],
			bestPerFrame: -1,
			threshold: -2,
			outOfSet: false,
			theta: [0, 0],
			styleThetas: [],
			nearestStyle: 'normal',
			ms: 1,
		};
		const failed = actions.analyseResult(initial_state(), { result: null, error: 'cannot analyse b.bvh: too short' });
		const scored = actions.analyseResult(failed, { result, error: null });
		expect(scored.analyse.error).toBeNull();
		expect(scored.analyse.result).toBe(result);
	});
});

describe("the CHMM verdict beside the style classifier's in the explorer", () => {
	const golden = readJson('tests/fixtures/chmm_golden.json') as {
		model: string;
		pose_dim: number;
		clips: {
			name: string;
			content: string;
			style: string;
			poses: number[];
			frames: number;
			posterior: number[];
			log_likelihood: number[];
		}[];
	};
	const prepared = prepare_chmm(read_chmm(JSON.parse(readFileSync(repo(golden.model), 'utf8')), golden.model));
	const { contents, styles } = prepared.model;
	const clip_of = (name: string, frames: number, poses: Float64Array | null) =>
		({ name, frames, mismatch: null, encoded: poses && { poses } }) as unknown as Clip;

	it.each(golden.clips.map((c) => [c.name, c] as const))(
		"%s: Python's top content, its posterior and its best-fitting style",
		(_, clip) => {
			const verdict = explorer_verdict(prepared, clip_of(clip.name, clip.frames, Float64Array.from(clip.poses)));
			const top = contents.indexOf(clip.content);
			const scores = clip.log_likelihood.slice(top * styles.length, (top + 1) * styles.length);
			expect(verdict).toMatchObject({
				clip: clip.name,
				content: clip.content,
				style: styles[scores.indexOf(Math.max(...scores))],
				error: null,
			});
			expect(Math.abs(verdict.posterior - clip.posterior[top])).toBeLessThanOrEqual(1e-6);
		},
	);

	it('a motion too short to score says why instead of a verdict', () => {
		const verdict = explorer_verdict(prepared, clip_of('short', 1, new Float64Array(golden.pose_dim)));
		expect(verdict.content).toBeNull();
		expect(verdict_text(verdict, null)).toMatch(
			/^CHMM: cannot classify this motion \(the clip has 1 frame\(s\); the CHMMs need at least 3\)$/,
		);
	});

	it("says whether the CHMM's best-fitting style agrees with the style classifier", () => {
		const verdict: ExplorerVerdict = {
			clip: 'c',
			content: 'walk',
			posterior: 0.974,
			style: 'elderly',
			outOfSet: false,
			error: null,
		};
		expect(verdict_text(verdict, null)).toBe('CHMM, style unknown: walk (97 %), best-fitting style elderly');
		expect(verdict_text(verdict, { style: 'elderly' })).toBe(
			'CHMM, style unknown: walk (97 %), best-fitting style elderly — agrees with the style classifier',
		);
		expect(verdict_text({ ...verdict, outOfSet: true }, { style: 'active' })).toBe(
			'CHMM, style unknown: walk (97 %), best-fitting style elderly — unlike any trained content — the style classifier says active',
		);
	});

	it('is state of its own: a new verdict replaces the last, none when the explorer shows nothing', () => {
		const verdict: ExplorerVerdict = {
			clip: 'c',
			content: 'run',
			posterior: 1,
			style: 'active',
			outOfSet: false,
			error: null,
		};
		const shown = actions.analyseExplorerVerdict(initial_state(), { verdict });
		expect(shown.analyse.explorerVerdict).toBe(verdict);
		expect(actions.analyseExplorerVerdict(shown, { verdict: null }).analyse.explorerVerdict).toBeNull();
	});
});
