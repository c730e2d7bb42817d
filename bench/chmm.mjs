#!/usr/bin/env node
/**
 * `npm run bench:chmm`: how long the Analyse panel takes to score a 120-frame clip against
 * every (content, style) of the shipped CHMM (model/chmm.ts `analyse_clip`: 10 contents × 7
 * styles, 12 states), in headless Chromium on the built app, through the page's own test hook.
 * The clip is tests/fixtures/synthetic.bvh (the dataset skeleton, the project's synthetic motion), opened as a user would. Goal: ≤ 5 ms (p50).
 *
 * Prints and writes bench/results/chmm.json: { "commit", "model", "frames", "p50_ms", "p95_ms", "goal_ms", "reps",
 * "baseline_p50_ms", "ratio" }. The baseline, timed in the same page and run, is a plain loop of
 * 1M multiply-adds over a Float64Array: a shared machine's load shows in both, the ratio stays.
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
		await page.locator('input[type=file]').setInputFiles(join(ROOT, 'tests/fixtures/synthetic.bvh'));
		await page.waitForFunction(() => window.__motionLab?.clipName === 'synthetic.bvh', null, { timeout: 30_000 });
		await page.getByRole('button', { name: 'Pause' }).click();
		const { times, baseline } = await page.evaluate(([frames, reps, warmup]) => {
			const hook = window.__motionLabAnalyse;
			const values = new Float64Array(1 << 20).fill(1.0001);
			const loop = () => {
				const started = performance.now();
				let sum = 0;
				for (let i = 0; i < values.length; i++) sum += values[i] * values[i];
				return sum > 0 ? performance.now() - started : NaN;
			};
			for (let i = 0; i < warmup; i++) hook.timeShownClip(frames) + loop();
			const times = [], baseline = [];
			for (let i = 0; i < reps; i++) {
				times.push(hook.timeShownClip(frames));
				baseline.push(loop());
			}
			return { times, baseline };
		}, [FRAMES, REPS, WARMUP]);
		const result = {
			commit: execSync('git rev-parse HEAD', { cwd: ROOT }).toString().trim(),
			model: 'chmm-d2', frames: FRAMES, reps: REPS,
			p50_ms: Number(quantile(times, 0.5).toFixed(3)), p95_ms: Number(quantile(times, 0.95).toFixed(3)), goal_ms: GOAL_MS,
			baseline_p50_ms: Number(quantile(baseline, 0.5).toFixed(3)),
		};
		result.ratio = Number((result.p50_ms / result.baseline_p50_ms).toFixed(2));
		mkdirSync(join(ROOT, 'bench/results'), { recursive: true });
		writeFileSync(join(ROOT, 'bench/results/chmm.json'), JSON.stringify(result, null, 1) + '\n');
		console.log(`score a ${FRAMES}-frame clip against 70 (content, style) models: p50 ${result.p50_ms} ms, p95 ${result.p95_ms} ms ` +
			`(goal ≤ ${GOAL_MS} ms: ${result.p50_ms <= GOAL_MS ? 'met' : 'missed'}); ${result.ratio}× the 1M multiply-add baseline ` +
			`(${result.baseline_p50_ms} ms in the same run)`);
	} finally {
		await browser.close();
		await app.close();
	}
}

main().catch((error) => {
	console.error(error);
	process.exit(1);
});
