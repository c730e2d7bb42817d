/**
 * The latent explorer's panel: model picker, the five modes (explore, grid, interpolate,
 * styles, transfer), the current code (prior sample, reset, start from a real clip or a
 * dropped BVH, style, sequence length, sliders, DASAE style-code sliders and scatter), and
 * the output (BVH export, the code as text, the recognised style). It dispatches actions
 * and shows the state; decoding and encoding happen in explorer/controller.ts.
 */
import { BLEND_CURVES, type BlendCurve } from '../../model/latent';
import { format_code, parse_code } from '../../model/code_text';
import { KINDS } from '../../model/model_kinds';
import { model_label } from '../../model/onnx_models';
import { verdict_text } from '../analyse/explorer_verdict';
import { download_text, el } from '../dom';
import { Lifecycle } from '../lifecycle';
import type { AppState } from '../state';
import type { Store } from '../store';
import { ClipPicker } from './clip_picker';
import type { EncodePurpose, ExplorerController } from './controller';
import {
	EXPLORER_MODES,
	type ExplorerMode,
	explorer_model,
	MAX_FRAMES,
	MIN_FRAMES,
	own_skeleton_of,
	TRANSFER_STRENGTH,
	transfer_style_code,
} from './explorer_state';
import { clip_bvh, clip_bvh_on_own_skeleton, export_file_name } from './export';
import { show_familiarity } from './familiarity_view';
import { StyleScatter } from './scatter';
import { LatentSliders } from './sliders';

const MODE_LABELS: Record<ExplorerMode, string> = {
	explore: 'Explore',
	grid: 'Grid',
	interpolate: 'Interpolate',
	styles: 'Styles',
	transfer: 'Transfer',
};
const MODE_HELP: Record<ExplorerMode, string> = {
	explore:
		'The current code, held constant over the sequence, decoded (thesis algorithm 4). Drag a slider: the motion follows.',
	grid: '5 × 5 decodes of the current code with two components set from −r σ to +r σ about the atlas mean: columns vary the first, rows the second (thesis fig. 8.3).',
	interpolate:
		'One continuous motion from code A to code B: the decoder receives the time-varying code (thesis algorithm 5). Left: A, middle: the blend, right: B.',
	styles:
		"Same code, every style, side by side (thesis figs. 8.4–8.7). DASAE: each style's mean style code from the atlas.",
	transfer:
		"DASAE style transfer: the content clip's content code with the style clip's style code. Left: content reconstruction, middle: transfer, right: style source; a dropped content clip shows itself on the left, its transfer as your clip + the change, and the plain decode at the far right.",
};

/** A file input behind a button, and the same drop target for a .bvh. */
function bvh_input(
	label: string,
	onFile: (file: File) => void,
	signal: AbortSignal,
): { button: HTMLButtonElement; input: HTMLInputElement } {
	const input = el('input', { type: 'file', accept: '.bvh', class: 'hidden', 'aria-label': label });
	const button = el('button', { type: 'button', title: `${label} (or drop a .bvh here)` }, 'BVH…');
	button.addEventListener('click', () => input.click(), { signal });
	input.addEventListener(
		'change',
		() => {
			const file = input.files?.[0];
			input.value = '';
			if (file !== undefined) onFile(file);
		},
		{ signal },
	);
	return { button, input };
}

/** Lets `zone` take a dropped file for itself (the page's drop target would open it as a clip). */
function drop_zone(zone: HTMLElement, onFile: (file: File) => void, signal: AbortSignal): void {
	const stop = (event: DragEvent) => {
		if (!event.dataTransfer?.types.includes('Files')) return;
		event.preventDefault();
		event.stopPropagation();
		zone.classList.toggle('dropping', event.type === 'dragenter' || event.type === 'dragover');
	};
	zone.addEventListener('dragenter', stop, { signal });
	zone.addEventListener('dragover', stop, { signal });
	zone.addEventListener('dragleave', () => zone.classList.remove('dropping'), { signal });
	zone.addEventListener(
		'drop',
		(event) => {
			stop(event);
			zone.classList.remove('dropping');
			const file = event.dataTransfer?.files[0];
			if (file !== undefined) onFile(file);
		},
		{ signal },
	);
}

