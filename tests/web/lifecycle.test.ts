import { describe, expect, it } from 'vitest';
import { Lifecycle } from '../../web/src/ui/lifecycle';
import { initial_state } from '../../web/src/ui/state';
import { Store } from '../../web/src/ui/store';

describe('Lifecycle', () => {
	it('lets go of listeners, the store subscription, appended nodes and owned parts in one dispose()', () => {
		const store = new Store(initial_state()),
			life = new Lifecycle(),
			target = new EventTarget(),
			seen: string[] = [];
		const node = { remove: () => seen.push('removed') } as unknown as ChildNode;
		const parent = { append: () => seen.push('appended') } as unknown as ParentNode;
		life.append(parent, node);
		life.own({ dispose: () => seen.push('part') });
		life.defer(() => seen.push('deferred'));
		life.listen(target, 'click', () => seen.push('click'));
		life.follow(store, (state, previous) => seen.push(previous === null ? 'now' : `change ${state.loop}`));
		target.dispatchEvent(new Event('click'));
		store.dispatch('setLoop', { loop: false });
		expect(seen).toEqual(['appended', 'now', 'click', 'change false']);

		seen.length = 0;
		life.dispose();
		expect(seen).toEqual(['deferred', 'part', 'removed']); // last first, after the subscription
		target.dispatchEvent(new Event('click'));
		store.dispatch('setLoop', { loop: true });
		life.dispose();
		expect(seen).toEqual(['deferred', 'part', 'removed']);
		expect(life.signal.aborted).toBe(true);
	});
});
