/**
 * The IK mode's state, actions and controller (web/src/ui/ik/) in Node: a real store, a real
 * IKSession, the shipped prior tables fetched and checked as the page does (fetch served
 * from public/), clip edits solved by a scheduler the test steps by hand. The browser half
 * (panel, gizmos, drags) is tests/e2e/ik.mjs.
 */
import { readFileSync } from 'node:fs';
import { afterEach, beforeEach, describe, expect, it, vi } from 'vitest';
import { mean_code } from '../../web/src/model/latent';
import { read_manifest } from '../../web/src/model/manifest';
import { decoded_clips } from '../../web/src/model/onnx_service';
import { parse_bvh } from '../../web/src/skeleton/bvh';
import { clip_requests, decode_batch, scene_from_clips } from '../../web/src/ui/explorer/scene';
import { IKController } from '../../web/src/ui/ik/controller';
import { ik_actions } from '../../web/src/ui/ik/ik_actions';
import { load_own_motion } from '../../web/src/retarget/own_motion';
import { clip_status } from '../../web/src/ui/ik/panel';
import { current_frame, initial_state, shown_clip } from '../../web/src/ui/state';
import { Store } from '../../web/src/ui/store';
import { load_atlas_from_disk, shipped_models } from './explorer_setup';
import { datasetSkeleton, readJson, readText, repo, until_state } from './fixtures';

const downloads = vi.hoisted(() => [] as [string, string][]);
vi.mock('../../web/src/ui/dom', async (original) => ({
	...(await original<typeof import('../../web/src/ui/dom')>()),
	download_text: (text: string, name: string) => downloads.push([text, name]),
}));

const MANIFEST_URL = new URL('http://motion-lab.test/models/manifest.json');
const HAND = 1;
const synthetic = readText('tests/fixtures/synthetic.bvh');

/** fetch() of the app's origin, answered from public/ (404 for `missing`). */
function serve_public(missing: string[] = []): void {
	vi.stubGlobal('fetch', async (url: URL | string) => {
		const path = new URL(String(url)).pathname;
		if (missing.some((m) => path.endsWith(m))) return new Response('not found', { status: 404 });
		return new Response(readFileSync(repo(`public${path}`)));
	});
}

interface App {
	store: Store;
	controller: IKController;
	step(): boolean; // runs the next scheduled slice; false when none is waiting
}

function app(): App {
	const store = new Store(initial_state());
	const manifest = read_manifest(readJson('public/models/manifest.json'), MANIFEST_URL);
	const queue: (() => void)[] = [];
	const controller = new IKController(store, Promise.resolve(manifest), (next) => queue.push(next));
	store.dispatch('setDataset', { dataset: datasetSkeleton(), attribution: manifest.attribution });
	return {
		store,
		controller,
		step: () => {
			const next = queue.shift();
			next?.();
			return next !== undefined;
		},
	};
}

const until_priors = async (store: Store): Promise<void> => {
	await until_state(store, (state) => state.ik.priors.loaded);
};

