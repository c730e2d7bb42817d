/**
 * What the benchmarks share: the median of their timings and the commit they measured.
 *
 *   median([3, 1, 2, 10])                          // 2.5
 *   git_commit(ROOT)                               // { commit: '94b030d…', dirty: false }
 *   git_commit(ROOT, { untracked: true }).dirty    // files git does not track count as edits too
 */
import { execSync } from 'node:child_process';

/** The middle value of `values`, the mean of the two middle ones for an even count; NaN for none. */
export function median(values) {
	const s = [...values].sort((a, b) => a - b),
		n = s.length;
	return n === 0 ? NaN : n % 2 ? s[(n - 1) / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
}

/**
 * The commit checked out at `root` and whether the working tree differs from it (tracked files
 * only, unless `untracked`); { commit: 'unknown', dirty: false } outside a git checkout.
 */
export function git_commit(root, { untracked = false } = {}) {
	const git = (command) =>
		execSync(command, { cwd: root, stdio: ['ignore', 'pipe', 'ignore'] })
			.toString()
			.trim();
	try {
		const commit = git('git rev-parse HEAD');
		const dirty = git(`git status --porcelain${untracked ? '' : ' --untracked-files=no'}`) !== '';
		return { commit, dirty };
	} catch {
		return { commit: 'unknown', dirty: false };
	}
}
