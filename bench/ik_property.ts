/**
 * `npm run ik:property [-- <runs> [<seed>]]`: the IK property check (tests/web/ik_property.ts)
 * at scale — 100,000 random inputs by default, run before resolving IK changes.
 */
import { property_check } from '../tests/web/ik_property';

export async function main(argv: string[]): Promise<number> {
	const runs = Number(argv[0] ?? 100_000),
		seed = Number(argv[1] ?? 2);
	const start = performance.now();
	const report = property_check(runs, seed);
	const seconds = (performance.now() - start) / 1000;
	console.log(`IK property check: ${report.runs} random inputs (seed ${seed}) in ${seconds.toFixed(1)} s`);
	console.log(
		`  per solver: ${Object.entries(report.perSolver)
			.map(([k, v]) => `${k} ${v}`)
			.join(', ')}; most iterations seen ${report.maxIterationsSeen}`,
	);
	if (report.failures.length === 0) {
		console.log('  no NaN/Inf, no exception, every solve within its iteration cap');
		return 0;
	}
	console.log(`  FAILURES (first ${report.failures.length}):`);
	for (const f of report.failures) console.log(`    ${f}`);
	return 1;
}
