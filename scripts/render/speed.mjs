/**
 * Render blocks of what a user waits for (docs/benchmarks.md, the README's headline): the
 * interactive latencies of bench/results/interactive.json (`npm run bench:interactive`) and
 * the time to the first decoded frame of bench/results/first-frame.json
 * (`npm run bench:first-frame`). Registered in scripts/render_docs.mjs.
 *
 * Every verdict is computed from the numbers against the named goals below (issue 14).
 */

import { commit_of, fixed, int, list, machine_text, pct, source, table } from './format.mjs';

export const INTERACTIVE = 'bench/results/interactive.json';
export const FIRST_FRAME = 'bench/results/first-frame.json';
/** A block whose results file has not been written yet says so, and which command writes it. */
const not_measured = (path, command) => `Not measured yet: \`${command}\` writes \`${path}\`.`;

/** Event → end of the render() that draws it, p95 (ms); a clip edit's whole wait (ms). */
export const INTERACTIVE_GOALS = {
	ik_drag_p95_ms: 16,
	slider_single_p95_ms: 33,
	slider_grid_p95_ms: 100,
	foot_lock_1800_ms: 1000,
	// the latent-space IK issue's: refreshed at least every 100 ms while dragging, and the first
	// update within the single-view slider's p95 of the same run + 20 ms
	live_gap_p95_ms: 100,
	live_first_over_slider_ms: 20,
};
/** Navigation → first decoded frame drawn, median of the cold loads (ms). */
export const FIRST_FRAME_GOALS = { local: 1500, '20mbit-40ms': 5000 };
/** The speed issue's "in any case the page's own part ≤ 1.0 s": the main thread's own work before the first frame. */
export const FIRST_FRAME_OWN_GOAL_MS = 1000;
const IK_SOLVERS = ['JDLS', 'MGIK-10', 'MGIK-100'];
const LOCK_SOLVERS = ['JDLS', 'MGIK-100'];
const NETWORK_NAMES = {
	local: 'local (same machine)',
	'20mbit-40ms': '20 Mbit/s, 40 ms round trip (Chromium emulation)',
};

const ms = (x) => (x >= 100 ? int(x) : fixed(x, 1));
const verdict = (met) => (met ? 'met' : '**missed**');

/** The goal rows of the interactive benchmark: [what, measured, target, met, kind] (kind: ik, ik-page, slider, slider-page, live, lock; the headline picks rows by it). */
export function interactive_goals(r) {
	const slowest = IK_SOLVERS.reduce((a, b) => (r.ik_drag[b].p95_total_ms > r.ik_drag[a].p95_total_ms ? b : a));
	const g = INTERACTIVE_GOALS;
	return [
		[
			'IK drag, p95 (slowest of JDLS, MGIK-10, MGIK-100)',
			`${ms(r.ik_drag[slowest].p95_total_ms)} ms (${slowest})`,
			`≤ ${g.ik_drag_p95_ms} ms`,
			r.ik_drag[slowest].p95_total_ms <= g.ik_drag_p95_ms,
			'ik',
		],
		[
			'latent slider, single view, p95',
			`${ms(r.slider_single.p95_total_ms)} ms`,
			`≤ ${g.slider_single_p95_ms} ms`,
			r.slider_single.p95_total_ms <= g.slider_single_p95_ms,
			'slider',
		],
		[
			'latent slider, 5 × 5 grid, p95',
			`${ms(r.slider_grid.p95_total_ms)} ms`,
			`≤ ${g.slider_grid_p95_ms} ms`,
			r.slider_grid.p95_total_ms <= g.slider_grid_p95_ms,
			'slider',
		],
		// The speed issue's fallback for a missed slider goal: the page's own part (the browser's frame work on the
		// software rasteriser taken out, sample by sample) within the same goal.
		...(r.slider_single.p95_page_ms === undefined
			? []
			: [
					['single view', r.slider_single, g.slider_single_p95_ms],
					['5 × 5 grid', r.slider_grid, g.slider_grid_p95_ms],
				].map(([name, s, goal]) => [
					`latent slider, ${name}, p95 of the page's part (the browser's frame work after render() taken out)`,
					`${ms(s.p95_page_ms)} ms`,
					`≤ ${goal} ms`,
					s.p95_page_ms <= goal,
					'slider-page',
				])),
		...ik_page_goals(r),
		...live_goals(r),
		...LOCK_SOLVERS.map((s) => [
			`foot lock on ${int(r.foot_lock.clip.frames)} frames, ${s}, p50`,
			`${ms(r.foot_lock[s].p50_total_ms)} ms`,
			`≤ ${fixed(g.foot_lock_1800_ms / 1000, 0)} s`,
			r.foot_lock[s].p50_total_ms <= g.foot_lock_1800_ms,
			'lock',
		]),
	];
}

