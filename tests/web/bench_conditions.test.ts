/**
 * bench/conditions.mjs: a committed benchmark result is never taken on a loaded machine unless
 * it says so, and the docs render that mark (scripts/render/format.mjs machine_text).
 */
import { describe, expect, it } from 'vitest';
import { js_gemm_probe, LoadedMachineError, machine_record, QUIET_LOAD, quiet_start } from '../../bench/conditions.mjs';
import { machine_text } from '../../scripts/render/format.mjs';

describe('benchmark conditions', () => {
	it('refuses a committed run above the quiet load, naming the load and --loaded', () => {
		expect(QUIET_LOAD).toBe(1.5);
		const busy = () => quiet_start('bench:test', { committed: true, argv: [], load: 2.25 });
		expect(busy).toThrow(LoadedMachineError);
		expect(busy).toThrow(/2\.25 .*above 1\.5.*--loaded/);
	});

	it('runs a loaded machine with --loaded, or for an uncommitted file, and marks it loaded', () => {
		expect(quiet_start('bench:test', { committed: true, argv: ['--loaded'], load: 3 }).loaded).toBe(true);
		expect(quiet_start('bench:test', { committed: false, argv: [], load: 3 }).loaded).toBe(true);
		expect(quiet_start('bench:test', { committed: true, argv: [], load: 0.4 }).loaded).toBe(false);
	});

	it('records the machine, and the docs say first that a loaded run is not representative', () => {
		const probe = js_gemm_probe(32, 3);
		expect(probe.n).toBe(32);
		expect(probe.gflops).toBeGreaterThan(0);
		const loaded = machine_record(quiet_start('bench:test', { committed: true, argv: ['--loaded'], load: 2 }), {
			js_gemm: probe,
		});
		expect(loaded).toMatchObject({ loaded: true, load_average_1min_before: 2, load_average_1min_measuring: 2 });
		expect(loaded.cpus).toBeGreaterThan(0);
		const text = machine_text(loaded);
		expect(text.startsWith('**measured on a loaded machine (--loaded): not representative**')).toBe(true);
		expect(text).toContain('JavaScript GEMM');
		const quiet = machine_text({
			...loaded,
			loaded: false,
			load_average_1min_before: 0.2,
			load_average_1min_measuring: 0.3,
			load_average_1min_after: 0.3,
		});
		expect(quiet).not.toContain('loaded machine');
		expect(quiet).toContain('0.20 before, 0.30 as it measured and 0.30 after');
		// The load after a run counts the run's own browser: quiet before and while measuring is not "busy"
		const own = machine_text({
			...loaded,
			cpus: 2, // the thresholds are per core
			loaded: false,
			load_average_1min_before: 0.7,
			load_average_1min_measuring: 0.9,
			load_average_1min_after: 3.6,
		});
		expect(own).not.toContain('busy');
		expect(own).toContain("the load after is the benchmark's own");
		const busy = machine_text({
			...loaded,
			cpus: 2,
			loaded: false,
			load_average_1min_before: 0.7,
			load_average_1min_measuring: 2.4,
			load_average_1min_after: 3.6,
		});
		expect(busy).toContain('busy: other jobs were running');
	});
});
