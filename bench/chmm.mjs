#!/usr/bin/env node
/**
 * `npm run bench:chmm`: how long the Analyse panel takes to classify a 120-frame clip with the
 * shipped CHMM (model/chmm.ts `analyse_clip`: 10 contents × 7 styles, 12 states), in headless
 * Chromium on the built app (scripts/built_app.mjs), through the page's own test hook, the clip
 * opened as a user would. Timed separately: the whole analysis (goal ≤ 5 ms, p50), its scoring
 * against all 70 (content, style) pairs and its θ fit (eq. 4.7, THETA_STEPS EM steps).
 *
 * The clip: the real test-split walk named in tests/fixtures/chmm_golden.json, unpacked from the
 * dataset archive (scripts/dataset_archive.mjs); without the archive, the project's synthetic
 * motion (tests/fixtures/synthetic.bvh, 40 frames) played three times over.
 *
 * Prints and writes bench/results/chmm.json: { "commit", "model", "clip", "frames", "reps",
 * "p50_ms", "p95_ms", "score_p50_ms", "theta_p50_ms", "goal_ms", "baseline_p50_ms", "ratio",
 * "score_ratio", "theta_ratio" }. The baseline, timed in the same page and run, interleaved, is a
 * plain loop of 1M multiply-adds over a Float64Array: a shared machine's load shows in both, the
 * ratios stay. Options: CHROMIUM=/path.
 */
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { CHROMIUM_ARGS, serve_built_app } from '../scripts/built_app.mjs';
import { archive_missing, unpack_clips } from '../scripts/dataset_archive.mjs';
import { results_json } from '../scripts/results_json.mjs';
import { machine_line, machine_record, measuring, quiet_start, report_failure } from './conditions.mjs';
import { git_commit } from './stats.mjs';
import { wasm_gemm_probe_at } from './wasm_probe.mjs';

const ROOT = fileURLToPath(new URL('..', import.meta.url));
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const FRAMES = 120,
	REPS = 60,
	WARMUP = 5,
	GOAL_MS = 5;

const quantile = (values, q) => {
	const sorted = [...values].sort((a, b) => a - b);
	return sorted[Math.min(sorted.length - 1, Math.max(0, Math.ceil(q * sorted.length) - 1))];
};
const round = (v) => Number(v.toFixed(3));

/** The clip to open: { name, buffer }, and a function that removes what was unpacked. */
function bench_clip() {
	if (archive_missing() === null) {
		const { file } = JSON.parse(readFileSync(join(ROOT, 'tests/fixtures/chmm_golden.json'), 'utf8')).test_clip;
		const {
			files: [path],
			remove,
		} = unpack_clips([file]);
		const buffer = readFileSync(path);
		remove();
		return { name: file, buffer };
	}
	const [header, motion] = readFileSync(join(ROOT, 'tests/fixtures/synthetic.bvh'), 'utf8').split(/^MOTION\n/m);
	const lines = motion.trim().split('\n');
	const rows = lines.slice(2);
	const text = [header + 'MOTION', `Frames: ${3 * rows.length}`, lines[1], ...rows, ...rows, ...rows].join('\n') + '\n';
	return { name: 'synthetic-x3.bvh', buffer: Buffer.from(text) };
}

async function main() {
	const start = quiet_start('bench:chmm', { committed: true });
	const app = await serve_built_app();
	measuring(start); // after the build
	const browser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS });
	try {
		const page = await browser.newPage();
		await page.goto(app.url);
		await page.waitForFunction(() => window.__motionLabAnalyse?.status === 'ready', null, { timeout: 30_000 });
		const clip = bench_clip();
		await page
			.locator('input[type=file][aria-label="BVH file"]')
			.setInputFiles({ name: clip.name, mimeType: 'text/plain', buffer: clip.buffer });
		await page.waitForFunction((name) => window.__motionLab?.clipName === name, clip.name, { timeout: 30_000 });
		await page.getByRole('button', { name: 'Pause' }).click();
		const { times, baseline } = await page.evaluate(
			([frames, reps, warmup]) => {
				const hook = window.__motionLabAnalyse;
				const values = new Float64Array(1 << 20).fill(1.0001);
				const loop = () => {
					const started = performance.now();
					let sum = 0;
					for (let i = 0; i < values.length; i++) sum += values[i] * values[i];
					return sum > 0 ? performance.now() - started : NaN;
				};
				for (let i = 0; i < warmup; i++) hook.timeShownClip(frames) && loop();
				const times = [],
					baseline = [];
				for (let i = 0; i < reps; i++) {
					times.push(hook.timeShownClip(frames));
					baseline.push(loop());
				}
				return { times, baseline };
			},
			[FRAMES, REPS, WARMUP],
		);
		const p50 = (key) =>
			quantile(
				times.map((t) => t[key]),
				0.5,
			);
		const base = quantile(baseline, 0.5);
		const result = {
			commit: git_commit(ROOT).commit,
			model: 'chmm-d2',
			clip: clip.name,
			frames: FRAMES,
			reps: REPS,
			p50_ms: round(p50('analyse')),
			p95_ms: round(
				quantile(
					times.map((t) => t.analyse),
					0.95,
				),
			),
			score_p50_ms: round(p50('score')),
			theta_p50_ms: round(p50('theta')),
			goal_ms: GOAL_MS,
			baseline_p50_ms: round(base),
			ratio: Number((p50('analyse') / base).toFixed(2)),
			score_ratio: Number((p50('score') / base).toFixed(2)),
			theta_ratio: Number((p50('theta') / base).toFixed(2)),
			machine: machine_record(start, { wasm_gemm: await wasm_gemm_probe_at(browser, app.url) }),
		};
		mkdirSync(join(ROOT, 'bench/results'), { recursive: true });
		writeFileSync(join(ROOT, 'bench/results/chmm.json'), results_json(result, 'bench/results/chmm.json'));
		console.log(machine_line(result.machine));
		console.log(
			`analyse a ${FRAMES}-frame clip (${clip.name}): p50 ${result.p50_ms} ms, p95 ${result.p95_ms} ms ` +
				`(goal ≤ ${GOAL_MS} ms: ${result.p50_ms <= GOAL_MS ? 'met' : 'missed'}), ${result.ratio}× the baseline; of which ` +
				`scoring against 70 (content, style) pairs ${result.score_p50_ms} ms (${result.score_ratio}×), θ fit ${result.theta_p50_ms} ms ` +
				`(${result.theta_ratio}×); baseline: 1M multiply-adds ${result.baseline_p50_ms} ms in the same run`,
		);
	} finally {
		await browser.close();
		await app.close();
	}
}

main().catch((error) => report_failure('bench:chmm', error));
