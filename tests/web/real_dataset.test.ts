/**
 * Every clip of the real dataset, when MOTION_LAB_BVH_DIR names a folder of its BVH files
 * (the archive's data/ folder, unpacked): read → write → read is exact to the printed
 * precision, the skeleton is the dataset's, and BVH → pose vectors → positions stays below
 * 0.01 cm. About 30 ms a clip.
 *
 *   MOTION_LAB_BVH_DIR=/tmp/bandai-namco-motion-2/data npx vitest run tests/web/real_dataset.test.ts
 */
import { readdirSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { parse_bvh, write_bvh } from '../../web/src/skeleton/bvh';
import { bvh_to_local, forward_kinematics } from '../../web/src/skeleton/fk';
import { decode, encode } from '../../web/src/skeleton/pose';
import { skeleton_mismatch } from '../../web/src/skeleton/skeleton';
import { datasetSkeleton } from './fixtures';

const folder = process.env.MOTION_LAB_BVH_DIR;

describe.skipIf(folder === undefined)('the real dataset (MOTION_LAB_BVH_DIR)', () => {
	it('round trips every clip', () => {
		const { spec } = datasetSkeleton();
		const names = readdirSync(folder!).filter((n) => n.endsWith('.bvh')).sort();
		expect(names.length).toBeGreaterThan(0);
		let worst = 0, worstClip = '';
		for (const name of names) {
			const bvh = parse_bvh(readFileSync(join(folder!, name), 'utf8'), name);
			// Exact to the printed precision: the written text reads back to itself, and to
			// within half a unit of its last decimal of what the dataset printed.
			const written = write_bvh(bvh);
			const reread = parse_bvh(written, name);
			expect(write_bvh(reread)).toBe(written);
			let printError = 0;
			for (let i = 0; i < bvh.motion.length; i++) printError = Math.max(printError, Math.abs(reread.motion[i] - bvh.motion[i]));
			expect(printError, name).toBeLessThanOrEqual(5e-7);
			expect(skeleton_mismatch(spec.skeleton, bvh), name).toBeNull();
			const [rotations, translations] = bvh_to_local(bvh);
			const original = new Float64Array(translations.length), again = new Float64Array(translations.length);
			const scratch = new Float64Array(rotations.length);
			forward_kinematics(scratch, original, bvh.parents, rotations, translations);
			const [poses, root0] = encode(spec, rotations, translations);
			forward_kinematics(scratch, again, bvh.parents, ...decode(spec, poses, root0));
			for (let i = 0; i < original.length; i++) {
				const error = Math.abs(original[i] - again[i]);
				if (error > worst) [worst, worstClip] = [error, name];
			}
		}
		expect(worst, `worst clip ${worstClip}`).toBeLessThan(0.01);
	}, 600_000);
});
