#!/usr/bin/env node
/**
 * `npm run bench:first-frame`: time from navigation to the first decoded frame drawn
 * (`?explore`, the explorer's default model), on cold loads (a fresh browser context each:
 * empty cache), from the static server a deployed site would be (scripts/static_server.mjs:
 * precompressed files with Content-Encoding, cross-origin-isolation headers), locally and
 * with Chromium's network emulation at 20 Mbit/s down, 40 ms round trip.
 *
 * Two builds are compared in the same run, their loads interleaved (first-frame times move by
 * ~0.6 s between runs on this machine): `before`, a commit's tree (git archive; default below),
 * and `after`, the working tree. Each build is served as its own vite config builds it.
 *
 *   npm run bench:first-frame                       # before = BEFORE below
 *   npm run bench:first-frame -- --before <commit>  # another baseline
 *   npm run bench:first-frame -- --quick            # 2 loads each, writes first-frame-quick.json
 *
 * Writes bench/results/first-frame.json: per build and network, every load's time, the median,
 * and for the median load when each file on the path finished arriving, the main thread's
 * long tasks (> 50 ms, the Long Tasks API) before the frame, and, from a Chromium trace of
 * the load (categories toplevel and gpu), the main thread's time before the frame split into
 * the page's own work and the software rasteriser's:
 *
 *   busy_ms      the page's main thread running tasks (the union of its RunTask events)
 *   gpu_wait_ms  of it, blocked on the GPU process (command-buffer waits: shader compiles
 *                and links, glReadPixels of the WebGL canvas for the software compositor)
 *   own_ms       busy − gpu_wait: the page's own work (its script, style, layout), the
 *                issue's "the page's own part ≤ 1.0 s"
 *   worker_ms    the decoder worker's thread running tasks (runtime start-up, sessions, decodes)
 *
 * each for the median load and as medians over the loads (main_thread_medians: each its own
 * median, so they need not add up). Every load is traced, the timed ones too: tracing these
 * few categories costs the page little, and both builds alike.
 */
import { execSync } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync, rmSync, symlinkSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';
import { build_app, CHROMIUM_ARGS, ROOT } from '../scripts/built_app.mjs';
import { serve_static } from '../scripts/static_server.mjs';
import { results_json } from '../scripts/results_json.mjs';
import { machine_line, machine_record, measuring, quiet_start, report_failure } from './conditions.mjs';
import { git_commit } from './stats.mjs';
import { wasm_gemm_probe_at } from './wasm_probe.mjs';

/** The last commit before the first frame's work (issue 14, item 4): the runtime fetched by ORT, no precompressed files. */
const BEFORE = '24ef278';
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const QUICK = process.argv.includes('--quick');
const LOADS = QUICK ? 2 : 5;
/** Chromium's emulation: 20 Mbit/s down, 5 Mbit/s up, 40 ms added to every round trip. */
const NETWORKS = {
	local: null,
	'20mbit-40ms': { offline: false, latency: 40, downloadThroughput: 20e6 / 8, uploadThroughput: 5e6 / 8 },
};
/** The files on the first frame's path, by a part of their URL. */
const FILES = {
	'/assets/index-': 'main script',
	'/assets/decoder_worker-': 'worker script',
	'ort-wasm-simd-threaded.wasm': 'runtime',
	'manifest.json': 'manifest',
	'skeleton.json': 'skeleton',
	'.decoder.onnx': 'decoder',
	'.atlas.json': 'atlas',
	'.atlas.bin': 'atlas codes',
};
const LONG_TASKS = 8; // the longest main-thread tasks kept per load
const TRACE_MARK = 'motion-lab-trace-origin';

const arg = (name, fallback) => (process.argv.includes(name) ? process.argv[process.argv.indexOf(name) + 1] : fallback);
// The lower median, not stats.mjs's mean of the two middle loads: it must be one of the loads (its arrivals are reported).
const median = (values) => [...values].sort((a, b) => a - b)[Math.floor((values.length - 1) / 2)];
const round = (v, digits = 0) => Number(v.toFixed(digits));

/** The tree of `ref` built as that commit builds itself (its own vite.config.ts), with this checkout's node_modules. */
async function build_commit(ref) {
	const tree = mkdtempSync(join(tmpdir(), 'motion-lab-before-'));
	execSync(`git archive ${ref} | tar -x -C ${tree}`, { cwd: ROOT, shell: '/bin/bash' });
	symlinkSync(join(ROOT, 'node_modules'), join(tree, 'node_modules'));
	const outDir = join(tree, 'dist');
	execSync(`npx vite build --logLevel warn --outDir ${outDir} --emptyOutDir`, { cwd: tree, stdio: 'inherit' });
	return { tree, outDir };
}

