/**
 * BVH export of a decoded clip: it re-imports with the same joint positions, three.js's
 * BVHLoader reads it, and the licence travels in the file name because comment lines do not
 * survive BVHLoader (nor Blender, whose importer requires HIERARCHY on the first line).
 */
import { BVHLoader } from 'three/addons/loaders/BVHLoader.js';
import { afterEach, describe, expect, it, vi } from 'vitest';
import { rng } from '../../web/src/math/random';
import { normals } from '../../web/src/model/latent';
import { parse_bvh, write_bvh } from '../../web/src/skeleton/bvh';
import { clip_from_bvh, clip_from_poses } from '../../web/src/skeleton/clip';
import { clip_bvh, export_file_name } from '../../web/src/ui/explorer/export';
import { datasetSkeleton } from './fixtures';

const dataset = datasetSkeleton();
const D = dataset.spec.dim;

/** A plausible generated clip: the mean pose with smooth noise, travelling and turning. */
function generated(frames: number): ReturnType<typeof clip_from_poses> {
	const noise = normals(rng(9), frames * D), poses = new Float64Array(frames * D);
	for (let t = 0; t < frames; t++) {
		for (let d = 0; d < D; d++) poses[t * D + d] = dataset.meanPose[d] + 0.3 * dataset.stdPose[d] * Math.sin(t / 9 + noise[d]);
	}
	return clip_from_poses(dataset, poses, [12, -30, 0.4], 'generated');
}

afterEach(() => vi.restoreAllMocks());

describe('BVH export', () => {
	const clip = generated(90);
	const text = clip_bvh(dataset, clip);

	it('re-imports with every joint where it was drawn (≤ 0.01 cm)', () => {
		const back = clip_from_bvh(parse_bvh(text, 'export.bvh'), 'export.bvh', dataset);
		expect(back.mismatch).toBeNull();
		expect(back.frames).toBe(clip.frames);
		let worst = 0;
		for (let i = 0; i < clip.positions.length; i++) worst = Math.max(worst, Math.abs(back.positions[i] - clip.positions[i]));
		expect(worst).toBeLessThanOrEqual(0.01);
	});

	it('starts with HIERARCHY and is read by three.js\'s BVHLoader without complaint', () => {
		expect(text.startsWith('HIERARCHY\n')).toBe(true);
		const errors = vi.spyOn(console, 'error').mockImplementation(() => {});
		const result = new BVHLoader().parse(text);
		expect(errors).not.toHaveBeenCalled();
		expect(result.skeleton.bones).toHaveLength(dataset.spec.skeleton.names.length + dataset.spec.skeleton.endSites.size);
		expect(result.clip.duration).toBeCloseTo((clip.frames - 1) * clip.frameTime, 4);
	});

	it('a comment line before HIERARCHY breaks BVHLoader, which is why the licence goes in the file name', () => {
		const errors = vi.spyOn(console, 'error').mockImplementation(() => {});
		const commented = write_bvh(parse_bvh(text, 'export.bvh'), 'Motion Lab, model sae\nCC BY-NC 4.0');
		expect(commented.startsWith('# Motion Lab, model sae\n# CC BY-NC 4.0\nHIERARCHY')).toBe(true);
		expect(parse_bvh(commented, 'commented.bvh').names).toEqual(dataset.spec.skeleton.names); // our reader skips comments
		let failed = false;
		try {
			new BVHLoader().parse(commented);
		} catch {
			failed = true;
		}
		expect(failed || errors.mock.calls.some(([m]) => String(m).includes('HIERARCHY expected'))).toBe(true);
		expect(export_file_name('casae-delta', 'elderly')).toBe('motion-lab_casae-delta_elderly_CC-BY-NC-4.0.bvh');
		expect(export_file_name('dasae-d2-delta', null)).toBe('motion-lab_dasae-d2-delta_CC-BY-NC-4.0.bvh');
	});
});
