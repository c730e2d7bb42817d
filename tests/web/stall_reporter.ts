/**
 * A vitest reporter that names the test files still running once each has run STALL_AFTER_MS,
 * and again every minute after, with the last test it reported starting (a worker reports them in
 * batches, so a test that blocks at once may show as the one before it; a file stuck in its imports
 * is not named, as vitest announces a file once collected). The default reporter prints a file
 * only when it ends, and testTimeout cannot interrupt synchronous code (a child process waited
 * on, a loop), so without this a file that never ends leaves CI silent until its time limit.
 * vitest.config.ts adds it beside the default reporter.
 */
import { relative } from 'node:path';
import type { Reporter, TestCase, TestModule } from 'vitest/node';

const STALL_AFTER_MS = 120_000,
	REPEAT_MS = 60_000;

interface Running {
	started: number;
	test: string;
	reported: number;
}

export default class StallReporter implements Reporter {
	private readonly running = new Map<string, Running>();
	private timer: ReturnType<typeof setInterval> | null = null;

	onTestRunStart(): void {
		this.timer ??= setInterval(() => this.report(), 5_000).unref();
	}

	onTestModuleStart(module: TestModule): void {
		this.running.set(module.moduleId, { started: Date.now(), test: '(none reported yet)', reported: 0 });
	}

	onTestCaseReady(test: TestCase): void {
		const running = this.running.get(test.module.moduleId);
		if (running) running.test = test.fullName;
	}

	onTestModuleEnd(module: TestModule): void {
		this.running.delete(module.moduleId);
	}

	onTestRunEnd(): void {
		if (this.timer !== null) clearInterval(this.timer);
		this.timer = null;
		this.running.clear();
	}

	private report(): void {
		const now = Date.now();
		for (const [id, running] of this.running) {
			const since = now - running.started;
			if (since < STALL_AFTER_MS || now - running.reported < REPEAT_MS) continue;
			running.reported = now;
			process.stderr.write(
				`[stall] ${relative(process.cwd(), id)} has run ${Math.round(since / 1000)} s; the last test it reported starting: ${running.test}\n`,
			);
		}
	}
}
