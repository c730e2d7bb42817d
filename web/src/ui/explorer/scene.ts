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
import type { DatasetSkeleton } from '../../skeleton/skeleton_file';
import { type ExplorerScene, type ExplorerState, transfer_style_code } from './explorer_state';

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
	clip: Clip | null; // a dropped BVH's own motion (row null)
	inPlace: boolean; // planar root motion removed (grid cells stay in their cell)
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
}

const fmt = (v: number): string => (v >= 0 ? '+' : '−') + Math.abs(v).toFixed(2);

/** The decoder's conditioning over T frames for a style index or a DASAE style code. */
function condition(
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
	const add = (seq: Sequence, view: Omit<PlannedView, 'row' | 'clip'>): void => {
		views.push({ ...view, row: sequences.length, clip: null });
		sequences.push(seq);
	};
	const constant = (code: Float32Array, style: number, styleCode: Float32Array | null): Sequence => ({
		codes: repeat(code, T),
		cond: condition(model, T, style, styleCode),
	});
	const styleName = (s: number) => model.styles[s] ?? `style ${s}`;
	const at = (slot: number): [number, number, number] => [slot * ROW_SPACING_CM, 0, 0];
	let layout: DecodeBatch['layout'] = 'row',
		main = 0,
		columns = 1,
		title: string = e.mode;

	switch (e.mode) {
		case 'explore': {
			layout = 'single';
			const suffix = kind.style === 'one-hot' ? ` · ${styleName(e.style)}` : '';
			add(constant(e.code, e.style, e.styleCode), {
				label: `${label}${suffix}`,
				look: 'main',
				root0: [0, 0, 0],
				inPlace: false,
			});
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
				add(constant(code, e.style, e.styleCode), {
					label: row === columns - 1 ? `${name(e.grid.axes[0])} ${fmt(values[0][column])}` : '',
					sideLabel: column === 0 ? `${name(e.grid.axes[1])} ${fmt(values[1][row])}` : '',
					look: 'main',
					root0: [x, z, 0],
					inPlace: e.grid.inPlace,
				});
			});
			title = `grid ${name(e.grid.axes[0])} × ${name(e.grid.axes[1])}, centre`;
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
				add(constant(e.code!, s, styleCode), {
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
			add(constant(content?.code ?? e.code, 0, content?.styleCode ?? e.styleCode), {
				label: `content: ${contentLabel} (reconstruction)`,
				look: 'other',
				root0: at(-1),
				inPlace: false,
			});
			const strength = e.transfer.strength;
			add(constant(e.code, 0, transfer_style_code(e)), {
				label: `transfer: content × style${strength === 1 ? '' : `, strength ${strength.toFixed(2)}`}`,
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
	};
}

/** What the worker computes for the views decoded (onnx_service.ts decodeClips), in the order of batch.views. */
export function clip_requests(batch: DecodeBatch): ClipRequest[] {
	return batch.views.flatMap((v) => (v.row === null ? [] : [{ row: v.row, root0: v.root0, inPlace: v.inPlace }]));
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
 * The scene from the worker's decoded clips (one per decoded view, in order) and any real clips
 * the batch shows; `latest`: no newer input arrived while it was decoded.
 */
export function scene_from_clips(
	batch: DecodeBatch,
	made: DecodedClip[],
	dataset: DatasetSkeleton,
	request: number,
	latest = true,
): ExplorerScene {
	let next = 0;
	const views = batch.views.map((view) => {
		const name = `${batch.modelId}: ${view.label || batch.title}`;
		const clip =
			view.row !== null
				? assemble_clip(dataset, made[next++], view.root0, name)
				: clip_from_poses(dataset, Float64Array.from(view.clip!.encoded!.poses), view.root0, name);
		return { label: view.label, sideLabel: view.sideLabel ?? '', look: view.look, clip };
	});
	if (next !== made.length) throw new Error(`${batch.modelId}: ${made.length} decoded clips for ${next} views`);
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
