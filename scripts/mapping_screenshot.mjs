#!/usr/bin/env node
/**
 * `npm run screenshot:mapping`: docs/images/mapping.png, the joint-mapping dialog on the built
 * app in headless Chromium, for the project's CMU-named fixture skeleton (extra hip, back,
 * neck and finger joints; tests/fixtures/retarget/cmu-extra-joints.bvh).
 */
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { chromium } from 'playwright-core';
import { ROOT, serve_built_app } from './built_app.mjs';

const app = await serve_built_app();
const browser = await chromium.launch({
	executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
	headless: true,
	args: ['--no-sandbox', '--disable-gpu', '--enable-unsafe-swiftshader'],
});
try {
	const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
	await page.goto(app.url);
	await page.waitForFunction(() => window.__motionLab?.referenceShown, null, { timeout: 60_000 });
	await page
		.locator('input[type=file][aria-label="BVH file"]')
		.setInputFiles(join(ROOT, 'tests/fixtures/retarget/cmu-extra-joints.bvh'));
	await page.waitForFunction(
		() => window.__motionLab.clipName === 'cmu-extra-joints.bvh' && window.__motionLab.poseDim > 0,
		null,
		{ timeout: 60_000 },
	);
	await page.waitForTimeout(400); // a few frames of motion
	await page.keyboard.press('Space');
	await page.getByRole('button', { name: 'Joint mapping…' }).click();
	await page.getByRole('dialog', { name: 'Joint mapping' }).waitFor();
	await page.waitForTimeout(300);
	mkdirSync(join(ROOT, 'docs/images'), { recursive: true });
	await page.screenshot({ path: join(ROOT, 'docs/images/mapping.png') });
	console.log('wrote docs/images/mapping.png (cmu-extra-joints.bvh)');
} finally {
	await browser.close();
	await app.close();
}