function options(select: HTMLSelectElement, entries: [string, string][]): void {
	select.replaceChildren(...entries.map(([value, text]) => el('option', { value }, text)));
}

export class ExplorerPanel {
	readonly button: HTMLButtonElement;
	readonly element: HTMLElement;
	private readonly life = new Lifecycle();
	private readonly modelSelect: HTMLSelectElement;
	private readonly status: HTMLElement;
	private readonly runtimeBar: HTMLProgressElement;
	private readonly notice: HTMLElement;
	private readonly tabs = new Map<ExplorerMode, HTMLButtonElement>();
	private readonly sections = new Map<ExplorerMode, HTMLElement>();
	private readonly help: HTMLElement;
	private readonly body: HTMLElement;
	private readonly origin: HTMLElement;
	private readonly startPicker = new ClipPicker('Start from');
	private readonly interpPicker = new ClipPicker('Interpolation clip');
	private readonly contentPicker = new ClipPicker('Content clip');
	private readonly stylePicker = new ClipPicker('Style clip');
	private readonly styleRow: HTMLElement;
	private readonly styleSelect: HTMLSelectElement;
	private readonly frames: HTMLInputElement;
	private readonly seconds: HTMLOutputElement;
	private readonly basis: HTMLSelectElement;
	private readonly sliders: LatentSliders;
	private readonly styleBlock: HTMLElement;
	private readonly scatter: StyleScatter;
	private readonly grid: {
		basis: HTMLSelectElement;
		a: HTMLSelectElement;
		b: HTMLSelectElement;
		range: HTMLInputElement;
		inPlace: HTMLInputElement;
	};
	private readonly interp: {
		a: HTMLElement;
		b: HTMLElement;
		duration: HTMLInputElement;
		durationOut: HTMLOutputElement;
		curve: HTMLSelectElement;
	};
	private readonly transfer: {
		content: HTMLElement;
		style: HTMLElement;
		strength: HTMLInputElement;
		strengthOut: HTMLOutputElement;
		strengthNote: HTMLElement;
	};
	private readonly familiarity: { current: HTMLElement; content: HTMLElement; style: HTMLElement }; // readouts of encoded clips
	private readonly residual: { row: HTMLElement; toggle: HTMLInputElement }; // residual editing of a dropped clip
	private readonly codeText: HTMLTextAreaElement;
	private readonly recognised: HTMLElement;
	private readonly chmmVerdict: HTMLElement;
	private readonly exportButton: HTMLButtonElement;
	private readonly ownExportButton: HTMLButtonElement;
	private codeShown = '';
	private codeFormatted = ''; // the current code as text, formatted when it changes
	private drawn: unknown[] = []; // what the sliders and the code text were drawn from
	private readonly mount: () => void;

