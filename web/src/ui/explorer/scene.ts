/**
 * What to decode for the explorer's current state, and the decoded poses turned into the
 * clips of the 3-D view. Pure functions; explorer/controller.ts runs the decoder between them.
 *
 *   const batch = decode_batch(state.explorer, model, atlas);   // feeds [B, T, ·] + where each sequence goes
 *   const { clips } = await client.decodeClips(key, batch.feeds, clip_requests(batch));   // the worker's FK
 *   const scene = scene_from_clips(batch, clips, dataset, request);
 */
import { type Atlas, style_centroids } from '../../model/atlas';
import { blend_weights, grid_codes, one_hot, repeat, stack, trajectory } from '../../model/latent';
import { KINDS } from '../../model/model_kinds';
import { type ModelInfo, model_label } from '../../model/onnx_models';
import type { ClipRequest, DecodedClip } from '../../model/onnx_service';
import type { Feeds } from '../../model/onnx_runtime';
import { type Clip, clip_from_poses } from '../../skeleton/clip';
import { residual_edit, without_travel } from '../../skeleton/pose';
import type { DatasetSkeleton } from '../../skeleton/skeleton_file';
import { type CodeSource, type ExplorerScene, type ExplorerState, transfer_style_code } from './explorer_state';

export const ROW_SPACING_CM = 130;
export const GRID_SPACING_CM = 150;

interface Sequence {
	codes: Float32Array; // [T * Z]
	cond: Float32Array | null; // [T * S] one-hot or [T * k] style codes
}

export interface PlannedView {
	label: string;
	sideLabel?: string;
	look: 'main' | 'other';
	root0: [number, number, number]; // x, z, heading where the view's motion starts
	row: number | null; // batch row decoded for it, or null for a real clip
	clip: Clip | null; // a dropped BVH's own motion: shown as it is (row null) or changed by its row's decode (residual)
	residual: ResidualPlan | null; // the view shows `clip` changed by its row's decode ⊖ the anchor's reconstruction
	inPlace: boolean; // planar root motion removed (grid cells stay in their cell)
}

/** A residual view's clip ⊕ (decode of `row` ⊖ decode of `before`), from the clip's frame `start` (its encoded window's). */
export interface ResidualPlan {
	before: number; // batch row of the anchor's reconstruction D(z)
	start: number;
}

export interface DecodeBatch {
	modelId: string;
	feeds: Feeds;
	batch: number;
	frames: number;
	views: PlannedView[];
	layout: ExplorerScene['layout'];
	layoutKey: string;
	main: number;
	columns: number;
	title: string; // names the main view's clip when its label is empty (a grid's centre)
	before: number | null; // batch row of the anchor's reconstruction, decoded for the residual views only
}

const fmt = (v: number): string => (v >= 0 ? '+' : '−') + Math.abs(v).toFixed(2);

/** The decoder's conditioning over T frames for a style index or a DASAE style code. */
export function condition(
	model: ModelInfo,
	frames: number,
	style: number,
	styleCode: Float32Array | null,
): Float32Array | null {
	switch (KINDS[model.kind].style) {
		case 'one-hot':
			return one_hot(style, model.styles.length, frames);
		case 'code':
			return repeat(styleCode!, frames);
		case 'none':
			return null;
	}
}

