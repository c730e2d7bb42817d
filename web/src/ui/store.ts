/** The one place state changes: dispatch runs a named action and tells the listeners. */
import { type ActionName, actions, type PayloadArgs } from './actions';
import type { AppState } from './state';

export type Listener = (state: AppState, previous: AppState) => void;

export class Store {
	private state: AppState;
	private readonly listeners = new Set<Listener>();

	constructor(initial: AppState) {
		this.state = initial;
	}

	getState(): AppState {
		return this.state;
	}

	dispatch<K extends ActionName>(name: K, ...payload: PayloadArgs<K>): void {
		const perform = actions[name] as (state: AppState, payload?: unknown) => AppState;
		const previous = this.state;
		const next = perform(previous, payload[0]);
		if (next === previous) return;
		this.state = next;
		for (const listener of this.listeners) listener(next, previous);
	}

	/** Calls `listener` after every change; returns the unsubscribe function. */
	subscribe(listener: Listener): () => void {
		this.listeners.add(listener);
		return () => this.listeners.delete(listener);
	}
}
