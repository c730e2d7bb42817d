import { defineConfig } from 'vitest/config';

// Unit and parity tests run in node; the browser tests are tests/e2e (real Chromium).
export default defineConfig({
	test: {
		root: '.',
		include: ['tests/web/**/*.test.ts'],
		environment: 'node',
		// A hang guard, not a speed limit: tests wait on states, never on clocks, and parity and real-data
		// tests run heavy WASM and numeric work that one shared core (taskset -c 0 npm test) makes slower.
		testTimeout: 300_000,
		// …which cannot stop synchronous code: the stall reporter names a file that runs on past every limit.
		reporters: ['default', './tests/web/stall_reporter.ts'],
	},
});
