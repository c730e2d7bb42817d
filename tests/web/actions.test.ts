import { describe, expect, it } from 'vitest';
import { read_manifest } from '../../web/src/model/manifest';
import { current_frame, initial_state, shown_clip } from '../../web/src/ui/state';
import { Store } from '../../web/src/ui/store';
import { datasetSkeleton, readJson, readText } from './fixtures';

const synthetic = readText('tests/fixtures/synthetic.bvh');
const attribution = read_manifest(
	readJson('public/models/manifest.json'),
	new URL('http://test/models/manifest.json'),
).attribution;

function loadedStore(): Store {
	const store = new Store(initial_state());
	store.dispatch('setDataset', { dataset: datasetSkeleton(), attribution });
	store.dispatch('loadBvh', { text: synthetic, source: 'synthetic.bvh' });
	return store;
}

describe('the store', () => {
	it('shows the reference pose until a clip loads', () => {
		const store = new Store(initial_state());
		expect(shown_clip(store.getState())).toBeNull();
		store.dispatch('setDataset', { dataset: datasetSkeleton(), attribution });
		const reference = shown_clip(store.getState())!;
		expect(reference.frames).toBe(1);
		expect(reference.skeleton.names).toHaveLength(22);
		expect(store.getState().clip).toBeNull();
	});

	it('loads a clip of the dataset skeleton with pose vectors and plays it', () => {
		const { clip, playing, error } = loadedStore().getState();
		expect(clip!.name).toBe('synthetic.bvh');
		expect(clip!.mismatch).toBeNull();
		expect(clip!.encoded!.poses).toHaveLength(40 * 67);
		expect(clip!.encoded!.root0[2]).toBeCloseTo(0, 1); // the synthetic walk heads along +Z
		expect(playing).toBe(true);
		expect(error).toBeNull();
	});

	it('keeps the previous clip when a file fails, and says where', () => {
		const store = loadedStore();
		const before = store.getState().clip;
		store.dispatch('loadBvh', { text: synthetic.replace('Frames: 40', 'Frames: 41'), source: 'short.bvh' });
		const state = store.getState();
		expect(state.clip).toBe(before);
		expect(state.playing).toBe(true);
		expect(state.error).toBe('short.bvh:174: file truncated: header says 41 frames, found 40');
		store.dispatch('dismissError');
		expect(store.getState().error).toBeNull();
	});

	it('retargets a clip of another humanoid skeleton, and marks one it cannot map without pose vectors', () => {
		const store = loadedStore();
		store.dispatch('loadBvh', { text: synthetic.replace(/Spine/g, 'Spine1'), source: 'renamed.bvh' });
		const renamed = store.getState();
		expect(renamed.clip!.mismatch).toBeNull();
		expect(renamed.retarget!.summary).toContain(
			'folded into mapped joints: joint_Root, Spine1; held at the training mean: Spine',
		);
		store.dispatch('loadBvh', { text: synthetic.replace(/Hand_L/g, 'Paw_L'), source: 'other.bvh' });
		const { clip, retarget } = store.getState();
		expect(clip!.mismatch).toBe(
			"other skeleton: unknown joints ['Paw_L'], missing joints ['Hand_L']; not a humanoid this app can " +
				'retarget: could not find the left arm (Hand_L)',
		);
		expect(clip!.encoded).toBeNull();
		expect(retarget).toBeNull();
	});

	it('plays, loops, and stops at the end without loop', () => {
		const store = loadedStore();
		const frameTime = store.getState().clip!.frameTime;
		store.dispatch('tick', { dt: 5 * frameTime });
		store.dispatch('tick', { dt: 5 * frameTime });
		expect(current_frame(store.getState())).toBe(10);
		store.dispatch('tick', { dt: 60 }); // a tab back from the background moves on a little, not a minute
		expect(current_frame(store.getState())).toBe(17);
		store.dispatch('setSpeed', { speed: 2 });
		store.dispatch('tick', { dt: 5 * frameTime });
		expect(current_frame(store.getState())).toBe(27);
		store.dispatch('tick', { dt: 0.2 }); // 12 frames at 2×
		expect(current_frame(store.getState())).toBe(39);
		store.dispatch('tick', { dt: 0.05 }); // 3 more frames: past the end, wraps
		expect(current_frame(store.getState())).toBe(2);
		store.dispatch('setLoop', { loop: false });
		for (let i = 0; i < 10; i++) store.dispatch('tick', { dt: 0.2 });
		expect(current_frame(store.getState())).toBe(39);
		expect(store.getState().playing).toBe(false);
		store.dispatch('play'); // from the end: starts over
		expect(current_frame(store.getState())).toBe(0);
		expect(store.getState().playing).toBe(true);
	});

	it('seeks and steps within the clip', () => {
		const store = loadedStore();
		store.dispatch('seek', { frame: 25 });
		expect(current_frame(store.getState())).toBe(25);
		store.dispatch('step', { frames: 1 });
		expect(current_frame(store.getState())).toBe(26);
		expect(store.getState().playing).toBe(false);
		store.dispatch('seek', { frame: 400 });
		expect(current_frame(store.getState())).toBe(39);
		store.dispatch('step', { frames: -100 });
		expect(current_frame(store.getState())).toBe(0);
	});

	it('tells listeners about changes only', () => {
		const store = loadedStore();
		store.dispatch('pause');
		let calls = 0;
		store.subscribe(() => calls++);
		store.dispatch('tick', { dt: 0.1 }); // paused: nothing changes
		store.dispatch('pause');
		expect(calls).toBe(0);
		store.dispatch('toggleFollow');
		expect(calls).toBe(1);
	});
});
