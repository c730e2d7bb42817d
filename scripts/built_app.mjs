/**
 * The built app on a local server, for the scripts that drive it in Chromium (the e2e tests,
 * the benchmarks, the screenshots): `vite build` into a temporary folder, `vite preview` on a
 * free port (it sends the cross-origin-isolation headers of vite.config.ts).
 *
 *   const app = await serve_built_app();
 *   await page.goto(app.url);
 *   await app.close();   // stops the server and removes the build
 */
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { build, preview } from 'vite';

export const ROOT = fileURLToPath(new URL('..', import.meta.url));

/** @returns {Promise<{ url: string, close: () => Promise<void> }>} */
export async function serve_built_app() {
	const options = { root: join(ROOT, 'web'), configFile: join(ROOT, 'vite.config.ts'), logLevel: 'warn' };
	const outDir = mkdtempSync(join(tmpdir(), 'motion-lab-dist-'));
	await build({ ...options, build: { outDir, emptyOutDir: true } });
	const server = await preview({
		...options, build: { outDir }, preview: { host: '127.0.0.1', port: 0, strictPort: false, open: false },
	});
	const url = server.resolvedUrls?.local[0];
	const close = async () => {
		await new Promise((resolve) => server.httpServer.close(resolve));
		rmSync(outDir, { recursive: true, force: true });
	};
	if (!url) {
		await close();
		throw new Error('vite preview did not report a URL');
	}
	return { url, close };
}
