#!/usr/bin/env node
/**
 * `npm run screenshot:explorer`: docs/images/explorer.png, the latent explorer on the built
 * app in headless Chromium: a 5 × 5 grid of the first ASAE model in the manifest (thesis
 * fig. 8.3), or of the first model when none is an ASAE. Re-run after exporting new models.
 */
import { mkdirSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import { chromium } from 'playwright-core';
import { ROOT, serve_built_app } from './built_app.mjs';

const manifest = JSON.parse(readFileSync(join(ROOT, 'public/models/manifest.json'), 'utf8'));
const model = (manifest.models.find((m) => m.kind === 'asae') ?? manifest.models[0])?.id;
if (!model) throw new Error('the manifest ships no models');

const app = await serve_built_app();
const browser = await chromium.launch({
	executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
	headless: true,
	args: ['--no-sandbox', '--disable-gpu', '--enable-unsafe-swiftshader'],
});
try {
	const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
	await page.goto(`${app.url}?explore=${model}`);
	const settled = () =>
		page.waitForFunction(() => window.__motionLabExplorer?.ready && window.__motionLabExplorer.idle, null, {
			timeout: 60_000,
		});
	await settled();
	await page.getByRole('button', { name: 'Sample from prior' }).click();
	await page.getByRole('tab', { name: 'Grid' }).click();
	await page.waitForFunction(
		() => window.__motionLabExplorer.views.length === 25 && window.__motionLabExplorer.idle,
		null,
		{ timeout: 60_000 },
	);
	await page.waitForTimeout(1500); // a few frames of motion
	await page.getByRole('button', { name: 'Pause' }).click();
	await page.waitForTimeout(300);
	mkdirSync(join(ROOT, 'docs/images'), { recursive: true });
	await page.screenshot({ path: join(ROOT, 'docs/images/explorer.png') });
	console.log(`wrote docs/images/explorer.png (${model}, grid)`);
} finally {
	await browser.close();
	await app.close();
}
