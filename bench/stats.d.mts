/** bench/stats.mjs: the middle value of `values`, the mean of the two middle ones for an even count; NaN for none. */
export function median(values: readonly number[]): number;
/** bench/stats.mjs: the commit checked out at `root` and whether the working tree differs from it (tracked files only, unless `untracked`); { commit: 'unknown', dirty: false } outside a git checkout. */
export function git_commit(root: string, options?: { untracked?: boolean }): { commit: string; dirty: boolean };
