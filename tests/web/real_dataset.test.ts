/**
 * Clips of the real dataset through the TypeScript pipeline: the skeleton is the dataset's,
 * and BVH → pose vectors → BVH (written as text and read back, which holds every value to
 * half a unit of its 6th decimal) puts every joint within 0.01 cm of where the original
 * file has it.
 *
 * By default: a seeded 10 % sample of the clips of ../shared/datasets/bandai-namco-motion-2.tar.xz
 * (docs/architecture.md, "The data"), unpacked to a temporary folder and removed after (~25 s on two idle cores:
 * two passes of xz over the archive, then ~50 ms a clip). Skipped, saying so, only when the archive is absent.
 * Every clip of a folder instead (the archive's data/ folder, unpacked):
 *
 *   MOTION_LAB_BVH_DIR=/tmp/bandai-namco-motion-2/data npx vitest run tests/web/real_dataset.test.ts
 */
import { existsSync, readdirSync, readFileSync, rmSync } from 'node:fs';
import { basename, join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { rng } from '../../web/src/math/random';
import { parse_bvh, write_bvh } from '../../web/src/skeleton/bvh';
import { bvh_to_local, forward_kinematics } from '../../web/src/skeleton/fk';
import { decode, encode, local_to_bvh } from '../../web/src/skeleton/pose';
import { skeleton_mismatch } from '../../web/src/skeleton/skeleton';
import { archive_members, extract_members } from './archive';
import { datasetSkeleton, repo } from './fixtures';

const ARCHIVE = repo('../shared/datasets/bandai-namco-motion-2.tar.xz');
const SAMPLE = 0.1;
const SEED = 2902;
const folder = process.env.MOTION_LAB_BVH_DIR;

/** `count` of `items`, chosen by a seeded Fisher–Yates shuffle (the same every run). */
function seeded_sample<T>(items: T[], count: number, seed: number): T[] {
	const out = items.slice(),
		next = rng(seed);
	for (let i = out.length - 1; i > 0; i--) {
		const j = Math.floor(next() * (i + 1));
		[out[i], out[j]] = [out[j], out[i]];
	}
	return out.slice(0, count);
}

/** World positions of every joint of every frame [F * J * 3] from local rotations and translations. */
function positions(parents: Int32Array, rotations: Float64Array, translations: Float64Array): Float64Array {
	const out = new Float64Array(translations.length);
	forward_kinematics(new Float64Array(rotations.length), out, parents, rotations, translations);
	return out;
}

const source = folder !== undefined ? 'folder' : existsSync(ARCHIVE) ? 'archive' : null;
if (source === null) console.log(`real dataset round trip skipped: no ${ARCHIVE} (and MOTION_LAB_BVH_DIR is not set)`);

describe.skipIf(source === null)(
	source === 'folder'
		? 'the real dataset: every clip of MOTION_LAB_BVH_DIR'
		: `the real dataset: a seeded ${100 * SAMPLE} % sample of the archive's clips`,
	() => {
		let dir = folder ?? '';
		let files: string[] = [];

		beforeAll(() => {
			if (source === 'folder') {
				files = readdirSync(dir)
					.filter((n) => n.endsWith('.bvh'))
					.sort()
					.map((n) => join(dir, n));
				return;
			}
			const threads = 2; // the archive has 21 xz blocks: two threads decompress it
			const members = archive_members(ARCHIVE, threads)
				.filter((m) => m.endsWith('.bvh'))
				.sort();
			const picked = seeded_sample(members, Math.ceil(SAMPLE * members.length), SEED).sort();
			dir = extract_members(ARCHIVE, picked, threads);
			files = picked.map((m) => join(dir, m));
			console.log(`real dataset: ${picked.length} of ${members.length} clips (seed ${SEED}) unpacked to ${dir}`);
		}, 300_000); // two tar calls, each bounded by ./archive.ts

		afterAll(() => {
			if (source === 'archive' && dir !== '') rmSync(dir, { recursive: true, force: true });
		});

		it("round trips every clip: the skeleton is the dataset's, BVH → pose vectors → BVH puts every joint within 0.01 cm", () => {
			const { spec } = datasetSkeleton();
			expect(files.length).toBeGreaterThan(source === 'archive' ? 200 : 0);
			let worst = 0,
				worstClip = '';
			let printError = 0;
			for (const file of files) {
				const name = basename(file);
				const bvh = parse_bvh(readFileSync(file, 'utf8'), name);
				expect(skeleton_mismatch(spec.skeleton, bvh), name).toBeNull();
				const [rotations, translations] = bvh_to_local(bvh);
				const original = positions(bvh.parents, rotations, translations);
				// BVH → pose vectors → BVH text → read again: the joints where the original file has them
				const [poses, root0] = encode(spec, rotations, translations);
				const rebuilt = local_to_bvh(spec.skeleton, ...decode(spec, poses, root0), bvh.frameTime);
				const back = parse_bvh(write_bvh(rebuilt), `${name} (round trip)`);
				expect(back.motion.length, name).toBe(bvh.motion.length);
				// the text holds what was written to half a unit of its last (6th) decimal
				for (let i = 0; i < back.motion.length; i++)
					printError = Math.max(printError, Math.abs(back.motion[i] - rebuilt.motion[i]));
				const again = positions(back.parents, ...bvh_to_local(back));
				for (let i = 0; i < original.length; i++) {
					const error = Math.abs(original[i] - again[i]);
					if (error > worst) [worst, worstClip] = [error, name];
				}
			}
			expect(printError).toBeLessThanOrEqual(5e-7);
			console.log(
				`real dataset: worst joint error after BVH → pose vectors → BVH ${worst.toExponential(2)} cm (${worstClip}) over ${files.length} clips`,
			);
			expect(worst, `worst clip ${worstClip}`).toBeLessThan(0.01);
		}, 600_000);
	},
);
