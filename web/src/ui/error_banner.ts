/**
 * The error banner: the last error (a BvhError names file and line) until it is dismissed
 * or a file loads. The app stays usable underneath; the previous clip keeps playing.
 */
import { el } from './dom';
import { Lifecycle } from './lifecycle';
import type { Store } from './store';

export class ErrorBanner {
	readonly element: HTMLElement;
	private readonly message: HTMLElement;
	private readonly life = new Lifecycle();

	constructor(parent: HTMLElement, store: Store) {
		this.message = el('span', { class: 'message' });
		const close = el(
			'button',
			{ type: 'button', class: 'close', title: 'Dismiss (Esc)', 'aria-label': 'Dismiss error' },
			'×',
		);
		this.element = el(
			'div',
			{ class: 'error-banner', role: 'alert', hidden: '' },
			el('strong', {}, 'Could not load: '),
			this.message,
			close,
		);
		this.life.append(parent, this.element);
		this.life.listen(close, 'click', () => store.dispatch('dismissError'));
		this.life.subscribe(store, (state, previous) => {
			if (state.error !== previous.error) this.show(state.error);
		});
		this.show(store.getState().error);
	}

	dispose(): void {
		this.life.dispose();
	}

	private show(error: string | null): void {
		this.element.hidden = error === null;
		this.message.textContent = error ?? '';
	}
}
