/**
 * The conditions a benchmark measures under, recorded in every results file, and the rule that
 * keeps a busy machine's timings out of the committed ones: a run that writes a committed
 * results file refuses to start when the 1-minute load average is above QUIET_LOAD, unless it
 * is told `--loaded`, and then its file says `"loaded": true` (the docs render that mark).
 *
 *   const start = quiet_start('bench:decode', { committed: !QUICK });   // before the build; throws LoadedMachineError when busy
 *   const app = await serve_built_app();
 *   measuring(start);                                                   // the load once the build is done
 *   ...the run...
 *   result.machine = machine_record(start, { wasm_gemm: await wasm_gemm_probe_at(browser, app.url) });
 *
 * The throughput probe says how fast this machine multiplies matrices where the benchmark's
 * work runs: WASM in the page (wasm_probe.mjs) for the browser benchmarks, JavaScript
 * (js_gemm_probe) for those that run in Node.
 */
import { cpus, getPriority, loadavg } from 'node:os';
import { median } from './stats.mjs';

export const QUIET_LOAD = 1.5;

export class LoadedMachineError extends Error {}

const round = (v, digits = 2) => Number(v.toFixed(digits));

/**
 * The load before a run, checked: a run that will write a committed results file (`committed`)
 * on a machine loaded above QUIET_LOAD throws, naming the load and the way out, unless `argv`
 * holds `--loaded`. `load`: the 1-minute load average (the machine's, unless a test gives one).
 * Returns { load_before, load_measuring, loaded, committed }.
 */
export function quiet_start(name, { committed, argv = process.argv, load = loadavg()[0] } = {}) {
	const loaded = load > QUIET_LOAD;
	if (committed && loaded && !argv.includes('--loaded'))
		throw new LoadedMachineError(
			`${name}: the load average over the last minute is ${load.toFixed(2)} on ${cpus().length} cores, above ${QUIET_LOAD}: ` +
				'other processes are running, so the timings would not be those of this machine. ' +
				'Stop them and run again, or pass --loaded to write the results marked as measured on a loaded machine.',
		);
	return { load_before: load, load_measuring: load, loaded, committed: Boolean(committed) };
}

/** Notes the load as the measuring starts (after a build, which raises it by itself); returns `start`. */
export function measuring(start) {
	start.load_measuring = loadavg()[0];
	return start;
}

/** What a results file records of the machine: CPU model, cores, load before, as measuring started and after, priority, the `loaded` mark, `extra` (the probes). */
export function machine_record(start, extra = {}) {
	return {
		cpu: cpus()[0]?.model ?? '',
		cpus: cpus().length,
		load_average_1min_before: round(start.load_before),
		load_average_1min_measuring: round(start.load_measuring),
		load_average_1min_after: round(loadavg()[0]),
		loaded: start.loaded,
		nice: getPriority(),
		...extra,
	};
}

/** The console line of machine_record's numbers. */
export function machine_line(machine) {
	const probes = Object.entries(machine)
		.filter(([, v]) => v !== null && typeof v === 'object' && 'gflops' in v)
		.map(([name, v]) => `${name} ${v.gflops} GFLOP/s`);
	return (
		`${machine.cpu} · ${machine.cpus} cores · load ${machine.load_average_1min_before} before, ${machine.load_average_1min_after} after` +
		`${probes.length ? ` · ${probes.join(', ')}` : ''}${machine.loaded ? ' · LOADED: these timings are not representative' : ''}`
	);
}

/**
 * JavaScript's matrix-multiply throughput on this machine: the median of `reps` products of two
 * n × n Float64Array matrices (i-k-j loops, the IK kernels' own style), in ms and GFLOP/s.
 */
export function js_gemm_probe(n = 192, reps = 7) {
	const a = Float64Array.from({ length: n * n }, (_, i) => Math.sin(i)),
		b = Float64Array.from({ length: n * n }, (_, i) => Math.cos(i)),
		c = new Float64Array(n * n);
	const times = [];
	for (let r = 0; r < reps; r++) {
		const t0 = performance.now();
		c.fill(0);
		for (let i = 0; i < n; i++)
			for (let k = 0; k < n; k++) {
				const aik = a[i * n + k];
				for (let j = 0; j < n; j++) c[i * n + j] += aik * b[k * n + j];
			}
		times.push(performance.now() - t0);
	}
	if (!Number.isFinite(c[0])) throw new Error('js_gemm_probe: a non-finite product');
	const ms = median(times);
	return { n, ms: round(ms, 3), gflops: Number(((2 * n ** 3) / (ms * 1e6)).toPrecision(3)) };
}

/** A benchmark's failure on the console, then exit 1: a loaded machine's refusal as its message, anything else with its stack. */
export function report_failure(name, error) {
	console.error(
		error instanceof LoadedMachineError ? error.message : `${name}: ${error instanceof Error ? error.stack : error}`,
	);
	process.exit(1);
}
