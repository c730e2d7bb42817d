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
 * - The load average is sampled after the build (which would otherwise be what it measures)
 *   and again at the end. Time to the first decoded frame is bench/first_frame.mjs's.
 *
 * Options: THREADS=1 (or any N) to force onnxruntime-web's thread count; CHROMIUM=/path.
 */
import { existsSync, mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { cpus, getPriority, loadavg } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { CHROMIUM_ARGS, serve_built_app } from '../scripts/built_app.mjs';
import { results_json } from '../scripts/results_json.mjs';
import { git_commit } from './stats.mjs';

const ROOT = fileURLToPath(new URL('..', import.meta.url));
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const ROUNDS = 4,
	REPS_SEQ = 15,
	REPS_GRID = 5,
	WARMUP = 5; // per round and model

const quantile = (values, q) => {
	const sorted = [...values].sort((a, b) => a - b);
	return sorted[Math.min(sorted.length - 1, Math.max(0, Math.ceil(q * sorted.length) - 1))];
};
const round = (v, digits = 3) => Number(v.toFixed(digits));

// ------------------------------------------------------------------ a MatMul probe in ONNX

/** Protobuf wire format, just what an ONNX ModelProto needs. */
const varint = (n) => {
	const out = [];
	let v = BigInt(n);
	do {
		let byte = Number(v & 0x7fn);
		v >>= 7n;
		if (v > 0n) byte |= 0x80;
		out.push(byte);
	} while (v > 0n);
	return out;
};
const field = (number, wire, payload) => [...varint((number << 3) | wire), ...payload];
const int = (number, value) => field(number, 0, varint(value));
const bytes = (number, data) => field(number, 2, [...varint(data.length), ...data]);
const text = (number, s) => bytes(number, [...new TextEncoder().encode(s)]);
const message = (number, parts) => bytes(number, parts.flat());

function value_info(name, dims) {
	const shape = dims.map((d) => message(1, [typeof d === 'string' ? text(2, d) : int(1, d)]));
	return [text(1, name), message(2, [message(1, [int(1, 1), message(2, shape)])])];
}

/** x [B, K] → (MatMul W [K, N] → Tanh → MatMul V [N, K] → Tanh) × (steps / 2) → y [B, K]. */
function matmul_chain(k, n, steps, seed = 1) {
	let state = seed;
	const weights = (rows, cols, name) => {
		const data = new Float32Array(rows * cols);
		for (let i = 0; i < data.length; i++) {
			state = (state * 1103515245 + 12345) >>> 0;
			data[i] = (state / 2 ** 32 - 0.5) * 0.2;
		}
		return [int(1, rows), int(1, cols), int(2, 1), text(8, name), bytes(9, [...new Uint8Array(data.buffer)])];
	};
	const nodes = [];
	let x = 'x';
	for (let s = 0; s < steps; s++) {
		const w = s % 2 === 0 ? 'W' : 'V',
			m = `m${s}`,
			y = s === steps - 1 ? 'y' : `t${s}`;
		nodes.push(message(1, [text(1, x), text(1, w), text(2, m), text(4, 'MatMul')]));
		nodes.push(message(1, [text(1, m), text(2, y), text(4, 'Tanh')]));
		x = y;
	}
	const graph = [
		...nodes,
		text(2, 'probe'),
		message(5, weights(k, n, 'W')),
		message(5, weights(n, k, 'V')),
		message(11, value_info('x', ['B', k])),
		message(12, value_info('y', ['B', k])),
	];
	return Uint8Array.from([...int(1, 8), ...message(8, [text(1, ''), int(2, 17)]), ...message(7, graph)]);
}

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
	const probe = async (k, n, steps, batch, reps) => {
		const model = Array.from(matmul_chain(k, n, steps));
		const feeds = { x: { data: Array.from({ length: batch * k }, (_, i) => Math.sin(i)), dims: [batch, k] } };
		const times = await page.evaluate(
			([m, f, r]) => window.__motionLabExplorer.benchOnnx(m, ['x'], ['y'], f, r),
			[model, feeds, reps],
		);
		const ms = quantile(times.slice(2), 0.5),
			flop = 2 * batch * k * n * steps;
		return { ms: round(ms), gflops: round(flop / (ms * 1e6), 2), ops: 2 * steps };
	};
	const wasm = {
		gemm_512x512x512: await probe(512, 512, 2, 512, 8),
		chain_240_matmul_b1_100x400: await probe(100, 400, 240, 1, 12),
		chain_240_matmul_b25_100x400: await probe(100, 400, 240, 25, 12),
	};
	await page.close();
	return { out, info, wasm, problems };
}

async function main() {
	if (!existsSync(CHROMIUM)) throw new Error(`no Chromium at ${CHROMIUM} (apt-get install chromium, or set CHROMIUM)`);
	const manifest = JSON.parse(readFileSync(join(ROOT, 'public/models/manifest.json'), 'utf8'));
	const models = manifest.models.map((m) => m.id);
	if (models.length === 0) throw new Error('the manifest ships no models');
	const app = await serve_built_app();
	const url = app.url;
	const loadBefore = loadavg()[0]; // after the build
	const browser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS });
	try {
		const context = await browser.newContext({ viewport: { width: 1100, height: 720 } });
		const forced = process.env.THREADS ? Number(process.env.THREADS) : null;
		const main = await bench_models(context, url, models, forced);
		const single = forced === null && main.info.threads > 1 ? await bench_models(context, url, models, 1) : null;
		await context.close();
		const { commit, dirty } = git_commit(ROOT, { untracked: true });
		const load = loadBefore,
			loadAfter = loadavg()[0];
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
			machine: {
				cpus: cpus().length,
				cpu: cpus()[0]?.model ?? '',
				load_average_1min: round(load, 2),
				load_average_1min_after: round(loadAfter, 2),
				nice: getPriority(),
			},
			chromium: browser.version(),
			versions: { chromium: browser.version(), 'onnxruntime-web': version('onnxruntime-web'), node: process.version },
			date: new Date().toISOString(),
		};
		const problems = [...main.problems, ...(single?.problems ?? [])];

		console.log(
			`decode benchmark · ${models.length} decoders · Chromium ${browser.version()} · ${cpus().length} cores, load ${load.toFixed(2)} before, ${loadAfter.toFixed(2)} after`,
		);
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
		if (load > 1.0)
			console.log(
				`  note: load average ${load.toFixed(2)} on ${cpus().length} cores: other processes were running; these times are not representative`,
			);
		mkdirSync(join(ROOT, 'bench/results'), { recursive: true });
		writeFileSync(join(ROOT, 'bench/results/decode.json'), results_json(result, 'bench/results/decode.json'));
		console.log('  wrote bench/results/decode.json');
	} finally {
		await browser.close();
		await app.close();
	}
}

main().catch((error) => {
	console.error(`bench:decode: ${error instanceof Error ? error.stack : error}`);
	process.exit(1);
});
