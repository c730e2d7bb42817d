/** The explorer's actions and what they ask the decoder for (scene.ts), on the shipped models. */
import { describe, expect, it } from 'vitest';
import { format_code } from '../../web/src/model/code_text';
import { familiarity_reading } from '../../web/src/model/familiarity';
import { mean_code, pca_coords } from '../../web/src/model/latent';
import { KINDS } from '../../web/src/model/model_kinds';
import type { ModelInfo } from '../../web/src/model/onnx_models';
import { actions } from '../../web/src/ui/actions';
import { decoded_clips } from '../../web/src/model/onnx_service';
import { clip_requests, decode_batch, scene_from_clips } from '../../web/src/ui/explorer/scene';
import { type CodeSource, transfer_style_code } from '../../web/src/ui/explorer/explorer_state';
import { clip_from_poses } from '../../web/src/skeleton/clip';
import { residual_edit } from '../../web/src/skeleton/pose';
import { type AppState, initial_state, shown_clip } from '../../web/src/ui/state';
import { datasetSkeleton } from './fixtures';
import { load_atlas_from_disk, shipped_models } from './explorer_setup';

const models = shipped_models();
const dataset = datasetSkeleton();

/** An app with the explorer open and `model` loaded. */
function loaded(model: ModelInfo, others: ModelInfo[] = models): AppState {
	let s = actions.setDataset(initial_state(), {
		dataset,
		attribution: { dataset: 'd', license: 'l', citation: 'c', url: 'u', alsoTrainedOn: [] },
	});
	s = actions.toggleExplorer(s);
	s = actions.explorerModels(s, {
		models: others,
		unavailable: {},
		classifier: null,
		contentClassifier: null,
		manifestError: null,
		preferred: model.id,
	});
	expect(s.explorer.modelId).toBe(model.id);
	expect(s.explorer.loading).toBe(true);
	return actions.modelLoaded(s, { id: model.id, atlas: load_atlas_from_disk(model) });
}

/** The state's decode, "run" by a fake decoder that outputs the mean pose, turned into clips by the worker's own code. */
function decoded(s: AppState, model: ModelInfo): AppState {
	const batch = decode_batch(s.explorer, model, s.explorer.atlas!)!;
	const D = dataset.spec.dim,
		poses = new Float32Array(batch.batch * batch.frames * D);
	for (let i = 0; i < poses.length; i++) poses[i] = dataset.meanPose[i % D];
	const clips = decoded_clips(
		{ data: poses, dims: [batch.batch, batch.frames, D] },
		clip_requests(batch),
		dataset,
		'fake decoder',
	);
	return actions.explorerDecoded(s, { scene: scene_from_clips(batch, clips, dataset, 1) });
}