	constructor(
		toolbar: HTMLElement,
		parent: HTMLElement,
		private readonly store: Store,
		controller: ExplorerController,
	) {
		const signal = this.life.signal;
		const dispatch = store.dispatch.bind(store) as Store['dispatch'];
		const encode = (purpose: EncodePurpose) => (file: File) =>
			void file
				.text()
				.then((text) => controller.encodeBvh(text, file.name, purpose))
				.catch((error: Error) => dispatch('showError', { message: `${file.name}: ${error.message}` }));
		const button = (text: string, title: string, fn: () => void, cls = '') => {
			const b = el('button', { type: 'button', title, ...(cls ? { class: cls } : {}) }, text);
			this.life.listen(b, 'click', fn);
			return b;
		};

		this.button = el(
			'button',
			{
				type: 'button',
				class: 'explorer-toggle',
				'aria-pressed': 'false',
				title: 'Explore what the motion models learned: latent sliders, grids, interpolation, styles, style transfer',
			},
			'Explore',
		);
		this.life.append(toolbar, this.button);
		this.life.listen(this.button, 'click', () => dispatch('toggleExplorer'));

		// Header: model and status.
		this.modelSelect = el('select', { class: 'model-select', 'aria-label': 'Model' });
		this.life.listen(this.modelSelect, 'change', () => dispatch('selectModel', { id: this.modelSelect.value }));
		this.status = el('p', { class: 'detail status', role: 'status' });
		this.runtimeBar = el('progress', { class: 'runtime-progress', 'aria-label': 'Model runtime loaded', hidden: '' });
		this.notice = el('p', { class: 'notice explorer-notice', role: 'alert', hidden: '' });
		const close = button('×', 'Close the explorer', () => dispatch('toggleExplorer'), 'close');
		close.setAttribute('aria-label', 'Close the explorer');

		// Modes.
		const tablist = el('div', { class: 'mode-tabs', role: 'tablist', 'aria-label': 'Explorer mode' });
		for (const mode of EXPLORER_MODES) {
			const tab = el(
				'button',
				{ type: 'button', role: 'tab', 'aria-selected': 'false', 'data-mode': mode },
				MODE_LABELS[mode],
			);
			this.life.listen(tab, 'click', () => dispatch('setExplorerMode', { mode }));
			this.tabs.set(mode, tab);
			tablist.append(tab);
		}
		this.help = el('p', { class: 'detail help' });

		// Grid.
		this.grid = {
			basis: el('select', { 'aria-label': 'Grid axes are' }),
			a: el('select', { 'aria-label': 'Grid columns vary' }),
			b: el('select', { 'aria-label': 'Grid rows vary' }),
			range: el('input', { type: 'number', min: '0.5', max: '3', step: '0.5', 'aria-label': 'Grid range (σ)' }),
			inPlace: el('input', { type: 'checkbox', 'aria-label': 'Grid skeletons walk in place' }),
		};
		options(this.grid.basis, [
			['dims', 'dimensions'],
			['pca', 'principal directions'],
		]);
		this.life.listen(this.grid.basis, 'change', () =>
			dispatch('setGrid', { basis: this.grid.basis.value as 'dims' | 'pca' }),
		);
		const setAxes = () => dispatch('setGrid', { axes: [Number(this.grid.a.value), Number(this.grid.b.value)] });
		this.life.listen(this.grid.a, 'change', setAxes);
		this.life.listen(this.grid.b, 'change', setAxes);
		this.life.listen(this.grid.range, 'change', () => dispatch('setGrid', { range: Number(this.grid.range.value) }));
		this.life.listen(this.grid.inPlace, 'change', () => dispatch('setGrid', { inPlace: this.grid.inPlace.checked }));
		this.sections.set(
			'grid',
			el(
				'div',
				{ class: 'mode-section' },
				el('label', { class: 'field' }, 'Axes ', this.grid.basis),
				el('label', { class: 'field' }, 'Columns ', this.grid.a),
				el('label', { class: 'field' }, 'Rows ', this.grid.b),
				el('label', { class: 'field' }, 'Range ± ', this.grid.range, ' σ'),
				el('label', { class: 'option' }, this.grid.inPlace, ' in place (no root travel)'),
			),
		);

		// Interpolation.
		this.interp = {
			a: el('span', { class: 'source-label' }),
			b: el('span', { class: 'source-label' }),
			duration: el('input', { type: 'range', min: '1', max: '120', step: '1', 'aria-label': 'Transition (frames)' }),
			durationOut: el('output', { class: 'value' }),
			curve: el('select', { 'aria-label': 'Blend curve' }),
		};
		options(
			this.interp.curve,
			BLEND_CURVES.map((c) => [c, c]),
		);
		this.life.listen(this.interp.duration, 'input', () =>
			dispatch('setInterpolation', { duration: Number(this.interp.duration.value) }),
		);
		this.life.listen(this.interp.curve, 'change', () =>
			dispatch('setInterpolation', { curve: this.interp.curve.value as BlendCurve }),
		);
		const endRow = (end: 'a' | 'b') =>
			el(
				'div',
				{ class: 'source-row' },
				el('strong', {}, end.toUpperCase()),
				end === 'a' ? this.interp.a : this.interp.b,
				el(
					'span',
					{ class: 'buttons' },
					button('Current', `Code ${end.toUpperCase()} := the current code`, () =>
						dispatch('setInterpolationEnd', { end, from: 'current' }),
					),
					button('Sample', `Code ${end.toUpperCase()} := a new prior sample`, () =>
						dispatch('setInterpolationEnd', { end, from: 'sample' }),
					),
					button('Clip', `Code ${end.toUpperCase()} := the clip chosen below`, () => {
						const clip = this.interpPicker.selected();
						if (clip !== null) dispatch('setInterpolationEnd', { end, from: { clip } });
					}),
				),
			);
		this.sections.set(
			'interpolate',
			el(
				'div',
				{ class: 'mode-section' },
				endRow('a'),
				endRow('b'),
				this.interpPicker.element,
				el('label', { class: 'field' }, 'Transition ', this.interp.duration, this.interp.durationOut),
				el('label', { class: 'field' }, 'Curve ', this.interp.curve),
			),
		);

		this.sections.set('styles', el('div', { class: 'mode-section' }));

		// Style transfer (DASAE).
		this.transfer = {
			content: el('span', { class: 'source-label' }),
			style: el('span', { class: 'source-label' }),
			strength: el('input', {
				type: 'range',
				min: String(TRANSFER_STRENGTH.min),
				max: String(TRANSFER_STRENGTH.max),
				step: String(TRANSFER_STRENGTH.step),
				'aria-label': 'Transfer strength',
				title: "0: the content clip in its own style; 1: in the style clip's style; above 1: further that way",
			}),
			strengthOut: el('output', { class: 'value' }),
			strengthNote: el(
				'p',
				{ class: 'detail', hidden: '' },
				'Strength needs a content clip of its own (Use as content, or a BVH): the current code has no style code of its own to start from.',
			),
		};
		this.life.listen(this.transfer.strength, 'input', () =>
			dispatch('setTransferStrength', { strength: Number(this.transfer.strength.value) }),
		);
		const readout = (): HTMLElement => el('p', { class: 'detail familiarity', hidden: '' });
		this.familiarity = { current: readout(), content: readout(), style: readout() };
		const slot = (which: 'content' | 'style', picker: ClipPicker, label: HTMLElement) => {
			const file = bvh_input(`Encode a BVH as the ${which} source`, encode(which), signal);
			const zone = el(
				'div',
				{ class: 'source-slot', 'data-slot': which },
				el('div', { class: 'source-row' }, el('strong', {}, which === 'content' ? 'Content' : 'Style'), label),
				this.familiarity[which],
				picker.element,
				el(
					'span',
					{ class: 'buttons' },
					button(`Use as ${which}`, `The chosen atlas clip is the ${which} source`, () => {
						const clip = picker.selected();
						if (clip !== null) dispatch('setTransferSource', { slot: which, from: { clip } });
					}),
					file.button,
					file.input,
				),
			);
			drop_zone(zone, encode(which), signal);
			return zone;
		};
		this.sections.set(
			'transfer',
			el(
				'div',
				{ class: 'mode-section' },
				slot('content', this.contentPicker, this.transfer.content),
				slot('style', this.stylePicker, this.transfer.style),
				el('label', { class: 'field' }, 'Strength ', this.transfer.strength, this.transfer.strengthOut),
				this.transfer.strengthNote,
			),
		);

		// The current code.
		this.origin = el('span', { class: 'origin' });
		const startFile = bvh_input('Encode a BVH as the current code', encode('current'), signal);
		this.styleSelect = el('select', { 'aria-label': 'Style' });
		this.life.listen(this.styleSelect, 'change', () => dispatch('setStyle', { style: Number(this.styleSelect.value) }));
		this.styleRow = el('label', { class: 'field' }, 'Style ', this.styleSelect);
		this.frames = el('input', {
			type: 'number',
			min: String(MIN_FRAMES),
			max: String(MAX_FRAMES),
			step: '10',
			'aria-label': 'Sequence length (frames)',
		});
		this.seconds = el('output', { class: 'value' });
		this.life.listen(this.frames, 'change', () => dispatch('setFrames', { frames: Number(this.frames.value) }));
		this.basis = el('select', { 'aria-label': 'Sliders move along' });
		options(this.basis, [
			['dims', 'latent dimensions'],
			['pca', 'principal directions (atlas PCA)'],
		]);
		this.life.listen(this.basis, 'change', () =>
			dispatch('setSliderBasis', { basis: this.basis.value as 'dims' | 'pca' }),
		);
		this.sliders = this.life.own(new LatentSliders(store));
		this.scatter = this.life.own(new StyleScatter(store));
		this.styleBlock = el(
			'div',
			{ class: 'style-block' },
			el('h3', { class: 'section-title' }, 'Style code'),
			this.sliders.styleElement,
			this.scatter.element,
		);
		const startZone = el(
			'div',
			{ class: 'source-slot', 'data-slot': 'current' },
			this.startPicker.element,
			el(
				'span',
				{ class: 'buttons' },
				button('Use clip', "Start from the chosen clip's code (its central window, from the atlas)", () => {
					const clip = this.startPicker.selected();
					if (clip !== null) dispatch('useAtlasClip', { clip });
				}),
				startFile.button,
				startFile.input,
			),
		);
		drop_zone(startZone, encode('current'), signal);
		const residualToggle = el('input', { type: 'checkbox', 'aria-label': 'Keep my clip (residual edits)' });
		this.life.listen(residualToggle, 'change', () => dispatch('setResidual', { on: residualToggle.checked }));
		this.residual = {
			toggle: residualToggle,
			row: el(
				'div',
				{ class: 'residual', hidden: '' },
				el('label', { class: 'option' }, residualToggle, ' keep my clip (residual edits)'),
				el(
					'p',
					{ class: 'detail' },
					"Edits change your clip by what the model changes — your clip + (the edited decode − the model's " +
						'reconstruction of your clip) — so its own detail survives; the plain decode is shown beside it. ' +
						'Off: the plain decode alone.',
				),
			),
		};
		const codeSection = el(
			'section',
			{ class: 'code-section' },
			el('h3', { class: 'section-title' }, 'Code'),
			el('p', { class: 'detail' }, 'From: ', this.origin),
			this.familiarity.current,
			this.residual.row,
			el(
				'div',
				{ class: 'buttons' },
				button(
					'Sample from prior',
					"A new code from the model's prior (SAE: the Gaussian fitted to training codes)",
					() => dispatch('sampleCode'),
				),
				button('Reset', 'Back to the atlas mean code', () => dispatch('resetCode')),
			),
			el('p', { class: 'detail' }, 'Start from a real clip (by content and style) or a dropped BVH:'),
			startZone,
			this.styleRow,
			el('label', { class: 'field' }, 'Length ', this.frames, ' frames ', this.seconds),
			el('label', { class: 'field' }, 'Sliders ', this.basis),
			this.sliders.element,
			this.styleBlock,
		);

		// Output.
		this.exportButton = button(
			'Export BVH',
			'Download the motion on screen (the highlighted skeleton) as BVH of the dataset skeleton; ' +
				'the file name carries the model and the data licence',
			() => this.exportBvh(false),
		);
		this.ownExportButton = button(
			'Export on own skeleton',
			'Download the motion on screen on the skeleton of the BVH it was ' +
				'encoded from (its frame rate, units and up axis); the file name carries the model and the data licence',
			() => this.exportBvh(true),
		);
		this.codeText = el('textarea', {
			class: 'code-text',
			rows: '3',
			spellcheck: 'false',
			'aria-label': 'Latent code as text',
		});
		const copy = button(
			'Copy code',
			'Copy the current code as text, to share or reproduce this motion',
			() => void this.copyCode(),
		);
		const apply = button('Apply pasted code', 'Decode the code pasted into the box above', () => this.applyCode());
		this.recognised = el('p', { class: 'recognised', hidden: '' });
		this.chmmVerdict = el('p', { class: 'chmm-verdict', hidden: '' });
		const outputSection = el(
			'section',
			{ class: 'output-section' },
			el('h3', { class: 'section-title' }, 'Output'),
			el('div', { class: 'buttons' }, this.exportButton, this.ownExportButton),
			el(
				'p',
				{ class: 'detail' },
				'BVH files name the model and the licence in the file name (Blender and three.js reject comment lines).',
			),
			this.codeText,
			el('div', { class: 'buttons' }, copy, apply),
			this.recognised,
			this.chmmVerdict,
		);

		this.body = el(
			'div',
			{ class: 'explorer-body' },
			tablist,
			this.help,
			...this.sections.values(),
			codeSection,
			outputSection,
		);
		this.element = el(
			'aside',
			{ class: 'panel side-panel explorer-panel', 'aria-label': 'Latent explorer', hidden: '' },
			el('div', { class: 'explorer-head' }, el('h2', {}, 'Latent explorer'), close),
			el('label', { class: 'field' }, 'Model ', this.modelSelect),
			this.status,
			this.runtimeBar,
			this.notice,
			this.body,
			el(
				'p',
				{ class: 'explorer-attribution' },
				'Models trained on Bandai-Namco-Research-Motiondataset-2 · CC BY-NC 4.0 · non-commercial use only; ' +
					"some also on other people's motion (their sources in About).",
			),
		);
		// Mounted on first opening: until then the page has only the Open… file input.
		this.mount = () => {
			if (this.element.parentElement === null) parent.append(this.element);
		};
		this.life.defer(() => this.element.remove());

		this.life.follow(store, (state, previous) => this.update(state, previous));
	}