/** The decode needed for the current state, or null while a model, atlas or code is missing. */
export function decode_batch(e: ExplorerState, model: ModelInfo, atlas: Atlas): DecodeBatch | null {
	const kind = KINDS[model.kind];
	if (e.code === null || (kind.style === 'code' && e.styleCode === null)) return null;
	const T = e.frames,
		label = model_label(model);
	const sequences: Sequence[] = [];
	const views: PlannedView[] = [];
	const add = (seq: Sequence, view: Omit<PlannedView, 'row' | 'clip' | 'residual'>): void => {
		views.push({ ...view, row: sequences.length, clip: null, residual: null });
		sequences.push(seq);
	};
	const constant = (code: Float32Array, style: number, styleCode: Float32Array | null): Sequence => ({
		codes: repeat(code, T),
		cond: condition(model, T, style, styleCode),
	});
	const styleName = (s: number) => model.styles[s] ?? `style ${s}`;
	const at = (slot: number): [number, number, number] => [slot * ROW_SPACING_CM, 0, 0];
	// Residual editing (explorer_state.ts): the anchor's reconstruction D(z) is decoded as row
	// `before`, and an edited view shows the anchor's clip ⊕ (its own decode ⊖ that row).
	const anchor: CodeSource | null = e.residual && e.mode !== 'interpolate' ? e.anchor : null;
	const residual =
		anchor === null
			? null
			: {
					clip: anchor.clip,
					plan: {
						before: sequences.push(constant(anchor.code, anchor.style ?? e.style, anchor.styleCode)) - 1,
						start: anchor.clipStart,
					},
				};
	/** Adds the decode `seq` with a view of it, edited (the anchor's clip + its change) when there is an anchor; returns its row. */
	const addEdited = (seq: Sequence, view: Omit<PlannedView, 'row' | 'clip' | 'residual'>): number => {
		const row = sequences.length;
		sequences.push(seq);
		views.push({ ...view, row, clip: residual?.clip ?? null, residual: residual?.plan ?? null });
		return row;
	};
	/** Adds a view of an already added row's plain decode. */
	const addPlain = (row: number, view: Omit<PlannedView, 'row' | 'clip' | 'residual'>): void => {
		views.push({ ...view, row, clip: null, residual: null });
	};
	let layout: DecodeBatch['layout'] = 'row',
		main = 0,
		columns = 1,
		title: string = e.mode;

	switch (e.mode) {
		case 'explore': {
			const name = `${label}${kind.style === 'one-hot' ? ` · ${styleName(e.style)}` : ''}`;
			const row = addEdited(constant(e.code, e.style, e.styleCode), {
				label: residual === null ? name : `${name} · your clip + the change`,
				look: 'main',
				root0: [0, 0, 0],
				inPlace: false,
			});
			layout = residual === null ? 'single' : 'row';
			if (residual !== null)
				addPlain(row, { label: `${name} · plain decode`, look: 'other', root0: at(1), inPlace: false });
			break;
		}
		case 'grid': {
			layout = 'grid';
			columns = 5;
			const { codes, values } = grid_codes(atlas, e.code, e.grid.axes, e.grid.basis, e.grid.range, columns);
			const name = (axis: number) => (e.grid.basis === 'pca' ? `PC${axis + 1}` : `z${axis + 1}`);
			// Row 0 (the lowest value of the second axis) nearest the camera, so values grow up the screen.
			codes.forEach((code, i) => {
				const row = Math.floor(i / columns),
					column = i % columns;
				const x = (column - (columns - 1) / 2) * GRID_SPACING_CM,
					z = ((columns - 1) / 2 - row) * GRID_SPACING_CM;
				addEdited(constant(code, e.style, e.styleCode), {
					label: row === columns - 1 ? `${name(e.grid.axes[0])} ${fmt(values[0][column])}` : '',
					sideLabel: column === 0 ? `${name(e.grid.axes[1])} ${fmt(values[1][row])}` : '',
					look: 'main',
					root0: [x, z, 0],
					inPlace: e.grid.inPlace,
				});
			});
			title = `grid ${name(e.grid.axes[0])} × ${name(e.grid.axes[1])}, centre${residual === null ? '' : ', your clip + the change'}`;
			main = Math.floor(codes.length / 2);
			break;
		}
		case 'interpolate': {
			const current = { code: e.code, styleCode: e.styleCode, label: e.origin || 'current code' };
			const a = e.interp.a ?? current,
				b = e.interp.b ?? current;
			const weights = blend_weights(T, Math.min(e.interp.duration, T), e.interp.curve);
			let cond: Float32Array | null = condition(model, T, e.style, e.styleCode);
			if (kind.style === 'code') cond = trajectory(a.styleCode ?? e.styleCode!, b.styleCode ?? e.styleCode!, weights);
			add(constant(a.code, e.style, a.styleCode ?? e.styleCode), {
				label: `A: ${a.label}`,
				look: 'other',
				root0: at(-1),
				inPlace: false,
			});
			add(
				{ codes: trajectory(a.code, b.code, weights), cond },
				{
					label: `A → B · ${Math.min(e.interp.duration, T)} frames, ${e.interp.curve}`,
					look: 'main',
					root0: at(0),
					inPlace: false,
				},
			);
			add(constant(b.code, e.style, b.styleCode ?? e.styleCode), {
				label: `B: ${b.label}`,
				look: 'other',
				root0: at(1),
				inPlace: false,
			});
			main = 1;
			break;
		}
		case 'styles': {
			if (!kind.decodesEachStyle) return null;
			const centroids = kind.style === 'code' ? style_centroids(atlas, model.styles) : null;
			main = Math.min(e.style, model.styles.length - 1);
			model.styles.forEach((name, s) => {
				const styleCode = centroids !== null ? (s === main ? e.styleCode : centroids[s]) : null;
				addEdited(constant(e.code!, s, styleCode), {
					label: name,
					look: s === main ? 'main' : 'other',
					root0: at(s - main),
					inPlace: false,
				});
			});
			break;
		}
		case 'transfer': {
			if (!kind.transfersStyle) return null;
			const content = e.transfer.content,
				style = e.transfer.style;
			const contentLabel = content?.label ?? e.origin ?? 'current code';
			if (residual !== null)
				// The anchor's clip itself: changed by its own reconstruction's change, none.
				views.push({
					label: `content: ${contentLabel} (your clip)`,
					look: 'other',
					root0: at(-1),
					row: residual.plan.before,
					clip: residual.clip,
					residual: residual.plan,
					inPlace: false,
				});
			else
				add(constant(content?.code ?? e.code, 0, content?.styleCode ?? e.styleCode), {
					label: `content: ${contentLabel} (reconstruction)`,
					look: 'other',
					root0: at(-1),
					inPlace: false,
				});
			const strength = e.transfer.strength;
			const transferLabel = `transfer: content × style${strength === 1 ? '' : `, strength ${strength.toFixed(2)}`}`;
			const transferRow = addEdited(constant(e.code, 0, transfer_style_code(e)), {
				label: residual === null ? transferLabel : `${transferLabel} · your clip + the change`,
				look: 'main',
				root0: at(0),
				inPlace: false,
			});
			if (style?.clip) {
				views.push({
					label: `style: ${style.label}`,
					look: 'other',
					root0: at(1),
					row: null,
					clip: style.clip,
					residual: null,
					inPlace: false,
				});
			} else {
				add(constant(style?.code ?? e.code, 0, style?.styleCode ?? e.styleCode), {
					label: `style: ${style?.label ?? 'current style code'} (reconstruction)`,
					look: 'other',
					root0: at(1),
					inPlace: false,
				});
			}
			if (residual !== null)
				addPlain(transferRow, {
					label: `${transferLabel} · plain decode`,
					look: 'other',
					root0: at(2),
					inPlace: false,
				});
			main = 1;
			break;
		}
	}

	const inputs = model.decoder.inputs,
		B = sequences.length;
	const feeds: Feeds = {
		[inputs[0]]: { data: stack(sequences.map((s) => s.codes)), dims: [B, T, sequences[0].codes.length / T] },
	};
	if (inputs.length > 1) {
		const cond = sequences.map((s) => s.cond!);
		feeds[inputs[1]] = { data: stack(cond), dims: [B, T, cond[0].length / T] };
	}
	return {
		modelId: model.id,
		feeds,
		batch: B,
		frames: T,
		views,
		layout,
		main,
		columns,
		layoutKey: `${model.id}|${e.mode}|${views.length}|${layout === 'grid' ? e.grid.inPlace : ''}`,
		title,
		before: residual?.plan.before ?? null,
	};
}

