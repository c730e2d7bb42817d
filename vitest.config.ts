import { defineConfig } from 'vitest/config';

// Unit and parity tests run in node; the browser tests are tests/e2e (real Chromium).
export default defineConfig({
	test: {
		root: '.',
		include: ['tests/web/**/*.test.ts'],
		environment: 'node',
		// Parity and real-data tests run heavy WASM and numeric work; npm test runs pytest on the other core.
		testTimeout: 60_000,
	},
});
