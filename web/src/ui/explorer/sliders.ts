/**
 * A slider for every latent dimension (range ±3σ of the atlas statistics, value shown), or
 * for every principal direction of the atlas PCA; for DASAE also one per style-code
 * dimension. Dragging dispatches setLatent / setPcaCoord / setStyleCodeDim; the decoder
 * catches up with latest-request-wins scheduling (explorer/controller.ts).
 */
import type { Atlas } from '../../model/atlas';
import { dim_range, pca_coords, pca_range } from '../../model/latent';
import { el } from '../dom';
import type { Store } from '../store';
import type { ExplorerState, SliderBasis } from './explorer_state';

const STEPS = 1000;

interface Row {
	input: HTMLInputElement;
	output: HTMLOutputElement;
	shown: number; // the value last written (writing a range input's value restyles it)
}

function slider_row(
	list: HTMLElement,
	name: string,
	title: string,
	[min, max]: [number, number],
	onInput: (v: number) => void,
	signal: AbortSignal,
): Row {
	const input = el('input', {
		type: 'range',
		min: String(min),
		max: String(max),
		step: String((max - min) / STEPS),
		'aria-label': name,
		title,
	});
	const output = el('output', { class: 'value' });
	input.addEventListener('input', () => onInput(Number(input.value)), { signal });
	list.append(el('label', { class: 'slider-row', title }, el('span', { class: 'name' }, name), input, output));
	return { input, output, shown: NaN };
}

function show(row: Row, value: number): void {
	if (value === row.shown) return;
	const text = value.toFixed(2);
	if (row.output.value !== text) row.output.value = text;
	if (document.activeElement === row.input) return; // the user is dragging it: it shows the value already
	row.input.value = String(value);
	row.shown = value;
}

export class LatentSliders {
	readonly element: HTMLElement;
	readonly styleElement: HTMLElement;
	private readonly list: HTMLElement;
	private readonly styleList: HTMLElement;
	private rows: Row[] = [];
	private styleRows: Row[] = [];
	private built: { atlas: Atlas; basis: SliderBasis } | null = null;
	private abort = new AbortController();

	constructor(private readonly store: Store) {
		this.list = el('div', { class: 'slider-list', role: 'group', 'aria-label': 'Latent code' });
		this.styleList = el('div', { class: 'slider-list', role: 'group', 'aria-label': 'Style code' });
		this.element = this.list;
		this.styleElement = this.styleList;
	}

	dispose(): void {
		this.abort.abort();
	}

	update(e: ExplorerState): void {
		const atlas = e.atlas;
		if (atlas === null || e.code === null) {
			if (this.built !== null) this.clear();
			return;
		}
		if (this.built?.atlas !== atlas || this.built.basis !== e.basis) this.build(atlas, e.basis);
		if (e.basis === 'pca') {
			const coords = pca_coords(atlas, e.code);
			this.rows.forEach((row, p) => {
				show(row, coords[p]);
			});
		} else {
			this.rows.forEach((row, d) => {
				show(row, e.code![d]);
			});
		}
		if (e.styleCode !== null)
			this.styleRows.forEach((row, d) => {
				show(row, e.styleCode![d]);
			});
	}

	private clear(): void {
		this.abort.abort();
		this.abort = new AbortController();
		this.list.replaceChildren();
		this.styleList.replaceChildren();
		this.rows = [];
		this.styleRows = [];
		this.built = null;
	}

	private build(atlas: Atlas, basis: SliderBasis): void {
		this.clear();
		const signal = this.abort.signal,
			store = this.store;
		if (basis === 'pca') {
			for (let p = 0; p < atlas.pca.count; p++) {
				const share = (100 * atlas.pca.explained[p]).toFixed(1);
				this.rows.push(
					slider_row(
						this.list,
						`PC${p + 1}`,
						`principal direction ${p + 1} of the atlas codes (${share} % of their variance); ±3σ`,
						pca_range(atlas, p),
						(value) => store.dispatch('setPcaCoord', { index: p, value }),
						signal,
					),
				);
			}
		} else {
			for (let d = 0; d < atlas.contentDim; d++) {
				this.rows.push(
					slider_row(
						this.list,
						`z${d + 1}`,
						`latent dimension ${d + 1}; range: atlas mean ± 3σ`,
						dim_range(atlas, d),
						(value) => store.dispatch('setLatent', { dim: d, value }),
						signal,
					),
				);
			}
		}
		for (let k = 0; k < atlas.styleCodeDim; k++) {
			this.styleRows.push(
				slider_row(
					this.styleList,
					`s${k + 1}`,
					`style-code dimension ${k + 1}; range: atlas mean ± 3σ`,
					dim_range(atlas, atlas.contentDim + k),
					(value) => store.dispatch('setStyleCodeDim', { dim: k, value }),
					signal,
				),
			);
		}
		this.built = { atlas, basis };
	}
}