/**
 * What the worker computes for the views decoded (onnx_service.ts decodeClips), in the order of
 * batch.views, then the anchor's reconstruction when residual views need it. A residual view's
 * decode keeps its root travel: the view removes it after the edit, where it is in place.
 */
export function clip_requests(batch: DecodeBatch): ClipRequest[] {
	const requests = batch.views.flatMap((v) =>
		v.row === null ? [] : [{ row: v.row, root0: v.root0, inPlace: v.inPlace && v.residual === null }],
	);
	if (batch.before !== null) requests.push({ row: batch.before, root0: [0, 0, 0], inPlace: false });
	return requests;
}

const templates = new WeakMap<DatasetSkeleton, Clip>();

/** A clip of the dataset skeleton from pose vectors and joint positions computed elsewhere (the worker). */
function assemble_clip(dataset: DatasetSkeleton, made: DecodedClip, root0: ArrayLike<number>, name: string): Clip {
	let template = templates.get(dataset);
	if (template === undefined) {
		template = clip_from_poses(dataset, dataset.meanPose, [0, 0, 0], 'template'); // bones, sites, path joint of the skeleton
		templates.set(dataset, template);
	}
	return {
		...template,
		name,
		frames: made.poses.length / dataset.spec.dim,
		positions: made.positions,
		sites: made.sites,
		encoded: { poses: made.poses, root0: Float64Array.from(root0), spec: dataset.spec },
	};
}

