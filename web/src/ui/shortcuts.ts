/** Keyboard shortcuts, each one dispatching an action (listed in the About panel). */
import type { Store } from './store';
import { shown_clip } from './state';

export class Shortcuts {
	private readonly abort = new AbortController();

	constructor(store: Store, openFile: () => void) {
		window.addEventListener(
			'keydown',
			(event) => {
				if (event.ctrlKey || event.metaKey || event.altKey) return;
				// Form controls keep their own keys (arrows move the scrub slider by themselves).
				if (
					event.target instanceof HTMLElement &&
					event.target.closest('input, select, textarea, button') !== null &&
					event.key !== 'Escape'
				)
					return;
				const state = store.getState(),
					clip = shown_clip(state);
				switch (event.key) {
					case ' ':
						store.dispatch('togglePlay');
						break;
					case 'ArrowLeft':
						store.dispatch('step', { frames: -1 });
						break;
					case 'ArrowRight':
						store.dispatch('step', { frames: 1 });
						break;
					case 'Home':
						store.dispatch('seek', { frame: 0 });
						break;
					case 'End':
						store.dispatch('seek', { frame: clip === null ? 0 : clip.frames - 1 });
						break;
					case 'l':
					case 'L':
						store.dispatch('setLoop', { loop: !state.loop });
						break;
					case 'f':
					case 'F':
						store.dispatch('toggleFollow');
						break;
					case 'o':
					case 'O':
						openFile();
						break;
					case 'Escape':
						if (state.aboutOpen) store.dispatch('toggleAbout');
						else store.dispatch('dismissError');
						break;
					default:
						return;
				}
				event.preventDefault();
			},
			{ signal: this.abort.signal },
		);
	}

	dispose(): void {
		this.abort.abort();
	}
}
