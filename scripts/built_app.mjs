/**
 * The built app on a local server, for the scripts that drive it in Chromium (the e2e tests,
 * the benchmarks, the screenshots): `vite build` into a temporary folder (with its brotli and
 * gzip copies, scripts/precompress.mjs), served as a static host serves it
 * (scripts/static_server.mjs): precompressed files with Content-Encoding and, unless asked
 * otherwise, the cross-origin-isolation headers.
 *
 *   const app = await serve_built_app();
 *   await page.goto(app.url);
 *   const plain = await app.serve({ isolation: false });   // the same build from a host without COOP/COEP
 *   await app.close();   // stops every server and removes the build
 */
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { build } from 'vite';
import { serve_static } from './static_server.mjs';

export const ROOT = fileURLToPath(new URL('..', import.meta.url));

/** The flags every script launches headless Chromium with: no GPU (WebGL 2 on SwiftShader), no network of its own, a quiet profile. */
export const CHROMIUM_ARGS = [
	'--no-sandbox',
	'--disable-gpu',
	'--disable-quic',
	'--no-first-run',
	'--disable-background-networking',
	'--disable-component-update',
	'--disable-sync',
	'--enable-unsafe-swiftshader',
];

/**
 * `vite build` of the working tree into `outDir` (a new temporary folder by default); returns the folder.
 * `minify: false` keeps function names readable in profiles (bench/profile_explorer.mjs).
 */
export async function build_app(outDir = mkdtempSync(join(tmpdir(), 'motion-lab-dist-')), { minify = true } = {}) {
	await build({
		root: join(ROOT, 'web'),
		configFile: join(ROOT, 'vite.config.ts'),
		logLevel: 'warn',
		build: { outDir, emptyOutDir: true, ...(minify ? {} : { minify: false }) },
	});
	return outDir;
}

/**
 * @param {{ isolation?: boolean }} [options]
 * @returns {Promise<{ url: string, dir: string, serve: (o?: { isolation?: boolean }) => Promise<{ url: string }>, close: () => Promise<void> }>}
 */
export async function serve_built_app({ isolation = true } = {}) {
	const dir = await build_app();
	const servers = [];
	const serve = async (options = {}) => {
		const server = await serve_static(dir, options);
		servers.push(server);
		return server;
	};
	const { url } = await serve({ isolation });
	return {
		url,
		dir,
		serve,
		close: async () => {
			await Promise.all(servers.map((s) => s.close()));
			rmSync(dir, { recursive: true, force: true });
		},
	};
}