	dispose(): void {
		this.life.dispose();
	}

	/** Hidden while another mode (IK) has the viewport. */
	setSuspended(suspended: boolean): void {
		this.element.classList.toggle('suspended', suspended);
	}

	get scatterView(): StyleScatter {
		return this.scatter;
	}

	private update(state: AppState, previous: AppState | null): void {
		const e = state.explorer,
			p = previous?.explorer ?? null;
		if (p !== null && e === p && state.analyse.explorerVerdict === previous!.analyse.explorerVerdict) return;
		this.button.setAttribute('aria-pressed', String(e.active));
		this.element.hidden = !e.active;
		if (!e.active) return;
		this.mount();
		const model = explorer_model(e);

		if (p === null || e.models !== p.models || e.unavailable !== p.unavailable || e.modelId !== p.modelId) {
			this.modelSelect.replaceChildren(
				...e.models.map((m) => {
					const reason = e.unavailable[m.id];
					const option = el('option', { value: m.id }, `${model_label(m)} · ${m.id}${reason ? ' (unavailable)' : ''}`);
					if (reason) option.title = reason;
					return option;
				}),
			);
			this.modelSelect.value = e.modelId ?? '';
			this.modelSelect.disabled = e.models.length === 0;
		}

		let status = '';
		if (e.manifestError !== null) status = `No models: ${e.manifestError}`;
		else if (model === null) status = e.models.length === 0 ? 'Loading the manifest…' : 'Choose a model.';
		else if (e.unavailable[model.id]) status = `${model.id} is unavailable: ${e.unavailable[model.id]}`;
		else if (e.loading && !e.runtime.ready && e.runtime.total > 0) {
			const mb = (bytes: number) => (bytes / 1e6).toFixed(1);
			status =
				e.runtime.loaded < e.runtime.total
					? `Loading the model runtime: ${mb(e.runtime.loaded)} of ${mb(e.runtime.total)} MB…`
					: 'Starting the model runtime…';
		} else if (e.loading) status = `Loading ${model.id}…`;
		else if (e.atlas !== null) {
			const code =
				KINDS[model.kind].style === 'code'
					? `content ${model.latentDim}-D + style ${model.styleCodeDim}-D`
					: `${model.latentDim}-D code`;
			status = `${model_label(model)}: ${code}, atlas of ${e.atlas.clips.length} clips; prior ${model.prior === 'code_gaussian' ? 'Gaussian fitted to codes' : 'N(0, I)'}.`;
			if (model.recipe !== null) status += ` Training: ${model.recipe}.`;
		}
		this.status.textContent = status;
		this.runtimeBar.hidden = e.runtime.ready || e.runtime.total === 0 || e.manifestError !== null;
		this.runtimeBar.max = Math.max(1, e.runtime.total);
		this.runtimeBar.value = e.runtime.loaded;
		this.status.classList.toggle('bad', e.manifestError !== null || (model !== null && model.id in e.unavailable));
		this.notice.hidden = e.notice === null;
		this.notice.textContent = e.notice ?? '';
		const ready = model !== null && e.atlas !== null && !e.loading && !(model.id in e.unavailable);
		this.body.hidden = !ready;
		if (!ready || model === null || e.atlas === null) return;

		const kind = KINDS[model.kind];
		for (const [mode, tab] of this.tabs) {
			const usable = mode === 'styles' ? kind.decodesEachStyle : mode === 'transfer' ? kind.transfersStyle : true;
			tab.disabled = !usable;
			tab.title = usable
				? MODE_HELP[mode]
				: mode === 'styles'
					? 'Needs a model conditioned on style (CASAE, ASFSAE) or DASAE'
					: 'Needs a DASAE model';
			tab.setAttribute('aria-selected', String(mode === e.mode));
		}
		for (const [mode, section] of this.sections) section.hidden = mode !== e.mode;
		this.help.textContent = MODE_HELP[e.mode];

		if (p === null || e.atlas !== p.atlas) {
			for (const picker of [this.startPicker, this.interpPicker, this.contentPicker, this.stylePicker])
				picker.setAtlas(e.atlas);
			options(
				this.styleSelect,
				model.styles.map((s, i) => [String(i), s]),
			);
		}
		this.origin.textContent = e.origin;
		this.styleRow.hidden = kind.style === 'none';
		this.styleSelect.value = String(e.style);
		if (document.activeElement !== this.frames) this.frames.value = String(e.frames);
		this.seconds.value = `(${(e.frames / model.fps).toFixed(1)} s)`;
		this.basis.value = e.basis;
		// The sliders and the code text follow the code alone: redrawn when what they show changed
		// since they were last drawn (not since the previous state: this returns early while loading).
		const drawn = [e.code, e.styleCode, e.basis, e.atlas, e.frames, e.style, model.id];
		const redraw = drawn.some((v, i) => v !== this.drawn[i]);
		this.drawn = drawn;
		if (redraw) this.sliders.update(e);
		this.styleBlock.hidden = kind.style !== 'code';
		if (kind.style === 'code') this.scatter.update(e, model.styles);

		// Grid controls.
		if (p === null || e.atlas !== p.atlas || e.grid.basis !== p.grid.basis) {
			const count = e.grid.basis === 'pca' ? e.atlas.pca.count : e.atlas.contentDim;
			const axes: [string, string][] = Array.from({ length: count }, (_, i) => [
				String(i),
				e.grid.basis === 'pca' ? `PC${i + 1}` : `z${i + 1}`,
			]);
			options(this.grid.a, axes);
			options(this.grid.b, axes);
		}
		this.grid.basis.value = e.grid.basis;
		this.grid.a.value = String(e.grid.axes[0]);
		this.grid.b.value = String(e.grid.axes[1]);
		if (document.activeElement !== this.grid.range) this.grid.range.value = String(e.grid.range);
		this.grid.inPlace.checked = e.grid.inPlace;

		// Interpolation controls.
		this.interp.a.textContent = e.interp.a?.label ?? 'current code';
		this.interp.b.textContent = e.interp.b?.label ?? 'current code';
		this.interp.duration.max = String(e.frames);
		this.interp.duration.value = String(Math.min(e.interp.duration, e.frames));
		this.interp.durationOut.value = `${Math.min(e.interp.duration, e.frames)} frames`;
		this.interp.curve.value = e.interp.curve;

		this.transfer.content.textContent = e.transfer.content?.label ?? 'current code';
		this.transfer.style.textContent = e.transfer.style?.label ?? 'current style code';
		this.transfer.strength.value = String(e.transfer.strength);
		this.transfer.strengthOut.value = e.transfer.strength.toFixed(2);
		this.transfer.strengthNote.hidden = e.transfer.content !== null || e.transfer.strength === 1;
		show_familiarity(this.familiarity.current, e.familiarity, model);
		this.residual.row.hidden = e.anchor === null || e.mode === 'interpolate';
		this.residual.toggle.checked = e.residual;
		show_familiarity(this.familiarity.content, e.transfer.content?.familiarity ?? null, model);
		show_familiarity(this.familiarity.style, e.transfer.style?.familiarity ?? null, model);

		// Output.
		this.exportButton.disabled = e.scene === null;
		this.ownExportButton.hidden = own_skeleton_of(e) === null;
		this.ownExportButton.disabled = e.scene === null;
		if (redraw) {
			const transfer = e.mode === 'transfer' && kind.transfersStyle;
			this.codeFormatted =
				e.code === null
					? ''
					: format_code({
							model: model.id,
							frames: e.frames,
							latent: e.code,
							style: kind.style === 'one-hot' ? model.styles[e.style] : null,
							styleCode: kind.style === 'code' ? (transfer ? transfer_style_code(e) : e.styleCode) : null,
							transferStrength: transfer ? e.transfer.strength : null,
						});
		}
		const text = this.codeFormatted;
		if (text !== this.codeShown && document.activeElement !== this.codeText) {
			this.codeText.value = text;
			this.codeShown = text;
		}
		this.recognised.hidden = e.classifier === null || e.recognised === null;
		if (e.recognised !== null) {
			const { style, probability, content } = e.recognised;
			this.recognised.textContent =
				`Style classifier recognises: ${style} (${(100 * probability).toFixed(0)} %)` +
				(content === null
					? ''
					: ` · content classifier: ${content.label} (${(100 * content.probability).toFixed(0)} %)`);
		}
		const verdict = state.analyse.explorerVerdict;
		this.chmmVerdict.hidden = verdict === null;
		if (verdict !== null)
			this.chmmVerdict.textContent = verdict_text(verdict, e.classifier === null ? null : e.recognised);
	}

