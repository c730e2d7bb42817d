/**
 * Where MGIK's time goes, against JDLS (the "≤ 2.5 × JDLS" goal):
 *
 *   node bench/run.mjs bench/ik_profile.ts [--data <cache>] [--split test]
 *
 * On every 12th clip of the split, per frame and per method: the whole solve (the
 * benchmark protocol), the solve capped at 0 iterations (input check, GP prediction and
 * Σ* formation for MGIK, one FK), and the GP prediction and Σ*[L, :] formation alone;
 * per-iteration cost = (whole − capped) / iterations. Medians over clips, µs.
 */
import { FULL_MASK, ik_chain, to_hips_frame } from '../web/src/ik/chain';
import { JDLSSolver } from '../web/src/ik/jdls';
import { MGIKSolver } from '../web/src/ik/mgik';
import type { IKSolver } from '../web/src/ik/solver';
import { DEFAULT_CACHE, load_cache_clips, load_public, run_clip, type BenchClip } from './ik';
import { median } from './stats.mjs';

function capped(solver: IKSolver, clip: BenchClip, start: Float64Array): number {
	const theta = Float64Array.from(start);
	const t0 = performance.now();
	for (let f = 0; f < clip.frames; f++) {
		solver.solve(
			{
				theta,
				rootRotation: clip.rootRot.subarray(4 * f, 4 * f + 4),
				rootPosition: clip.rootPos.subarray(3 * f, 3 * f + 3),
				targets: clip.targets.subarray(15 * f, 15 * f + 15),
				mask: FULL_MASK,
			},
			theta,
			{ maxIterations: 0 },
		);
	}
	return ((performance.now() - t0) * 1000) / clip.frames;
}

function parts(solver: MGIKSolver, clip: BenchClip): [number, number] {
	const hips = new Float64Array(15),
		q = new Float64Array(4),
		{ rows } = solver.layout(FULL_MASK);
	const sigmaRows = new Float64Array(60 * 60);
	let predict = 0,
		sigma = 0;
	for (let f = 0; f < clip.frames; f++) {
		to_hips_frame(
			clip.rootRot.subarray(4 * f, 4 * f + 4),
			clip.rootPos.subarray(3 * f, 3 * f + 3),
			clip.targets.subarray(15 * f, 15 * f + 15),
			hips,
			q,
		);
		const t0 = performance.now();
		solver.prior.predict(hips, FULL_MASK, solver.mean, solver.weights);
		const t1 = performance.now();
		solver.prior.covariance_rows(solver.weights, rows, sigmaRows);
		sigma += performance.now() - t1;
		predict += t1 - t0;
	}
	return [(predict * 1000) / clip.frames, (sigma * 1000) / clip.frames];
}

export async function main(argv: string[]): Promise<number> {
	const data = argv.includes('--data') ? argv[argv.indexOf('--data') + 1] : DEFAULT_CACHE;
	const split = argv.includes('--split') ? argv[argv.indexOf('--split') + 1] : 'test';
	const { dataset, priors } = load_public(new URL('../public', import.meta.url).pathname);
	const chain = ik_chain(dataset.spec, dataset.effectors);
	const clips = load_cache_clips(data, split, dataset, true, null);
	const start = dataset.meanPose.slice(7, 67);
	const solvers: IKSolver[] = [new JDLSSolver(chain), ...[...priors.values()].map((p) => new MGIKSolver(chain, p))];
	for (const s of solvers) run_clip(s, clips[0], start); // JIT warm-up
	console.log(`IK profile: ${clips.length} clips (${split}, every 12th), µs per frame, medians over clips`);
	console.log('method     whole  iters  0-iter  per-iter  GP predict  Σ*[L,:]  active clusters');
	for (const s of solvers) {
		const whole: number[] = [],
			iters: number[] = [],
			zero: number[] = [],
			predict: number[] = [],
			sigma: number[] = [],
			active: number[] = [];
		for (const clip of clips) {
			const r = run_clip(s, clip, start);
			whole.push((r.ms * 1000) / r.frames);
			iters.push(r.iterations / r.frames);
			zero.push(capped(s, clip, start));
			if (s instanceof MGIKSolver) {
				const [p, g] = parts(s, clip);
				predict.push(p);
				sigma.push(g);
				active.push(Array.from(s.weights).filter((w) => w > 0).length);
			}
		}
		const w = median(whole),
			i = median(iters),
			z = median(zero);
		console.log(
			`${s.name.padEnd(9)} ${w.toFixed(1).padStart(6)} ${i.toFixed(2).padStart(6)} ${z.toFixed(1).padStart(7)} ${((w - z) / i).toFixed(1).padStart(9)}` +
				(predict.length
					? ` ${median(predict).toFixed(1).padStart(11)} ${median(sigma).toFixed(1).padStart(8)} ${median(active).toFixed(0).padStart(16)}`
					: ''),
		);
	}
	return 0;
}
