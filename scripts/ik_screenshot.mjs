#!/usr/bin/env node
/**
 * `npm run screenshot:ik`: docs/images/ik.png, the IK mode on the built app in headless
 * Chromium: the mean pose, the left hand's gizmo dragged out from the body with MGIK-100, the
 * prior's mean pose drawn as the ghost. Re-run after exporting new prior tables or changing
 * the IK panel.
 */
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { chromium } from 'playwright-core';
import { ROOT, serve_built_app } from './built_app.mjs';

const HAND_L = 1; // EFFECTOR_NAMES index
const DRAG = [70, -20]; // CSS pixels: out from the body, a little up

const app = await serve_built_app();
const browser = await chromium.launch({
	executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
	headless: true,
	args: ['--no-sandbox', '--disable-gpu', '--enable-unsafe-swiftshader'],
});
try {
	const page = await browser.newPage({ viewport: { width: 1100, height: 720 } });
	await page.goto(app.url);
	const wait = (predicate, arg) => page.waitForFunction(predicate, arg, { timeout: 60_000 });
	await wait(() => window.__motionLab?.referenceShown && window.__motionLab.renderedFrames > 0);
	await page.getByRole('button', { name: 'IK' }).click();
	await wait(() => window.__motionLabIK?.active && window.__motionLabIK.priorsLoaded);
	await page.locator('.ik-solver').selectOption('MGIK-100');
	if (!(await page.locator('.ik-ghost').isChecked())) await page.locator('.ik-ghost').check();
	await wait((i) => window.__motionLabIK.selected === i, HAND_L);

	// The gizmo's centre handle moves the target in the view plane; a few pointer moves, as a hand would.
	const box = await page.locator('.viewport canvas').boundingBox();
	const at = await page.evaluate((i) => window.__motionLabIK.screenOf(i), HAND_L);
	const solves = await page.evaluate(() => window.__motionLabIK.solves);
	const [x, y] = [box.x + at.x, box.y + at.y];
	await page.mouse.move(x, y);
	await page.mouse.move(x + 1, y);
	await page.mouse.down();
	for (let s = 1; s <= 12; s++) await page.mouse.move(x + 1 + (DRAG[0] * s) / 12, y + (DRAG[1] * s) / 12);
	await page.mouse.up();
	await wait((n) => window.__motionLabIK.solves > n, solves + 3);
	const stats = await page.evaluate(() => window.__motionLabIK.stats);
	if (!(stats?.targetErrorCm <= 1.0)) throw new Error(`the drag did not solve: ${JSON.stringify(stats)}`);
	await page.mouse.move(box.x + 20, box.y + box.height - 100); // the pointer off the gizmo, so no handle is highlighted
	await page.waitForTimeout(300);
	mkdirSync(join(ROOT, 'docs/images'), { recursive: true });
	await page.screenshot({ path: join(ROOT, 'docs/images/ik.png') });
	console.log(
		`wrote docs/images/ik.png (MGIK-100, left hand dragged; target error ${stats.targetErrorCm.toFixed(2)} cm)`,
	);
} finally {
	await browser.close();
	await app.close();
}
