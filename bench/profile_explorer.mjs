#!/usr/bin/env node
/**
 * Where the explorer's slider time goes: a CPU profile (Chrome DevTools protocol) of the page's
 * main thread and its decode worker while a latent slider is dragged, on an unminified build.
 * Prints the functions with the most self time in each. A development tool beside
 * bench:interactive (which times the same drag end to end); writes nothing.
 *
 *   node bench/profile_explorer.mjs [--grid]   # a slider drag, in the single view or the grid
 *   node bench/profile_explorer.mjs --load     # the page load, to the first decoded frame
 */
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';
import { build_app, CHROMIUM_ARGS } from '../scripts/built_app.mjs';
import { serve_static } from '../scripts/static_server.mjs';

const GRID = process.argv.includes('--grid');
const LOAD = process.argv.includes('--load'); // profile the page load to the first decoded frame instead
const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));

/** Self time per function (ms) of a DevTools CPU profile, the `top` largest. */
function top_self(profile, top = 25) {
	const byId = new Map(profile.nodes.map((n) => [n.id, n]));
	const self = new Map();
	profile.samples.forEach((id, i) => {
		const f = byId.get(id).callFrame,
			dt = (profile.timeDeltas[i + 1] ?? 0) / 1000;
		const key = `${f.functionName || '(anonymous)'}  ${f.url.split('/').pop()}:${f.lineNumber + 1}`;
		self.set(key, (self.get(key) ?? 0) + dt);
	});
	const total = [...self.values()].reduce((a, b) => a + b, 0);
	return { total, rows: [...self.entries()].sort((a, b) => b[1] - a[1]).slice(0, top) };
}

const dir = await build_app(undefined, { minify: false });
const server = await serve_static(dir, {});
const profileDir = mkdtempSync(join(tmpdir(), 'motion-lab-profile-browser-'));
const context = await chromium.launchPersistentContext(profileDir, {
	executablePath: '/usr/bin/chromium',
	headless: true,
	viewport: { width: 1280, height: 800 },
	args: CHROMIUM_ARGS,
});
try {
	const page = context.pages()[0] ?? (await context.newPage());
	const workers = [];
	page.on('worker', (w) => workers.push(w));
	const ready = () => window.__motionLabExplorer?.ready && window.__motionLabExplorer.idle;
	if (LOAD) {
		const cdp = await context.newCDPSession(page);
		await cdp.send('Profiler.enable');
		await cdp.send('Profiler.setSamplingInterval', { interval: 200 });
		await cdp.send('Profiler.start');
		const started = Date.now();
		await page.goto(`${server.url}?explore`);
		await page.waitForFunction(ready, null, { timeout: 180_000, polling: 20 });
		const { total, rows } = top_self((await cdp.send('Profiler.stop')).profile);
		console.log(
			`page load to the first decoded frame: ${Date.now() - started} ms, ${total.toFixed(0)} ms sampled on the main thread`,
		);
		for (const [key, ms] of rows) console.log(`  ${ms.toFixed(1).padStart(8)} ms  ${key}`);
		process.exit(0);
	}
	await page.goto(`${server.url}?explore`);
	await page.waitForFunction(ready, null, { timeout: 180_000, polling: 100 });
	if (GRID) {
		await page.getByRole('tab', { name: 'Grid' }).click();
		await page.waitForFunction(
			() => window.__motionLabExplorer.views.length === 25 && window.__motionLabExplorer.idle,
			null,
			{ timeout: 120_000 },
		);
	}
	const main = await context.newCDPSession(page);
	await main.send('Profiler.enable');
	await main.send('Profiler.setSamplingInterval', { interval: 200 });
	const workerSessions = [];
	for (const w of workers) {
		try {
			const s = await context.newCDPSession(w);
			await s.send('Profiler.enable');
			await s.send('Profiler.setSamplingInterval', { interval: 200 });
			workerSessions.push(s);
		} catch (error) {
			console.log(`worker profile unavailable: ${error.message}`);
		}
	}
	await main.send('Profiler.start');
	for (const s of workerSessions) await s.send('Profiler.start');
	const slider = page.getByRole('slider', { name: 'z1', exact: true });
	await slider.scrollIntoViewIfNeeded();
	const box = await slider.boundingBox();
	const started = Date.now();
	for (let d = 0; d < 3; d++) {
		const x = box.x + box.width * (d % 2 ? 0.8 : 0.2),
			y = box.y + box.height / 2,
			dx = (d % 2 ? -0.6 : 0.6) * box.width;
		await page.mouse.move(x, y);
		await page.mouse.down();
		for (let s = 1; s <= 25; s++) {
			await page.mouse.move(x + (dx * s) / 25, y);
			await sleep(16);
		}
		await page.mouse.up();
		await page.waitForFunction(ready, null, { timeout: 120_000, polling: 50 });
	}
	const wall = Date.now() - started;
	const report = (name, profile) => {
		const { total, rows } = top_self(profile);
		console.log(`\n${name}: ${total.toFixed(0)} ms sampled over ${wall} ms of dragging`);
		for (const [key, ms] of rows) console.log(`  ${ms.toFixed(1).padStart(8)} ms  ${key}`);
	};
	report('main thread', (await main.send('Profiler.stop')).profile);
	for (const [i, s] of workerSessions.entries()) report(`worker ${i}`, (await s.send('Profiler.stop')).profile);
} finally {
	await context.close();
	await server.close();
	rmSync(dir, { recursive: true, force: true });
	rmSync(profileDir, { recursive: true, force: true });
}
