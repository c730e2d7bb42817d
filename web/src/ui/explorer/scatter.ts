/**
 * The DASAE style codes of the atlas as a 2-D scatter coloured by style label (thesis
 * fig. 8.9); clicking picks the style code under the pointer (the two plotted dimensions;
 * any others keep their values). With k > 2 the plotted pair is chosen.
 */
import type { Atlas } from '../../model/atlas';
import { el } from '../dom';
import type { Store } from '../store';
import type { ExplorerState } from './explorer_state';

export const STYLE_COLORS = ['#ff7a2f', '#4c8dff', '#6fcf97', '#f2c94c', '#bb6bd9', '#56ccf2', '#eb5757', '#9aa4b5'];
const SIZE = 232; // CSS pixels
const MARGIN = 10;

export class StyleScatter {
	readonly element: HTMLElement;
	private readonly canvas: HTMLCanvasElement;
	private readonly legend: HTMLElement;
	private readonly axisX: HTMLSelectElement;
	private readonly axisY: HTMLSelectElement;
	private atlas: Atlas | null = null;
	private styles: string[] = [];
	private base: ImageBitmap | HTMLCanvasElement | null = null;
	private bounds = { x0: 0, x1: 1, y0: 0, y1: 1 };
	private axes: [number, number] = [0, 1];
	private current: Float32Array | null = null;
	private readonly abort = new AbortController();

	constructor(private readonly store: Store) {
		const ratio = Math.min(window.devicePixelRatio || 1, 2);
		this.canvas = el('canvas', {
			class: 'scatter',
			width: String(SIZE * ratio),
			height: String(SIZE * ratio),
			role: 'img',
			'aria-label': 'Atlas style codes coloured by style; click to pick a style code',
		});
		this.canvas.style.width = this.canvas.style.height = `${SIZE}px`;
		this.legend = el('div', { class: 'legend' });
		this.axisX = el('select', { 'aria-label': 'scatter x axis' });
		this.axisY = el('select', { 'aria-label': 'scatter y axis' });
		this.element = el(
			'div',
			{ class: 'scatter-box' },
			el('div', { class: 'axes', hidden: '' }, 'axes ', this.axisX, ' × ', this.axisY),
			this.canvas,
			this.legend,
		);
		const signal = this.abort.signal;
		this.canvas.addEventListener('click', (event) => this.pick(event), { signal });
		for (const select of [this.axisX, this.axisY]) {
			select.addEventListener(
				'change',
				() => {
					this.axes = [Number(this.axisX.value), Number(this.axisY.value)];
					this.drawBase();
					this.draw();
				},
				{ signal },
			);
		}
	}

	dispose(): void {
		this.abort.abort();
	}

	update(e: ExplorerState, styles: string[]): void {
		if (e.atlas !== this.atlas) {
			this.atlas = e.atlas;
			this.styles = styles;
			this.axes = [0, 1];
			const k = e.atlas?.styleCodeDim ?? 0;
			const options = () => Array.from({ length: k }, (_, d) => el('option', { value: String(d) }, `s${d + 1}`));
			this.axisX.replaceChildren(...options());
			this.axisY.replaceChildren(...options());
			this.axisX.value = '0';
			this.axisY.value = '1';
			(this.element.firstElementChild as HTMLElement).hidden = k <= 2;
			this.legend.replaceChildren(
				...styles.map((s, i) =>
					el('span', { class: 'key' }, el('i', { style: `background:${STYLE_COLORS[i % STYLE_COLORS.length]}` }), s),
				),
			);
			this.drawBase();
		}
		if (e.styleCode !== this.current) {
			this.current = e.styleCode;
			this.draw();
		}
	}

	/** The plotted position of the current style code, in CSS pixels of the canvas (for tests). */
	markerAt(): { x: number; y: number } | null {
		if (this.current === null) return null;
		return this.toPixel(this.current[this.axes[0]], this.current[this.axes[1]]);
	}