describe('the IK mode (ui/ik/)', () => {
	beforeEach(() => serve_public());
	afterEach(() => vi.unstubAllGlobals());

	it('is unavailable until the dataset skeleton has loaded, and for clips of another skeleton', () => {
		const store = new Store(initial_state());
		store.dispatch('toggleIK');
		expect(store.getState().ik.active).toBe(false);
		const { store: ready } = app();
		ready.dispatch('loadBvh', {
			text: readText('tests/fixtures/synthetic.bvh').replace(/Hand_L/g, 'Paw_L'),
			source: 'other.bvh',
		});
		expect(shown_clip(ready.getState())!.encoded).toBeNull();
		ready.dispatch('toggleIK');
		expect(ready.getState().ik.active).toBe(false);
	});

	it('poses the mean pose: the session is reported, the priors load once and enable every solver', async () => {
		const { store, controller } = app();
		store.dispatch('play');
		store.dispatch('toggleIK');
		let ik = store.getState().ik;
		expect(ik.active && !store.getState().playing).toBe(true);
		expect(controller.session).not.toBeNull();
		expect(ik.session).toMatchObject({ source: null, frames: 1, mask: 0, solver: 'JDLS', canUndo: false });
		expect(ik.selected).toBe(HAND);
		expect(ik.session!.choices.filter((c) => !c.available).map((c) => c.reason)[0]).toBe(
			'the IK prior tables are still loading',
		);
		store.dispatch('ikSetSolver', { solver: 'MGIK-100' }); // not yet available: refused
		expect(store.getState().ik.request).toBeNull();
		await until_priors(store);
		ik = store.getState().ik;
		expect(ik.priors.reason).toBe('');
		expect(ik.session!.choices.every((c) => c.available)).toBe(true);
		store.dispatch('ikSetSolver', { solver: 'MGIK-100' });
		expect(store.getState().ik.session!.solver).toBe('MGIK-100');

		// a drag: pinned, solved onto the target, one undo step
		const s = controller.session!,
			start = Array.from(s.targets),
			solves = store.getState().ik.session!.solves;
		const hand = Array.from(s.effectors.subarray(3, 6));
		store.dispatch('ikDragStart', { effector: HAND });
		for (let k = 1; k <= 5; k++)
			store.dispatch('ikDrag', { effector: HAND, target: [hand[0] + 2 * k, hand[1] - 2 * k, hand[2]] });
		store.dispatch('ikDragEnd');
		ik = store.getState().ik;
		expect(ik.session!.mask).toBe(1 << HAND);
		expect(ik.session!.solves).toBe(solves + 5); // one per pointer move
		expect(ik.session!.stats!.targetErrorCm).toBeLessThanOrEqual(0.1);
		expect(ik.session!.stats!.solver).toBe('MGIK-100');
		expect(
			Math.hypot(s.effectors[3] - hand[0] - 10, s.effectors[4] - hand[1] + 10, s.effectors[5] - hand[2]),
		).toBeLessThan(0.1);
		expect(ik.session!.canUndo).toBe(true);
		store.dispatch('ikUndo');
		expect(Array.from(s.targets)).toEqual(start);
		expect(store.getState().ik.session!).toMatchObject({ mask: 0, canUndo: false, canRedo: true });
		store.dispatch('ikRedo');
		expect(store.getState().ik.session!.mask).toBe(1 << HAND);
		// unpin from the panel; leave; enter again: the tables are not fetched twice
		store.dispatch('ikPin', { effector: HAND, pinned: false });
		expect(store.getState().ik.session!.mask).toBe(0);
		store.dispatch('closeIK');
		expect(controller.session).toBeNull();
		expect(store.getState().ik.session).toBeNull();
		vi.stubGlobal('fetch', () => Promise.reject(new Error('fetched again')));
		store.dispatch('toggleIK');
		expect(store.getState().ik.session!.choices.every((c) => c.available)).toBe(true); // at once, from the tables loaded before
	});

	it('on a clip: follows the playhead, applies an edit in slices, shows it, undoes back to the very clip loaded', async () => {
		const { store, controller, step } = app();
		store.dispatch('loadBvh', { text: synthetic, source: 'synthetic.bvh' });
		const loaded = store.getState().clip!;
		store.dispatch('pause');
		store.dispatch('seek', { frame: 20 });
		store.dispatch('toggleIK');
		await until_priors(store);
		const s = controller.session!;
		expect(store.getState().ik.session).toMatchObject({ source: 'synthetic.bvh', frame: 20, frames: 40 });
		store.dispatch('seek', { frame: 24 }); // scrubbing poses that frame
		expect(s.frame).toBe(24);
		store.dispatch('seek', { frame: 20 });
		expect(s.frame).toBe(20);

		store.dispatch('ikApplyToClip'); // nothing pinned: says so, edits nothing
		expect(clip_status(store.getState().ik)).toMatch(/^IK: pin or drag an effector first/);
		const hand = Array.from(s.effectors.subarray(3, 6));
		store.dispatch('ikDragStart', { effector: HAND });
		store.dispatch('ikDrag', { effector: HAND, target: [hand[0] + 6, hand[1] - 8, hand[2]] });
		store.dispatch('ikDragEnd');
		store.dispatch('ikSetWindow', { before: 8, after: 8.4 });
		expect([store.getState().ik.before, store.getState().ik.after]).toEqual([8, 8]);
		store.dispatch('ikApplyToClip');
		let ik = store.getState().ik;
		expect(ik.job).toMatchObject({ kind: 'sequence', solved: 0, total: 17 });
		expect(clip_status(ik)).toBe('Re-solving: frame 0 of 17…');
		const request = ik.request;
		store.dispatch('ikUndo'); // refused while the clip solves
		store.dispatch('ikPin', { effector: 0, pinned: true });
		expect(store.getState().ik.request).toBe(request);
		store.dispatch('seek', { frame: 5 }); // the playhead moves, the key frame stays
		expect(s.frame).toBe(20);
		store.dispatch('seek', { frame: 20 });
		let slices = 0;
		while (step()) slices++;
		expect(slices).toBeGreaterThanOrEqual(1);
		ik = store.getState().ik;
		expect(ik.job).toBeNull();
		expect(ik.session!.lastEdit).toMatchObject({ kind: 'sequence', first: 12, last: 28, frames: 17, solver: 'JDLS' });
		expect(clip_status(ik)).toMatch(/^Applied to frames 13–29 \(17 re-solved with JDLS; /);
		const edited = store.getState().clip!;
		expect(edited.name).toBe('synthetic.bvh (IK edit)');
		expect(edited.frameTime).toBe(loaded.frameTime);
		expect(current_frame(store.getState())).toBe(20);
		// undo: the clip loaded, the same object, and the playhead back on the key frame
		store.dispatch('seek', { frame: 3 });
		expect(s.frame).toBe(3);
		store.dispatch('ikUndo'); // the edit
		expect(store.getState().clip).toBe(loaded);
		expect(current_frame(store.getState())).toBe(20);
		expect(s.frame).toBe(20);
		store.dispatch('ikRedo');
		expect(store.getState().clip!.name).toBe('synthetic.bvh (IK edit)');
		expect(store.getState().clip).not.toBe(edited); // a clip of the same motion, made again

		// foot lock on a clip whose feet travel with the root: no contacts, nothing changes
		store.dispatch('ikFootLock');
		expect(store.getState().ik.job).toBeNull();
		expect(clip_status(store.getState().ik)).toMatch(/^Foot lock: 0 contacts found/);

		// a newly loaded clip ends the edit
		store.dispatch('loadBvh', { text: synthetic, source: 'again.bvh' });
		expect(store.getState().ik.active).toBe(false);
		expect(controller.session).toBeNull();
	});

	it('while a live drag solves, only its own moves reach the session; a kept pin is removed only when listed', async () => {
		const { store } = app();
		store.dispatch('toggleIK');
		await until_priors(store);
		const base = store.getState();
		const live = { ...base, ik: { ...base.ik, job: { kind: 'live' as const, solved: 0, total: 0, progress: 0 } } };
		const target: [number, number, number] = [10, 100, 20];
		expect(ik_actions.ikDrag(live, { effector: HAND, target }).ik.request).toEqual({
			kind: 'drag',
			effector: HAND,
			target,
		});
		expect(ik_actions.ikDragEnd(live).ik.request).toEqual({ kind: 'dragEnd' });
		expect(ik_actions.ikPin(live, { effector: 3, pinned: true })).toBe(live);
		expect(ik_actions.ikApplyLatent(live)).toBe(live);
		const solving = {
			...live,
			ik: { ...live.ik, job: { kind: 'latent' as const, solved: 3, total: 60, progress: 0.05 } },
		};
		expect(ik_actions.ikDrag(solving, { effector: HAND, target })).toBe(solving); // a solve on release takes no drags
		// the mean pose has no kept pins and cannot be solved through a model: nothing to remove
		expect(base.ik.session?.kept).toEqual([]);
		expect(ik_actions.ikRemoveConstraint(base, { frame: 0, effector: HAND })).toBe(base);
		const listed = {
			...base,
			ik: { ...base.ik, session: { ...base.ik.session!, latent: '', kept: [{ frame: 4, effector: HAND }] } },
		};
		expect(ik_actions.ikRemoveConstraint(listed, { frame: 4, effector: 2 })).toBe(listed);
		expect(ik_actions.ikRemoveConstraint(listed, { frame: 4, effector: HAND }).ik.request).toEqual({
			kind: 'removeConstraint',
			frame: 4,
			effector: HAND,
		});
	});

	it('missing prior tables: MGIK and GP stay disabled with the reason, JDLS and CCD work', async () => {
		serve_public(['gp-100.bin']);
		const { store } = app();
		store.dispatch('toggleIK');
		await until_priors(store);
		const ik = store.getState().ik;
		expect(ik.priors.reason).toMatch(/^the IK prior tables failed to load: \/ik\/gp-100\.bin: HTTP 404$/);
		expect(ik.session!.choices.filter((c) => c.available).map((c) => c.name)).toEqual(['JDLS', 'CCD']);
		expect(ik.session!.choices.find((c) => c.name === 'MGIK-10')!.reason).toBe(ik.priors.reason);
		store.dispatch('ikSetSolver', { solver: 'CCD' });
		expect(store.getState().ik.session!.solver).toBe('CCD');
	});

	it("exports a retargeted clip on the user's own skeleton, and other clips on the dataset's", () => {
		const { store } = app();
		store.dispatch('loadBvh', {
			text: readText('tests/fixtures/retarget/humanik-zup-metres.bvh'),
			source: 'humanik.bvh',
		});
		store.dispatch('toggleIK');
		downloads.length = 0;
		store.dispatch('ikExportClipOwn');
		store.dispatch('ikExportClip');
		const [[own, ownName], [plain, plainName]] = downloads;
		expect(ownName).toBe('humanik-ik_own-skeleton.bvh');
		const source = parse_bvh(readText('tests/fixtures/retarget/humanik-zup-metres.bvh'), 'humanik.bvh');
		const back = parse_bvh(own, ownName);
		expect(back.names).toEqual(source.names);
		expect(back.frameTime).toBeCloseTo(source.frameTime, 7);
		expect(back.offsets).toEqual(source.offsets); // metres, z up, as the file was
		expect(plainName).toBe('humanik-ik.bvh');
		expect(parse_bvh(plain, plainName).names).toEqual(datasetSkeleton().spec.skeleton.names);
		store.dispatch('closeIK');
		store.dispatch('loadBvh', { text: synthetic, source: 'synthetic.bvh' });
		store.dispatch('toggleIK');
		const before = store.getState().ik.request;
		store.dispatch('ikExportClipOwn'); // not a retargeted clip: nothing to go back to
		expect(store.getState().ik.request).toBe(before);
	});

	it("exports the explorer's motion of a dropped Mixamo clip, and its IK edit, on the Mixamo skeleton", () => {
		const { store, controller, step } = app();
		const model = shipped_models().find((m) => m.kind === 'dasae')!,
			dataset = datasetSkeleton();
		const mixamo = readText('tests/fixtures/retarget/mixamo-tpose.bvh'),
			source = parse_bvh(mixamo, 'mixamo-tpose.bvh');
		const { retarget: own } = load_own_motion(source, 'mixamo-tpose.bvh', dataset);
		store.dispatch('toggleExplorer');
		store.dispatch('explorerModels', {
			models: [model],
			unavailable: {},
			classifier: null,
			contentClassifier: null,
			manifestError: null,
			preferred: model.id,
		});
		store.dispatch('modelLoaded', { id: model.id, atlas: load_atlas_from_disk(model) });
		const mean = mean_code(store.getState().explorer.atlas!);
		store.dispatch('useEncoded', {
			source: {
				label: 'mixamo-tpose.bvh',
				code: mean.code,
				styleCode: mean.styleCode,
				style: null,
				clip: null,
				clipStart: 0,
				own,
				familiarity: null,
			},
		});
		// The decode, "run" by a fake decoder that outputs the mean pose, as the worker assembles it.
		const batch = decode_batch(store.getState().explorer, model, store.getState().explorer.atlas!)!,
			D = dataset.spec.dim;
		const poses = Float32Array.from({ length: batch.batch * batch.frames * D }, (_, i) => dataset.meanPose[i % D]);
		const clips = decoded_clips(
			{ data: poses, dims: [batch.batch, batch.frames, D] },
			clip_requests(batch),
			dataset,
			'fake decoder',
		);
		store.dispatch('explorerDecoded', { scene: scene_from_clips(batch, clips, dataset, 1) });

		store.dispatch('toggleIK');
		expect(store.getState().ik.session!.ownSkeleton).toBe(true);
		downloads.length = 0;
		store.dispatch('ikExportClipOwn');
		const [[text, name]] = downloads;
		expect(name).toMatch(/-ik_own-skeleton\.bvh$/);
		const back = parse_bvh(text, name);
		expect(back.names).toEqual(source.names);
		expect(back.frameTime).toBeCloseTo(source.frameTime, 7);

		const hand = Array.from(controller.session!.effectors.subarray(3, 6));
		store.dispatch('ikDragStart', { effector: HAND });
		store.dispatch('ikDrag', { effector: HAND, target: [hand[0] + 6, hand[1] - 8, hand[2]] });
		store.dispatch('ikDragEnd');
		store.dispatch('ikApplyToClip');
		while (step());
		expect(store.getState().clip!.name).toMatch(/\(IK edit\)$/); // the edit is now the shown clip, the explorer closed
		store.dispatch('closeIK');
		store.dispatch('toggleIK');
		expect(store.getState().ik.session!.ownSkeleton).toBe(true); // the edited clip keeps its rig
		store.dispatch('closeIK');
		store.dispatch('loadBvh', { text: synthetic, source: 'synthetic.bvh' });
		store.dispatch('toggleIK');
		expect(store.getState().ik.session!.ownSkeleton).toBe(false);
	});
});