/**
 * An IK drag's p95 of the page's code alone (solve, state update, render()), when the run
 * split it (files before it did not): the rest of an IK sample is Chromium holding the
 * pointer move for the next frame (inputMs) and the browser's frame work.
 */
function ik_page_goals(r) {
	if (IK_SOLVERS.some((s) => r.ik_drag[s].p95_own_ms === undefined)) return [];
	const slowest = IK_SOLVERS.reduce((a, b) => (r.ik_drag[b].p95_own_ms > r.ik_drag[a].p95_own_ms ? b : a)),
		goal = INTERACTIVE_GOALS.ik_drag_p95_ms;
	return [
		[
			"IK drag, p95 of the page's part (its code: solve, state update, render(); slowest solver)",
			`${ms(r.ik_drag[slowest].p95_own_ms)} ms (${slowest})`,
			`≤ ${goal} ms`,
			r.ik_drag[slowest].p95_own_ms <= goal,
			'ik-page',
		],
	];
}

/** The live latent-space IK goals, when the run measured them (files before it did not). */
function live_goals(r) {
	const live = r.latent_live,
		g = INTERACTIVE_GOALS;
	if (live?.p95_gap_ms === undefined) return [];
	const first = r.slider_single.p95_total_ms + g.live_first_over_slider_ms;
	const row = (what, value, limit) => [
		`live latent-space IK drag, ${what}`,
		`${ms(value)} ms`,
		`≤ ${ms(limit)} ms`,
		value <= limit,
		'live',
	];
	return [
		row('gap between decodes drawn while dragging, p95', live.p95_gap_ms, g.live_gap_p95_ms),
		row(
			"first update after the drag starts, p95 (the slider's p95 in this run + 20 ms)",
			live.p95_first_update_ms,
			first,
		),
		// as for the sliders: the page's own part, the browser's frame work on the software rasteriser taken out
		...(live.p95_gap_page_ms === undefined
			? []
			: [
					row(
						"gap between decodes drawn, p95 of the page's part (the browser's frame work taken out)",
						live.p95_gap_page_ms,
						g.live_gap_p95_ms,
					),
					row(
						"first update, p95 of the page's part (the browser's frame work taken out)",
						live.p95_first_update_page_ms,
						first,
					),
				]),
	];
}

function interactive_run(ctx) {
	const r = ctx.maybe_json(INTERACTIVE);
	if (r === null) return not_measured(INTERACTIVE, 'npm run bench:interactive');
	const v = r.versions,
		p = r.protocol;
	return [
		`Measured with \`npm run bench:interactive\` on ${r.date.slice(0, 10)} at commit ${commit_of(r)}: Chromium ${v.chromium} headless at ` +
			`${p.viewport.width} × ${p.viewport.height}, real pointer events (${p.drags} drags of ${p.moves_per_drag} moves, ${p.move_interval_ms} ms apart, per row), ` +
			`WebGL 2 on the software rasteriser (${v.webgl_renderer.replace(/\|/g, '/')}: Chromium runs with --disable-gpu` +
			`${v.multisampling === false ? `; the app detects it and draws without multisampling${v.shadows === false ? ' or shadows' : ''}, render/stage.ts` : v.multisampling ? '; drawn with 4× multisampling' : ''}), three ${v.three}, onnxruntime-web ${v['onnxruntime-web']}; ` +
			`${machine_text(r.machine)}.`,
		'',
		source(INTERACTIVE),
	].join('\n');
}

