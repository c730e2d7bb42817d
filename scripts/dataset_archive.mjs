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
 * Other people's clips come from OTHER_PERFORMERS the same way, named with their folder:
 *
 *   unpack_clips(['cmu-on-cc-rig/007_05.bvh'], OTHER_PERFORMERS)   // files[0] ends in 007_05.bvh
 */
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { basename, join } from 'node:path';
import { fileURLToPath } from 'node:url';

export const ARCHIVE =
	process.env.MOTION_LAB_ARCHIVE ??
	fileURLToPath(new URL('../../shared/datasets/bandai-namco-motion-2.tar.xz', import.meta.url));

/** The other-performers archive (people the training data never saw), or $MOTION_LAB_OTHER_PERFORMERS. */
export const OTHER_PERFORMERS =
	process.env.MOTION_LAB_OTHER_PERFORMERS ??
	fileURLToPath(new URL('../../shared/datasets/other-performers.tar.xz', import.meta.url));

/** Why the real-data tests cannot run (null when they can). */
export function archive_missing(archive = ARCHIVE) {
	const variable = archive === OTHER_PERFORMERS ? 'MOTION_LAB_OTHER_PERFORMERS' : 'MOTION_LAB_ARCHIVE';
	return existsSync(archive) ? null : `no dataset archive at ${archive} (set ${variable} to point at it)`;
}

/**
 * Unpacks the clips named (file names, or their last folders and file name, whatever folder
 * the archive keeps them in) into a temporary folder, each as its file name.
 */
export function unpack_clips(names, archive = ARCHIVE) {
	const dir = mkdtempSync(join(tmpdir(), 'motion-lab-clips-'));
	try {
		execFileSync('tar', [
			'-xJf',
			archive,
			'-C',
			dir,
			'--wildcards',
			'--no-anchored',
			'--transform=s|.*/||',
			...names.map((n) => `*/${n}`),
		]);
	} catch (error) {
		rmSync(dir, { recursive: true, force: true });
		throw new Error(`could not unpack ${names.join(', ')} from ${archive}: ${error.message}`);
	}
	const files = names.map((n) => join(dir, basename(n)));
	const absent = files.filter((f) => !existsSync(f));
	if (absent.length > 0) {
		rmSync(dir, { recursive: true, force: true });
		throw new Error(`${archive} has no ${absent.map((f) => basename(f)).join(', ')}`);
	}
	return { files, remove: () => rmSync(dir, { recursive: true, force: true }) };
}
