/**
 * A user's own skeleton through the app: loaded, retargeted for the dataset features, shown on
 * its own rig upright, and exported back onto it with its joint count, frame rate and root travel.
 */
import { BVHLoader } from 'three/examples/jsm/loaders/BVHLoader.js';
import { describe, expect, it } from 'vitest';
import { read_manifest } from '../../web/src/model/manifest';
import { num_frames, parse_bvh, write_bvh } from '../../web/src/skeleton/bvh';
import { from_dataset_frame, motion_from_bvh } from '../../web/src/retarget/source';
import { local_to_bvh } from '../../web/src/skeleton/pose';
import { own_skeleton_bvh } from '../../web/src/retarget/own_motion';
import { initial_state } from '../../web/src/ui/state';
import { Store } from '../../web/src/ui/store';
import { datasetSkeleton, readJson, readText, root_travel } from './fixtures';

const dataset = datasetSkeleton();
const attribution = read_manifest(
	readJson('public/models/manifest.json'),
	new URL('http://test/models/manifest.json'),
).attribution;

function load(name: string, text = readText(`tests/fixtures/retarget/${name}.bvh`)) {
	const store = new Store(initial_state());
	store.dispatch('setDataset', { dataset, attribution });
	store.dispatch('loadBvh', { text, source: `${name}.bvh` });
	return store.getState();
}

describe('a clip on its own skeleton', () => {
	for (const name of ['mixamo-tpose', 'cmu-extra-joints', 'poser-apose-120fps', 'humanik-zup-metres']) {
		it(`${name}: retargeted, shown upright on its own rig, exported back onto it`, () => {
			const source = parse_bvh(readText(`tests/fixtures/retarget/${name}.bvh`), name);
			const state = load(name);
			const clip = state.clip!;
			expect(clip.mismatch).toBeNull();
			expect(state.retarget).not.toBeNull();
			expect(clip.skeleton.names).toEqual(source.names); // the user's rig on screen
			expect(clip.encoded!.poses.length).toBe(clip.frames * dataset.spec.dim);
			expect(clip.body).toMatch(
				/^retargeted from its own skeleton: 21 joints mapped \((y|z) up, (cm|m), legs ×0\.96\d/,
			);
			const J = clip.skeleton.names.length,
				head = source.names.findIndex((n) => /head$/i.test(n));
			expect(clip.positions[3 * head + 1]).toBeGreaterThan(130); // upright and in centimetres whatever the file's frame
			const back = own_skeleton_bvh(state.retarget!, dataset, clip.encoded!.poses, clip.encoded!.root0, clip.frameTime);
			const again = parse_bvh(write_bvh(back), 'back.bvh');
			expect(again.names).toEqual(source.names);
			expect(again.channels).toEqual(source.channels);
			expect(again.frameTime).toBeCloseTo(source.frameTime, 7);
			expect(num_frames(again)).toBe(num_frames(source));
			const loaded = new BVHLoader().parse(write_bvh(back)); // what three.js makes of the export
			expect(loaded.skeleton.bones.filter((bone) => bone.name !== 'ENDSITE').map((bone) => bone.name)).toEqual(
				source.names,
			);
			expect(loaded.clip.duration).toBeCloseTo((num_frames(source) - 1) * source.frameTime, 4);
			const [a, b] = [root_travel(source), root_travel(again)];
			for (let k = 0; k < 3; k++) expect(Math.abs(a[k] - b[k])).toBeLessThan(1e-4 * Math.max(1, Math.abs(a[k])));
			expect(J).toBe(source.names.length);
		});
	}

	it('the dataset skeleton with z up in metres is turned upright and scaled', () => {
		const plain = parse_bvh(readText('tests/fixtures/synthetic.bvh'), 'synthetic.bvh');
		const zUp = from_dataset_frame(motion_from_bvh(plain), { up: 'z', units: 'm' });
		const text = write_bvh(
			local_to_bvh({ ...plain, offsets: zUp.offsets }, zUp.rotations, zUp.translations, plain.frameTime),
		);
		const state = load('synthetic-z-up-m', text);
		expect([
			state.retarget!.plan.frame.up,
			state.retarget!.plan.frame.units,
			state.retarget!.plan.sameSkeleton,
		]).toEqual(['z', 'm', true]);
		const a = state.clip!.encoded!.poses,
			b = load('synthetic', readText('tests/fixtures/synthetic.bvh')).clip!.encoded!.poses;
		expect(Math.max(...a.map((v, i) => Math.abs(v - b[i])))).toBeLessThan(1e-3); // through a 6-decimal file in metres
	});

	it('the dataset skeleton on another body is not retargeted', () => {
		const state = load('other-body-5pc');
		expect(state.retarget).toBeNull();
		expect(state.clip!.body).toMatch(/^bone lengths differ from the dataset's by up to/);
	});

	it("a skeleton without a humanoid's limbs plays as it is and says which limbs are missing", () => {
		const text = readText('tests/fixtures/retarget/mixamo-tpose.bvh').replace(/mixamorig:Left/g, 'mixamorig:Front');
		const state = load('front', text);
		expect(state.retarget).toBeNull();
		expect(state.clip!.encoded).toBeNull();
		expect(state.clip!.frames).toBeGreaterThan(1);
		expect(state.clip!.mismatch).toContain(
			'could not find the left arm (UpperArm_L, LowerArm_L, Hand_L); left leg (UpperLeg_L, LowerLeg_L, Foot_L)',
		);
	});
});
