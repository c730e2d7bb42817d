/** Building panel DOM without a framework. */

type Child = Node | string;

/** `el('button', { class: 'play', title: 'Play (Space)' }, 'Play')` */
export function el<K extends keyof HTMLElementTagNameMap>(
	tag: K,
	attributes: Record<string, string> = {},
	...children: Child[]
): HTMLElementTagNameMap[K] {
	const element = document.createElement(tag);
	for (const [name, value] of Object.entries(attributes)) element.setAttribute(name, value);
	element.append(...children);
	return element;
}

const SVG = 'http://www.w3.org/2000/svg';

/** A 16×16 icon from SVG path data, coloured by the text colour. */
export function icon(path: string): SVGSVGElement {
	const svg = document.createElementNS(SVG, 'svg');
	svg.setAttribute('viewBox', '0 0 16 16');
	svg.setAttribute('aria-hidden', 'true');
	const shape = document.createElementNS(SVG, 'path');
	shape.setAttribute('d', path);
	svg.append(shape);
	return svg;
}

export const ICONS = {
	play: 'M4 2.5v11l9-5.5z',
	pause: 'M3.5 2.5h3v11h-3zM9.5 2.5h3v11h-3z',
	stepBack: 'M3 3h2v10H3zM13 3v10L6 8z',
	stepForward: 'M11 3h2v10h-2zM3 3v10l7-5z',
};

/** Hands `text` to the browser as a download named `name`. */
export function download_text(text: string, name: string): void {
	const url = URL.createObjectURL(new Blob([text], { type: 'text/plain' }));
	const link = el('a', { href: url, download: name });
	document.body.append(link);
	link.click();
	link.remove();
	setTimeout(() => URL.revokeObjectURL(url), 1000);
}
