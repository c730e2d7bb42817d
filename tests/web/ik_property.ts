/**
 * Property check shared by tests/web/ik_solvers.test.ts (10,000 inputs) and
 * `npm run ik:property -- 100000` (bench/ik_property.ts): random starts, roots, targets
 * (reachable, perturbed, far, huge), pinned subsets, iteration caps and tolerances over
 * every solver; the output must be finite and every solve must end within its cap.
 */
import { chain_fk, chain_state, effector_positions } from '../../web/src/ik/chain';
import { CCDSolver } from '../../web/src/ik/ccd';
import { GPSolver } from '../../web/src/ik/gp';
import { JDLSSolver } from '../../web/src/ik/jdls';
import { MGIKSolver } from '../../web/src/ik/mgik';
import type { IKSolver } from '../../web/src/ik/solver';
import { chain, cluster_factors, gauss, load_prior, random_rotation, sample_pose } from './ik_setup';
import { rng } from '../../web/src/math/random';

export interface PropertyReport {
	runs: number;
	failures: string[]; // the first few, reproducible by seed and index
	perSolver: Record<string, number>;
	maxIterationsSeen: number;
}

export function property_check(runs: number, seed = 1): PropertyReport {
	const p10 = load_prior('gp-10'),
		p100 = load_prior('gp-100');
	const solvers: IKSolver[] = [
		new JDLSSolver(chain),
		new MGIKSolver(chain, p10),
		new MGIKSolver(chain, p100),
		new GPSolver(chain, p100),
		new CCDSolver(chain),
	];
	const factors = cluster_factors(p100),
		random = rng(seed),
		state = chain_state(chain);
	const theta = new Float64Array(60),
		out = new Float64Array(60),
		targets = new Float64Array(15),
		pose = new Float64Array(60);
	const rootRot = new Float64Array(4),
		rootPos = new Float64Array(3);
	const report: PropertyReport = { runs, failures: [], perSolver: {}, maxIterationsSeen: 0 };
	for (let run = 0; run < runs; run++) {
		const solver = solvers[run % solvers.length];
		report.perSolver[solver.name] = (report.perSolver[solver.name] ?? 0) + 1;
		const startKind = Math.floor(random() * 3);
		if (startKind === 0) sample_pose(p100, factors, random, 1.0, theta);
		else if (startKind === 1)
			for (let k = 0; k < 60; k++) theta[k] = (2 * random() - 1) * 3.1; // anything up to ±π per coordinate
		else theta.fill(0);
		random_rotation(random, rootRot);
		for (let c = 0; c < 3; c++) rootPos[c] = gauss(random) * (random() < 0.1 ? 1e4 : 100);
		const targetKind = Math.floor(random() * 5);
		chain_fk(chain, state, rootRot, rootPos, sample_pose(p100, factors, random, 1.5, pose));
		effector_positions(chain, state, targets);
		for (let r = 0; r < 15; r++) {
			if (targetKind === 1)
				targets[r] += 20 * gauss(random); // near, maybe out of reach
			else if (targetKind === 2)
				targets[r] = 300 * gauss(random); // mostly unreachable
			else if (targetKind === 3)
				targets[r] = 1e6 * gauss(random); // absurdly far
			else if (targetKind === 4) targets[r] = rootPos[r % 3] + 1e-3 * gauss(random); // all at the Hips
		}
		const mask = Math.floor(random() * 32);
		const maxIterations = Math.floor(random() * 21);
		const toleranceCm = random() < 0.5 ? 0.1 : 10 ** (-4 + 5 * random());
		let problem = '';
		try {
			const stats = solver.solve({ theta, rootRotation: rootRot, rootPosition: rootPos, targets, mask }, out, {
				maxIterations,
				toleranceCm,
			});
			for (let k = 0; k < 60; k++) if (!Number.isFinite(out[k])) problem = `theta[${k}] = ${out[k]}`;
			if (!Number.isFinite(stats.targetErrorCm) || !Number.isFinite(stats.rmsErrorCm) || !Number.isFinite(stats.ms))
				problem = `stats not finite: ${JSON.stringify(stats)}`;
			if (!(stats.iterations >= 0 && stats.iterations <= maxIterations))
				problem = `${stats.iterations} iterations, cap ${maxIterations}`;
			report.maxIterationsSeen = Math.max(report.maxIterationsSeen, stats.iterations);
		} catch (error) {
			problem = `threw ${(error as Error).message}`;
		}
		if (problem && report.failures.length < 10)
			report.failures.push(`seed ${seed} run ${run} ${solver.name} mask ${mask}: ${problem}`);
	}
	return report;
}
