#!/usr/bin/env node
/**
 * `npm run screenshot:explorer`: docs/images/explorer.png, the latent explorer on the built
 * app in headless Chromium: a 5 × 5 grid of the first ASAE model in the manifest (thesis
 * fig. 8.3), or of the first model when none is an ASAE. Re-run after exporting new models.
 */
import { mkdirSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { build, preview } from 'vite';

const ROOT = fileURLToPath(new URL('..', import.meta.url));
const manifest = JSON.parse(readFileSync(join(ROOT, 'public/models/manifest.json'), 'utf8'));
const model = (manifest.models.find((m) => m.kind === 'asae') ?? manifest.models[0])?.id;
if (!model) throw new Error('the manifest ships no models');

const outDir = mkdtempSync(join(tmpdir(), 'motion-lab-shot-'));
await build({ root: join(ROOT, 'web'), configFile: join(ROOT, 'vite.config.ts'), logLevel: 'warn', build: { outDir, emptyOutDir: true } });
const server = await preview({
	root: join(ROOT, 'web'), configFile: join(ROOT, 'vite.config.ts'), logLevel: 'warn',
	build: { outDir }, preview: { host: '127.0.0.1', port: 0, strictPort: false, open: false },
});
const browser = await chromium.launch({
	executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium', headless: true,
	args: ['--no-sandbox', '--disable-gpu', '--enable-unsafe-swiftshader'],
});
try {
	const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
	await page.goto(`${server.resolvedUrls.local[0]}?explore=${model}`);
	const settled = () => page.waitForFunction(() => window.__motionLabExplorer?.ready && window.__motionLabExplorer.idle, null, { timeout: 60_000 });
	await settled();
	await page.getByRole('button', { name: 'Sample from prior' }).click();
	await page.getByRole('tab', { name: 'Grid' }).click();
	await page.waitForFunction(() => window.__motionLabExplorer.views.length === 25 && window.__motionLabExplorer.idle, null, { timeout: 60_000 });
	await page.waitForTimeout(1500); // a few frames of motion
	await page.getByRole('button', { name: 'Pause' }).click();
	await page.waitForTimeout(300);
	mkdirSync(join(ROOT, 'docs/images'), { recursive: true });
	await page.screenshot({ path: join(ROOT, 'docs/images/explorer.png') });
	console.log(`wrote docs/images/explorer.png (${model}, grid)`);
} finally {
	await browser.close();
	await new Promise((resolve) => server.httpServer.close(resolve));
	rmSync(outDir, { recursive: true, force: true });
}
