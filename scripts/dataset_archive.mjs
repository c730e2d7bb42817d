/**
 * Clips of the dataset archive for the tests that need real motion (docs/architecture.md, "The
 * data": the dataset is CC BY-NC and never committed, so a test names its clips and unpacks
 * them when it runs).
 *
 *   const reason = archive_missing();            // null, or why the test is skipped
 *   const { files, remove } = unpack_clips(['dataset-2_walk_active_012.bvh']);
 *   ...read files[0]...; remove();
 *
 * The archive is ../shared/datasets/bandai-namco-motion-2.tar.xz next to the repository, or
 * $MOTION_LAB_ARCHIVE. tar reads the whole xz stream once (~12 s here) whatever it unpacks.
 */
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';

export const ARCHIVE =
	process.env.MOTION_LAB_ARCHIVE ??
	fileURLToPath(new URL('../../shared/datasets/bandai-namco-motion-2.tar.xz', import.meta.url));

/** Why the real-data tests cannot run (null when they can). */
export function archive_missing() {
	return existsSync(ARCHIVE) ? null : `no dataset archive at ${ARCHIVE} (set MOTION_LAB_ARCHIVE to point at it)`;
}

/** Unpacks the clips named (file names, whatever folder the archive keeps them in) into a temporary folder. */
export function unpack_clips(names) {
	const dir = mkdtempSync(join(tmpdir(), 'motion-lab-clips-'));
	try {
		execFileSync('tar', [
			'-xJf',
			ARCHIVE,
			'-C',
			dir,
			'--wildcards',
			'--no-anchored',
			'--transform=s|.*/||',
			...names.map((n) => `*/${n}`),
		]);
	} catch (error) {
		rmSync(dir, { recursive: true, force: true });
		throw new Error(`could not unpack ${names.join(', ')} from ${ARCHIVE}: ${error.message}`);
	}
	const files = names.map((n) => join(dir, n));
	const absent = files.filter((f) => !existsSync(f));
	if (absent.length > 0) {
		rmSync(dir, { recursive: true, force: true });
		throw new Error(`${ARCHIVE} has no ${absent.join(', ')}`);
	}
	return { files, remove: () => rmSync(dir, { recursive: true, force: true }) };
}
