#!/usr/bin/env node
/**
 * `npm run bench:interactive`: what a user waits for, end to end, in headless Chromium at
 * 1280 × 800 driven by real pointer events (playwright's page.mouse), on the built app.
 * Each latency runs from the input event's timestamp to the end of the render() call of the
 * first animation frame that draws what it asked for, measured in the page by
 * window.__motionLabLatency (web/src/ui/hooks/latency_hook.ts), split into solve (or decode),
 * state update, render and the rest (waiting for the decode in flight or the next frame).
 *
 *   - IK drag: the left hand's gizmo dragged with JDLS, MGIK-10 and MGIK-100 on the reference pose
 *   - explorer slider: a latent slider dragged in the single view and in the 5 × 5 grid
 *   - foot lock on a 1,800-frame clip: a 60 s decoded walk (one code of a walking atlas clip
 *     through the decoder for 1,800 frames, opened as a BVH), the "Foot lock" button with JDLS
 *     and MGIK-100, LOCK_RUNS times each (undone in between)
 *   - live latent-space IK: the left hand dragged on DASAE+'s decode at frame LIVE_FRAME with
 *     "live: drags solve through the model", LIVE_DRAGS drags out and back: the gaps between the
 *     decodes drawn while the pointer is down (the first from the first move), and the first
 *     update of each drag (first move → its first decode drawn), each also less the main
 *     thread's time in the browser's frame work (the software rasteriser's part), with what
 *     each decode cost
 *
 * Chromium runs with --disable-gpu: WebGL 2 is SwiftShader, the software rasteriser (its
 * renderer string is recorded), so render() here is CPU work on the shared cores.
 *
 * Writes bench/results/interactive.json with commit, machine, the load average before and
 * after (sampled after the build), versions and per-scenario p50/p95 of every part.
 *
 *   npm run bench:interactive               # the committed protocol
 *   npm run bench:interactive -- --quick    # a few samples each, while developing (writes interactive-quick.json)
 *   npm run bench:interactive -- --sliders  # the two slider scenarios alone, with the decode's round trip split
 *                                           # (profiling the queue; writes interactive-sliders-quick.json)
 */
import { mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';
import { runnerImport } from 'vite';
import { CHROMIUM_ARGS, ROOT, serve_built_app } from '../scripts/built_app.mjs';
import { results_json } from '../scripts/results_json.mjs';
import { machine_line, machine_record, measuring, quiet_start, report_failure } from './conditions.mjs';
import { git_commit } from './stats.mjs';
import { wasm_gemm_probe_at } from './wasm_probe.mjs';

const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const QUICK = process.argv.includes('--quick');
const SLIDERS = process.argv.includes('--sliders');
const VIEWPORT = { width: 1280, height: 800 };
const DRAGS = QUICK ? 1 : 8; // per scenario: 8 × 25 = 200 events, what a p95 needs
const MOVES = QUICK ? 8 : 25; // pointer moves per drag
const MOVE_MS = 16; // between moves: a 60 Hz pointer
const LOCK_RUNS = QUICK ? 1 : 2;
const LONG_FRAMES = 1800; // 60 s at 30 fps
const SOLVERS = ['JDLS', 'MGIK-10', 'MGIK-100'];
const HAND_L = 1; // effector index of the left hand (ik/chain.ts: head, hands, feet)
const LIVE_MODEL = 'dasae-plus-d8-delta';
const LIVE_FRAME = 30;
const LIVE_DRAGS = QUICK ? 2 : 24; // × ~10 decodes drawn each: the ≥ 200 gaps a p95 needs

const quantile = (values, q) => {
	const sorted = [...values].sort((a, b) => a - b);
	return sorted[Math.min(sorted.length - 1, Math.max(0, Math.ceil(q * sorted.length) - 1))];
};
const round = (v, digits = 2) => Number(v.toFixed(digits));
const sleep = (ms) => new Promise((resolve) => setTimeout(resolve, ms));
const PARTS = [
	'totalMs',
	'solveMs',
	'stateMs',
	'renderMs',
	'otherMs',
	'workerMs',
	'fkMs',
	'queueMs',
	'toWorkerMs',
	'fromWorkerMs',
	'frameWorkMs',
	'inputMs',
];

/**
 * p50 and p95 of every part the samples have, and their count; for a decode's samples also
 * `page`: event → drawn less the main thread's time in the browser's own frame work (on the
 * software rasteriser, drawing and reading back the WebGL canvas), the part the page's code
 * and the worker are answerable for, per sample before the quantiles. For IK drags `own`
 * too: the page's code alone (solve, state update and render()).
 */
function summary(samples, pending) {
	const out = { samples: samples.length, waiting_at_the_end: pending };
	const values_of = (part) =>
		part === 'pageMs'
			? samples.filter((s) => s.frameWorkMs !== undefined).map((s) => s.totalMs - s.frameWorkMs)
			: part === 'ownMs'
				? samples.filter((s) => s.inputMs !== undefined).map((s) => s.solveMs + s.stateMs + s.renderMs)
				: samples.map((s) => s[part]).filter((v) => v !== undefined);
	for (const part of [...PARTS, 'pageMs', 'ownMs']) {
		const values = values_of(part);
		if (values.length === 0) continue;
		const name = part.replace(/Ms$/, '');
		out[`p50_${name}_ms`] = round(quantile(values, 0.5));
		out[`p95_${name}_ms`] = round(quantile(values, 0.95));
	}
	return out;
}

const until = (page, fn, arg, timeout = 120_000) => page.waitForFunction(fn, arg, { timeout, polling: 50 });

/** Drags from (x, y) by (dx, dy) in MOVES pointer moves, MOVE_MS apart. */
async function drag(page, x, y, dx, dy) {
	await page.mouse.move(x, y);
	await page.mouse.move(x + 1, y); // TransformControls picks its handle on hover
	await page.mouse.down();
	for (let s = 1; s <= MOVES; s++) {
		await page.mouse.move(x + 1 + (dx * s) / MOVES, y + (dy * s) / MOVES);
		await sleep(MOVE_MS);
	}
	await page.mouse.up();
}

async function measured(page, kind, run) {
	await page.evaluate((k) => window.__motionLabLatency.start(k), kind);
	await run();
	await sleep(300); // the last event's frame
	return page.evaluate(() => window.__motionLabLatency.stop());
}

async function ik_drags(page, url) {
	await page.goto(url);
	await until(page, () => window.__motionLab?.referenceShown && window.__motionLab.renderedFrames > 0);
	await page.getByRole('button', { name: 'IK' }).click();
	await until(page, () => window.__motionLabIK?.active && window.__motionLabIK.priorsLoaded);
	const out = {};
	for (const solver of SOLVERS) {
		await page.locator('.ik-solver').selectOption(solver);
		const samples = [];
		let pending = 0;
		for (let d = 0; d < DRAGS; d++) {
			const box = await page.locator('.viewport canvas').boundingBox();
			await page.locator('.ik-select').nth(HAND_L).click();
			const at = await page.evaluate((k) => window.__motionLabIK.screenOf(k), HAND_L);
			const sign = d % 2 === 0 ? 1 : -1; // out and back, so the hand stays reachable
			const r = await measured(page, 'ik', () => drag(page, box.x + at.x, box.y + at.y, sign * 60, sign * -40));
			samples.push(...r.samples);
			pending += r.pending;
		}
		out[solver] = summary(samples, pending);
	}
	return out;
}

async function slider_drags(page, url, mode) {
	const lab = () => window.__motionLabExplorer?.ready && window.__motionLabExplorer.idle;
	if (mode === 'grid') {
		await page.getByRole('tab', { name: 'Grid' }).click();
		await until(
			page,
			() =>
				window.__motionLabExplorer.mode === 'grid' &&
				window.__motionLabExplorer.views.length === 25 &&
				window.__motionLabExplorer.idle,
		);
	} else {
		await page.goto(`${url}?explore`);
		await until(page, lab);
	}
	const slider = page.getByRole('slider', { name: 'z1', exact: true });
	await slider.scrollIntoViewIfNeeded();
	const samples = [];
	let pending = 0;
	for (let d = 0; d < DRAGS; d++) {
		const box = await slider.boundingBox();
		const value = await slider.evaluate((s) => (Number(s.value) - Number(s.min)) / (Number(s.max) - Number(s.min)));
		const x = box.x + 8 + value * (box.width - 16),
			y = box.y + box.height / 2; // the thumb
		const dx = (value < 0.5 ? 1 : -1) * 0.4 * box.width;
		const r = await measured(page, 'decode', () => drag(page, x, y, dx, 0));
		samples.push(...r.samples);
		pending += r.pending;
		await until(page, lab);
	}
	return summary(samples, pending);
}

/**
 * Live latent-space IK drags (ui/ik/controller.ts runLive), each waited on until its
 * refinement after release has ended; per drag the gaps between decodes drawn while the pointer
 * was down (the first counted from the first move, the last to the release) and the first
 * update, and per decode drawn its cost (LiveTiming) and the wait from shown to drawn.
 */
async function latent_live_drags(page, url) {
	await page.goto(`${url}?explore=${LIVE_MODEL}`);
	await until(
		page,
		(m) =>
			window.__motionLabExplorer?.ready && window.__motionLabExplorer.modelId === m && window.__motionLabExplorer.idle,
		LIVE_MODEL,
	);
	if (await page.evaluate(() => window.__motionLab.playing)) await page.getByRole('button', { name: 'Pause' }).click();
	await page.locator('.scrub').fill(String(LIVE_FRAME));
	await until(page, (f) => window.__motionLab.frame === f, LIVE_FRAME);
	await page.getByRole('button', { name: 'IK' }).click();
	await until(page, () => window.__motionLabIK?.active && window.__motionLabIK.priorsLoaded);
	await page.getByLabel('live: drags solve through the model').check();
	await page.locator('.ik-select').nth(HAND_L).click();
	const gaps = [],
		gapPages = [], // each gap less the browser's frame work in it: the page's part
		first = [],
		firstPages = [],
		costs = [];
	let drawnLate = 0,
		measured = 0;
	for (let d = 0; d < LIVE_DRAGS; d++) {
		await sleep(500); // the next drag's linearisation is prepared while nothing is dragged
		const box = await page.locator('.viewport canvas').boundingBox();
		const at = await page.evaluate((k) => window.__motionLabIK.screenOf(k), HAND_L);
		const sign = d % 2 === 0 ? 1 : -1;
		await page.evaluate(() => window.__motionLabLatency.startLive());
		await drag(page, box.x + at.x, box.y + at.y, sign * 40, sign * -30);
		await until(page, () => !window.__motionLabIK.liveSolving);
		await sleep(100); // the last decode's frame
		const {
			drags: [record],
			frameWork,
		} = await page.evaluate(() => window.__motionLabLatency.stopLive());
		if (record === undefined || Number.isNaN(record.firstMove)) continue;
		measured++;
		// the main thread's time in the browser's own frame work (on the software rasteriser) within [from, to]
		const rasteriser = (from, to) =>
			frameWork.reduce((sum, f) => sum + Math.max(0, Math.min(to, f.end + f.ms) - Math.max(from, f.end)), 0);
		const during = record.previews.filter((p) => p.drawn <= record.up);
		drawnLate += record.previews.filter((p) => Number.isNaN(p.drawn)).length;
		const times = [record.firstMove, ...during.map((p) => p.drawn), record.up];
		for (let i = 1; i < times.length; i++) {
			gaps.push(times[i] - times[i - 1]);
			gapPages.push(times[i] - times[i - 1] - rasteriser(times[i - 1], times[i]));
		}
		if (during.length > 0) {
			first.push(during[0].drawn - record.firstMove);
			firstPages.push(during[0].drawn - record.firstMove - rasteriser(record.firstMove, during[0].drawn));
		}
		costs.push(...record.previews.filter((p) => !Number.isNaN(p.drawn)));
	}
	const stats = (values, name) => ({
		[`p50_${name}_ms`]: round(quantile(values, 0.5)),
		[`p95_${name}_ms`]: round(quantile(values, 0.95)),
	});
	return {
		model: LIVE_MODEL,
		frame: LIVE_FRAME,
		drags: measured,
		gaps: gaps.length,
		...stats(gaps, 'gap'),
		...stats(gapPages, 'gap_page'),
		first_updates: first.length,
		...stats(first, 'first_update'),
		...stats(firstPages, 'first_update_page'),
		decodes_drawn: costs.length,
		decodes_never_drawn: drawnLate,
		p50_tries: quantile(
			costs.map((c) => c.tries),
			0.5,
		),
		...stats(
			costs.map((c) => c.solveMs),
			'solve',
		),
		...stats(
			costs.map((c) => c.decodeMs),
			'decode',
		),
		...stats(
			costs.map((c) => c.showMs),
			'show',
		),
		...stats(
			costs.map((c) => c.drawn - c.shown),
			'to_drawn',
		),
	};
}

/** A 60 s decoded walk: the code of the first walk/normal atlas clip, decoded for LONG_FRAMES frames, as BVH text. */
async function long_walk(page) {
	await page.getByRole('tab', { name: 'Explore' }).click();
	await page.getByLabel('Start from: content').selectOption('walk');
	await page.getByLabel('Start from: style').selectOption('normal');
	await page.getByRole('button', { name: 'Use clip' }).click();
	await until(
		page,
		() =>
			window.__motionLabExplorer.ready &&
			window.__motionLabExplorer.idle &&
			window.__motionLabExplorer.mode === 'explore',
	);
	const { code, model } = await page.evaluate(() => ({
		code: window.__motionLabExplorer.code,
		model: window.__motionLabExplorer.modelId,
	}));
	const manifest = JSON.parse(readFileSync(join(ROOT, 'public/models/manifest.json'), 'utf8'));
	const entry = manifest.models.find((m) => m.id === model);
	if (entry.decoder.inputs.length !== 1) throw new Error(`${model}: the long clip needs a decoder of the code alone`);
	const latent = Array.from({ length: LONG_FRAMES }, () => code).flat();
	const outputs = await page.evaluate(
		([name, data, dims]) => window.__motionLabExplorer.runModel('decoder', { [name]: { data, dims } }),
		[entry.decoder.inputs[0], latent, [1, LONG_FRAMES, code.length]],
	);
	const { module } = await runnerImport(join(ROOT, 'bench/interactive_clip.ts'));
	return {
		model,
		text: module.poses_to_bvh(
			JSON.parse(readFileSync(join(ROOT, 'public/skeleton.json'), 'utf8')),
			outputs[entry.decoder.outputs[0]].data,
		),
	};
}

async function foot_locks(page, walk) {
	await page
		.locator('input[type=file][aria-label="BVH file"]')
		.setInputFiles({ name: 'walk-60s.bvh', mimeType: 'text/plain', buffer: Buffer.from(walk.text) });
	await until(
		page,
		(n) => window.__motionLab.clipName === 'walk-60s.bvh' && window.__motionLab.frames === n,
		LONG_FRAMES,
	);
	await page.getByRole('button', { name: 'Pause' }).click();
	await page.getByRole('button', { name: 'IK' }).click();
	await until(page, () => window.__motionLabIK?.active && window.__motionLabIK.priorsLoaded);
	const out = {};
	for (const solver of ['JDLS', 'MGIK-100']) {
		await page.locator('.ik-solver').selectOption(solver);
		const samples = [];
		let pending = 0,
			contacts = 0,
			frames = 0;
		for (let r = 0; r < LOCK_RUNS; r++) {
			const result = await measured(page, 'job', async () => {
				await page.getByRole('button', { name: 'Foot lock' }).click();
				await until(page, () => !window.__motionLabIK.busy && window.__motionLabIK.lastEdit?.kind === 'foot-lock');
			});
			samples.push(...result.samples);
			pending += result.pending;
			({ contacts, frames } = await page.evaluate(() => window.__motionLabIK.lastEdit));
			await page.getByRole('button', { name: 'Undo' }).click();
			await until(
				page,
				() => window.__motionLabIK.lastEdit === null || window.__motionLabIK.lastEdit.kind !== 'foot-lock',
			);
		}
		out[solver] = {
			...summary(samples, pending),
			contacts,
			frames_solved: frames,
			p50_frames: quantile(
				samples.map((s) => s.frames),
				0.5,
			),
		};
	}
	return {
		clip: {
			frames: LONG_FRAMES,
			model: walk.model,
			source: "the first walk/normal atlas clip's code, decoded for 60 s",
		},
		...out,
	};
}

async function webgl_renderer(page) {
	return page.evaluate(() => {
		const gl = document.createElement('canvas').getContext('webgl2');
		if (!gl) return 'no WebGL 2';
		const info = gl.getExtension('WEBGL_debug_renderer_info');
		return String(info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER));
	});
}