function interactive_table(ctx) {
	const r = ctx.maybe_json(INTERACTIVE);
	if (r === null) return not_measured(INTERACTIVE, 'npm run bench:interactive');
	const row = (name, s, extra = '') => [
		name,
		`${ms(s.p50_total_ms)} / ${ms(s.p95_total_ms)}`,
		ms(s.p50_solve_ms),
		ms(s.p50_state_ms),
		ms(s.p50_render_ms),
		ms(s.p50_other_ms),
		`${s.samples}${extra}`,
	];
	const lock = r.foot_lock;
	const rows = [
		...IK_SOLVERS.map((s) => row(`IK drag, ${s}`, r.ik_drag[s])),
		row('latent slider, single view', r.slider_single),
		row('latent slider, 5 × 5 grid', r.slider_grid),
		...LOCK_SOLVERS.map((s) =>
			row(
				`foot lock, ${int(lock.clip.frames)} frames, ${s}`,
				lock[s],
				` (${int(lock[s].frames_solved)} frames solved, ${lock[s].contacts} contacts, ${lock[s].p50_frames} slices)`,
			),
		),
	];
	const live = r.latent_live;
	const liveText =
		live?.p95_gap_ms === undefined
			? ''
			: `\n\nLive latent-space IK (IK mode's "live: drags solve through the model" on ${live.model}'s decode at frame ${live.frame + 1}, ` +
				`${live.drags} drags of the left hand): the motion was redrawn every ${ms(live.p50_gap_ms)} ms at p50 and ${ms(live.p95_gap_ms)} ms at p95 ` +
				`while the pointer was down (${int(live.gaps)} gaps, from the first move to the release), and each drag's first update came ` +
				`${ms(live.p50_first_update_ms)} / ${ms(live.p95_first_update_ms)} ms (p50 / p95) after its first move. Per decode drawn, at p50: ` +
				`${live.p50_tries} ${live.p50_tries === 1 ? 'try' : 'tries'} of the solver taking ${ms(live.p50_solve_ms)} ms (each one decode of the whole motion in the worker and the page's step), ` +
				`${ms(live.p50_decode_ms)} ms for a decode of its own (only when no kept try had one), ${ms(live.p50_show_ms)} ms showing it (the session, the store, the panel) ` +
				`and ${ms(live.p50_to_drawn_ms)} ms until the render() that drew it; the rest of a gap is the pointer events' handling and the frames drawn between.` +
				(live.p50_gap_page_ms === undefined
					? ''
					: ` Of a gap, the main thread spent all but ${ms(live.p50_gap_page_ms)} ms (p50; ${ms(live.p95_gap_page_ms)} at p95) in the browser's own work for the frames drawn in it (on the software rasteriser, drawing and reading back the canvas); ` +
						`of a first update, all but ${ms(live.p50_first_update_page_ms)} / ${ms(live.p95_first_update_page_ms)} ms.`);
	const single = r.slider_single,
		grid = r.slider_grid;
	const ikText = IK_SOLVERS.every((s) => r.ik_drag[s].p50_input_ms !== undefined)
		? '\n\nAn IK drag, split (p50 / p95, ms): ' +
			IK_SOLVERS.map((s) => {
				const d = r.ik_drag[s];
				return (
					`${s}: from the event's timestamp to its first listener ${ms(d.p50_input_ms)} / ${ms(d.p95_input_ms)}, ` +
					`the page's code (solve, state update, render()) ${ms(d.p50_own_ms)} / ${ms(d.p95_own_ms)}`
				);
			}).join('; ') +
			". The rest of a sample is the pointer move's wait for the next frame: Chromium dispatches pointer moves at the start of a frame, so the page's handler runs up to a frame interval after the event's timestamp."
		: '';
	return [
		table(
			[
				'action',
				'event → drawn, p50 / p95 (ms)',
				'solve or decode (ms)',
				'state update (ms)',
				'render() (ms)',
				'waiting and the rest (ms)',
				'samples',
			],
			rows,
		),
		'',
		"Parts at p50. Solve: the IK solver's own time; for a slider the decoder worker's answer — session.run " +
			`(${ms(single.p50_worker_ms)} ms single, ${ms(grid.p50_worker_ms)} ms grid), forward kinematics (${ms(single.p50_fk_ms)} and ${ms(grid.p50_fk_ms)} ms) ` +
			`and the rest of the round trip, both messages and the wait behind the worker's other requests (${ms(single.p50_queue_ms)} and ${ms(grid.p50_queue_ms)} ms: ` +
			'the style classifier shares the worker; it runs once the scene has settled, ui/settle.ts' +
			(single.p50_toWorker_ms === undefined
				? ''
				: `; split, the message to the worker ${ms(single.p50_toWorker_ms)} and ${ms(grid.p50_toWorker_ms)} ms, the answer's way back to the page ${ms(single.p50_fromWorker_ms)} and ${ms(grid.p50_fromWorker_ms)} ms, ` +
					`of which the main thread spent ${ms(single.p50_frameWork_ms)} and ${ms(grid.p50_frameWork_ms)} ms in the browser's own work for a frame after render() ` +
					`(${pct(single.p50_frameWork_ms / single.p50_fromWorker_ms, 0)} and ${pct(grid.p50_frameWork_ms / grid.p50_fromWorker_ms, 0)} of the way back; p95 ${ms(single.p95_frameWork_ms)} and ${ms(grid.p95_frameWork_ms)} ms)`) +
			'); for a foot lock the solving summed over its ~12 ms slices. ' +
			'State update: the input handler and the store (for a slider also the scene assembly). The rest: waiting for the decode in flight ' +
			'(a newer slider position replaces one still waiting) and for the next animation frame, and for a foot lock what the page did between its slices (each slice is its own task).' +
			liveText +
			ikText,
		'',
		source(INTERACTIVE),
	].join('\n');
}