/**
 * A residual view's clip: the anchor's clip from its encoded window's start, ⊕ (its row's
 * decode ⊖ the anchor's reconstruction), as long as both the decode and the rest of the clip.
 */
function residual_clip(
	dataset: DatasetSkeleton,
	view: PlannedView,
	after: DecodedClip,
	before: DecodedClip,
	name: string,
): Clip {
	const D = dataset.spec.dim,
		own = view.clip!.encoded!.poses,
		{ start } = view.residual!;
	const frames = Math.min(after.poses.length / D, own.length / D - start);
	const poses = residual_edit(
		new Float64Array(frames * D),
		D,
		own.subarray(start * D, (start + frames) * D),
		before.poses.subarray(0, frames * D),
		after.poses.subarray(0, frames * D),
	);
	return clip_from_poses(dataset, view.inPlace ? without_travel(poses, D) : poses, view.root0, name);
}

/**
 * The scene from the worker's decoded clips (clip_requests(batch)'s, in order) and any real
 * clips the batch shows; `latest`: no newer input arrived while it was decoded.
 */
export function scene_from_clips(
	batch: DecodeBatch,
	made: DecodedClip[],
	dataset: DatasetSkeleton,
	request: number,
	latest = true,
): ExplorerScene {
	const expected = clip_requests(batch).length;
	if (made.length !== expected)
		throw new Error(`${batch.modelId}: ${made.length} decoded clips for ${expected} requests`);
	const before = batch.before === null ? null : made[made.length - 1];
	let next = 0;
	const views = batch.views.map((view) => {
		const name = `${batch.modelId}: ${view.label || batch.title}`;
		let clip: Clip;
		if (view.row === null)
			clip = clip_from_poses(dataset, Float64Array.from(view.clip!.encoded!.poses), view.root0, name);
		else if (view.residual === null || before === null) clip = assemble_clip(dataset, made[next++], view.root0, name);
		else clip = residual_clip(dataset, view, made[next++], before, name);
		return { label: view.label, sideLabel: view.sideLabel ?? '', look: view.look, clip };
	});
	return {
		request,
		latest,
		layout: batch.layout,
		layoutKey: batch.layoutKey,
		views,
		main: batch.main,
		columns: batch.columns,
	};
}