describe('the explorer state', () => {
	const model = models[0];

	it('opens on the preferred model, starts from the atlas mean, and plays', () => {
		const s = loaded(model);
		expect(s.explorer.active && s.playing).toBe(true);
		expect(Array.from(s.explorer.code!)).toEqual(Array.from(mean_code(s.explorer.atlas!).code));
		expect(s.explorer.origin).toBe('atlas mean');
	});

	it('ignores an atlas that arrives for a model no longer selected', () => {
		let s = loaded(model);
		expect(models.length, 'a second shipped model').toBeGreaterThan(1);
		s = actions.selectModel(s, { id: models[models.length - 1].id });
		expect(actions.modelLoaded(s, { id: model.id, atlas: load_atlas_from_disk(model) }).explorer.atlas).toBeNull();
	});

	it('moves one latent dimension; a PCA slider moves the code along one direction', () => {
		let s = loaded(model);
		const before = s.explorer.code!;
		s = actions.setLatent(s, { dim: 3, value: 1.25 });
		expect(s.explorer.code![3]).toBe(1.25);
		expect(s.explorer.code![2]).toBe(before[2]);
		expect(before[3]).not.toBe(1.25); // codes are values: the old one is untouched
		s = actions.setPcaCoord(s, { index: 0, value: 1.5 });
		expect(pca_coords(s.explorer.atlas!, s.explorer.code!)[0]).toBeCloseTo(1.5, 4);
		expect(s.explorer.origin).toBe('atlas mean, edited');
	});

	it('samples reproducibly, resets, starts from an atlas clip', () => {
		let s = actions.sampleCode(loaded(model));
		const first = Array.from(s.explorer.code!);
		expect(s.explorer.origin).toBe('prior sample 1');
		expect(Array.from(actions.sampleCode(loaded(model)).explorer.code!)).toEqual(first);
		s = actions.sampleCode(s);
		expect(Array.from(s.explorer.code!)).not.toEqual(first);
		s = actions.resetCode(s);
		expect(s.explorer.origin).toBe('atlas mean');
		s = actions.useAtlasClip(s, { clip: 5 });
		const atlas = s.explorer.atlas!;
		expect(Array.from(s.explorer.code!)).toEqual(
			Array.from(atlas.central.subarray(5 * atlas.codeDim, 5 * atlas.codeDim + atlas.contentDim)),
		);
		expect(s.explorer.origin).toContain(atlas.clips[5].name.replace('.bvh', ''));
	});

	it("keeps an encoded clip's familiarity readout with the code it gave (edits too), a transfer's per slot, none for other codes", () => {
		let s = loaded(model);
		const mean = mean_code(s.explorer.atlas!);
		const familiarity = familiarity_reading([2, 3, 9], model.familiarity);
		const source: CodeSource = {
			label: 'walk.bvh',
			code: mean.code,
			styleCode: mean.styleCode,
			style: null,
			clip: null,
			clipStart: 0,
			own: null,
			familiarity,
		};
		expect(s.explorer.familiarity).toBeNull();
		s = actions.useEncoded(s, { source });
		expect(s.explorer.familiarity).toBe(familiarity);
		s = actions.setLatent(s, { dim: 0, value: 0.5 });
		expect(s.explorer.familiarity).toBe(familiarity); // still the clip the code was encoded from ("walk.bvh, edited")
		for (const next of [actions.sampleCode(s), actions.resetCode(s), actions.useAtlasClip(s, { clip: 2 })]) {
			expect(next.explorer.familiarity).toBeNull();
		}
		const dasae = models.find((m) => m.kind === 'dasae');
		if (dasae === undefined) return;
		s = actions.setExplorerMode(loaded(dasae), { mode: 'transfer' });
		const styleSource = { ...source, styleCode: mean_code(s.explorer.atlas!).styleCode };
		s = actions.setTransferSource(s, { slot: 'style', from: { source: styleSource } });
		expect([s.explorer.transfer.style?.familiarity, s.explorer.familiarity]).toEqual([familiarity, null]);
		s = actions.setTransferSource(s, { slot: 'content', from: { source: styleSource } });
		expect(s.explorer.familiarity).toBe(familiarity);
		s = actions.setTransferSource(s, { slot: 'content', from: { clip: 0 } });
		expect(s.explorer.familiarity).toBeNull();
	});

	it('clamps the sequence length', () => {
		const s = loaded(model);
		expect(actions.setFrames(s, { frames: 5 }).explorer.frames).toBe(10);
		expect(actions.setFrames(s, { frames: 10_000 }).explorer.frames).toBe(600);
	});

	it('applies a pasted code, also one of another model once that has loaded', () => {
		let s = loaded(model);
		const code = Float32Array.from({ length: model.latentDim }, (_, i) => i / 10);
		const text = {
			model: model.id,
			frames: 90,
			latent: code,
			style: KINDS[model.kind].style === 'one-hot' ? model.styles[1] : null,
			styleCode: null,
			transferStrength: null,
		};
		s = actions.applyCode(s, { shared: text });
		expect(Array.from(s.explorer.code!)).toEqual(Array.from(code));
		expect(s.explorer.frames).toBe(90);
		expect(actions.applyCode(s, { shared: { ...text, latent: code.slice(1) } }).explorer.notice).toBe(
			`latent code: "latent" has ${model.latentDim - 1} numbers, ${model.id} needs ${model.latentDim}`,
		);
		expect(actions.applyCode(s, { shared: { ...text, model: 'nope' } }).explorer.notice).toBe(
			'latent code: no model "nope" in the manifest',
		);
		const other = models.find((m) => m.id !== model.id);
		if (other === undefined)
			throw new Error('the manifest ships one model: a second is needed to test a code of another model');
		const otherCode = Float32Array.from({ length: other.latentDim }, () => 0.5);
		const shared = {
			model: other.id,
			frames: 60,
			latent: otherCode,
			style: KINDS[other.kind].style === 'one-hot' ? other.styles[0] : null,
			styleCode: other.kind === 'dasae' ? new Float32Array(other.styleCodeDim) : null,
			transferStrength: null,
		};
		s = actions.applyCode(s, { shared });
		expect(s.explorer.modelId).toBe(other.id);
		expect(s.explorer.loading).toBe(true);
		s = actions.modelLoaded(s, { id: other.id, atlas: load_atlas_from_disk(other) });
		expect(Array.from(s.explorer.code!)).toEqual(Array.from(otherCode));
		expect(s.explorer.origin).toBe('pasted code');
		expect(format_code({ ...shared })).toContain(`"model":"${other.id}"`);
	});

	it('marks a model that failed to load, and keeps the rest', () => {
		let s = loaded(model);
		s = actions.modelFailed(s, { id: model.id, message: '/models/x.onnx: HTTP 404' });
		expect(s.explorer.unavailable[model.id]).toBe('/models/x.onnx: HTTP 404');
		expect(s.explorer.atlas).toBeNull();
		expect(s.explorer.models).toHaveLength(models.length);
	});

	it('shows the decoded main view in the playback bar, and the loaded clip again when closed', () => {
		let s = decoded(loaded(model), model);
		expect(shown_clip(s)).toBe(s.explorer.scene!.views[0].clip);
		expect(shown_clip(s)!.frames).toBe(120);
		s = actions.toggleExplorer(s);
		expect(shown_clip(s)).toBe(s.reference);
	});

	it("the worker's clips (onnx_service.ts decoded_clips): each view its batch row, in place without planar root motion", () => {
		const s = actions.setExplorerMode(loaded(model), { mode: 'grid' });
		const batch = decode_batch(s.explorer, model, s.explorer.atlas!)!;
		const D = dataset.spec.dim,
			T = batch.frames,
			poses = new Float32Array(batch.batch * T * D);
		// every batch row its own motion: the mean pose, walking forward at a row-dependent speed, its joints swaying
		for (let b = 0; b < batch.batch; b++) {
			for (let t = 0; t < T; t++) {
				for (let d = 0; d < D; d++)
					poses[(b * T + t) * D + d] = dataset.meanPose[d] + (d >= 7 ? 0.2 * Math.sin((t + 3 * b + d) / 7) : 0);
				const o = (b * T + t) * D;
				poses[o + 1] = 0; // planar velocity (cm per frame) straight ahead, no turning
				poses[o + 2] = 1 + b;
				poses[o + 3] = 0;
			}
		}
		const requests = clip_requests(batch);
		expect(requests).toHaveLength(25);
		expect(requests.every((r) => r.inPlace)).toBe(true);
		const clips = decoded_clips({ data: poses, dims: [batch.batch, T, D] }, requests, dataset, 'test');
		const scene = scene_from_clips(batch, clips, dataset, 3);
		expect(scene.views).toHaveLength(25);
		requests.forEach((r, i) => {
			const clip = scene.views[i].clip,
				J = clip.skeleton.names.length;
			const row = poses.subarray(r.row * T * D, (r.row + 1) * T * D);
			for (let t = 0; t < T; t += 17) {
				for (let d = 0; d < D; d++) expect(clip.encoded!.poses[t * D + d]).toBe(d >= 1 && d <= 3 ? 0 : row[t * D + d]);
			}
			// in place: the Hips stay over their start, whatever the row's speed
			expect(
				Math.hypot(
					clip.positions[3 * ((T - 1) * J + 1)] - r.root0[0],
					clip.positions[3 * ((T - 1) * J + 1) + 2] - r.root0[1],
				),
			).toBeLessThan(1e-6);
			expect(clip.frames).toBe(T);
		});
		// not in place: the root travels with the row's speed
		const free = decoded_clips(
			{ data: poses, dims: [batch.batch, T, D] },
			[{ row: 4, root0: [0, 0, 0], inPlace: false }],
			dataset,
			'test',
		)[0];
		const J = dataset.spec.skeleton.names.length,
			end = 3 * ((T - 1) * J + 1);
		expect(Math.hypot(free.positions[end], free.positions[end + 2])).toBeGreaterThan(4 * (T - 2));
		expect(() =>
			decoded_clips(
				{ data: poses, dims: [batch.batch, T, D] },
				[{ row: 25, root0: [0, 0, 0], inPlace: true }],
				dataset,
				'sae/decoder',
			),
		).toThrow('sae/decoder: no batch row 25');
		expect(() =>
			decoded_clips({ data: poses, dims: [batch.batch, (T * D) / 60, 60] }, requests, dataset, 'sae/decoder'),
		).toThrow("sae/decoder: outputs 60 numbers per frame, the skeleton's pose vectors have 67");
	});

	it('keeps the newest decode when answers arrive out of order', () => {
		const s = decoded(loaded(model), model);
		const newer = { ...s.explorer.scene!, request: 5 };
		const t = actions.explorerDecoded(s, { scene: newer });
		expect(actions.explorerDecoded(t, { scene: { ...newer, request: 4 } }).explorer.scene!.request).toBe(5);
	});
});

