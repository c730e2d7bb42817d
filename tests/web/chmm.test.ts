/**
 * The CHMM scorer (web/src/model/chmm.ts) against Python's (training/chmm/em.py score_all) on
 * the fixture `python -m training chmm-export` writes: the same log-likelihoods to 1e-6
 * relative and the same content posteriors (eq. 4.5), from the same pose vectors.
 */
import { createHash } from 'node:crypto';
import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { analyse_clip, chmm_features, prepare_chmm, read_chmm, score_features } from '../../web/src/model/chmm';
import { readJson, repo } from './fixtures';

interface GoldenClip {
	name: string;
	content: string;
	poses: number[];
	frames: number;
	log_likelihood: number[];
	posterior: number[];
	theta: number[];
}
const golden = readJson('tests/fixtures/chmm_golden.json') as {
	model: string;
	sha256: string;
	pose_dim: number;
	clips: GoldenClip[];
};
const bytes = readFileSync(repo(golden.model));
const model = read_chmm(JSON.parse(bytes.toString('utf8')), golden.model);
const prepared = prepare_chmm(model);

describe('CHMM scoring (thesis eq. 4.5)', () => {
	it('the fixture was written from the shipped model file', () => {
		expect(createHash('sha256').update(bytes).digest('hex')).toBe(golden.sha256);
	});

	it.each(golden.clips.map((c) => [c.name, c] as const))(
		'%s: log-likelihoods match Python to 1e-6 relative',
		(_, clip) => {
			const scores = score_features(prepared, chmm_features(model, clip.poses, clip.frames, golden.pose_dim));
			expect(scores.length).toBe(clip.log_likelihood.length);
			const worst = Math.max(...clip.log_likelihood.map((want, i) => Math.abs(scores[i] - want) / Math.abs(want)));
			expect(worst).toBeLessThanOrEqual(1e-6);
		},
	);

	it.each(golden.clips.map((c) => [c.name, c] as const))(
		'%s: posteriors match and the true content ranks first',
		(_, clip) => {
			const analysis = analyse_clip(prepared, clip.poses, clip.frames, golden.pose_dim);
			clip.posterior.forEach((want, i) => {
				expect(Math.abs(analysis.posterior[i] - want)).toBeLessThanOrEqual(1e-6);
			});
			expect(model.contents[analysis.ranking[0]]).toBe(clip.content);
		},
	);

	it.each(golden.clips.map((c) => [c.name, c] as const))(
		'%s: the θ fitted to the clip (eq. 4.7) matches Python to 1e-6',
		(_, clip) => {
			const { theta } = analyse_clip(prepared, clip.poses, clip.frames, golden.pose_dim);
			clip.theta.forEach((want, i) => {
				expect(Math.abs(theta[i] - want)).toBeLessThanOrEqual(1e-6 * Math.max(1, Math.abs(want)));
			});
		},
	);

	it('a clip too short to score is refused, saying how many frames it needs', () => {
		const clip = golden.clips[0];
		expect(() => chmm_features(model, clip.poses, 1, golden.pose_dim)).toThrow(
			/1 frame\(s\); the CHMMs need at least 3/,
		);
	});

	it('a clip with a NaN frame is refused, naming the frame', () => {
		const clip = golden.clips[0];
		const poses = clip.poses.slice();
		poses[3 * golden.pose_dim + 10] = Number.NaN; // a frame the step skips: still refused
		expect(() => chmm_features(model, poses, clip.frames, golden.pose_dim)).toThrow(
			/frame 3 of the clip is not finite/,
		);
	});

	it('a corrupt file fails naming the field', () => {
		const doc = JSON.parse(bytes.toString('utf8'));
		doc.trans = doc.trans.slice(1);
		expect(() => read_chmm(doc, 'chmm-d2.json')).toThrow(/trans/);
	});
});
