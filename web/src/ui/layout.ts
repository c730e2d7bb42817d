/** The page's fixed frame that the panels attach to. */
import { el } from './dom';

export interface Layout {
	root: HTMLElement; // the drop target
	viewport: HTMLElement; // the canvas goes here
	toolbar: HTMLElement; // Open…, About
	side: HTMLElement; // clip information
	overlay: HTMLElement; // banner and dialogs
	bottom: HTMLElement; // the playback bar
}

export function create_layout(root: HTMLElement): Layout {
	const viewport = el('div', { class: 'viewport' });
	const toolbar = el('div', { class: 'toolbar' });
	const side = el('div', { class: 'side' });
	const overlay = el('div', { class: 'overlay' });
	const bottom = el('div', { class: 'bottom' });
	root.replaceChildren(
		viewport,
		el('header', { class: 'panel head' }, el('h1', {}, 'Motion Lab'), toolbar, side),
		overlay,
		bottom,
	);
	return { root, viewport, toolbar, side, overlay, bottom };
}
