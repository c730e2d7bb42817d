#!/usr/bin/env node
/**
 * `npm run bench:decode`: decoding speed of every shipped decoder in headless Chromium, on
 * the built app (scripts/built_app.mjs, as tests/e2e does), through the page's own decoder
 * worker (onnxruntime-web, WASM + SIMD, threads when cross-origin isolated).
 *
 * Prints and writes bench/results/decode.json:
 *   { "commit", "models": { "<id>": { "p50_ms_seq120", "p95_ms_seq120", "p50_ms_grid25", … } }, "machine", "versions", … }
 *
 * - seq120: one 120-frame sequence [1, 120, Z] (the explorer's single view); grid25: the 5 × 5
 *   grid [25, 120, Z]. Each decode goes the way the explorer's do (`decodeClips`): session.run
 *   (the `p50_ms_*` figures), then forward kinematics of the decoded clips in the worker (`fk`),
 *   the worker's answer as the page receives it (`answer`: both postMessages included), and
 *   the page's scene assembly after it (`assembly`). Playback is paused while measuring.
 * - Models are interleaved: ROUNDS rounds, each a block of every model in turn, so a change
 *   in the machine's load during the run reaches every model alike.
 * - Limits: the decoder's FLOPs (from its LSTM sizes) against two probes run in the same
 *   worker: a large MatMul (the WASM GEMM peak) and a chain of 240 dependent [B,100]×[100,400]
 *   MatMuls (what a 2-layer, 120-step LSTM recurrence does), so the per-op cost shows.
 * - The machine (bench/conditions.mjs): CPU, cores, the load average after the build (which
 *   would otherwise be what it measures) and at the end; above 1.5 before, the run refuses to
 *   write the committed file unless given --loaded, which marks it. Time to the first decoded
 *   frame is bench/first_frame.mjs's.
 *
 * Options: THREADS=1 (or any N) to force onnxruntime-web's thread count; CHROMIUM=/path;
 * --loaded to write the results of a loaded machine, marked; --quick for one round, written
 * to bench/results/decode-quick.json (not committed).
 */