async function main() {
	const start = quiet_start('bench:interactive', { committed: !QUICK && !SLIDERS });
	const app = await serve_built_app();
	const profile = mkdtempSync(join(tmpdir(), 'motion-lab-interactive-'));
	measuring(start); // after the build, so the build's own load is not what is sampled first
	let context;
	try {
		context = await chromium.launchPersistentContext(profile, {
			executablePath: CHROMIUM,
			headless: true,
			viewport: VIEWPORT,
			args: CHROMIUM_ARGS,
		});
		context.setDefaultTimeout(120_000); // the shared machine can take tens of seconds to load a page
		const page = await context.newPage();
		const problems = [];
		page.on('pageerror', (e) => problems.push(e.message));
		const ik = SLIDERS ? {} : await ik_drags(page, app.url);
		const single = await slider_drags(page, app.url, 'single');
		const grid = await slider_drags(page, app.url, 'grid');
		const lock = SLIDERS ? {} : await foot_locks(page, await long_walk(page));
		const live = SLIDERS ? {} : await latent_live_drags(page, app.url);
		const renderer = await webgl_renderer(page);
		const backend = await page.evaluate(() => window.__motionLabExplorer.backend);
		const multisampling = await page.evaluate(() => !window.__motionLab.softwareRendering);
		const shadows = await page.evaluate(() => window.__motionLab.viewerShadows);
		const machine = machine_record(start, { wasm_gemm: await wasm_gemm_probe_at(context, app.url) });
		const version = (name) =>
			JSON.parse(readFileSync(join(ROOT, 'node_modules', name, 'package.json'), 'utf8')).version;
		const result = {
			...git_commit(ROOT, { untracked: true }),
			date: new Date().toISOString(),
			quick: QUICK,
			protocol: {
				viewport: VIEWPORT,
				drags: DRAGS,
				moves_per_drag: MOVES,
				move_interval_ms: MOVE_MS,
				foot_lock_runs: LOCK_RUNS,
				latent_live_drags: LIVE_DRAGS,
			},
			machine,
			versions: {
				chromium: context.browser()?.version() ?? null,
				webgl_renderer: renderer,
				decoding_backend: backend.phase === 'chosen' ? backend.choice.backend : `not chosen (${backend.phase})`,
				multisampling,
				shadows,
				three: version('three'),
				'onnxruntime-web': version('onnxruntime-web'),
				node: process.version,
			},
			ik_drag: ik,
			slider_single: single,
			slider_grid: grid,
			foot_lock: lock,
			latent_live: live,
			page_errors: problems,
		};
		console.log(
			`interactive benchmark · Chromium ${result.versions.chromium} headless ${VIEWPORT.width} × ${VIEWPORT.height} · WebGL: ${renderer}`,
		);
		console.log(machine_line(machine));
		const row = (name, s) =>
			console.log(
				`  ${name.padEnd(26)} total p50 ${String(s.p50_total_ms).padStart(7)} p95 ${String(s.p95_total_ms).padStart(7)} ms · ` +
					`solve ${s.p50_solve_ms} / state ${s.p50_state_ms} / render ${s.p50_render_ms} / other ${s.p50_other_ms} (p50, ${s.samples} samples)`,
			);
		if (!SLIDERS)
			for (const solver of SOLVERS) {
				const s = ik[solver];
				row(`IK drag ${solver}`, s);
				console.log(
					`    event → first listener p50/p95 ${s.p50_input_ms}/${s.p95_input_ms} ms · the page's code (solve, state, render()) ${s.p50_own_ms}/${s.p95_own_ms} ms`,
				);
			}
		row('slider, single view', single);
		row('slider, 5 × 5 grid', grid);
		for (const [name, s] of [
			['single view', single],
			['5 × 5 grid', grid],
		])
			console.log(
				`  ${name} decode round trip p50/p95: worker ${s.p50_worker_ms}/${s.p95_worker_ms} · FK ${s.p50_fk_ms}/${s.p95_fk_ms} · ` +
					`to the worker ${s.p50_toWorker_ms}/${s.p95_toWorker_ms} · back to the page ${s.p50_fromWorker_ms}/${s.p95_fromWorker_ms} ms ` +
					`(of it, the main thread in the browser's frame work ${s.p50_frameWork_ms}/${s.p95_frameWork_ms} ms); ` +
					`event → drawn less that frame work ${s.p50_page_ms}/${s.p95_page_ms} ms`,
			);
		if (!SLIDERS)
			for (const solver of ['JDLS', 'MGIK-100']) row(`foot lock ${LONG_FRAMES} frames ${solver}`, lock[solver]);
		if (!SLIDERS)
			console.log(
				`  live latent IK (${live.model}, frame ${live.frame}): gaps between decodes drawn p50 ${live.p50_gap_ms} p95 ${live.p95_gap_ms} ms ` +
					`(page's part ${live.p50_gap_page_ms} / ${live.p95_gap_page_ms}; ${live.gaps}); ` +
					`first update p50 ${live.p50_first_update_ms} p95 ${live.p95_first_update_ms} ms (page's part ${live.p50_first_update_page_ms} / ${live.p95_first_update_page_ms}; ${live.first_updates}); per decode p50: ` +
					`${live.p50_tries} tries ${live.p50_solve_ms} ms, decode ${live.p50_decode_ms}, show ${live.p50_show_ms}, to drawn ${live.p50_to_drawn_ms} ms`,
			);
		if (problems.length) console.log(`  page errors: ${problems.join(' | ')}`);
		const file = join(
			ROOT,
			`bench/results/interactive${SLIDERS ? '-sliders' : ''}${QUICK || SLIDERS ? '-quick' : ''}.json`,
		);
		mkdirSync(join(ROOT, 'bench/results'), { recursive: true });
		writeFileSync(file, results_json(result, file.slice(ROOT.length)));
		console.log(`  wrote ${file.slice(ROOT.length)}`);
	} finally {
		await context?.close();
		await app.close();
		rmSync(profile, { recursive: true, force: true });
	}
}

main().catch((error) => report_failure('bench:interactive', error));
