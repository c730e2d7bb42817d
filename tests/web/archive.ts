/**
 * tar on the datasets' .tar.xz archives for the real-data tests, bounded in time. The tests call
 * it synchronously, and testTimeout cannot interrupt a synchronous wait, so a tar (or its xz)
 * that never returned would hold vitest until CI's own limit. Here coreutils' `timeout` stops
 * a run past TAR_LIMIT_S, with the helpers tar forks (its process group: a killed tar's xz
 * could otherwise keep the output pipe open, and Node's own spawn timeout waits for that pipe),
 * and it is tried once more; then the test fails naming the archive.
 *
 *   const names = archive_members(archive);                 // every member's name, as tar lists them
 *   const dir = extract_members(archive, names.slice(0, 3)); // a new temporary folder; rmSync it after
 */
import { spawnSync } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

// Listing or extracting either archive takes 3–10 s on two busy cores (one xz pass over ~60–80 MB);
// two tries of two calls fit the callers' hook and test limits (real_dataset's beforeAll, testTimeout).
const TAR_LIMIT_S = 45;
const TIMED_OUT = new Set([124, 137]); // timeout's status when it stopped the command (137: it had to SIGKILL)

/** tar with `args`, its stdout; xz's threads from `threads` (XZ_OPT=-T…). */
function tar(archive: string, args: string[], threads: number): string {
	const env = { ...process.env, XZ_OPT: `-T${threads}` };
	for (let attempt = 1; ; attempt++) {
		const run = spawnSync('timeout', ['-k', '10', String(TAR_LIMIT_S), 'tar', ...args], {
			encoding: 'utf8',
			env,
			maxBuffer: 64 << 20,
			// tar's and xz's messages go straight to the test's stderr
			stdio: ['ignore', 'pipe', 'inherit'],
		});
		if (run.error) throw new Error(`tar ${args[0]} on ${archive} could not run: ${run.error.message}`);
		if (run.status === 0) return run.stdout;
		if (run.status !== null && TIMED_OUT.has(run.status) && attempt === 1) continue;
		throw new Error(
			run.status !== null && TIMED_OUT.has(run.status)
				? `tar ${args[0]} on ${archive} did not finish within ${TAR_LIMIT_S} s, twice`
				: `tar ${args[0]} on ${archive} failed (exit ${run.status ?? run.signal})`,
		);
	}
}

/** The archive's member names in tar's order. */
export function archive_members(archive: string, threads = 1): string[] {
	return tar(archive, ['-tJf', archive], threads)
		.split('\n')
		.filter((name) => name !== '');
}

/** The named members unpacked into a new temporary folder (its path); the folder is removed if tar fails. */
export function extract_members(archive: string, members: readonly string[], threads = 1): string {
	const dir = mkdtempSync(join(tmpdir(), 'motion-lab-archive-'));
	try {
		tar(archive, ['-xJf', archive, '-C', dir, ...members], threads);
		return dir;
	} catch (error) {
		rmSync(dir, { recursive: true, force: true });
		throw error;
	}
}
