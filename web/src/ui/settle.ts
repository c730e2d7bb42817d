/**
 * Work that follows what is on screen but need not keep up with a drag: the style
 * classifier's and the CHMM's verdicts on the explorer's motion. Each scene of a slider drag
 * would otherwise queue a classification in the decode worker ahead of the next decode, and
 * score the CHMM on the main thread before the next frame, so the drag waited for verdicts
 * nobody can read while it moves. A Settle runs its job once the scene has stopped changing
 * for `ms`; and a scene decoded while newer input waited (ExplorerScene.latest false) is not
 * scheduled at all, since a slow decode would otherwise leave gaps longer than `ms` mid-drag.
 *
 *   const settle = new Settle(150);
 *   settle.schedule(() => classify());   // again on every change: only the last one runs
 *   settle.pending;                       // true until it has run
 *   settle.dispose();                     // drops what waits
 */
export const SETTLE_MS = 150;

export class Settle {
	private timer: ReturnType<typeof setTimeout> | null = null;

	constructor(private readonly ms = SETTLE_MS) {}

	/** Runs `job` `ms` after the last call, unless called again (or disposed) before then. */
	schedule(job: () => void): void {
		if (this.timer !== null) clearTimeout(this.timer);
		this.timer = setTimeout(() => {
			this.timer = null;
			job();
		}, this.ms);
	}

	get pending(): boolean {
		return this.timer !== null;
	}

	dispose(): void {
		if (this.timer !== null) clearTimeout(this.timer);
		this.timer = null;
	}
}
