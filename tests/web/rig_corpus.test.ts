/**
 * A seeded sample of 10 clips of other-performers.tar.xz (people the training data never saw, on
 * Character Creator, Blender and Daz rigs) through the page's retargeter, judged by three.js's FK
 * (tests/web/rig_corpus.ts). `npm run check:rigs` runs every clip, in both languages. Skipped,
 * saying why, without the archive; its clips are never committed.
 */
import { existsSync, readFileSync, rmSync } from 'node:fs';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { extract_members } from './archive';
import { check_clip, corpus_clips, corpus_sample, row_problems } from './rig_corpus';
import { datasetSkeleton, repo } from './fixtures';

const ARCHIVE = process.env.MOTION_LAB_OTHER_PERFORMERS ?? repo('../shared/datasets/other-performers.tar.xz');
const missing = existsSync(ARCHIVE) ? '' : `${ARCHIVE} not present (set MOTION_LAB_OTHER_PERFORMERS)`;

// What Python's corpus.sample draws from 127 names (tests/python/test_rig_corpus.py): both languages check the same clips.
const SAMPLE_OF_127 = [35, 42, 48, 54, 56, 57, 62, 98, 110, 113];

it('draws the sample Python draws', () => {
	const name = (n: number): string => `clip-${String(n).padStart(3, '0')}.bvh`;
	expect(
		corpus_sample(
			Array.from({ length: 127 }, (_, n) => name(n)),
			10,
		),
	).toEqual(SAMPLE_OF_127.map(name));
});

describe.skipIf(missing !== '')(`the rig corpus, a seeded sample${missing ? ` (skipped: ${missing})` : ''}`, () => {
	it('retargets 10 clips with finite pose vectors and limb directions within the goals', () => {
		const chosen = corpus_sample(corpus_clips(ARCHIVE), 10);
		expect(new Set(chosen.map((n) => n.split('/').at(-2))).size).toBeGreaterThan(1);
		const dir = extract_members(ARCHIVE, chosen);
		try {
			const { spec } = datasetSkeleton();
			const failures = chosen
				.map((name) => {
					const row = check_clip(readFileSync(join(dir, name), 'utf8'), name, spec);
					return [name, row_problems(row)] as const;
				})
				.filter(([, problems]) => problems.length > 0);
			expect(failures).toEqual([]);
		} finally {
			rmSync(dir, { recursive: true, force: true });
		}
	});
});