function interactive_goals_block(ctx) {
	const r = ctx.maybe_json(INTERACTIVE);
	if (r === null) return not_measured(INTERACTIVE, 'npm run bench:interactive');
	const goals = interactive_goals(r);
	const met = goals.filter((g) => g[3]).length;
	return [
		table(
			['goal', 'measured', 'target', 'verdict'],
			goals.map(([what, value, target, ok]) => [what, value, target, verdict(ok)]),
		),
		'',
		`${met} of ${goals.length} goals met in this run, on ${machine_text(r.machine)}.`,
		'',
		source(INTERACTIVE),
	].join('\n');
}

/** The first-frame goals: [network, after's median, target, met]. */
export function first_frame_goals(f) {
	return Object.entries(FIRST_FRAME_GOALS)
		.filter(([n]) => f.results[n])
		.map(([n, goal]) => [n, f.results[n].after.median_ms, goal, f.results[n].after.median_ms <= goal]);
}

/** The page's own part per network, where the run split the main thread (files before it did not): [network, median own ms, met]. */
export function first_frame_own_goals(f) {
	return Object.keys(FIRST_FRAME_GOALS)
		.filter((n) => f.results[n]?.after.main_thread_medians)
		.map((n) => {
			const own = f.results[n].after.main_thread_medians.own_ms;
			return [n, own, own <= FIRST_FRAME_OWN_GOAL_MS];
		});
}

