/**
 * The one place state changes: dispatch runs a named action and tells the listeners.
 *
 * A listener may dispatch (a controller reporting what it did): that action runs after
 * every listener has seen the change being told, so each listener sees every change once,
 * in order, as (next, previous) pairs that chain.
 */
import { type ActionName, actions, type PayloadArgs } from './actions';
import type { AppState } from './state';

export type Listener = (state: AppState, previous: AppState) => void;

export class Store {
	private state: AppState;
	private readonly listeners = new Set<Listener>();
	private readonly queue: [ActionName, unknown][] = [];
	private notifying = false;

	constructor(initial: AppState) {
		this.state = initial;
	}

	getState(): AppState {
		return this.state;
	}

	dispatch<K extends ActionName>(name: K, ...payload: PayloadArgs<K>): void {
		this.queue.push([name, payload[0]]);
		if (this.notifying) return; // dispatched by a listener: runs once this change has been told
		this.notifying = true;
		try {
			for (let next = this.queue.shift(); next !== undefined; next = this.queue.shift()) this.perform(...next);
		} finally {
			this.notifying = false;
			this.queue.length = 0;
		}
	}

	/** Calls `listener` after every change; returns the unsubscribe function. */
	subscribe(listener: Listener): () => void {
		this.listeners.add(listener);
		return () => this.listeners.delete(listener);
	}

	private perform(name: ActionName, payload: unknown): void {
		const perform = actions[name] as (state: AppState, payload?: unknown) => AppState;
		const previous = this.state;
		const next = perform(previous, payload);
		if (next === previous) return;
		this.state = next;
		for (const listener of this.listeners) listener(next, previous);
	}
}
