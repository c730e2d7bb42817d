/**
 * How MGIK's cost per frame grows with the prior's clusters (M) and the pinned effectors:
 *
 *   node bench/run.mjs bench/ik_scaling.ts [--public <dir with more priors>] [--data <cache>]
 *
 * The benchmark protocol (warm start, stop < 1 mm or 20 iterations) on every 48th test
 * clip, with 1 to 5 effectors pinned (right hand; both hands; + head; + left foot; all),
 * for every prior in the manifest — the shipped M = 10 and 100, and any others in
 * --public (built for this plot only, never shipped: `python -m training ikprior --data
 * <cache> --clusters 30 300 --public <tmp> --no-fixture`, with public/ copied there
 * first). JDLS runs the same frames as the baseline; every method runs clip by clip in
 * turn. Writes bench/results/ik-scaling.json (medians over clips, ms per frame) and
 * bench/results/ik-scaling.png (matplotlib from .venv, bench/ik_scaling_plot.py).
 */
import { execFileSync } from 'node:child_process';
import { writeFileSync } from 'node:fs';
import { cpus, loadavg } from 'node:os';
import { join } from 'node:path';
import { ik_chain } from '../web/src/ik/chain';
import { JDLSSolver } from '../web/src/ik/jdls';
import { MGIKSolver } from '../web/src/ik/mgik';
import type { IKSolver } from '../web/src/ik/solver';
import { EFFECTOR_NAMES } from '../web/src/skeleton/skeleton';
import { DEFAULT_CACHE, load_cache_clips, load_public, run_clip } from './ik';
import { results_json } from '../scripts/results_json.mjs';
import { median } from './stats.mjs';

const REPO = new URL('..', import.meta.url).pathname;
const STRIDE = 48;
/** The pinned sets, one per count: right hand; both hands; + head; + left foot; all five. */
const PINNED = [
	['Hand_R'],
	['Hand_L', 'Hand_R'],
	['Head', 'Hand_L', 'Hand_R'],
	['Head', 'Hand_L', 'Hand_R', 'Foot_L'],
	[...EFFECTOR_NAMES],
];

export async function main(argv: string[]): Promise<number> {
	const option = (name: string, fallback: string): string =>
		argv.includes(name) ? argv[argv.indexOf(name) + 1] : fallback;
	const { dataset, priors } = load_public(option('--public', join(REPO, 'public')));
	const chain = ik_chain(dataset.spec, dataset.effectors);
	const clips = load_cache_clips(option('--data', DEFAULT_CACHE), 'test', dataset, false, null).filter(
		(_, i) => i % STRIDE === 0,
	);
	const start = dataset.meanPose.slice(7, 67);
	const clusters = [...priors.keys()].sort((a, b) => a - b);
	const solvers: IKSolver[] = [new JDLSSolver(chain), ...clusters.map((m) => new MGIKSolver(chain, priors.get(m)!))];
	const loadBefore = loadavg()[0];
	console.log(
		`IK scaling: ${clips.length} test clips (every ${STRIDE}th), priors M = ${clusters.join(', ')}; load average ${loadBefore.toFixed(2)} on ${cpus().length} cores`,
	);
	const rows: { pinned: string[]; method: string; ms_per_frame: number; iterations: number }[] = [];
	for (const names of PINNED) {
		const mask = names.reduce((m, name) => m | (1 << (EFFECTOR_NAMES as readonly string[]).indexOf(name)), 0);
		for (const s of solvers) run_clip(s, clips[0], start, mask); // JIT warm-up (and α, the tables for this subset)
		const per = new Map<string, { ms: number[]; it: number; frames: number }>(
			solvers.map((s) => [s.name, { ms: [], it: 0, frames: 0 }]),
		);
		for (const clip of clips) {
			for (const s of solvers) {
				const r = run_clip(s, clip, start, mask),
					p = per.get(s.name)!;
				p.ms.push(r.ms / r.frames);
				p.it += r.iterations;
				p.frames += r.frames;
			}
		}
		for (const [method, p] of per)
			rows.push({ pinned: names, method, ms_per_frame: median(p.ms), iterations: p.it / p.frames });
		const jdls = median(per.get('JDLS')!.ms);
		console.log(
			`${names.length} pinned: ${[...per].map(([m, p]) => `${m} ${median(p.ms).toFixed(4)} ms (${(median(p.ms) / jdls).toFixed(2)}×)`).join(', ')}`,
		);
	}
	const json = join(REPO, 'bench/results/ik-scaling.json'),
		png = join(REPO, 'bench/results/ik-scaling.png');
	writeFileSync(
		json,
		results_json(
			{
				date: new Date().toISOString(),
				machine: {
					cpu: cpus()[0]?.model ?? 'unknown',
					cores: cpus().length,
					node: process.version,
					load_average_1min: { before: Number(loadBefore.toFixed(2)), after: Number(loadavg()[0].toFixed(2)) },
				},
				clips: clips.length,
				frames: clips.reduce((a, c) => a + c.frames, 0),
				clusters,
				rows,
			},
			json,
		),
	);
	execFileSync(join(REPO, '.venv/bin/python'), [join(REPO, 'bench/ik_scaling_plot.py'), json, png], {
		stdio: 'inherit',
	});
	console.log(`wrote ${json} and ${png}`);
	return 0;
}