describe.each(models.map((m) => [m.id, m] as const))('what %s decodes in each mode', (_, model) => {
	const conditional = KINDS[model.kind].style === 'one-hot',
		dasae = model.kind === 'dasae';

	it('explore: one sequence of the current code, [1, T, Z] (+ its condition)', () => {
		const s = loaded(model);
		const batch = decode_batch(s.explorer, model, s.explorer.atlas!)!;
		expect(batch.views).toHaveLength(1);
		expect(Object.keys(batch.feeds)).toEqual(model.decoder.inputs);
		expect(batch.feeds[model.decoder.inputs[0]].dims).toEqual([1, 120, model.latentDim]);
		if (conditional) expect(batch.feeds.style.dims).toEqual([1, 120, model.styles.length]);
		if (dasae) expect(batch.feeds.style_code.dims).toEqual([1, 120, model.styleCodeDim]);
		const code = batch.feeds[model.decoder.inputs[0]].data;
		expect(Array.from(code.subarray(119 * model.latentDim))).toEqual(Array.from(s.explorer.code!));
	});

	it('grid: 25 sequences, the centre one decoded as the main view', () => {
		const s = actions.setExplorerMode(loaded(model), { mode: 'grid' });
		const batch = decode_batch(s.explorer, model, s.explorer.atlas!)!;
		expect(batch.batch).toBe(25);
		expect(batch.main).toBe(12);
		const t = decoded(s, model);
		const scene = t.explorer.scene!;
		expect(scene.views).toHaveLength(25);
		// In place: every cell's root stays at its own start.
		const clip = scene.views[24].clip,
			J = clip.skeleton.names.length;
		expect(clip.positions[3 * (119 * J + 1)]).toBeCloseTo(clip.positions[3], 6);
	});

	it('interpolate: A, the A→B trajectory, B', () => {
		let s = actions.setExplorerMode(loaded(model), { mode: 'interpolate' });
		s = actions.setInterpolationEnd(s, { end: 'a', from: 'sample' });
		s = actions.setInterpolationEnd(s, { end: 'b', from: { clip: 3 } });
		s = actions.setInterpolation(s, { duration: 40, curve: 'linear' });
		const batch = decode_batch(s.explorer, model, s.explorer.atlas!)!;
		const Z = model.latentDim,
			seq = batch.feeds[model.decoder.inputs[0]].data;
		expect(batch.batch).toBe(3);
		const row = (b: number, t: number) => Array.from(seq.subarray((b * 120 + t) * Z, (b * 120 + t + 1) * Z));
		expect(row(1, 0)).toEqual(Array.from(s.explorer.interp.a!.code));
		expect(row(1, 119)).toEqual(Array.from(s.explorer.interp.b!.code));
		expect(row(0, 119)).toEqual(row(0, 0));
		expect(row(1, 60)).not.toEqual(row(1, 0));
	});

	it(conditional || dasae ? 'styles: the same code with every style' : 'styles: not offered', () => {
		const s = actions.setExplorerMode(loaded(model), { mode: 'styles' });
		const batch = decode_batch(s.explorer, model, s.explorer.atlas!);
		if (!conditional && !dasae) {
			expect(batch).toBeNull();
			expect(s.explorer.mode).toBe('styles');
			return;
		}
		expect(batch!.batch).toBe(model.styles.length);
		const cond = batch!.feeds[model.decoder.inputs[1]];
		if (conditional) expect(cond.data[2 * 120 * model.styles.length + 2]).toBe(1);
		expect(batch!.views.map((v) => v.label)).toEqual(model.styles);
	});

	it(dasae ? 'transfer: content reconstruction, transfer, style source' : 'transfer: not offered', () => {
		let s = actions.setExplorerMode(loaded(model), { mode: 'transfer' });
		if (!dasae) {
			expect(decode_batch(s.explorer, model, s.explorer.atlas!)).toBeNull();
			return;
		}
		s = actions.setTransferSource(s, { slot: 'content', from: { clip: 0 } });
		s = actions.setTransferSource(s, { slot: 'style', from: { clip: 7 } });
		const atlas = s.explorer.atlas!,
			Z = model.latentDim,
			k = model.styleCodeDim;
		expect(Array.from(s.explorer.code!)).toEqual(Array.from(atlas.central.subarray(0, Z)));
		expect(Array.from(s.explorer.styleCode!)).toEqual(
			Array.from(atlas.central.subarray(7 * atlas.codeDim + Z, 7 * atlas.codeDim + Z + k)),
		);
		const batch = decode_batch(s.explorer, model, atlas)!;
		expect(batch.batch).toBe(3);
		expect(batch.main).toBe(1);
		const styleCodes = batch.feeds.style_code.data;
		expect(Array.from(styleCodes.subarray(0, k))).toEqual(Array.from(atlas.central.subarray(Z, Z + k)));
		expect(Array.from(styleCodes.subarray(120 * k, 121 * k))).toEqual(Array.from(s.explorer.styleCode!));
	});

	it.runIf(dasae)(
		"transfer strength: from the content clip's own style code (0) to the style clip's (1) and past it",
		() => {
			if (!dasae) return;
			let s = actions.setExplorerMode(loaded(model), { mode: 'transfer' });
			s = actions.setTransferSource(s, { slot: 'content', from: { clip: 0 } });
			s = actions.setTransferSource(s, { slot: 'style', from: { clip: 7 } });
			const own = s.explorer.transfer.content!.styleCode!,
				target = s.explorer.styleCode!,
				k = model.styleCodeDim;
			const decodedWith = (strength: number) => {
				const state = actions.setTransferStrength(s, { strength }).explorer;
				const batch = decode_batch(state, model, state.atlas!)!;
				expect(batch.views[batch.main].label).toBe(
					state.transfer.strength === 1
						? 'transfer: content × style'
						: `transfer: content × style, strength ${state.transfer.strength.toFixed(2)}`,
				);
				return Array.from(batch.feeds.style_code.data.subarray(120 * k, 121 * k)); // the transfer's first frame
			};
			const expected = (t: number) => Array.from(own, (a, i) => Math.fround((1 - t) * a + t * target[i]));
			expect(decodedWith(0)).toEqual(Array.from(own));
			expect(decodedWith(1)).toEqual(Array.from(target));
			expect(decodedWith(0.5)).toEqual(expected(0.5));
			expect(decodedWith(1.5)).toEqual(expected(1.5)); // past the style clip's style
			expect(decodedWith(-3)).toEqual(Array.from(own)); // clamped to 0
			expect(actions.setTransferStrength(s, { strength: 9 }).explorer.transfer.strength).toBe(1.5);
			expect(actions.setTransferStrength(s, { strength: Number.NaN })).toBe(s);
			// The content being the current code, there is no own style code to start from: strength changes nothing.
			const current = actions.setTransferStrength(
				actions.setTransferSource(actions.setExplorerMode(loaded(model), { mode: 'transfer' }), {
					slot: 'style',
					from: { clip: 7 },
				}),
				{ strength: 0.5 },
			);
			expect(transfer_style_code(current.explorer)).toBe(current.explorer.styleCode);
			// A pasted transfer names its strength where the code came from.
			const shared = {
				model: model.id,
				frames: 90,
				latent: s.explorer.code!,
				style: null,
				styleCode: target,
				transferStrength: 0.5,
			};
			expect(actions.applyCode(s, { shared }).explorer.origin).toBe('pasted code (a transfer at strength 0.50)');
		},
	);
});

