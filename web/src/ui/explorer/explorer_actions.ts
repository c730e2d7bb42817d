/**
 * The explorer's actions, merged into ui/actions.ts: each computes the next AppState from
 * the current one and a payload. Decoding is not done here: explorer/controller.ts watches
 * the state, asks the decoder worker, and reports back with `explorerDecoded`.
 */
import type { BackendStatus } from '../../model/backend';
import { type Atlas, atlas_code, style_centroids } from '../../model/atlas';
import type { SharedCode } from '../../model/code_text';
import {
	type BlendCurve,
	hash_string,
	mean_code,
	sample_prior,
	sample_style_code,
	with_pca_coord,
} from '../../model/latent';
import { KINDS } from '../../model/model_kinds';
import type { ClassifierInfo, ModelInfo } from '../../model/onnx_models';
import type { AppState } from '../state';
import {
	type CodeSource,
	type ExplorerMode,
	type ExplorerScene,
	type ExplorerState,
	explorer_model,
	MAX_FRAMES,
	MIN_FRAMES,
	type SliderBasis,
	TRANSFER_STRENGTH,
} from './explorer_state';

type S = AppState;

function with_explorer(state: S, changes: Partial<ExplorerState>): S {
	return { ...state, explorer: { ...state.explorer, ...changes } };
}

/** The loaded model and its atlas, or null while none is. */
function loaded(state: S): { model: ModelInfo; atlas: Atlas } | null {
	const model = explorer_model(state.explorer),
		atlas = state.explorer.atlas;
	return model !== null && atlas !== null && !state.explorer.loading ? { model, atlas } : null;
}

function prior_sample(state: S, model: ModelInfo, atlas: Atlas): CodeSource {
	const n = state.explorer.samples + 1,
		seed = (hash_string(model.id) + n * 7919) >>> 0;
	return {
		label: `prior sample ${n}`,
		code: sample_prior(model, atlas, seed),
		styleCode: atlas.styleCodeDim > 0 ? sample_style_code(atlas, seed) : null,
		style: null,
		clip: null,
		clipStart: 0,
		own: null,
		familiarity: null,
	};
}

function clip_source(model: ModelInfo, atlas: Atlas, clip: number): CodeSource {
	const row = atlas_code(atlas, clip),
		info = atlas.clips[clip];
	const style = model.styles.indexOf(info.style);
	return {
		label: `${info.content} · ${info.style} (${info.name.replace(/\.bvh$/i, '')})`,
		code: row.slice(0, atlas.contentDim),
		styleCode: atlas.styleCodeDim > 0 ? row.slice(atlas.contentDim) : null,
		style: style >= 0 ? style : null,
		clip: null,
		clipStart: 0,
		own: null,
		familiarity: null,
	};
}

function current_source(state: S): CodeSource | null {
	const e = state.explorer;
	if (e.code === null) return null;
	return {
		label: e.origin || 'current code',
		code: e.code,
		styleCode: e.styleCode,
		style: e.style,
		clip: null,
		clipStart: 0,
		own: e.own,
		familiarity: e.familiarity,
	};
}

/** Makes `source` the current code (and its style, where the model is conditioned on one). */
function use_source(state: S, model: ModelInfo, source: CodeSource): S {
	const style = KINDS[model.kind].style === 'one-hot' && source.style !== null ? source.style : state.explorer.style;
	return with_explorer(state, {
		code: source.code,
		styleCode: source.styleCode ?? state.explorer.styleCode,
		style,
		origin: source.label,
		own: source.own,
		familiarity: source.familiarity,
		anchor: source.clip !== null ? source : null,
		notice: null,
	});
}

/** Why a pasted code does not fit `model`, or null. */
function code_mismatch(model: ModelInfo, shared: SharedCode): string | null {
	if (shared.latent.length !== model.latentDim) {
		return `latent code: "latent" has ${shared.latent.length} numbers, ${model.id} needs ${model.latentDim}`;
	}
	const { style } = KINDS[model.kind];
	if (style === 'one-hot' && (shared.style === null || !model.styles.includes(shared.style))) {
		return `latent code: "style" must be one of ${model.styles.join(', ')} for ${model.id}, found ${JSON.stringify(shared.style)}`;
	}
	if (style === 'code' && shared.styleCode?.length !== model.styleCodeDim) {
		return `latent code: "style_code" must have ${model.styleCodeDim} numbers for ${model.id}`;
	}
	return null;
}