/** Total length of the union of intervals [start, end) (µs) up to `until`; sorts `intervals` in place. */
function covered(intervals, until) {
	let sum = 0,
		reached = -Infinity;
	for (const [a, b] of intervals.sort((x, y) => x[0] - y[0])) {
		const from = Math.max(a, reached),
			to = Math.min(b, until);
		if (to > from) sum += to - from;
		reached = Math.max(reached, b);
	}
	return sum;
}

/**
 * The header's busy_ms, gpu_wait_ms, own_ms and worker_ms from the load's trace, up to `ms`
 * after its navigation start. The page's clock is tied to the trace's by a performance.mark
 * set once the frame is seen (`markAt`: its startTime), which also names the page's main
 * thread (events of a new renderer's first moments can be missing from the trace, so the
 * mark is not set at navigation).
 */
function main_thread_split(trace, ms, markAt) {
	const mark = trace.find((e) => e.name === TRACE_MARK);
	if (mark === undefined) throw new Error(`the trace has no ${TRACE_MARK} mark`);
	const start = { pid: mark.pid, tid: mark.tid, ts: mark.ts - 1000 * markAt };
	const names = new Map(
		trace.filter((e) => e.name === 'thread_name' && e.pid === start.pid).map((e) => [e.tid, e.args.name]),
	);
	const end = start.ts + 1000 * ms;
	const spans = (tid, pattern) =>
		trace
			.filter((e) => e.pid === start.pid && e.tid === tid && e.ph === 'X' && e.ts >= start.ts && pattern.test(e.name))
			.map((e) => [e.ts, e.ts + e.dur]);
	// the decoder worker: the busiest worker thread (onnxruntime-web's own threads are workers too)
	const workers = [...names].filter(([, name]) => name === 'DedicatedWorker thread').map(([tid]) => tid);
	const busy = covered(spans(start.tid, /RunTask/), end),
		wait = covered(
			spans(start.tid, /WaitForGetOffset|WaitForToken|WaitForCmd|ReadPixels|CommandBufferHelper::Finish/),
			end,
		);
	return {
		busy_ms: round(busy / 1000),
		gpu_wait_ms: round(wait / 1000),
		own_ms: round((busy - wait) / 1000),
		worker_ms: round(Math.max(0, ...workers.map((tid) => covered(spans(tid, /RunTask/), end))) / 1000),
	};
}

async function cold_load(browser, url, network) {
	const context = await browser.newContext({ viewport: { width: 1280, height: 800 } });
	const page = await context.newPage();
	const cdp = await context.newCDPSession(page);
	const trace = [];
	cdp.on('Tracing.dataCollected', (d) => trace.push(...d.value));
	const traced = new Promise((resolve) => cdp.once('Tracing.tracingComplete', resolve));
	await cdp.send('Tracing.start', {
		traceConfig: { includedCategories: ['toplevel', 'gpu', 'blink.user_timing', 'loading', '__metadata'] },
		transferMode: 'ReportEvents',
	});
	if (network) {
		await cdp.send('Network.enable');
		await cdp.send('Network.emulateNetworkConditions', network);
	}
	const finished = [];
	page.on('requestfinished', (request) => finished.push(request));
	// Main-thread tasks over 50 ms (the Long Tasks API): what keeps the page from acting on what has arrived.
	await page.addInitScript(() => {
		window.__longTasks = [];
		new PerformanceObserver((list) =>
			window.__longTasks.push(...list.getEntries().map((e) => [e.startTime, e.duration])),
		).observe({ type: 'longtask', buffered: true });
	});
	await page.goto(`${url}?explore`, { timeout: 120_000 });
	await page.waitForFunction(() => window.__motionLabExplorer?.firstFrameMs != null, null, {
		timeout: 120_000,
		polling: 20,
	});
	const { ms, origin, tasks, markAt } = await page.evaluate(
		(mark) => ({
			ms: window.__motionLabExplorer.firstFrameMs,
			origin: performance.timeOrigin,
			tasks: window.__longTasks,
			markAt: performance.mark(mark).startTime,
		}),
		TRACE_MARK,
	);
	await cdp.send('Tracing.end');
	await traced;
	const arrived = {};
	let bytes = 0; // as sent (compressed), every file before the frame
	for (const request of finished) {
		const timing = request.timing();
		if (timing.startTime + timing.responseEnd - origin <= ms) bytes += (await request.sizes()).responseBodySize;
		const path = new URL(request.url()).pathname;
		const name = Object.entries(FILES).find(
			([part]) => path.includes(part) && !(part === '.atlas.json' && path.endsWith('.bin')),
		)?.[1];
		if (name && timing.responseEnd > 0) arrived[name] = round(timing.startTime + timing.responseEnd - origin);
	}
	await context.close();
	const before = tasks.filter(([start]) => start < ms);
	return {
		ms: round(ms),
		arrived,
		bytes,
		long_tasks_ms: round(before.reduce((a, [, d]) => a + d, 0)),
		main_thread: main_thread_split(trace, ms, markAt),
		longest_tasks: before
			.sort((a, b) => b[1] - a[1])
			.slice(0, LONG_TASKS)
			.map(([start, d]) => [round(start), round(d)]),
	};
}

