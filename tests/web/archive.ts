/**
 * tar on the datasets' .tar.xz archives for the real-data tests, bounded in time. The tests call
 * it synchronously, and testTimeout cannot interrupt a synchronous wait, so a tar (or its xz)
 * that never returned would hold vitest until CI's own limit. Here a run past TAR_LIMIT_MS is
 * killed and tried once more, then the test fails naming the archive.
 *
 *   const names = archive_members(archive);                 // every member's name, as tar lists them
 *   const dir = extract_members(archive, names.slice(0, 3)); // a new temporary folder; rmSync it after
 */
import { execFileSync } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

// Listing or extracting either archive takes 3–10 s on two busy cores: one xz pass over ~60–80 MB.
const TAR_LIMIT_MS = 180_000;

/** tar with `args`, its stdout; xz's threads from `threads` (XZ_OPT=-T…). */
function tar(archive: string, args: string[], threads: number): string {
	const env = { ...process.env, XZ_OPT: `-T${threads}` };
	for (let attempt = 1; ; attempt++) {
		try {
			return execFileSync('tar', args, {
				encoding: 'utf8',
				env,
				maxBuffer: 64 << 20,
				timeout: TAR_LIMIT_MS,
				killSignal: 'SIGKILL',
				// tar's and xz's messages go straight to the test's stderr: no pipe a killed tar's xz could hold open.
				stdio: ['ignore', 'pipe', 'inherit'],
			});
		} catch (error) {
			const timedOut = (error as NodeJS.ErrnoException).code === 'ETIMEDOUT';
			if (timedOut && attempt === 1) continue;
			throw new Error(
				timedOut
					? `tar ${args[0]} on ${archive} did not finish within ${TAR_LIMIT_MS / 1000} s, twice`
					: `tar ${args[0]} on ${archive} failed: ${(error as Error).message}`,
			);
		}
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