function first_frame_block(ctx) {
	const f = ctx.maybe_json(FIRST_FRAME);
	if (f === null) return not_measured(FIRST_FRAME, 'npm run bench:first-frame');
	const split = Object.values(f.results).some((r) => r.after.main_thread_medians);
	const rows = Object.entries(f.results).flatMap(([network, r]) =>
		['before', 'after'].map((build) => [
			NETWORK_NAMES[network] ?? network,
			build === 'before' ? `before (\`${f.before.slice(0, 7)}\`)` : 'after (this build)',
			`${int(r[build].median_ms)}`,
			r[build].runs_ms.map(int).join(', '),
			Object.entries(r[build].median_load.arrivals_ms)
				.sort((a, b) => a[1] - b[1])
				.map(([name, t]) => `${name} ${int(t)}`)
				.join(', '),
			fixed(r[build].median_load.bytes / 1e6, 2),
			int(r[build].median_load.long_tasks_ms),
			...(split
				? [
						r[build].main_thread_medians
							? ['busy_ms', 'gpu_wait_ms', 'own_ms'].map((k) => int(r[build].main_thread_medians[k])).join(' / ')
							: '—',
						r[build].main_thread_medians ? int(r[build].main_thread_medians.worker_ms) : '—',
					]
				: []),
		]),
	);
	const goals = first_frame_goals(f);
	const wire = Object.entries(f.results)
		.filter(([n]) => f.networks[n])
		.map(([n, r]) => {
			const { bytes, long_tasks_ms: busy } = r.after.median_load,
				seconds = bytes / f.networks[n].downloadThroughput;
			return (
				`At ${NETWORK_NAMES[n] ?? n} the ${fixed(bytes / 1e6, 2)} MB this build sends before its first frame need ${fixed(seconds, 1)} s on the wire ` +
				`(the frame came at ${fixed(r.after.median_ms / 1000, 1)} s); locally and there the main thread was busy in tasks over 50 ms for ` +
				`${fixed(f.results.local.after.median_load.long_tasks_ms / 1000, 1)} and ${fixed(busy / 1000, 1)} s before the frame.`
			);
		});
	return [
		`Measured with \`npm run bench:first-frame\` on ${f.date.slice(0, 10)} at commit ${commit_of(f)}: Chromium ${f.versions.chromium} headless, ` +
			`${f.loads} cold loads per build and network (fresh browser context, empty cache), the two builds' loads interleaved, ` +
			`served by scripts/static_server.mjs with the isolation headers; ${machine_text(f.machine)}.`,
		'',
		table(
			[
				'network',
				'build',
				'first decoded frame, median (ms)',
				'each load (ms)',
				'median load: file arrived at (ms)',
				'MB sent before it',
				'main-thread tasks > 50 ms before it (ms)',
				...(split
					? [
							'main thread before it: busy / blocked on the GPU process / own work (ms, medians)',
							'decoder worker busy before it (ms, median)',
						]
					: []),
			],
			rows,
		),
		'',
		...(split
			? [
					"From a Chromium trace of each load: the page's main thread running tasks before the first frame, of that the time blocked on the GPU process " +
						'(command-buffer waits: SwiftShader compiling and linking shaders, and the WebGL canvas read back for the software compositor), ' +
						"and the rest, the page's own work (script, style, layout); beside it the decoder worker's busy time, which runs alongside. " +
						'Each figure is its own median over the loads, so they need not add up (bench/first_frame.mjs says how each is measured).',
					'',
				]
			: []),
		table(
			['goal', 'measured (after)', 'target', 'verdict'],
			[
				...goals.map(([n, value, goal, ok]) => [
					`first decoded frame, ${NETWORK_NAMES[n] ?? n}, median`,
					`${int(value)} ms`,
					`≤ ${fixed(goal / 1000, 1)} s`,
					verdict(ok),
				]),
				...first_frame_own_goals(f).map(([n, own, ok]) => [
					`the page's own work on the main thread before the first frame, ${NETWORK_NAMES[n] ?? n}, median`,
					`${int(own)} ms`,
					`≤ ${fixed(FIRST_FRAME_OWN_GOAL_MS / 1000, 1)} s`,
					verdict(ok),
				]),
			],
		),
		'',
		...wire.flatMap((w) => [w, '']),
		source(FIRST_FRAME),
	].join('\n');
}