async function main() {
	const start = quiet_start('bench:first-frame', { committed: !QUICK });
	const before = arg('--before', BEFORE);
	const beforeCommit = execSync(`git rev-parse ${before}`, { cwd: ROOT }).toString().trim();
	const old = await build_commit(beforeCommit);
	const after = await build_app();
	const servers = { before: await serve_static(old.outDir), after: await serve_static(after) };
	measuring(start); // after both builds
	const browser = await chromium.launch({ executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS });
	const runs = {};
	let gemm = null;
	try {
		for (const [network, conditions] of Object.entries(NETWORKS)) {
			runs[network] = { before: [], after: [] };
			for (let i = 0; i < LOADS; i++) {
				for (const build of ['before', 'after'])
					runs[network][build].push(await cold_load(browser, servers[build].url, conditions));
			}
		}
		gemm = await wasm_gemm_probe_at(browser, servers.after.url);
	} finally {
		await browser.close();
		await Promise.all(Object.values(servers).map((s) => s.close()));
		rmSync(old.tree, { recursive: true, force: true });
		rmSync(after, { recursive: true, force: true });
	}
	const machine = machine_record(start, { wasm_gemm: gemm });
	const summary = (loads) => {
		const ms = loads.map((l) => l.ms),
			m = median(ms);
		const at = loads.find((l) => l.ms === m);
		const split = (key) => median(loads.map((l) => l.main_thread[key]));
		return {
			median_ms: m,
			runs_ms: ms,
			main_thread_medians: Object.fromEntries(Object.keys(at.main_thread).map((key) => [key, split(key)])),
			median_load: {
				arrivals_ms: at.arrived,
				bytes: at.bytes,
				long_tasks_ms: at.long_tasks_ms,
				main_thread: at.main_thread,
				longest_tasks: at.longest_tasks,
			},
		};
	};
	const result = {
		...git_commit(ROOT, { untracked: true }),
		before: beforeCommit,
		date: new Date().toISOString(),
		quick: QUICK,
		loads: LOADS,
		networks: NETWORKS,
		machine,
		versions: {
			chromium: browser.version(),
			'onnxruntime-web': JSON.parse(readFileSync(join(ROOT, 'node_modules/onnxruntime-web/package.json'), 'utf8'))
				.version,
		},
		results: Object.fromEntries(
			Object.entries(runs).map(([network, r]) => [network, { before: summary(r.before), after: summary(r.after) }]),
		),
	};
	console.log(`first decoded frame · Chromium ${result.versions.chromium}`);
	console.log(machine_line(machine));
	for (const [network, r] of Object.entries(result.results)) {
		for (const build of ['before', 'after']) {
			console.log(
				`  ${network.padEnd(12)} ${build.padEnd(6)} median ${String(r[build].median_ms).padStart(6)} ms  (${r[build].runs_ms.join(', ')})  arrivals ${JSON.stringify(r[build].median_load.arrivals_ms)}; main-thread tasks > 50 ms: ${r[build].median_load.long_tasks_ms} ms; main thread (medians) ${JSON.stringify(r[build].main_thread_medians)}`,
			);
		}
	}
	const file = join(ROOT, `bench/results/first-frame${QUICK ? '-quick' : ''}.json`);
	mkdirSync(join(ROOT, 'bench/results'), { recursive: true });
	writeFileSync(file, results_json(result, file.slice(ROOT.length)));
	console.log(`  wrote ${file.slice(ROOT.length)}`);
}

main().catch((error) => report_failure('bench:first-frame', error));
