/**
 * The Analyse panel: a toolbar toggle and a list of what the CHMMs (thesis chapter 4) make of
 * the motion on screen — each content's posterior with the style unknown (eq. 4.5) and the
 * style that fits it best, and a flag when the clip is unlike any trained content. It shows
 * `state.analyse` and dispatches actions; scoring is controller.ts's.
 */
import { el } from '../dom';
import { Lifecycle } from '../lifecycle';
import type { AppState } from '../state';
import type { Store } from '../store';
import type { AnalyseResult, AnalyseState } from './analyse_state';
import './analyse.css';

const TOGGLE_TITLE = 'Classify the motion on screen with the contextual HMMs (thesis chapter 4)';
const SHOWN = 5; // contents listed
const SVG = 'http://www.w3.org/2000/svg';
const PLOT = 160; // px, the θ plot's side

/** The learned style vectors (labelled dots) and the clip's θ (a ring) on the first two θ axes, fitted to the plot. */
function theta_points(r: AnalyseResult): SVGElement[] {
	const points = [...r.styleThetas.map((s) => s.theta), r.theta];
	const axis = (i: number) => points.map((p) => p[i] ?? 0);
	const [xs, ys] = [axis(0), axis(1)];
	const span = Math.max(Math.max(...xs) - Math.min(...xs), Math.max(...ys) - Math.min(...ys), 1e-9);
	const at = (p: number[]): [number, number] => [
		16 + ((p[0] - Math.min(...xs)) / span) * (PLOT - 32),
		PLOT - 16 - (((p[1] ?? 0) - Math.min(...ys)) / span) * (PLOT - 32),
	];
	const shape = (tag: string, attributes: Record<string, string>, text?: string): SVGElement => {
		const node = document.createElementNS(SVG, tag);
		for (const [k, v] of Object.entries(attributes)) node.setAttribute(k, v);
		if (text !== undefined) node.textContent = text;
		return node;
	};
	const [cx, cy] = at(r.theta);
	return [
		...r.styleThetas.flatMap(({ style, theta }) => {
			const [x, y] = at(theta);
			return [
				shape('circle', { cx: String(x), cy: String(y), r: '3', class: 'analyse-style-dot' }),
				shape('text', { x: String(x + 5), y: String(y + 3), class: 'analyse-style-label' }, style),
			];
		}),
		shape('circle', { cx: String(cx), cy: String(cy), r: '6', class: 'analyse-clip-theta' }),
	];
}

export class AnalysePanel {
	readonly button: HTMLButtonElement;
	readonly element: HTMLElement;
	private readonly status: HTMLElement;
	private readonly list: HTMLOListElement;
	private readonly familiar: HTMLElement;
	private readonly thetaLine: HTMLElement;
	private readonly thetaPlot: SVGSVGElement;
	private readonly life = new Lifecycle();

	constructor(toolbar: HTMLElement, parent: HTMLElement, store: Store) {
		this.button = el(
			'button',
			{ type: 'button', class: 'analyse-toggle', 'aria-pressed': 'false', title: TOGGLE_TITLE },
			'Analyse',
		);
		this.life.append(toolbar, this.button);
		this.status = el('p', { class: 'detail analyse-status', role: 'status' });
		this.list = el('ol', { class: 'analyse-contents' });
		this.familiar = el('p', { class: 'analyse-familiar' });
		this.thetaLine = el('p', { class: 'detail analyse-theta' });
		this.thetaPlot = document.createElementNS(SVG, 'svg');
		this.thetaPlot.setAttribute('class', 'analyse-theta-plot');
		this.thetaPlot.setAttribute('viewBox', `0 0 ${PLOT} ${PLOT}`);
		this.thetaPlot.setAttribute('aria-label', "the clip's θ among the learned style vectors");
		this.element = el(
			'section',
			{ class: 'panel side-panel analyse-panel', 'aria-label': 'Analyse', hidden: '' },
			el('h2', {}, 'Analyse'),
			this.status,
			this.list,
			this.familiar,
			this.thetaLine,
			this.thetaPlot,
		);
		this.life.append(parent, this.element);
		this.life.listen(this.button, 'click', () => store.dispatch('toggleAnalyse'));
		this.life.follow(store, (state) => this.render(state));
	}

	dispose(): void {
		this.life.dispose();
	}

	private render(state: AppState): void {
		const a = state.analyse;
		this.button.disabled = a.model.status === 'unavailable';
		this.button.title = a.model.status === 'unavailable' ? `Analyse is unavailable: ${a.model.reason}` : TOGGLE_TITLE;
		this.button.setAttribute('aria-pressed', String(a.open));
		this.element.hidden = !a.open;
		if (!a.open) return;
		this.status.textContent = status_line(a);
		this.list.replaceChildren(
			...(a.result?.contents.slice(0, SHOWN) ?? []).map((c) =>
				el(
					'li',
					{ class: 'analyse-content', 'data-content': c.name },
					el('span', { class: 'analyse-name' }, c.name),
					el('span', { class: 'analyse-posterior' }, `${(100 * c.posterior).toFixed(1)} %`),
					el('span', { class: 'detail' }, ` best style ${c.bestStyle}`),
				),
			),
		);
		const r = a.result;
		this.familiar.hidden = r === null;
		this.familiar.classList.toggle('analyse-unfamiliar', r?.outOfSet ?? false);
		this.familiar.textContent =
			r === null
				? ''
				: r.outOfSet
					? `Unlike any trained content: ${r.bestPerFrame.toFixed(1)} per frame, below the threshold ${r.threshold.toFixed(1)}.`
					: `Familiar: ${r.bestPerFrame.toFixed(1)} per frame (threshold ${r.threshold.toFixed(1)}).`;
		this.thetaLine.hidden = r === null;
		this.thetaLine.textContent =
			r === null
				? ''
				: `Style vector fitted to the clip (eq. 4.7): θ = (${r.theta.map((v) => v.toFixed(2)).join(', ')}), nearest learned style ${r.nearestStyle}.`;
		this.thetaPlot.replaceChildren(...(r === null ? [] : theta_points(r)));
	}
}

function status_line(a: AnalyseState): string {
	if (a.model.status === 'loading') return 'Loading the CHMMs…';
	if (a.model.status === 'unavailable') return `Unavailable: ${a.model.reason}`;
	if (a.error !== null) return a.error;
	if (a.result === null) return 'Nothing to analyse yet.';
	return `${a.result.clip}: content with the style unknown (${a.result.modelId}, ${a.result.ms.toFixed(1)} ms)`;
}
