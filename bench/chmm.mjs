#!/usr/bin/env node
/**
 * `npm run bench:chmm`: how long the Analyse panel takes to score a 120-frame clip against
 * every (content, style) of the shipped CHMM (model/chmm.ts `analyse_clip`: 10 contents × 7
 * styles, 12 states), in headless Chromium on the built app, through the page's own test hook.
 * The clip is tests/fixtures/chmm_walk.bvh, opened as a user would. Goal: ≤ 5 ms (p50).
 *
 * Prints and writes bench/results/chmm.json: { "commit", "model", "frames", "p50_ms", "p95_ms", "goal_ms", "reps" }.
 * Options: CHROMIUM=/path.
 */
import { execSync } from 'node:child_process';
import { mkdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { serve_built_app } from '../scripts/built_app.mjs';

const ROOT = fileURLToPath(new URL('..', import.meta.url));
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const FRAMES = 120, REPS = 60, WARMUP = 5, GOAL_MS = 5;
const ARGS = ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
	'--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader'];

const quantile = (values, q) => {
	const sorted = [...values].sort((a, b) => a - b);
	return sorted[Math.min(sorted.length - 1, Math.max(0, Math.ceil(q * sorted.length) - 1))];
};

async function main() {
	const app = await serve_built_app();
	const browser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args: ARGS });
	try {
		const page = await browser.newPage();
		await page.goto(app.url);
		await page.waitForFunction(() => window.__motionLabAnalyse?.status === 'ready', null, { timeout: 30_000 });
		await page.locator('input[type=file]').setInputFiles(join(ROOT, 'tests/fixtures/chmm_walk.bvh'));
		await page.waitForFunction(() => window.__motionLab?.clipName === 'chmm_walk.bvh', null, { timeout: 30_000 });
		await page.getByRole('button', { name: 'Pause' }).click();
		const times = await page.evaluate(([frames, reps, warmup]) => {
			const hook = window.__motionLabAnalyse;
			for (let i = 0; i < warmup; i++) hook.timeShownClip(frames);
			return Array.from({ length: reps }, () => hook.timeShownClip(frames));
		}, [FRAMES, REPS, WARMUP]);
		const result = {
			commit: execSync('git rev-parse HEAD', { cwd: ROOT }).toString().trim(),
			model: 'chmm-d2', frames: FRAMES, reps: REPS,
			p50_ms: Number(quantile(times, 0.5).toFixed(3)), p95_ms: Number(quantile(times, 0.95).toFixed(3)), goal_ms: GOAL_MS,
		};
		mkdirSync(join(ROOT, 'bench/results'), { recursive: true });
		writeFileSync(join(ROOT, 'bench/results/chmm.json'), JSON.stringify(result, null, 1) + '\n');
		console.log(`score a ${FRAMES}-frame clip against 70 (content, style) models: p50 ${result.p50_ms} ms, p95 ${result.p95_ms} ms ` +
			`(goal ≤ ${GOAL_MS} ms: ${result.p50_ms <= GOAL_MS ? 'met' : 'missed'})`);
	} finally {
		await browser.close();
		await app.close();
	}
}

main().catch((error) => {
	console.error(error);
	process.exit(1);
});
