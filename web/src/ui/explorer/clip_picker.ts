/**
 * Picking a clip of the atlas by content and style: two filters and the matching clips.
 * Used wherever a real clip's code is wanted (start from a clip, interpolation ends,
 * style-transfer sources).
 *
 *   const picker = new ClipPicker('Start from');
 *   picker.setAtlas(atlas);
 *   picker.selected();   // clip index, or null
 */
import { type Atlas, atlas_find } from '../../model/atlas';
import { el } from '../dom';

const ANY = '';
const MAX_LISTED = 400;

export class ClipPicker {
	readonly element: HTMLElement;
	private readonly content: HTMLSelectElement;
	private readonly style: HTMLSelectElement;
	private readonly clip: HTMLSelectElement;
	private atlas: Atlas | null = null;

	constructor(readonly name: string) {
		const tag = name.toLowerCase();
		this.content = el('select', { class: 'pick-content', 'aria-label': `${name}: content` });
		this.style = el('select', { class: 'pick-style', 'aria-label': `${name}: style` });
		this.clip = el('select', { class: 'pick-clip', 'aria-label': `${name}: clip` });
		this.element = el('div', { class: 'clip-picker', 'data-picker': tag }, this.content, this.style, this.clip);
		this.content.addEventListener('change', () => this.list());
		this.style.addEventListener('change', () => this.list());
	}

	setAtlas(atlas: Atlas | null): void {
		if (atlas === this.atlas) return;
		this.atlas = atlas;
		const labels = (key: 'content' | 'style') => [...new Set(atlas?.clips.map((c) => c[key]) ?? [])];
		this.content.replaceChildren(
			el('option', { value: ANY }, 'any content'),
			...labels('content').map((c) => el('option', { value: c }, c)),
		);
		this.style.replaceChildren(
			el('option', { value: ANY }, 'any style'),
			...labels('style').map((s) => el('option', { value: s }, s)),
		);
		this.list();
	}

	/** The chosen clip (index into atlas.clips), or null when none matches. */
	selected(): number | null {
		return this.clip.value === '' ? null : Number(this.clip.value);
	}

	/** Sets the filters (and the first matching clip); for tests and defaults. */
	choose(content: string | null, style: string | null): void {
		this.content.value = content ?? ANY;
		this.style.value = style ?? ANY;
		this.list();
	}

	private list(): void {
		const atlas = this.atlas;
		if (atlas === null) {
			this.clip.replaceChildren();
			return;
		}
		const found = atlas_find(atlas, this.content.value || null, this.style.value || null);
		const options = found
			.slice(0, MAX_LISTED)
			.map((i) => el('option', { value: String(i) }, atlas.clips[i].name.replace(/\.bvh$/i, '')));
		if (found.length === 0) options.push(el('option', { value: '', disabled: '' }, 'no clip matches'));
		if (found.length > MAX_LISTED)
			options.push(
				el('option', { value: '', disabled: '' }, `… ${found.length - MAX_LISTED} more: narrow the filters`),
			);
		this.clip.replaceChildren(...options);
	}
}
