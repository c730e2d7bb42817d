/**
 * Opening BVH files: an "Open…" button with a file picker, and dropping a file anywhere on
 * the page. Either way the text goes to the `loadBvh` action, which reports bad files.
 *
 *   const opener = new FileOpener(toolbar, document.body, store);
 *   opener.open();          // the picker, e.g. from a shortcut
 *   opener.dispose();
 */
import { el } from './dom';
import { Lifecycle } from './lifecycle';
import type { Store } from './store';

export class FileOpener {
	readonly button: HTMLButtonElement;
	private readonly input: HTMLInputElement;
	private readonly overlay: HTMLElement;
	private readonly life = new Lifecycle();
	private dragDepth = 0; // dragenter/dragleave fire for every child crossed

	constructor(
		toolbar: HTMLElement,
		dropTarget: HTMLElement,
		private readonly store: Store,
	) {
		this.input = el('input', { type: 'file', accept: '.bvh', class: 'hidden', 'aria-label': 'BVH file' });
		this.button = el(
			'button',
			{ type: 'button', title: 'Open a .bvh motion file (O); or drop one onto the page' },
			'Open…',
		);
		this.overlay = el('div', { class: 'drop-overlay', 'aria-hidden': 'true' }, 'Drop a .bvh file to play it');
		this.life.append(toolbar, this.button, this.input);
		this.life.append(dropTarget, this.overlay);

		this.life.listen(this.button, 'click', () => this.open());
		this.life.listen(this.input, 'change', () => {
			const file = this.input.files?.[0];
			this.input.value = ''; // choosing the same file again must fire 'change' again
			if (file !== undefined) void this.read(file);
		});
		this.life.listen(dropTarget, 'dragenter', (event) => {
			if (!carries_files(event)) return;
			event.preventDefault();
			this.dragDepth++;
			this.overlay.classList.add('visible');
		});
		this.life.listen(dropTarget, 'dragover', (event) => {
			if (carries_files(event)) event.preventDefault(); // without it the browser opens the file itself
		});
		this.life.listen(dropTarget, 'dragleave', () => {
			this.dragDepth = Math.max(0, this.dragDepth - 1);
			if (this.dragDepth === 0) this.overlay.classList.remove('visible');
		});
		this.life.listen(dropTarget, 'drop', (event) => {
			event.preventDefault();
			this.dragDepth = 0;
			this.overlay.classList.remove('visible');
			const file = event.dataTransfer?.files[0];
			if (file !== undefined) void this.read(file);
		});
	}

	open(): void {
		this.input.click();
	}

	dispose(): void {
		this.life.dispose();
	}

	private async read(file: File): Promise<void> {
		if (!file.name.toLowerCase().endsWith('.bvh')) {
			this.store.dispatch('showError', { message: `${file.name}: not a .bvh file` });
			return;
		}
		try {
			this.store.dispatch('loadBvh', { text: await file.text(), source: file.name });
		} catch (error) {
			this.store.dispatch('showError', { message: `${file.name}: ${(error as Error).message}` });
		}
	}
}

function carries_files(event: DragEvent): boolean {
	return event.dataTransfer?.types.includes('Files') ?? false;
}