	/** Canvas CSS pixel of style-code coordinates (x, y). */
	toPixel(x: number, y: number): { x: number; y: number } {
		const { x0, x1, y0, y1 } = this.bounds,
			span = SIZE - 2 * MARGIN;
		return { x: MARGIN + ((x - x0) / (x1 - x0)) * span, y: SIZE - MARGIN - ((y - y0) / (y1 - y0)) * span };
	}

	private fromPixel(px: number, py: number): [number, number] {
		const { x0, x1, y0, y1 } = this.bounds,
			span = SIZE - 2 * MARGIN;
		return [x0 + ((px - MARGIN) / span) * (x1 - x0), y0 + ((SIZE - MARGIN - py) / span) * (y1 - y0)];
	}

	private pick(event: MouseEvent): void {
		if (this.current === null) return;
		const box = this.canvas.getBoundingClientRect();
		const [x, y] = this.fromPixel(
			((event.clientX - box.left) / box.width) * SIZE,
			((event.clientY - box.top) / box.height) * SIZE,
		);
		const next = Float32Array.from(this.current);
		next[this.axes[0]] = x;
		next[this.axes[1]] = y;
		this.store.dispatch('setStyleCode', { styleCode: next });
	}

	/** The points, drawn once per atlas and axis pair. */
	private drawBase(): void {
		const atlas = this.atlas;
		this.base = null;
		if (atlas === null || atlas.styleCodeDim < 1) return;
		const { codeDim, contentDim } = atlas,
			[ax, ay] = this.axes,
			rows = atlas.stridedClip.length;
		const px = (r: number) => atlas.strided[r * codeDim + contentDim + ax];
		const py = (r: number) => atlas.strided[r * codeDim + contentDim + (atlas.styleCodeDim > 1 ? ay : ax)];
		let x0 = Infinity,
			x1 = -Infinity,
			y0 = Infinity,
			y1 = -Infinity;
		for (let r = 0; r < rows; r++) {
			x0 = Math.min(x0, px(r));
			x1 = Math.max(x1, px(r));
			y0 = Math.min(y0, py(r));
			y1 = Math.max(y1, py(r));
		}
		const padX = (x1 - x0) * 0.05 || 1,
			padY = (y1 - y0) * 0.05 || 1;
		this.bounds = { x0: x0 - padX, x1: x1 + padX, y0: y0 - padY, y1: y1 + padY };
		const layer = document.createElement('canvas');
		layer.width = this.canvas.width;
		layer.height = this.canvas.height;
		const g = layer.getContext('2d')!,
			ratio = layer.width / SIZE;
		g.scale(ratio, ratio);
		g.fillStyle = '#151920';
		g.fillRect(0, 0, SIZE, SIZE);
		g.globalAlpha = 0.55;
		for (let r = 0; r < rows; r++) {
			const s = this.styles.indexOf(atlas.clips[atlas.stridedClip[r]].style);
			g.fillStyle = STYLE_COLORS[(s < 0 ? 7 : s) % STYLE_COLORS.length];
			const p = this.toPixel(px(r), py(r));
			g.fillRect(p.x - 1, p.y - 1, 2, 2);
		}
		this.base = layer;
	}

	private draw(): void {
		const g = this.canvas.getContext('2d')!,
			ratio = this.canvas.width / SIZE;
		g.setTransform(1, 0, 0, 1, 0, 0);
		g.clearRect(0, 0, this.canvas.width, this.canvas.height);
		if (this.base !== null) g.drawImage(this.base, 0, 0);
		const at = this.markerAt();
		if (at === null) return;
		g.scale(ratio, ratio);
		g.strokeStyle = '#ffffff';
		g.lineWidth = 2;
		g.beginPath();
		g.arc(at.x, at.y, 6, 0, 2 * Math.PI);
		g.stroke();
	}
}