function apply_shared(state: S, model: ModelInfo, shared: SharedCode): S {
	const problem = code_mismatch(model, shared);
	if (problem !== null) return with_explorer(state, { notice: problem, pendingCode: null });
	return with_explorer(state, {
		code: shared.latent,
		styleCode: shared.styleCode ?? state.explorer.styleCode,
		style:
			shared.style !== null && model.styles.includes(shared.style)
				? model.styles.indexOf(shared.style)
				: state.explorer.style,
		frames: Math.min(MAX_FRAMES, Math.max(MIN_FRAMES, shared.frames)),
		origin:
			shared.transferStrength === null
				? 'pasted code'
				: `pasted code (a transfer at strength ${shared.transferStrength.toFixed(2)})`,
		own: null,
		familiarity: null,
		anchor: null,
		pendingCode: null,
		notice: null,
	});
}

function clamp_axis(axis: number, count: number): number {
	return Math.max(0, Math.min(count - 1, axis));
}

export const explorer_actions = {
	/** Opens or closes the explorer; opening plays the decoded motion. */
	toggleExplorer(state: S): S {
		const active = !state.explorer.active;
		const after = (state.clip ?? state.reference)?.frames ?? 0; // what shows once the explorer closes
		return { ...with_explorer(state, { active }), playing: active ? true : state.playing && after > 1 };
	},

	/** The manifest has been read: the usable models, those that are not and why, the style and content classifiers. */
	explorerModels(
		state: S,
		{
			models,
			unavailable,
			classifier,
			contentClassifier,
			manifestError,
			preferred,
		}: {
			models: ModelInfo[];
			unavailable: Record<string, string>;
			classifier: ClassifierInfo | null;
			contentClassifier: ClassifierInfo | null;
			manifestError: string | null;
			preferred: string | null;
		},
	): S {
		const usable = models.filter((m) => !(m.id in unavailable));
		const first = usable.find((m) => m.id === preferred) ?? usable[0] ?? null;
		const keep = state.explorer.modelId !== null && usable.some((m) => m.id === state.explorer.modelId);
		return with_explorer(state, {
			models,
			unavailable,
			classifier,
			contentClassifier,
			manifestError,
			...(keep || first === null ? {} : { modelId: first.id, loading: true, atlas: null, scene: null, code: null }),
		});
	},

	selectModel(state: S, { id }: { id: string }): S {
		if (id === state.explorer.modelId || !state.explorer.models.some((m) => m.id === id)) return state;
		return with_explorer(state, {
			modelId: id,
			loading: true,
			atlas: null,
			scene: null,
			code: null,
			styleCode: null,
			recognised: null,
			notice: null,
			transfer: { content: null, style: null, strength: 1 },
			interp: { ...state.explorer.interp, a: null, b: null },
		});
	},

	/** The model's sessions and atlas are ready: start from the atlas mean (or a code pasted meanwhile). */
	modelLoaded(state: S, { id, atlas }: { id: string; atlas: Atlas }): S {
		const model = explorer_model(state.explorer);
		if (id !== state.explorer.modelId || model === null) return state;
		const mean = mean_code(atlas);
		const pc = atlas.pca.count,
			dims = atlas.contentDim;
		const [a, b] = state.explorer.grid.axes,
			gridBasis = state.explorer.grid.basis,
			kind = KINDS[model.kind];
		const count = gridBasis === 'pca' ? pc : dims;
		const next = with_explorer(state, {
			loading: false,
			atlas,
			code: mean.code,
			styleCode: atlas.styleCodeDim > 0 ? mean.styleCode : null,
			style: Math.min(state.explorer.style, Math.max(0, model.styles.length - 1)),
			origin: 'atlas mean',
			own: null,
			familiarity: null,
			anchor: null,
			grid: { ...state.explorer.grid, axes: [clamp_axis(a, count), clamp_axis(b === a ? a + 1 : b, count)] },
			mode:
				state.explorer.mode === 'transfer' && !kind.transfersStyle
					? 'explore'
					: state.explorer.mode === 'styles' && !kind.decodesEachStyle
						? 'explore'
						: state.explorer.mode,
		});
		const pending = state.explorer.pendingCode;
		return pending !== null && pending.model === id ? apply_shared(next, model, pending) : next;
	},

	/** A model's file is missing, corrupt or unreadable: it is marked unavailable with the reason. */
	modelFailed(state: S, { id, message }: { id: string; message: string }): S {
		const unavailable = { ...state.explorer.unavailable, [id]: message };
		if (id !== state.explorer.modelId) return with_explorer(state, { unavailable });
		return with_explorer(state, { unavailable, loading: false, atlas: null, scene: null, code: null });
	},

	setExplorerMode(state: S, { mode }: { mode: ExplorerMode }): S {
		return mode === state.explorer.mode ? state : with_explorer(state, { mode, notice: null });
	},

	setSliderBasis(state: S, { basis }: { basis: SliderBasis }): S {
		return with_explorer(state, { basis });
	},

	setFrames(state: S, { frames }: { frames: number }): S {
		if (!Number.isFinite(frames)) return state;
		return with_explorer(state, { frames: Math.round(Math.min(MAX_FRAMES, Math.max(MIN_FRAMES, frames))) });
	},

	/** Raw dimension `dim` of the content code. */
	setLatent(state: S, { dim, value }: { dim: number; value: number }): S {
		const code = state.explorer.code;
		if (code === null || dim < 0 || dim >= code.length || !Number.isFinite(value)) return state;
		const next = new Float32Array(code);
		next[dim] = value;
		return with_explorer(state, { code: next, origin: edited(state.explorer.origin) });
	},

	/** Principal direction `index` of the atlas PCA: the code moves along it to coordinate `value`. */
	setPcaCoord(state: S, { index, value }: { index: number; value: number }): S {
		const code = state.explorer.code,
			atlas = state.explorer.atlas;
		if (code === null || atlas === null || index < 0 || index >= atlas.pca.count || !Number.isFinite(value))
			return state;
		return with_explorer(state, {
			code: with_pca_coord(atlas, code, index, value),
			origin: edited(state.explorer.origin),
		});
	},

	setStyleCodeDim(state: S, { dim, value }: { dim: number; value: number }): S {
		const code = state.explorer.styleCode;
		if (code === null || dim < 0 || dim >= code.length || !Number.isFinite(value)) return state;
		const next = new Float32Array(code);
		next[dim] = value;
		return with_explorer(state, { styleCode: next });
	},

	/** A DASAE style code picked by pointing in the scatter plot. */
	setStyleCode(state: S, { styleCode }: { styleCode: Float32Array }): S {
		const code = state.explorer.styleCode;
		if (code === null || styleCode.length !== code.length) return state;
		return with_explorer(state, { styleCode: Float32Array.from(styleCode) });
	},

	/** The style label: conditional models decode with it; DASAE takes that style's mean style code. */
	setStyle(state: S, { style }: { style: number }): S {
		const ready = loaded(state);
		if (ready === null || !Number.isInteger(style) || style < 0 || style >= ready.model.styles.length) return state;
		if (KINDS[ready.model.kind].style === 'code') {
			return with_explorer(state, { style, styleCode: style_centroids(ready.atlas, ready.model.styles)[style] });
		}
		return with_explorer(state, { style });
	},

	sampleCode(state: S): S {
		const ready = loaded(state);
		if (ready === null) return state;
		const source = prior_sample(state, ready.model, ready.atlas);
		return with_explorer(use_source(state, ready.model, source), { samples: state.explorer.samples + 1 });
	},

	resetCode(state: S): S {
		const ready = loaded(state);
		if (ready === null) return state;
		const mean = mean_code(ready.atlas);
		return with_explorer(state, {
			code: mean.code,
			styleCode: ready.atlas.styleCodeDim > 0 ? mean.styleCode : null,
			origin: 'atlas mean',
			own: null,
			familiarity: null,
			anchor: null,
			notice: null,
		});
	},

	/** Starts from the code of atlas clip `clip` (its central window). */
	useAtlasClip(state: S, { clip }: { clip: number }): S {
		const ready = loaded(state);
		if (ready === null || clip < 0 || clip >= ready.atlas.clips.length) return state;
		return use_source(state, ready.model, clip_source(ready.model, ready.atlas, clip));
	},

	/** Starts from a code the page encoded (a dropped BVH). */
	useEncoded(state: S, { source }: { source: CodeSource }): S {
		const ready = loaded(state);
		return ready === null ? state : use_source(state, ready.model, source);
	},

	setGrid(state: S, changes: Partial<ExplorerState['grid']>): S {
		const grid = { ...state.explorer.grid, ...changes };
		if (changes.basis !== undefined && changes.basis !== state.explorer.grid.basis)
			grid.axes = changes.basis === 'pca' ? [0, 1] : [7, 24];
		const atlas = state.explorer.atlas;
		if (atlas !== null) {
			const count = grid.basis === 'pca' ? atlas.pca.count : atlas.contentDim;
			grid.axes = [clamp_axis(grid.axes[0], count), clamp_axis(grid.axes[1], count)];
		}
		grid.range = Math.min(3, Math.max(0.1, grid.range));
		return with_explorer(state, { grid });
	},

	setInterpolation(state: S, changes: { duration?: number; curve?: BlendCurve }): S {
		const interp = { ...state.explorer.interp, ...changes };
		interp.duration = Math.max(1, Math.round(interp.duration));
		return with_explorer(state, { interp });
	},

	/** Sets code A or B of the interpolation: the current code, a new prior sample, or an atlas clip. */
	setInterpolationEnd(state: S, { end, from }: { end: 'a' | 'b'; from: 'current' | 'sample' | { clip: number } }): S {
		const ready = loaded(state);
		if (ready === null) return state;
		let source: CodeSource | null;
		let samples = state.explorer.samples;
		if (from === 'current') source = current_source(state);
		else if (from === 'sample') {
			source = prior_sample(state, ready.model, ready.atlas);
			samples++;
		} else
			source =
				from.clip >= 0 && from.clip < ready.atlas.clips.length
					? clip_source(ready.model, ready.atlas, from.clip)
					: null;
		if (source === null) return state;
		return with_explorer(state, { interp: { ...state.explorer.interp, [end]: source }, samples });
	},

	/** DASAE style transfer: the content clip's code becomes the current code, the style clip's style code the current style code. */
	setTransferSource(
		state: S,
		{ slot, from }: { slot: 'content' | 'style'; from: { clip: number } | { source: CodeSource } },
	): S {
		const ready = loaded(state);
		if (ready === null || !KINDS[ready.model.kind].transfersStyle) return state;
		const source =
			'source' in from
				? from.source
				: from.clip >= 0 && from.clip < ready.atlas.clips.length
					? clip_source(ready.model, ready.atlas, from.clip)
					: null;
		if (source === null || source.styleCode === null) return state;
		const transfer = { ...state.explorer.transfer, [slot]: source };
		if (slot === 'content') {
			return with_explorer(state, {
				transfer,
				code: source.code,
				origin: source.label,
				own: source.own,
				familiarity: source.familiarity,
				anchor: source.clip !== null ? source : null,
				notice: null,
			});
		}
		return with_explorer(state, { transfer, styleCode: source.styleCode, notice: null });
	},

	/** How far the transfer moves the content clip's style towards the style clip's (TRANSFER_STRENGTH). */
	setTransferStrength(state: S, { strength }: { strength: number }): S {
		if (!Number.isFinite(strength)) return state;
		const clamped = Math.min(TRANSFER_STRENGTH.max, Math.max(TRANSFER_STRENGTH.min, strength));
		return with_explorer(state, { transfer: { ...state.explorer.transfer, strength: clamped } });
	},

	/** Residual editing on or off (ExplorerState.residual): with it off, edits of a user's clip show the plain decode. */
	setResidual(state: S, { on }: { on: boolean }): S {
		return on === state.explorer.residual ? state : with_explorer(state, { residual: on });
	},

	/** A pasted code: applied now, or after its model (another one) has loaded. */
	applyCode(state: S, { shared }: { shared: SharedCode }): S {
		const e = state.explorer,
			model = e.models.find((m) => m.id === shared.model);
		if (model === undefined)
			return with_explorer(state, { notice: `latent code: no model "${shared.model}" in the manifest` });
		if (shared.model in e.unavailable)
			return with_explorer(state, {
				notice: `latent code: ${shared.model} is unavailable (${e.unavailable[shared.model]})`,
			});
		const problem = code_mismatch(model, shared);
		if (problem !== null) return with_explorer(state, { notice: problem });
		if (shared.model !== e.modelId || e.loading || e.atlas === null) {
			const switched = shared.model !== e.modelId ? explorer_actions.selectModel(state, { id: shared.model }) : state;
			return with_explorer(switched, { pendingCode: shared });
		}
		return apply_shared(state, model, shared);
	},

	/** A decode finished; older answers than the shown one are ignored. */
	explorerDecoded(state: S, { scene }: { scene: ExplorerScene }): S {
		const shown = state.explorer.scene;
		if (shown !== null && shown.request > scene.request) return state;
		return with_explorer(state, { scene });
	},

	/** How far the WASM runtime has loaded (the panel's progress bar); `ready` once it has started, on `threads`. */
	explorerRuntime(
		state: S,
		{ loaded, total, ready, threads }: { loaded: number; total: number; ready: boolean; threads?: number },
	): S {
		return with_explorer(state, {
			runtime: { loaded, total, ready, threads: threads ?? state.explorer.runtime.threads },
		});
	},

	/** Which runtime decodes: waiting to probe WebGPU, probing it, or chosen (model/backend.ts). */
	explorerBackend(state: S, { status }: { status: BackendStatus }): S {
		return with_explorer(state, { backend: status });
	},

	explorerRecognised(state: S, { recognised }: { recognised: ExplorerState['recognised'] }): S {
		return with_explorer(state, { recognised });
	},

	explorerNotice(state: S, { message }: { message: string | null }): S {
		return state.explorer.notice === message ? state : with_explorer(state, { notice: message });
	},
};

function edited(origin: string): string {
	return origin.endsWith(', edited') ? origin : `${origin || 'code'}, edited`;
}
