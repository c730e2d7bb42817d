/** ui/settle.ts: the verdicts on the explorer's motion run once a drag pauses, for its last scene only. */
import { afterEach, beforeEach, describe, expect, it, vi } from 'vitest';
import { Settle } from '../../web/src/ui/settle';

describe('Settle', () => {
	beforeEach(() => vi.useFakeTimers());
	afterEach(() => vi.useRealTimers());

	it('runs only the last of jobs scheduled closer together than its delay, that delay after it', () => {
		const settle = new Settle(150),
			ran: number[] = [];
		for (let k = 0; k < 10; k++) {
			settle.schedule(() => ran.push(k));
			vi.advanceTimersByTime(16); // a 60 Hz drag
		}
		expect(ran).toEqual([]);
		expect(settle.pending).toBe(true);
		vi.advanceTimersByTime(133);
		expect(ran).toEqual([]);
		vi.advanceTimersByTime(1);
		expect(ran).toEqual([9]);
		expect(settle.pending).toBe(false);
	});

	it('drops what waits when disposed', () => {
		const settle = new Settle(150),
			job = vi.fn();
		settle.schedule(job);
		settle.dispose();
		vi.advanceTimersByTime(1000);
		expect(job).not.toHaveBeenCalled();
		expect(settle.pending).toBe(false);
	});
});