describe.each(models.map((m) => [m.id, m] as const))('residual editing of a dropped clip with %s', (_, model) => {
	const D = dataset.spec.dim,
		CLIP_FRAMES = 200,
		START = 40;
	// The user's clip: the mean pose swaying and walking, its code the atlas mean encoded from frame START.
	const own = new Float64Array(CLIP_FRAMES * D);
	for (let t = 0; t < CLIP_FRAMES; t++)
		for (let d = 0; d < D; d++)
			own[t * D + d] = dataset.meanPose[d] + (d >= 4 ? 0.3 * Math.sin(t / 9 + d) : d === 2 ? 2 : 0);

	function anchored(frames = CLIP_FRAMES): AppState {
		const s = loaded(model);
		const mean = mean_code(s.explorer.atlas!);
		const source: CodeSource = {
			label: 'mine.bvh',
			code: mean.code,
			styleCode: mean.styleCode,
			style: KINDS[model.kind].style === 'one-hot' ? s.explorer.style : null,
			clip: clip_from_poses(dataset, own.slice(0, frames * D), [0, 0, 0], 'mine.bvh'),
			clipStart: START,
			own: null,
			familiarity: null,
		};
		return actions.useEncoded(s, { source });
	}

	/** A fake decoder whose motion follows its code: each batch row's first code number bends every joint and sets the speed. */
	function fake_decode(s: AppState) {
		const batch = decode_batch(s.explorer, model, s.explorer.atlas!)!;
		const codes = batch.feeds[model.decoder.inputs[0]],
			[B, T, Z] = codes.dims;
		const poses = new Float32Array(B * T * D);
		for (let b = 0; b < B; b++)
			for (let t = 0; t < T; t++) {
				const z = codes.data[(b * T + t) * Z];
				for (let d = 0; d < D; d++)
					poses[(b * T + t) * D + d] =
						dataset.meanPose[d] + (d >= 4 ? 0.1 * z * Math.cos(t / 7 + d) : d === 2 ? 1 + z : 0);
			}
		const requests = clip_requests(batch);
		const clips = decoded_clips({ data: poses, dims: [B, T, D] }, requests, dataset, 'fake decoder');
		return { batch, poses, T, scene: scene_from_clips(batch, clips, dataset, 1) };
	}
	const row = (poses: Float32Array, T: number, r: number, frames = T) =>
		Float64Array.from(poses.subarray(r * T * D, (r * T + frames) * D));
	const maxDiff = (a: ArrayLike<number>, b: ArrayLike<number>) => {
		expect(a.length).toBe(b.length);
		let worst = 0;
		for (let i = 0; i < a.length; i++) worst = Math.max(worst, Math.abs(a[i] - b[i]));
		return worst;
	};

	it('an unchanged code shows the clip itself beside the plain decode; an edit adds only the change', () => {
		let s = anchored();
		expect(s.explorer.anchor?.label).toBe('mine.bvh');
		let { batch, poses, T, scene } = fake_decode(s);
		expect(batch.before).toBe(0);
		expect(scene.views.map((v) => v.label)).toEqual([
			expect.stringContaining('your clip + the change'),
			expect.stringContaining('plain decode'),
		]);
		const window = own.subarray(START * D, (START + T) * D);
		expect(maxDiff(scene.views[0].clip.encoded!.poses, window)).toBeLessThan(1e-9);
		expect(maxDiff(scene.views[1].clip.encoded!.poses, row(poses, T, 1))).toBe(0);

		s = actions.setLatent(s, { dim: 0, value: s.explorer.code![0] + 1 });
		({ batch, poses, T, scene } = fake_decode(s));
		const main = scene.views[scene.main].clip.encoded!.poses;
		const expected = residual_edit(new Float64Array(T * D), D, window, row(poses, T, 0), row(poses, T, 1));
		expect(maxDiff(main, expected)).toBe(0);
		expect(maxDiff(main, window)).toBeGreaterThan(0.05); // the edit changed it
		expect(main[2] - window[2]).toBeCloseTo(1, 5); // the speed by the decodes' difference
		expect(maxDiff(scene.views[1].clip.encoded!.poses, row(poses, T, 1))).toBe(0);
	});

	it('off, or interpolating, shows the plain decode alone; a clip shorter than the sequence shows what there is', () => {
		const off = fake_decode(actions.setResidual(anchored(), { on: false }));
		expect(off.batch.before).toBeNull();
		expect(off.scene.views).toHaveLength(1);
		const interp = decode_batch(
			actions.setExplorerMode(anchored(), { mode: 'interpolate' }).explorer,
			model,
			loaded(model).explorer.atlas!,
		)!;
		expect(interp.before).toBeNull();
		const short = fake_decode(anchored(START + 50));
		expect(short.scene.views[0].clip.frames).toBe(50);
		expect(short.scene.views[1].clip.frames).toBe(120);
	});

	it("grid cells are the clip plus each cell's change, in place after the edit", () => {
		const { batch, scene } = fake_decode(actions.setExplorerMode(anchored(), { mode: 'grid' }));
		expect(scene.views).toHaveLength(25);
		expect(clip_requests(batch).filter((r) => r.inPlace)).toHaveLength(0);
		for (const view of scene.views) {
			const p = view.clip.encoded!.poses;
			for (let t = 0; t < 120; t += 13) expect([p[t * D + 1], p[t * D + 2], p[t * D + 3]]).toEqual([0, 0, 0]);
		}
	});

	it('another code, a prior sample or an atlas clip forgets the clip', () => {
		const s = anchored();
		for (const next of [actions.sampleCode(s), actions.resetCode(s), actions.useAtlasClip(s, { clip: 2 })])
			expect(next.explorer.anchor).toBeNull();
		expect(actions.setLatent(s, { dim: 0, value: 0.5 }).explorer.anchor).toBe(s.explorer.anchor);
	});

	it.runIf(KINDS[model.kind].transfersStyle)(
		'transfer: the clip, its residual transfer, the style, the plain transfer',
		() => {
			let s = actions.setExplorerMode(loaded(model), { mode: 'transfer' });
			const mean = mean_code(s.explorer.atlas!);
			const source: CodeSource = {
				label: 'mine.bvh',
				code: mean.code,
				styleCode: mean.styleCode,
				style: null,
				clip: clip_from_poses(dataset, own, [0, 0, 0], 'mine.bvh'),
				clipStart: START,
				own: null,
				familiarity: null,
			};
			s = actions.setTransferSource(s, { slot: 'content', from: { source } });
			s = actions.setTransferSource(s, { slot: 'style', from: { clip: 7 } });
			const { poses, T, scene } = fake_decode(s);
			expect(scene.views.map((v) => v.label)).toEqual([
				'content: mine.bvh (your clip)',
				expect.stringContaining('your clip + the change'),
				expect.stringContaining('style:'),
				expect.stringContaining('plain decode'),
			]);
			const window = own.subarray(START * D, (START + T) * D);
			expect(maxDiff(scene.views[0].clip.encoded!.poses, window)).toBeLessThan(1e-9);
			const expected = residual_edit(new Float64Array(T * D), D, window, row(poses, T, 0), row(poses, T, 1));
			expect(maxDiff(scene.views[1].clip.encoded!.poses, expected)).toBe(0);
		},
	);
});
