/**
 * The About panel: what Motion Lab is, how to drive the viewer, which runtime decodes the
 * models and why (model/backend.ts), and the data attribution the dataset's licence
 * requires wherever models or priors trained on it are used.
 */
import { backend_text } from '../model/backend';
import type { Attribution } from '../model/manifest';
import type { AppState } from './state';
import { el } from './dom';
import { Lifecycle } from './lifecycle';
import type { Store } from './store';

export const ATTRIBUTION =
	'Models and priors trained on Bandai-Namco-Research-Motiondataset-2 (Kobayashi et al. 2023, arXiv 2306.08861), ' +
	'CC BY-NC 4.0 — non-commercial use only.';

const CONTROLS: [string, string][] = [
	['Drag / right-drag / wheel', 'orbit / pan / zoom the camera'],
	['Space', 'play or pause'],
	['← →', 'previous / next frame'],
	['Home End', 'first / last frame'],
	['L  F', 'loop  /  camera follows the character'],
	['O', 'open a .bvh file (or drop one onto the page)'],
	['Esc', 'dismiss an error, close this panel'],
];

export class AboutPanel {
	readonly button: HTMLButtonElement;
	readonly element: HTMLElement;
	private readonly source: HTMLElement;
	private readonly backend: HTMLElement;
	private readonly life = new Lifecycle();

	constructor(toolbar: HTMLElement, parent: HTMLElement, store: Store) {
		this.button = el('button', { type: 'button', title: 'About Motion Lab, controls and data attribution' }, 'About');
		this.source = el('p', { class: 'detail' });
		this.backend = el('p', { class: 'backend' });
		const close = el('button', { type: 'button', class: 'close', title: 'Close (Esc)', 'aria-label': 'Close' }, '×');
		this.element = el(
			'aside',
			{ class: 'dialog about-panel', role: 'dialog', 'aria-label': 'About Motion Lab', hidden: '' },
			close,
			el('h2', {}, 'Motion Lab'),
			el(
				'p',
				{},
				"Tools for the statistical motion-synthesis models of Qi Wang's thesis ",
				el('em', {}, 'Statistical Models for Human Motion Synthesis'),
				' (École Centrale Marseille, 2018): ' +
					'a BVH viewer, a latent-space explorer for sequence autoencoders trained on real motion capture ' +
					'(sliders, grids, interpolation, style conditioning and transfer), and IK with a learned pose prior.',
			),
			el('h3', { class: 'section-title' }, 'Controls'),
			el('dl', {}, ...CONTROLS.flatMap(([keys, what]) => [el('dt', {}, keys), el('dd', {}, what)])),
			el('h3', { class: 'section-title' }, 'Decoding'),
			this.backend,
			el('h3', { class: 'section-title' }, 'Data'),
			el('p', { class: 'attribution' }, ATTRIBUTION),
			this.source,
		);
		this.life.append(toolbar, this.button);
		this.life.append(parent, this.element);

		this.life.listen(this.button, 'click', () => store.dispatch('toggleAbout'));
		this.life.listen(close, 'click', () => store.dispatch('toggleAbout'));
		this.life.subscribe(store, (state, previous) => {
			if (state.aboutOpen !== previous.aboutOpen) this.element.hidden = !state.aboutOpen;
			if (state.attribution !== previous.attribution) this.showSource(state.attribution);
			const { runtime, backend } = state.explorer;
			if (runtime !== previous.explorer.runtime || backend !== previous.explorer.backend) this.showBackend(state);
		});
		this.element.hidden = !store.getState().aboutOpen;
		this.showSource(store.getState().attribution);
		this.showBackend(store.getState());
	}

	dispose(): void {
		this.life.dispose();
	}

	private showBackend({ explorer: { runtime, backend } }: AppState): void {
		this.backend.textContent = runtime.ready
			? backend_text(backend, runtime.threads)
			: 'The models decode in onnxruntime-web, which starts when Explore opens (or the pointer reaches the toolbar).';
	}

	/** The manifest's own citation and link, once it has loaded. */
	private showSource(attribution: Attribution | null): void {
		if (attribution === null) {
			this.source.replaceChildren();
			return;
		}
		const link = (url: string) => el('a', { href: url, target: '_blank', rel: 'noopener noreferrer' }, url);
		const others = attribution.alsoTrainedOn;
		this.source.replaceChildren(
			`${attribution.citation}. ${attribution.dataset}, ${attribution.license}: `,
			link(attribution.url),
			...(others.length === 0
				? []
				: [
						el(
							'span',
							{ class: 'also-trained-on' },
							" Models whose recipe names other people's motion also trained, without labels, on clips from: ",
							...others.flatMap((o, i) => [`${i ? '; ' : ''}${o.dataset}, ${o.license}: `, link(o.url)]),
							'.',
						),
					]),
		);
	}
}
