/**
 * A vitest reporter that names the test files still running once each has run STALL_AFTER_MS,
 * and again every minute after, with the test it last began. The default reporter prints a file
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
	private readonly timer = setInterval(() => this.report(), 5_000).unref();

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
		clearInterval(this.timer);
	}

	private report(): void {
		const now = Date.now();
		for (const [id, running] of this.running) {
			const since = now - running.started;
			if (since < STALL_AFTER_MS || now - running.reported < REPEAT_MS) continue;
			running.reported = now;
			process.stderr.write(
				`[stall] ${relative(process.cwd(), id)} has run ${Math.round(since / 1000)} s; the test it last began: ${running.test}\n`,
			);
		}
	}
}