	/** The current code as text (what the box shows). */
	get shownCode(): string {
		return this.codeShown;
	}

	private async copyCode(): Promise<void> {
		this.codeText.value = this.codeShown;
		this.codeText.select();
		try {
			await navigator.clipboard.writeText(this.codeShown);
			this.store.dispatch('explorerNotice', { message: null });
		} catch {
			// No clipboard permission: the text is selected in the box for Ctrl+C.
		}
	}

	applyCode(text = this.codeText.value): void {
		try {
			this.store.dispatch('applyCode', { shared: parse_code(text) });
		} catch (error) {
			this.store.dispatch('explorerNotice', { message: (error as Error).message });
		}
		this.codeText.blur();
	}

	/**
	 * BVH text of the main view and its file name, on the dataset skeleton or (`ownSkeleton`)
	 * on the user's the motion came from; null when nothing is decoded or there is no such skeleton.
	 */
	exportText(ownSkeleton = false): { text: string; name: string } | null {
		const state = this.store.getState(),
			e = state.explorer,
			model = explorer_model(e),
			own = own_skeleton_of(e);
		if (e.scene === null || state.dataset === null || model === null || (ownSkeleton && own === null)) return null;
		const view = e.scene.views[e.scene.main];
		const tag =
			KINDS[model.kind].style === 'one-hot'
				? model.styles[e.style]
				: e.mode === 'transfer'
					? e.transfer.strength === 1
						? 'transfer'
						: `transfer-strength-${e.transfer.strength.toFixed(2)}`
					: e.mode === 'interpolate'
						? 'interpolation'
						: null;
		if (ownSkeleton && own !== null) {
			return {
				text: clip_bvh_on_own_skeleton(state.dataset, view.clip, own),
				name: export_file_name(model.id, tag, own.source),
			};
		}
		return { text: clip_bvh(state.dataset, view.clip), name: export_file_name(model.id, tag) };
	}

	private exportBvh(ownSkeleton: boolean): void {
		const out = this.exportText(ownSkeleton);
		if (out !== null) download_text(out.text, out.name);
	}
}
