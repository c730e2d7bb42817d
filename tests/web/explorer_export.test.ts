/**
 * BVH export of a decoded clip: it re-imports with the same joint positions, three.js's
 * BVHLoader reads it, and the licence travels in the file name because comment lines do not
 * survive BVHLoader (nor Blender, whose importer requires HIERARCHY on the first line). A
 * motion encoded from a retargeted BVH also exports on that BVH's skeleton.
 */
import { BVHLoader } from 'three/addons/loaders/BVHLoader.js';
import { afterEach, describe, expect, it, vi } from 'vitest';
import { rng } from '../../web/src/math/random';
import { normals } from '../../web/src/model/latent';
import { mean_code } from '../../web/src/model/latent';
import { num_frames, parse_bvh, write_bvh } from '../../web/src/skeleton/bvh';
import { clip_from_bvh, clip_from_poses } from '../../web/src/skeleton/clip';
import { decode, encode } from '../../web/src/skeleton/pose';
import { resample_local } from '../../web/src/skeleton/resample';
import { actions } from '../../web/src/ui/actions';
import { type CodeSource, own_skeleton_of } from '../../web/src/ui/explorer/explorer_state';
import { clip_bvh, clip_bvh_on_own_skeleton, export_file_name } from '../../web/src/ui/explorer/export';
import { load_own_motion } from '../../web/src/retarget/own_motion';
import { initial_state } from '../../web/src/ui/state';
import { load_atlas_from_disk, shipped_models } from './explorer_setup';
import { datasetSkeleton, readText, root_travel } from './fixtures';

const dataset = datasetSkeleton();
const D = dataset.spec.dim;

/** A plausible generated clip: the mean pose with smooth noise, travelling and turning. */
function generated(frames: number): ReturnType<typeof clip_from_poses> {
	const noise = normals(rng(9), frames * D),
		poses = new Float64Array(frames * D);
	for (let t = 0; t < frames; t++) {
		for (let d = 0; d < D; d++)
			poses[t * D + d] = dataset.meanPose[d] + 0.3 * dataset.stdPose[d] * Math.sin(t / 9 + noise[d]);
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
		for (let i = 0; i < clip.positions.length; i++)
			worst = Math.max(worst, Math.abs(back.positions[i] - clip.positions[i]));
		expect(worst).toBeLessThanOrEqual(0.01);
	});

	it("starts with HIERARCHY and is read by three.js's BVHLoader without complaint", () => {
		expect(text.startsWith('HIERARCHY\n')).toBe(true);
		const errors = vi.spyOn(console, 'error').mockImplementation(() => {});
		const result = new BVHLoader().parse(text);
		expect(errors).not.toHaveBeenCalled();
		expect(result.skeleton.bones).toHaveLength(
			dataset.spec.skeleton.names.length + dataset.spec.skeleton.endSites.size,
		);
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

/** The fixture on its own skeleton and as the explorer's encoder gets it: retargeted, at the model's 30 fps. */
function dropped(name: string) {
	const source = parse_bvh(readText(`tests/fixtures/retarget/${name}.bvh`), `${name}.bvh`);
	const { clip, retarget } = load_own_motion(source, `${name}.bvh`, dataset);
	const [local, translations] = decode(dataset.spec, clip.encoded!.poses, clip.encoded!.root0);
	const [rotations, positions] = resample_local(
		local,
		translations,
		dataset.spec.skeleton.names.length,
		source.frameTime,
		dataset.fps,
	);
	const [poses, root0] = encode(dataset.spec, rotations, positions);
	return { source, own: retarget!, at30: clip_from_poses(dataset, poses, root0, 'decoded') };
}

describe("export on the user's skeleton", () => {
	for (const name of ['mixamo-tpose', 'poser-apose-120fps', 'humanik-zup-metres']) {
		it(`${name}: the 30 fps motion goes back onto the rig with its joints, frame rate, units, up axis and root travel`, () => {
			const { source, own, at30 } = dropped(name);
			const back = parse_bvh(clip_bvh_on_own_skeleton(dataset, at30, own), 'back.bvh');
			expect(back.names).toEqual(source.names);
			expect(back.channels).toEqual(source.channels);
			expect(back.frameTime).toBeCloseTo(source.frameTime, 7);
			expect(num_frames(back)).toBe(num_frames(source));
			const [a, b] = [root_travel(source), root_travel(back)];
			for (let k = 0; k < 3; k++) expect(Math.abs(a[k] - b[k])).toBeLessThan(1e-4 * Math.max(1, Math.hypot(...a)));
		});
	}

	it("follows the code: kept by grids, styles and slider edits, the content clip's in a transfer, an end's in an interpolation", () => {
		const model = shipped_models().find((m) => m.kind === 'dasae')!;
		let s = actions.setDataset(initial_state(), {
			dataset,
			attribution: { dataset: 'd', license: 'l', citation: 'c', url: 'u', alsoTrainedOn: [] },
		});
		s = actions.toggleExplorer(s);
		s = actions.explorerModels(s, {
			models: [model],
			unavailable: {},
			classifier: null,
			contentClassifier: null,
			manifestError: null,
			preferred: model.id,
		});
		s = actions.modelLoaded(s, { id: model.id, atlas: load_atlas_from_disk(model) });
		const mean = mean_code(s.explorer.atlas!);
		const { own, at30 } = dropped('mixamo-tpose');
		const mixamo: CodeSource = {
			label: 'mixamo-tpose.bvh',
			code: mean.code,
			styleCode: mean.styleCode,
			style: null,
			clip: at30,
			clipStart: 0,
			own,
			familiarity: null,
		};
		expect(own_skeleton_of(s.explorer)).toBeNull(); // the atlas mean is nobody's motion

		s = actions.useEncoded(s, { source: mixamo });
		expect(own_skeleton_of(s.explorer)).toBe(own);
		s = actions.setLatent(s, { dim: 0, value: 0.5 });
		s = actions.setExplorerMode(s, { mode: 'grid' });
		expect(own_skeleton_of(s.explorer)).toBe(own);
		s = actions.setExplorerMode(s, { mode: 'interpolate' });
		s = actions.setInterpolationEnd(s, { end: 'b', from: { clip: 3 } });
		expect(own_skeleton_of(s.explorer)).toBe(own); // A is the current code
		s = actions.setInterpolationEnd(s, { end: 'a', from: 'sample' });
		expect(own_skeleton_of(s.explorer)).toBeNull();

		s = actions.setExplorerMode(s, { mode: 'transfer' });
		s = actions.setTransferSource(s, { slot: 'content', from: { clip: 0 } });
		expect(own_skeleton_of(s.explorer)).toBeNull();
		s = actions.setTransferSource(s, { slot: 'content', from: { source: mixamo } });
		s = actions.setTransferSource(s, { slot: 'style', from: { clip: 7 } });
		expect(own_skeleton_of(s.explorer)).toBe(own);
		for (const next of [actions.sampleCode(s), actions.resetCode(s), actions.useAtlasClip(s, { clip: 2 })]) {
			expect(own_skeleton_of(next.explorer)).toBeNull();
		}
		expect(export_file_name(model.id, 'transfer', 'mixamo-tpose.bvh')).toBe(
			`motion-lab_${model.id}_transfer_on-mixamo-tpose_CC-BY-NC-4.0.bvh`,
		);
	});
});