/** README headline rows: [measured, value, goal / reference]. */
export function speed_headline_rows(ctx) {
	const rows = [];
	const r = ctx.maybe_json(INTERACTIVE);
	if (r) {
		const g = interactive_goals(r),
			of = (kind) => g.filter((row) => row[4] === kind);
		const [ik] = of('ik'),
			sliders = of('slider'),
			page = of('slider-page'),
			live = of('live'),
			lock = of('lock');
		rows.push(
			['IK drag, event → drawn, p95 (slowest solver)', ik[1], `${ik[2]}: ${verdict(ik[3])}`],
			...of('ik-page').map((row) => [
				"IK drag, p95 of the page's part (its code: solve, state update, render())",
				row[1],
				`${row[2]}: ${verdict(row[3])}`,
			]),
			[
				'Latent slider, event → drawn, p95: single view / 5 × 5 grid',
				`${sliders[0][1]} / ${sliders[1][1]}`,
				`${sliders[0][2]} / ${sliders[1][2]}: ${verdict(sliders[0][3])} / ${verdict(sliders[1][3])}`,
			],
			...(page.length === 2
				? [
						[
							"Latent slider, p95 of the page's part (the browser's frame work taken out): single view / 5 × 5 grid",
							`${page[0][1]} / ${page[1][1]}`,
							`${page[0][2]} / ${page[1][2]}: ${verdict(page[0][3])} / ${verdict(page[1][3])}`,
						],
					]
				: []),
			...(live.length === 4
				? [
						[
							"Live latent-space IK drag, p95: gap between decodes drawn / first update (all; the page's part)",
							`${live[0][1]} / ${live[1][1]}; ${live[2][1]} / ${live[3][1]}`,
							`${live[0][2]} / ${live[1][2]}: ${verdict(live[0][3])} / ${verdict(live[1][3])}; ${verdict(live[2][3])} / ${verdict(live[3][3])}`,
						],
					]
				: []),
			[
				`Foot lock on a ${int(r.foot_lock.clip.frames)}-frame clip, p50: ${list(LOCK_SOLVERS)}`,
				list(lock.map((row) => row[1])),
				`${lock[0][2]}: ${list(lock.map((row) => verdict(row[3])))}`,
			],
		);
	}
	const f = ctx.maybe_json(FIRST_FRAME);
	if (f) {
		for (const [n, value, goal, ok] of first_frame_goals(f)) {
			rows.push([
				`First decoded frame after page load, ${n === 'local' ? 'local' : '20 Mbit/s, 40 ms'} (median of ${f.loads} cold loads)`,
				`${int(value)} ms`,
				`≤ ${fixed(goal / 1000, 1)} s: ${verdict(ok)}`,
			]);
		}
		const own = first_frame_own_goals(f);
		if (own.length > 0)
			rows.push([
				`First decoded frame: the page's own main-thread work before it (the time blocked on the GPU process taken out), ${own.map(([n]) => (n === 'local' ? 'local' : '20 Mbit/s')).join(' / ')}`,
				own.map(([, v]) => `${int(v)} ms`).join(' / '),
				`≤ ${fixed(FIRST_FRAME_OWN_GOAL_MS / 1000, 1)} s: ${own.map(([, , ok]) => verdict(ok)).join(' / ')}`,
			]);
	}
	return rows;
}

/** The README's line under its headline: how loaded the machine was when these were measured. */
export function speed_headline_sources(ctx) {
	return [INTERACTIVE, FIRST_FRAME].filter((p) => ctx.exists(p));
}

export const SPEED_BLOCKS = {
	'interactive-run': interactive_run,
	'interactive-table': interactive_table,
	'interactive-goals': interactive_goals_block,
	'first-frame': first_frame_block,
};
