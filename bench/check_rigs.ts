/**
 * The page's half of `npm run check:rigs`: every clip of other-performers.tar.xz through
 * web/src/retarget, judged by three.js's FK (tests/web/rig_corpus.ts), written to
 * docs/results/rigs-web.json. Run as `node bench/run.mjs bench/check_rigs.ts [archive]`.
 */
import { existsSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { cpus } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { read_skeleton_file } from '../web/src/skeleton/skeleton_file';
import { extract_members } from '../tests/web/archive';
import { check_clip, corpus_clips, row_problems } from '../tests/web/rig_corpus';
import { results_json } from '../scripts/results_json.mjs';

const REPO = fileURLToPath(new URL('..', import.meta.url));

export async function main(args: string[]): Promise<number> {
	const archive = args[0] ?? join(REPO, '../shared/datasets/other-performers.tar.xz');
	if (!existsSync(archive)) throw new Error(`${archive}: no such archive (other-performers.tar.xz)`);
	const { spec } = read_skeleton_file(
		JSON.parse(readFileSync(join(REPO, 'public/skeleton.json'), 'utf8')),
		'public/skeleton.json',
	);
	const started = Date.now();
	const clips = corpus_clips(archive);
	const dir = extract_members(archive, clips);
	const rows = [],
		failures = [];
	try {
		for (const [n, name] of clips.entries()) {
			let problems: string[];
			try {
				const row = check_clip(readFileSync(join(dir, name), 'utf8'), name, spec);
				rows.push(row);
				problems = row_problems(row);
				console.log(
					`[${n + 1}/${clips.length}] ${name}: ${row.limb_median_deg.toFixed(2)}° / ${row.limb_p95_deg.toFixed(2)}°, ` +
						`${row.contacts} contacts, drift ${row.drift_cm.toFixed(2)} cm${problems.length ? `  FAILS: ${problems.join('; ')}` : ''}`,
				);
			} catch (error) {
				problems = [String((error as Error).message)];
				console.log(`[${n + 1}/${clips.length}] ${name}: ${problems[0]}`);
			}
			if (problems.length) failures.push({ clip: name, problems });
		}
	} finally {
		rmSync(dir, { recursive: true, force: true });
	}
	const out = join(REPO, 'docs/results/rigs-web.json');
	writeFileSync(
		out,
		results_json(
			{
				what: 'other-performers clips retargeted onto the dataset skeleton (the page, web/src/retarget)',
				command: 'npm run check:rigs',
				archive: 'other-performers.tar.xz',
				clips: clips.length,
				failures,
				seconds: Math.round((Date.now() - started) / 100) / 10,
				cpu: cpus()[0]?.model ?? 'unknown',
				rows,
			},
			out,
			0,
		),
	); // one line: 127 rows, and the repository keeps to its size budget
	console.log(`wrote docs/results/rigs-web.json: ${clips.length} clips, ${failures.length} failed the goals`);
	return failures.length ? 1 : 0;
}
