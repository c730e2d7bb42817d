/**
 * What a panel, a controller or an assembly of them holds while it lives, let go of by one
 * dispose(): its store subscriptions, the DOM listeners added with its signal, the nodes it
 * put into the page and the parts it owns. A part that forgets one of them keeps reacting
 * to the store, or leaves DOM behind, after main.ts has disposed it (a hot reload).
 *
 *   private readonly life = new Lifecycle();
 *   this.life.append(parent, this.element);                          // removed by dispose()
 *   this.life.listen(this.button, 'click', () => store.dispatch('togglePlay'));
 *   this.life.follow(store, (state, previous) => this.update(state, previous));
 *   this.sliders = this.life.own(new LatentSliders(store));
 *   dispose(): void { this.life.dispose(); }
 */
import type { AppState } from './state';
import type { Listener, Store } from './store';

export class Lifecycle {
	private readonly abort = new AbortController();
	private readonly releases: (() => void)[] = [];

	/** Aborted by dispose(): for helpers that add listeners themselves (`{ signal }`). */
	get signal(): AbortSignal {
		return this.abort.signal;
	}

	/** `listener` on `target` until dispose(). */
	listen<K extends keyof HTMLElementEventMap>(
		target: EventTarget,
		type: K,
		listener: (event: HTMLElementEventMap[K]) => void,
	): void {
		target.addEventListener(type, listener as EventListener, { signal: this.abort.signal });
	}

	/** `listener` after every change of `store` until dispose(). */
	subscribe(store: Store, listener: Listener): void {
		this.releases.push(store.subscribe(listener));
	}

	/** As subscribe, and called once now with no previous state: a view shows the state from the start. */
	follow(store: Store, show: (state: AppState, previous: AppState | null) => void): void {
		this.subscribe(store, show);
		show(store.getState(), null);
	}

	/** `parent.append(...nodes)`, undone by dispose(). */
	append(parent: ParentNode, ...nodes: ChildNode[]): void {
		parent.append(...nodes);
		this.defer(() => {
			for (const node of nodes) node.remove();
		});
	}

	/** `part` is disposed with this; returns it. */
	own<T extends { dispose(): void }>(part: T): T {
		this.defer(() => part.dispose());
		return part;
	}

	/** `release` runs at dispose(). */
	defer(release: () => void): void {
		this.releases.push(release);
	}

	/**
	 * Listeners first; then the rest last-first, so what was built on something is let go of
	 * before it (a constructor subscribes once its DOM and parts exist: the subscription goes first).
	 * Disposing twice does nothing more.
	 */
	dispose(): void {
		this.abort.abort();
		for (let release = this.releases.pop(); release !== undefined; release = this.releases.pop()) release();
	}
}