import { existsSync, mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { CHROMIUM_ARGS, serve_built_app } from '../scripts/built_app.mjs';
import { results_json } from '../scripts/results_json.mjs';
import { machine_line, machine_record, measuring, quiet_start, report_failure } from './conditions.mjs';
import { git_commit } from './stats.mjs';
import { wasm_probe } from './wasm_probe.mjs';

const ROOT = fileURLToPath(new URL('..', import.meta.url));
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const QUICK = process.argv.includes('--quick'); // one round, written to decode-quick.json (not committed), never refused
const ROUNDS = QUICK ? 1 : 4,
	REPS_SEQ = 15,
	REPS_GRID = 5,
	WARMUP = 5; // per round and model

const quantile = (values, q) => {
	const sorted = [...values].sort((a, b) => a - b);
	return sorted[Math.min(sorted.length - 1, Math.max(0, Math.ceil(q * sorted.length) - 1))];
};
const round = (v, digits = 3) => Number(v.toFixed(digits));

// ------------------------------------------------------------------------------ the run

async function page_for(context, url, query) {
	const page = await context.newPage();
	const problems = [];
	page.on('console', (m) => {
		if (m.type() === 'error') problems.push(m.text());
	});
	page.on('pageerror', (e) => problems.push(e.message));
	await page.goto(`${url}${query}`, { timeout: 120_000 });
	await page.waitForFunction(() => window.__motionLabExplorer?.ready && window.__motionLabExplorer.idle, null, {
		timeout: 120_000,
	});
	return { page, problems };
}

async function select(page, id) {
	await page.getByLabel('Model', { exact: true }).selectOption(id);
	await page.waitForFunction(
		(m) =>
			window.__motionLabExplorer.modelId === m && window.__motionLabExplorer.ready && window.__motionLabExplorer.idle,
		id,
		{ timeout: 120_000 },
	);
	if (await page.evaluate(() => window.__motionLab.playing)) await page.getByRole('button', { name: 'Pause' }).click();
}

async function bench_models(context, url, models, threads) {
	const { page, problems } = await page_for(
		context,
		url,
		`?explore=${models[0]}${threads ? `&threads=${threads}` : ''}`,
	);
	const info = await page.evaluate(() => ({
		threads: window.__motionLabExplorer.threads,
		isolated: window.__motionLabExplorer.isolated,
	}));
	const raw = {},
		macs = {};
	const run = (mode, reps) =>
		page.evaluate(([m, r]) => window.__motionLabExplorer.benchDecode(m, 120, r), [mode, reps]);
	for (let r = 0; r < ROUNDS; r++) {
		for (const id of models) {
			await select(page, id);
			if (r === 0) {
				await run('explore', WARMUP);
				await run('grid', 2);
				macs[id] = await page.evaluate(() => window.__motionLabExplorer.decoderMacsPerFrame);
				raw[id] = {
					explore: { run: [], fk: [], roundTrip: [], assembly: [] },
					grid: { run: [], fk: [], roundTrip: [], assembly: [] },
				};
			}
			for (const [mode, reps] of [
				['explore', REPS_SEQ],
				['grid', REPS_GRID],
			]) {
				const times = await run(mode, reps);
				for (const part of Object.keys(times)) raw[id][mode][part].push(...times[part]);
			}
		}
	}
	const out = {};
	for (const id of models) {
		const { explore: seq, grid } = raw[id];
		const flops = 2 * macs[id] * 120;
		const p50 = quantile(seq.run, 0.5),
			g50 = quantile(grid.run, 0.5);
		out[id] = {
			p50_ms_seq120: round(p50),
			p95_ms_seq120: round(quantile(seq.run, 0.95)),
			p50_ms_grid25: round(g50),
			p95_ms_grid25: round(quantile(grid.run, 0.95)),
			p50_ms_seq120_fk: round(quantile(seq.fk, 0.5)),
			p50_ms_grid25_fk: round(quantile(grid.fk, 0.5)),
			p50_ms_seq120_answer: round(quantile(seq.roundTrip, 0.5)),
			p95_ms_seq120_answer: round(quantile(seq.roundTrip, 0.95)),
			p50_ms_grid25_answer: round(quantile(grid.roundTrip, 0.5)),
			p95_ms_grid25_answer: round(quantile(grid.roundTrip, 0.95)),
			p50_ms_seq120_assembly: round(quantile(seq.assembly, 0.5)),
			p50_ms_grid25_assembly: round(quantile(grid.assembly, 0.5)),
			decoder_mflop_seq120: round(flops / 1e6, 2),
			gflops_seq120: round(flops / (p50 * 1e6), 2),
			gflops_grid25: round((25 * flops) / (g50 * 1e6), 2),
		};
	}
	// WASM throughput probes in the same worker.
	const wasm = {
		gemm_512x512x512: await wasm_probe(page, 512, 512, 2, 512, 8),
		chain_240_matmul_b1_100x400: await wasm_probe(page, 100, 400, 240, 1, 12),
		chain_240_matmul_b25_100x400: await wasm_probe(page, 100, 400, 240, 25, 12),
	};
	await page.close();
	return { out, info, wasm, problems };
}

async function main() {
	if (!existsSync(CHROMIUM)) throw new Error(`no Chromium at ${CHROMIUM} (apt-get install chromium, or set CHROMIUM)`);
	const manifest = JSON.parse(readFileSync(join(ROOT, 'public/models/manifest.json'), 'utf8'));
	const models = manifest.models.map((m) => m.id);
	if (models.length === 0) throw new Error('the manifest ships no models');
	const start = quiet_start('bench:decode', { committed: !QUICK });
	const app = await serve_built_app();
	const url = app.url;
	measuring(start); // after the build, which raises the load by itself
	const browser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS });
	try {
		const context = await browser.newContext({ viewport: { width: 1100, height: 720 } });
		const forced = process.env.THREADS ? Number(process.env.THREADS) : null;
		const main = await bench_models(context, url, models, forced);
		const single = forced === null && main.info.threads > 1 ? await bench_models(context, url, models, 1) : null;
		await context.close();
		const { commit, dirty } = git_commit(ROOT, { untracked: true });
		const machine = machine_record(start, { wasm_gemm: main.wasm.gemm_512x512x512 });
		const version = (name) =>
			JSON.parse(readFileSync(join(ROOT, 'node_modules', name, 'package.json'), 'utf8')).version;
		const result = {
			commit,
			dirty,
			protocol: { rounds: ROUNDS, per_round: { seq120: REPS_SEQ, grid25: REPS_GRID }, interleaved: true },
			models: main.out,
			threads: main.info.threads,
			cross_origin_isolated: main.info.isolated,
			...(single ? { models_threads_1: single.out } : {}),
			wasm_probes: main.wasm,
			...(single ? { wasm_probes_threads_1: single.wasm } : {}),
			machine,
			chromium: browser.version(),
			versions: { chromium: browser.version(), 'onnxruntime-web': version('onnxruntime-web'), node: process.version },
			date: new Date().toISOString(),
		};
		const problems = [...main.problems, ...(single?.problems ?? [])];

		console.log(`decode benchmark · ${models.length} decoders · Chromium ${browser.version()}`);
		console.log(machine_line(machine));
		console.log(
			`onnxruntime-web ${result.versions['onnxruntime-web']} WASM + SIMD, ${main.info.threads} thread(s)${main.info.isolated ? ' (cross-origin isolated)' : ''}; ` +
				'session.run, FK and the answer (round trip) in the decoder worker, then scene assembly; models interleaved; playback paused',
		);
		console.log('');
		const row = (id, r, note = '') =>
			console.log(
				`  ${id.padEnd(18)} seq120 p50 ${r.p50_ms_seq120.toFixed(2).padStart(7)} ms  p95 ${r.p95_ms_seq120.toFixed(2).padStart(7)} ms   ` +
					`grid25 p50 ${r.p50_ms_grid25.toFixed(1).padStart(7)} ms   answer seq ${r.p50_ms_seq120_answer} (FK ${r.p50_ms_seq120_fk}) grid ${r.p50_ms_grid25_answer} (FK ${r.p50_ms_grid25_fk}) ms, ` +
					`assembly ${r.p50_ms_seq120_assembly} / ${r.p50_ms_grid25_assembly} ms   ${r.decoder_mflop_seq120} MFLOP/seq → ${r.gflops_seq120} / ${r.gflops_grid25} GFLOP/s${note}`,
			);
		for (const id of models) row(id, main.out[id]);
		if (single) {
			console.log(`  with 1 thread:`);
			for (const id of models) row(id, single.out[id]);
		}
		console.log('');
		for (const [name, p] of Object.entries(main.wasm))
			console.log(
				`  WASM probe ${name.padEnd(30)} ${p.ms.toFixed(2).padStart(8)} ms  ${p.gflops} GFLOP/s (${p.ops} ops)`,
			);
		console.log(`  goals: ≤ 5 ms per 120-frame sequence, ≤ 60 ms per 25-sequence grid (session.run)`);
		if (problems.length > 0) console.log(`  page problems: ${problems.join(' | ')}`);
		mkdirSync(join(ROOT, 'bench/results'), { recursive: true });
		const file = `bench/results/decode${QUICK ? '-quick' : ''}.json`;
		writeFileSync(join(ROOT, file), results_json(result, file));
		console.log(`  wrote ${file}`);
	} finally {
		await browser.close();
		await app.close();
	}
}

main().catch((error) => report_failure('bench:decode', error));
