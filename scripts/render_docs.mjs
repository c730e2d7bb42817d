#!/usr/bin/env node
/**
 * `npm run docs`: renders every measured number in the README and the docs from the results
 * files that the benchmarks and the training commands write. Nothing measured is typed by hand.
 *
 *   node scripts/render_docs.mjs            # rewrite the blocks in place
 *   node scripts/render_docs.mjs --check    # exit 1, naming file and block, if anything differs
 *
 * A block is the text between two marker comments on lines of their own:
 *
 *   <!-- render:decode-table -->
 *   … generated, replaced on every run …
 *   <!-- /render:decode-table -->
 *
 * Its name picks the renderer in BLOCKS below; each renderer reads its results files only:
 *
 *   bench/results/decode.json          npm run bench:decode
 *   bench/results/ik.json              npm run bench:ik
 *   bench/results/interactive.json, first-frame.json   npm run bench:interactive, bench:first-frame (renderers in render/speed.mjs)
 *   docs/results/generative-sanity.json   python -m training sanity --runs runs/finetune (the shipped models)
 *   docs/results/thesis-recipe/generative-sanity.json, dasae-style-size-12min.json   python -m training sanity --out docs/results/thesis-recipe
 *   docs/results/dataset.json          python -m training prepare
 *   docs/results/weight-screen/*.log, plain-code-logs/*.log, checkpoints/<id>/train.log   python -m training train
 *   public/ik/gp-*.json, public/models/manifest.json   python -m training ikprior / export
 *   docs/results/chmm.json             python -m training chmm (renderers in render/chmm.mjs)
 *   docs/results/chmm-missing-pairs.json   python -m training chmm-missing (render/chmm.mjs)
 *
 * Verdicts ("met", "within", "× JDLS") are computed here from those numbers by the rules
 * written next to them; a goal or threshold is a named constant, never a measurement.
 * The test tests/web/docs_rendered.test.ts calls render_all() and compares with the files.
 */
import { existsSync, readdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join, relative, sep } from 'node:path';
import { fileURLToPath } from 'node:url';
import { CHMM_BLOCKS } from './render/chmm.mjs';
import { EVAL_BLOCKS } from './render/eval.mjs';
import { FIRST_FRAME, SPEED_BLOCKS, speed_headline_rows, speed_headline_sources } from './render/speed.mjs';

// ---------------------------------------------------------------------------------------------
// Goals and thresholds (settings, not measurements).

/** The decode benchmark's goals: per decoder p50 of session.run for one 120-frame sequence and for a 25-sequence grid. */
const DECODE_GOALS = { seq_p50_ms: 5, grid_p50_ms: 60 };
/** The first-frame goal of decode.json files written before bench:first-frame (render/speed.mjs has today's). */
const OLD_FIRST_FRAME_GOAL_MS = 2000;
/** What MGIK was aimed to cost per frame, as a multiple of the speed-tuned JDLS (issue 14; the thesis: 1.1 / 0.55 ms = 2× for MGIK-10). */
const MGIK_COST_GOALS = { 'MGIK-10': 2.5, 'MGIK-100': 5 };
/** Thesis table 5.1 (C++, one core of a Xeon of its day), ms per frame: cited, not measured here. */
const THESIS_IK_MS = { JDLS: 0.55, 'MGIK-10': 1.1, 'MGIK-100': 3.1 };
/** `python -m training sanity` ships the DASAE with the best restyle accuracy among those within this × SAE's error (training/eval/sanity.py). */
const RECONSTRUCTION_TOLERANCE = 1.15;
/** A discriminator whose loss is below this has won: it tells the codes from N(0, I) almost always. */
const DISCRIMINATOR_WON = 0.1;
/** A discriminator whose loss stays above this is near chance (2 ln 2 ≈ 1.39 when it cannot tell at all). */
const DISCRIMINATOR_NEAR_CHANCE = 1.0;
/** Two validation losses within this fraction of each other "keep pace". */
const SAME_PACE = 0.05;

// ---------------------------------------------------------------------------------------------
// Markdown blocks.

const OPEN = /^<!-- render:([a-z0-9-]+) -->$/;
const CLOSE = /^<!-- \/render:([a-z0-9-]+) -->$/;

/**
 * The render blocks of a markdown text, in order: name, the body between the markers (without
 * the marker lines) and the 1-based line of the opening marker. Throws on unbalanced markers.
 * @param {string} text
 * @param {string} [file] for messages
 * @returns {{ name: string, body: string, line: number }[]}
 */
export function blocks_of(text, file = '(text)') {
	const lines = text.split('\n');
	const blocks = [];
	let open = null;
	lines.forEach((line, i) => {
		const o = OPEN.exec(line);
		const c = CLOSE.exec(line);
		if (o) {
			if (open) throw new Error(`${file}:${i + 1}: render:${o[1]} opens inside render:${open.name} (line ${open.line})`);
			open = { name: o[1], line: i + 1, start: i + 1 };
		} else if (c) {
			if (!open || open.name !== c[1]) throw new Error(`${file}:${i + 1}: /render:${c[1]} closes nothing open`);
			blocks.push({ name: open.name, body: lines.slice(open.start, i).join('\n'), line: open.line });
			open = null;
		}
	});
	if (open) throw new Error(`${file}:${open.line}: render:${open.name} is never closed`);
	return blocks;
}

/** Every markdown file that may hold blocks: README.md, docs/**, web/src/ik/README.md. */
export function doc_files(root) {
	const files = ['README.md'];
	const walk = (dir) => {
		for (const entry of readdirSync(join(root, dir), { withFileTypes: true }).sort((a, b) => a.name.localeCompare(b.name))) {
			const path = `${dir}/${entry.name}`;
			if (entry.isDirectory()) walk(path);
			else if (entry.name.endsWith('.md')) files.push(path);
		}
	};
	if (existsSync(join(root, 'docs'))) walk('docs');
	if (existsSync(join(root, 'web/src/ik/README.md'))) files.push('web/src/ik/README.md');
	return files.filter((f) => existsSync(join(root, f)));
}

/**
 * The expected text of every markdown file that holds render blocks, keyed by its path
 * relative to root ('/' separators), with each block's body rendered from the results files.
 * @param {string} root the repository root
 * @returns {Record<string, string>}
 */
export function render_all(root) {
	const ctx = context(root);
	const out = {};
	for (const file of doc_files(root)) {
		const text = readFileSync(join(root, file), 'utf8');
		if (blocks_of(text, file).length === 0) continue;
		out[file] = render_text(text, ctx, file);
	}
	return out;
}

/**
 * One markdown text with its blocks rendered (what render_all does to each file).
 * @param {string} root the repository root
 * @param {string} text
 * @param {string} [file] for messages
 */
export function render_markdown(root, text, file = '(text)') {
	return render_text(text, context(root), file);
}

function render_text(text, ctx, file) {
	const lines = text.split('\n');
	const result = [];
	let inside = null;
	lines.forEach((line, i) => {
		const o = OPEN.exec(line);
		const c = CLOSE.exec(line);
		if (o) {
			const render = BLOCKS[o[1]];
			if (!render) throw new Error(`${file}:${i + 1}: no renderer for render:${o[1]} (known: ${Object.keys(BLOCKS).join(', ')})`);
			inside = o[1];
			result.push(line, ...render(ctx).replace(/\n+$/, '').split('\n'));
		} else if (c) {
			inside = null;
			result.push(line);
		} else if (!inside) {
			result.push(line);
		}
	});
	return result.join('\n');
}

// ---------------------------------------------------------------------------------------------
// Results files.

function context(root) {
	const cache = new Map();
	const read = (path, parse) => {
		if (!cache.has(path)) {
			const full = join(root, path);
			cache.set(path, existsSync(full) ? parse(readFileSync(full, 'utf8')) : null);
		}
		return cache.get(path);
	};
	return {
		root,
		/** A JSON file, or null when it does not exist. */
		maybe_json: (path) => read(path, JSON.parse),
		/** A JSON file; throws, naming it and the command that writes it, when missing. */
		json(path, command) {
			const value = read(path, JSON.parse);
			if (value === null) throw new Error(`${path} is missing: it is written by \`${command}\``);
			return value;
		},
		/** A training log (`python -m training train` writes `train.log` in its run folder), parsed. */
		log(path) {
			const value = read(path, parse_log);
			if (value === null) throw new Error(`${path} is missing (a training log)`);
			return value;
		},
		exists: (path) => existsSync(join(root, path)),
	};
}

/**
 * A train.log: the config line and one entry per epoch.
 *   … training <name>: {config json}
 *   … epoch   5    3.9 min  d_a 0.0118  rec 0.4441  delta 0.0862  fool 5.6143  | val rec 0.4631 delta 0.0871
 *   … stopped <name> after epoch 41 (30.0 min); best val rec 0.4219
 */
export function parse_log(text) {
	let config = null;
	const epochs = [];
	for (const line of text.split('\n')) {
		const head = / training [^:]+: (\{.*\})$/.exec(line);
		if (head) {
			config = JSON.parse(head[1]);
			continue;
		}
		const e = / epoch +(\d+) +([\d.]+) min +(.*)\| val (.*)$/.exec(line);
		if (!e) continue;
		const pairs = (s) => Object.fromEntries([...s.matchAll(/([a-z_]+(?: [a-z]+)?) (-?[\d.]+(?:e-?\d+)?)/g)].map((m) => [m[1], Number(m[2])]));
		epochs.push({ epoch: Number(e[1]), minutes: Number(e[2]), train: pairs(e[3]), val: pairs(e[4]) });
	}
	if (!config) throw new Error('not a training log: no "training <name>: {config}" line');
	return { config, epochs };
}

// ---------------------------------------------------------------------------------------------
// Formatting.

const fixed = (x, digits) => Number(x).toFixed(digits);
const pct = (fraction, digits = 1) => (fraction > 0 && fixed(fraction * 100, digits) === fixed(0, digits) ? `< ${fixed(1 / 10 ** digits, digits)} %` : `${fixed(fraction * 100, digits)} %`);
/** "a, b and c", or the one value with "each" when they print alike. */
const same_or_list = (values, unit) => (new Set(values).size === 1 && values.length > 1 ? `${values[0]}${unit} each` : list(values.map((v) => `${v}${unit}`)));
/** 81365 → "81,365" (independent of the locale). */
const int = (n) => String(Math.round(n)).replace(/\B(?=(\d{3})+(?!\d))/g, ',');
const sci = (x) => {
	const [m, e] = Number(x).toExponential(2).split('e');
	return `${m}e${e.startsWith('+') ? e.slice(1).padStart(2, '0') : `-${e.slice(1).padStart(2, '0')}`}`;
};
const range = (values, digits, unit = '') => {
	const lo = fixed(Math.min(...values), digits);
	const hi = fixed(Math.max(...values), digits);
	return lo === hi ? `${lo}${unit}` : `${lo}–${hi}${unit}`;
};
const short_commit = (c) => `\`${String(c).slice(0, 7)}\``;
const commit_of = (r) => `${short_commit(r.commit)}${r.dirty ? ' plus uncommitted edits' : ''}`;
const table = (head, rows) => [
	`| ${head.join(' | ')} |`,
	`|${head.map(() => '---').join('|')}|`,
	...rows.map((r) => `| ${r.join(' | ')} |`),
].join('\n');
const source = (...paths) => `<sub>Rendered by \`npm run docs\` from ${paths.map((p) => `\`${p}\``).join(', ')}; do not edit.</sub>`;
const list = (items) => (items.length <= 1 ? items.join('') : `${items.slice(0, -1).join(', ')} and ${items.at(-1)}`);

// ---------------------------------------------------------------------------------------------
// Decode benchmark (bench/results/decode.json).

const DECODE = 'bench/results/decode.json';
const decode = (ctx) => ctx.json(DECODE, 'npm run bench:decode');

function decode_goals(d) {
	const models = Object.entries(d.models);
	const worst = (key) => models.reduce((a, b) => (b[1][key] > a[1][key] ? b : a));
	const [seq_id, seq] = worst('p50_ms_seq120');
	const [grid_id, grid] = worst('p50_ms_grid25');
	return [
		{ what: 'one 120-frame sequence, p50 (slowest decoder)', value: `${fixed(seq.p50_ms_seq120, 2)} ms (${seq_id})`, goal: `≤ ${DECODE_GOALS.seq_p50_ms} ms`, met: seq.p50_ms_seq120 <= DECODE_GOALS.seq_p50_ms },
		{ what: '5 × 5 grid of 120-frame sequences, p50 (slowest decoder)', value: `${fixed(grid.p50_ms_grid25, 1)} ms (${grid_id})`, goal: `≤ ${DECODE_GOALS.grid_p50_ms} ms`, met: grid.p50_ms_grid25 <= DECODE_GOALS.grid_p50_ms },
		// Files written before bench:first-frame existed carry the first frame (goal 2 s then); bench/results/first-frame.json has it now.
		...(d.first_frame_ms === undefined ? [] : [{ what: 'first decoded frame after navigation (median of cold loads)', value: `${int(d.first_frame_ms)} ms`, goal: `≤ ${OLD_FIRST_FRAME_GOAL_MS / 1000} s`, met: d.first_frame_ms <= OLD_FIRST_FRAME_GOAL_MS }]),
	];
}

function decode_run(ctx) {
	const d = decode(ctx);
	const load = d.machine.load_average_1min, after = d.machine.load_average_1min_after;
	return [
		`Measured with \`npm run bench:decode\` on ${d.date.slice(0, 10)} at commit ${commit_of(d)}: Chromium ${d.chromium} headless, ` +
			`${d.versions ? `onnxruntime-web ${d.versions['onnxruntime-web']} ` : ''}WASM + SIMD, ${d.threads} thread${d.threads === 1 ? '' : 's'}${d.cross_origin_isolated ? ', cross-origin isolated' : ''}, ` +
			(d.protocol ? `the models interleaved (${d.protocol.rounds} rounds of ${d.protocol.per_round.seq120} sequences and ${d.protocol.per_round.grid25} grids each); ` : '') +
			`${d.machine.cpus} × ${d.machine.cpu}, 1-minute load average ${fixed(load, 2)} ${after === undefined ? 'at the start' : `after the build and ${fixed(after, 2)} at the end`}` +
			`${Math.max(load, after ?? 0) > d.machine.cpus / 2 ? ' (busy: other jobs were running; timings are inflated and noisy)' : ''}` +
			`${d.machine.nice ? `; the benchmark and its browser ran at nice ${d.machine.nice}` : ''}.`,
		'',
		source(DECODE),
	].join('\n');
}

function decode_table(ctx) {
	const d = decode(ctx);
	const one = d.models_threads_1 ?? {};
	const rows = Object.entries(d.models).map(([id, m]) => [
		id,
		`${fixed(m.p50_ms_seq120, 2)} / ${fixed(m.p95_ms_seq120, 2)}`,
		`${fixed(m.p50_ms_grid25, 1)} / ${fixed(m.p95_ms_grid25, 1)}`,
		// (files written before the answer was timed with FK: the round trip of session.run alone, no FK or assembly)
		m.p50_ms_seq120_answer === undefined ? `${fixed(m.p50_ms_seq120_round_trip, 2)} / ${fixed(m.p50_ms_grid25_round_trip, 1)} (no FK)` : `${fixed(m.p50_ms_seq120_answer, 2)} / ${fixed(m.p50_ms_grid25_answer, 1)}`,
		m.p50_ms_seq120_fk === undefined ? '—' : `${fixed(m.p50_ms_seq120_fk, 2)} / ${fixed(m.p50_ms_grid25_fk, 1)}`,
		m.p50_ms_seq120_assembly === undefined ? '—' : `${fixed(m.p50_ms_seq120_assembly, 2)} / ${fixed(m.p50_ms_grid25_assembly, 1)}`,
		one[id] ? `${fixed(one[id].p50_ms_seq120, 2)} / ${fixed(one[id].p50_ms_grid25, 1)}` : '—',
		fixed(m.decoder_mflop_seq120, 1),
		`${fixed(m.gflops_seq120, 1)} / ${fixed(m.gflops_grid25, 1)}`,
	]);
	return [
		table(
			['decoder', 'session.run, 120-frame sequence p50 / p95 (ms)', 'session.run, 25-sequence grid p50 / p95 (ms)', 'worker\'s answer incl. FK, sequence / grid p50 (ms)',
				'of it FK', 'scene assembly after it', '1 thread: session.run sequence / grid p50 (ms)', 'MFLOP / sequence', 'GFLOP/s sequence / grid'],
			rows,
		),
		'',
		'The worker\'s answer is what the explorer waits for: session.run, forward kinematics of the decoded clips in the worker and both postMessages, as the page receives it; the page then assembles the scene.',
		'',
		source(DECODE),
	].join('\n');
}

function decode_goals_block(ctx) {
	const d = decode(ctx);
	const goals = decode_goals(d);
	const met = goals.filter((g) => g.met).length;
	return [
		table(['goal', 'measured', 'target', 'verdict'], goals.map((g) => [g.what, g.value, g.goal, g.met ? 'met' : '**missed**'])),
		'',
		`${met === goals.length ? 'All goals met' : `${met} of ${goals.length} goals met`} in this run (session.run alone; what a user waits for end to end is [below](#interactive-latency)).`,
		'',
		source(DECODE),
	].join('\n');
}

function decode_limits(ctx) {
	const d = decode(ctx);
	const models = Object.values(d.models);
	const p = d.wasm_probes;
	const gemm = p.gemm_512x512x512.gflops;
	const grid = models.map((m) => m.gflops_grid25);
	return [
		`A decoder costs ${range(models.map((m) => m.decoder_mflop_seq120), 1)} MFLOP per 120-frame sequence. ` +
			`The grid runs at ${range(grid, 1)} GFLOP/s, ${range(grid.map((g) => (100 * g) / gemm), 0)} % of the ${fixed(gemm, 1)} GFLOP/s ` +
			`that a 512³ MatMul reaches in the same WASM build and run; single sequences run at ${range(models.map((m) => m.gflops_seq120), 1)} GFLOP/s, ` +
			`against ${fixed(p.chain_240_matmul_b1_100x400.gflops, 1)} GFLOP/s for a chain of 240 dependent [1, 100] × [100, 400] MatMuls ` +
			`(the shape of a 2-layer LSTM's 120 steps) and ${fixed(p.chain_240_matmul_b25_100x400.gflops, 1)} GFLOP/s for the same chain at batch 25.`,
		'',
		source(DECODE),
	].join('\n');
}

// ---------------------------------------------------------------------------------------------
// IK benchmark (bench/results/ik.json).

const IK = 'bench/results/ik.json';
const ik = (ctx) => ctx.json(IK, 'npm run bench:ik');
const rms_mm = (m) => Math.sqrt(m.target_mse_m2) * 1000;

function ik_run(ctx) {
	const r = ik(ctx);
	const m = r.machine;
	const v = r.versions ?? {};
	const sel = r.selection ?? {};
	const grid = (name, unit) => (sel[name] ? `${sel[name].chosen}${unit} (${sel[name].criterion}, from ${sel[name].grid.map((g) => g.value).join(', ')})` : 'the default');
	return [
		`Measured with \`npm run bench:ik\` on ${r.date.slice(0, 10)} at commit ${commit_of(r)}, Node ${m.node}, ${m.cores} × ${m.cpu}, ` +
			`1-minute load average ${fixed(m.load_average_1min.before, 2)} before and ${fixed(m.load_average_1min.after, 2)} after; ` +
			`${int(r.clips.length)} clips, ${int(r.frames)} frames (${r.source.replace(/^.*split /, 'split ')}); stop at < ${r.protocol.tolerance_mm} mm or ${r.protocol.max_iterations} iterations. ` +
			(v.three ? `three ${v.three}, closed-chain-ik ${v['closed-chain-ik']}. ` : '') +
			'Accuracy is deterministic; timings are wall-clock on one core' + (m.load_average_1min.before > m.cores / 2 ? ', inflated by the load (the machine was shared)' : '') + '.',
		'',
		`Chosen on validation clips: JDLS damping λ = ${grid('JDLS', ' cm²')}; JDLS-accurate λ = ${grid('JDLS-accurate', ' cm²')}; closed-chain-ik restPoseFactor ${grid('closed-chain-ik', '')}, its rest pose the training mean.`,
		'',
		source(IK),
	].join('\n');
}

/** The peer the MGIK claims are made against: the results file names it (lowest joint error among the peers reaching the stop). */
const strongest_of = (r) => r.strongest_peer ?? 'JDLS';

function ik_table(ctx) {
	const r = ik(ctx);
	const jd = r.methods.JDLS;
	const peerName = strongest_of(r), peer = r.methods[peerName];
	const cap = (m) => (m.mean_iterations === 0 ? '—' : pct(m.unconverged_fraction));
	const rows = Object.entries(r.methods).map(([name, m]) => [
		name === peerName ? `**${name}**` : name,
		fixed(m.ms_per_frame, 4),
		fixed(m.ms_per_frame / jd.ms_per_frame, 2),
		sci(m.target_mse_m2),
		fixed(rms_mm(m), 2),
		fixed(m.joint_mse_rad2, 4),
		fixed(m.joint_mse_rad2 / peer.joint_mse_rad2, 3),
		fixed(m.linked_joint_mse_rad2, 4),
		fixed(m.linked_joint_mse_rad2 / peer.linked_joint_mse_rad2, 3),
		fixed(m.pose_change_rad, 4),
		fixed(m.jerk_rad, 4),
		m.mean_iterations === null ? '—' : fixed(m.mean_iterations, 2),
		m.mean_iterations === null ? pct(m.unconverged_fraction) : cap(m),
	]);
	const gt = r.ground_truth;
	rows.push(['ground truth', '', '', '', '', '', '', '', '', fixed(gt.pose_change_rad, 4), fixed(gt.jerk_rad, 4), '', '']);
	return [
		table(['method', 'ms / frame', '× JDLS', 'target MSE (m²)', 'target RMS (mm)', 'joint MSE (rad²)', `× ${peerName}`, `linked joint MSE (rad²)`, `× ${peerName}`,
			'mean \\|Δθ\\| (rad / frame)', 'mean \\|Δ³θ\\| (rad / frame³)', 'iterations', `frames not within 1 mm (${r.protocol.max_iterations}-iteration cap)`], rows),
		'',
		`In bold the strongest peer: the lowest joint error among the methods without a learned prior (${list(r.peers ?? ['JDLS', 'CCD'])}) that reach ≤ ${r.protocol.tolerance_mm} mm target RMS. ` +
			`"Linked": only the ${r.protocol.linked_coordinates ?? 39} coordinates that move a pinned effector. Δθ and Δ³θ: the frame-to-frame change and the jerk of the reconstructed clips, per coordinate. ` +
			'closed-chain-ik does not report its iterations; its last column counts the frames it ends more than 1 mm from a target.',
		'',
		source(IK),
	].join('\n');
}

function ik_summary(ctx) {
	const r = ik(ctx);
	const M = r.methods;
	const jd = M.JDLS;
	const tol = r.protocol.tolerance_mm;
	const peerName = strongest_of(r), peer = M[peerName];
	const x = (m, key, base = jd) => m[key] / base[key];
	const mg = ['MGIK-10', 'MGIK-100'].filter((k) => M[k]);
	const gp = ['GP-10', 'GP-100'].filter((k) => M[k]);
	const reach = mg.every((k) => rms_mm(M[k]) <= tol);
	const peersReaching = (r.peers ?? []).filter((p) => M[p] && rms_mm(M[p]) <= tol);
	const belowAll = mg.every((k) => peersReaching.every((p) => M[k].joint_mse_rad2 < M[p].joint_mse_rad2));
	const lines = [];
	lines.push(
		`${list(mg)} ${reach ? `reach the targets (${same_or_list(mg.map((k) => fixed(rms_mm(M[k]), 2)), ' mm RMS')}, within the ${tol} mm stop)` : `end ${same_or_list(mg.map((k) => fixed(rms_mm(M[k]), 2)), ' mm RMS')} from the targets`} ` +
			`with a joint error ${list(mg.map((k) => `${fixed(x(M[k], 'joint_mse_rad2', peer), 2)}×`))} that of the strongest peer, ${peerName} ` +
			`(${list(mg.map((k) => `${fixed(x(M[k], 'linked_joint_mse_rad2', peer), 2)}×`))} over the coordinates that move a pinned effector), ` +
			`${belowAll ? 'below every peer that reaches the stop' : '**not** below every peer that reaches the stop'}` +
			`; GP alone (no iteration) misses the targets by ${range(gp.map((k) => rms_mm(M[k]) / 10), 1)} cm RMS with a joint error ${range(gp.map((k) => x(M[k], 'joint_mse_rad2', peer)), 2)}× ${peerName}'s` +
			(M.CCD ? `; CCD takes ${fixed(M.CCD.mean_iterations, 1)} iterations per frame, stops at the cap on ${pct(M.CCD.unconverged_fraction, 0)} of frames and has ${fixed(x(M.CCD, 'joint_mse_rad2', peer), 2)}× ${peerName}'s joint error.` : '.'),
	);
	lines.push('');
	const gt = r.ground_truth;
	lines.push(
		`Smoothness (mean frame-to-frame change, ground truth ${fixed(gt.pose_change_rad, 4)} rad; mean jerk, ground truth ${fixed(gt.jerk_rad, 4)} rad): ` +
			`${list([...mg, peerName].map((k) => `${k} ${fixed(M[k].pose_change_rad, 4)} and ${fixed(M[k].jerk_rad, 4)} (jerk ${fixed(M[k].jerk_rad / gt.jerk_rad, 1)}× the ground truth's)`))}.`,
	);
	lines.push('');
	const costs = mg.map((k) => [k, x(M[k], 'ms_per_frame')]);
	lines.push(
		`Per frame, ${list(['JDLS', ...mg].map((k) => `${k} ${fixed(M[k].ms_per_frame, 3)} ms`))} ` +
			`(thesis, C++ on one core of a Xeon of its day: ${list(Object.entries(THESIS_IK_MS).map(([k, v]) => `${k} ${v} ms`))}). ` +
			`${list(costs.map(([k, c]) => `${k} costs ${fixed(c, 1)}× JDLS (goal ≤ ${MGIK_COST_GOALS[k]}×: ${c <= MGIK_COST_GOALS[k] ? 'met' : '**missed**'})`))}; JDLS needs ${fixed(jd.mean_iterations, 2)} iterations per frame, ` +
			`${list(mg.map((k) => `${k} ${fixed(M[k].mean_iterations, 2)}`))}.`,
	);
	lines.push('', source(IK));
	return lines.join('\n');
}

// ---------------------------------------------------------------------------------------------
// IK prior tables (public/ik/gp-*.json, written by `python -m training ikprior`).

function ik_prior(ctx) {
	const priors = [10, 100].map((m) => [m, ctx.json(`public/ik/gp-${m}.json`, 'python -m training ikprior')]);
	const frames = new Set(priors.map(([, p]) => p.stats.training_frames));
	const kb = (bytes) => (bytes >= 1e6 ? `${fixed(bytes / 1e6, 2)} MB` : `${fixed(bytes / 1e3, 0)} kB`);
	return [
		`Fitted on ${list([...frames].map(int))} training-split frames. With all five effectors pinned the fitted RBF length is ` +
			`${list(priors.map(([m, p]) => `${fixed(p.kernel.full.length, 0)} cm (M = ${m})`))}; the binary tables are ` +
			`${list(priors.map(([m, p]) => `${kb(p.bytes)} (M = ${m})`))}.`,
		'',
		source(...priors.map(([m]) => `public/ik/gp-${m}.json`)),
	].join('\n');
}

// ---------------------------------------------------------------------------------------------
// Generative models (python -m training sanity): the shipped models, fine-tuned with the
// generalisation recipe (sanity --runs runs/finetune --out docs/results), and the thesis-recipe
// runs they started from with the DASAE style-size sweep (sanity --out docs/results/thesis-recipe).

const SANITY = 'docs/results/generative-sanity.json';
const THESIS_SANITY = 'docs/results/thesis-recipe/generative-sanity.json';
const STYLE_SIZE_12 = 'docs/results/dasae-style-size-12min.json';
const MANIFEST = 'public/models/manifest.json';
const sanity = (ctx) => ctx.json(SANITY, 'python -m training sanity --runs runs/finetune');
const thesis_sanity = (ctx) => ctx.json(THESIS_SANITY, 'python -m training sanity --out docs/results/thesis-recipe');
const shipped_ids = (ctx) => new Set((ctx.maybe_json(MANIFEST)?.models ?? []).map((m) => m.id));
/**
 * The initialisation a thesis-recipe run trained with: the sanity report's field, else its
 * training log's config (checkpoints/<id>/train.log, the run a shipped model was fine-tuned
 * from), where a config without the field means "torch" (the field did not exist yet;
 * training/models/checkpoint.py loads such checkpoints the same way). Not the manifest's: a
 * fine-tune's config names the default, though its weights came from the run.
 */
function init_of(ctx, id, m) {
	if (m.init) return m.init;
	const log = shipped_log(id);
	return ctx.exists(log) ? (ctx.log(log).config.init ?? 'torch') : '—';
}
const restyle = (m) => (m.restyle_accuracy === null || m.restyle_accuracy === undefined ? '—' : pct(m.restyle_accuracy));
/** The models of sanity report `s` in its order with SAE first, the shipped ids before the others. */
function ordered(ctx, s) {
	const shipped = shipped_ids(ctx);
	const ids = Object.keys(s.models);
	const rank = (id) => (id === 'sae' ? 0 : shipped.has(id) ? 1 : 2);
	return ids.sort((a, b) => rank(a) - rank(b) || ids.indexOf(a) - ids.indexOf(b)).map((id) => [id, s.models[id]]);
}

/** The thesis-recipe runs: the shipped models' starting points and the DASAE sweep. */
function generative_table(ctx) {
	const s = thesis_sanity(ctx);
	const shipped = shipped_ids(ctx);
	const rows = ordered(ctx, s).map(([id, m]) => [
		id,
		shipped.has(id) ? 'yes' : '',
		init_of(ctx, id, m),
		fixed(m.minutes, 1),
		String(m.epochs),
		fixed(m.rad_per_joint, 4),
		fixed(m.cm_per_joint, 2),
		fixed(m.rad_vs_sae, 2),
		`${fixed(m.sample_speed_ratio_min, 2)}–${fixed(m.sample_speed_ratio_max, 2)}`,
		restyle(m),
	]);
	return [
		`Validation split, ${int(Object.values(s.models)[0].windows)} windows; \`python -m training sanity\` at commit ${short_commit(s.commit)} on \`${s.data}\` (split seed ${s.split_seed}).`,
		'',
		table(['model', 'fine-tuned into the shipped model', 'init', 'train min', 'epochs', 'val rad / joint', 'val cm / joint', '× SAE (rad)', 'sample speed ratio', 'restyle accuracy'], rows),
		'',
		source(THESIS_SANITY, MANIFEST),
	].join('\n');
}

/** The shipped models, fine-tuned with the generalisation recipe, beside the thesis-recipe runs they started from. */
function generative_shipped(ctx) {
	const s = sanity(ctx);
	const before = thesis_sanity(ctx).models;
	const sae = s.models.sae;
	const rows = Object.entries(s.models).map(([id, m]) => [
		id,
		fixed(m.minutes, 1),
		String(m.epochs),
		fixed(m.rad_per_joint, 4),
		fixed(m.cm_per_joint, 2),
		before[id] ? fixed(m.rad_per_joint / before[id].rad_per_joint, 2) : '—',
		sae ? fixed(m.rad_per_joint / sae.rad_per_joint, 2) : '—',
		`${fixed(m.sample_speed_ratio_min, 2)}–${fixed(m.sample_speed_ratio_max, 2)}`,
		restyle(m),
	]);
	return [
		`Validation split, ${int(Object.values(s.models)[0].windows)} windows; \`python -m training sanity\` at commit ${short_commit(s.commit)} on \`${s.data}\` (split seed ${s.split_seed}).`,
		'',
		table(['model', 'fine-tune min', 'epochs', 'val rad / joint', 'val cm / joint', '× before (rad)', '× SAE (rad)', 'sample speed ratio', 'restyle accuracy'], rows),
		'',
		source(SANITY, THESIS_SANITY),
	].join('\n');
}

function generative_notes(ctx) {
	const s = sanity(ctx);
	const shipped = shipped_ids(ctx);
	const all = ordered(ctx, s);
	const adversarial = all.filter(([id, m]) => shipped.has(id) && m.kind !== 'sae');
	const best = all.reduce((a, b) => (b[1].rad_per_joint < a[1].rad_per_joint ? b : a));
	const casae = all.find(([, m]) => m.kind === 'casae');
	const disentangled = all.filter(([id, m]) => shipped.has(id) && (m.kind === 'asfsae' || m.kind === 'dasae') && m.restyle_accuracy !== null);
	const lines = [
		`The style classifier recognises the style of ${pct(s.style_classifier_val_accuracy)} of real validation windows.`,
		'',
		`Every shipped adversarial model reconstructs within ${fixed(100 * (Math.max(...adversarial.map(([, m]) => m.rad_vs_sae)) - 1), 0)} % of SAE's error ` +
			`(${list(adversarial.map(([id, m]) => `${id} ${fixed(m.rad_vs_sae, 2)}×`))}); ${best[0]} reconstructs best (${fixed(best[1].rad_per_joint, 4)} rad / joint).`,
	];
	if (casae && disentangled.length && casae[1].restyle_accuracy < Math.min(...disentangled.map(([, m]) => m.restyle_accuracy))) {
		lines.push(
			'',
			`${casae[0]} restyles only ${pct(casae[1].restyle_accuracy)} of windows against ${list(disentangled.map(([id, m]) => `${pct(m.restyle_accuracy)} for ${id}`))}: ` +
				'its code carries the clip\'s style itself and the decoder follows the code over the label, the entanglement that ASFSAE and DASAE are built to remove.',
		);
	}
	lines.push('', source(SANITY, MANIFEST));
	return lines.join('\n');
}

function dasae_style_size(ctx) {
	const s = thesis_sanity(ctx);
	const dasae = Object.entries(s.models).filter(([, m]) => m.kind === 'dasae');
	const size = (id) => (/-d(\d+)-/.exec(id) ?? [])[1];
	const within = dasae.filter(([, m]) => m.rad_vs_sae <= RECONSTRUCTION_TOLERANCE);
	const best = s.best_dasae && s.models[s.best_dasae];
	const top = Math.max(...dasae.map(([, m]) => m.restyle_accuracy));
	const lines = [
		`At ${range(dasae.map(([, m]) => m.minutes), 0)} minutes the style code transfers at ${range(dasae.map(([, m]) => 100 * m.restyle_accuracy), 1, ' %')} for every DASAE tried ` +
			`(${list(dasae.map(([id, m]) => `${id} ${pct(m.restyle_accuracy)}`))}), while reconstruction ranges over ${range(dasae.map(([, m]) => m.rad_vs_sae), 2)}× SAE's error. ` +
			`${within.length} of ${dasae.length} ${within.length === 1 ? 'is' : 'are'} within ${RECONSTRUCTION_TOLERANCE}× SAE's error` +
			(best
				? `; \`sanity\` picks the best transfer among those within, ${s.best_dasae} (d${size(s.best_dasae)}, ${init_of(ctx, s.best_dasae, best)} initialisation, ${fixed(best.rad_vs_sae, 2)}× SAE, ${pct(best.restyle_accuracy)}${best.restyle_accuracy === top ? ', the best transfer of all' : ''})` +
					(shipped_ids(ctx).has(s.best_dasae) ? ', and the shipped DASAE is it, fine-tuned.' : `, but the manifest ships ${[...shipped_ids(ctx)].filter((id) => id.startsWith('dasae')).join(', ') || 'no DASAE'}.`)
				: '.'),
	];
	const short = ctx.maybe_json(STYLE_SIZE_12);
	if (short) {
		const runs = Object.entries(short.models);
		lines.push(
			'',
			`An earlier comparison at ${range(runs.map(([, m]) => m.minutes), 0)} minutes, before the content code was standardised ` +
				`([dasae-style-size-12min.json](results/dasae-style-size-12min.json), commit ${short_commit(short.commit)}): ` +
				`${runs.map(([id, m]) => `d${size(id)} restyles ${pct(m.restyle_accuracy)} at ${fixed(m.rad_vs_sae, 2)}× SAE's error`).join('; ')}.`,
		);
	}
	lines.push('', source(THESIS_SANITY, ...(short ? [STYLE_SIZE_12] : [])));
	return lines.join('\n');
}

// ---------------------------------------------------------------------------------------------
// Training logs: the D_a weight screen and the plain-code runs.

const SCREEN_DIR = 'docs/results/weight-screen';
const PLAIN_DIR = 'docs/results/plain-code-logs';
/** The training log of a reported run, kept next to its weights (see .gitignore). */
const shipped_log = (id) => `checkpoints/${id}/train.log`;
const at = (log, n) => log.epochs.find((e) => e.epoch === n);
const best_val = (log) => Math.min(...log.epochs.map((e) => e.val.rec));
const last = (log) => log.epochs.at(-1);
const SCREEN_EPOCHS = [5, 12];
/** A loss weight as the command line writes it: 3e-4, 1e-3. */
const weight = (x) => (x >= 0.01 ? String(x) : x.toExponential());
/** What the discriminator's losses over a run say about it. */
const adversary = (values) =>
	Math.max(...values) < DISCRIMINATOR_WON ? 'wins outright' : Math.min(...values) >= DISCRIMINATOR_NEAR_CHANCE ? 'stays near chance' : 'stays engaged';

function screen_logs(ctx) {
	const dir = join(ctx.root, SCREEN_DIR);
	return readdirSync(dir)
		.filter((f) => f.endsWith('.log'))
		.map((f) => ({ path: `${SCREEN_DIR}/${f}`, log: ctx.log(`${SCREEN_DIR}/${f}`) }))
		.sort((a, b) => a.log.config.loss_weights[1] - b.log.config.loss_weights[1]);
}

function weight_screen_table(ctx) {
	const cell = (log, n, key) => {
		const e = at(log, n);
		if (!e) return '—';
		const v = key === 'd_a' ? e.train.d_a : e.val.rec;
		return v === undefined ? '—' : fixed(v, key === 'd_a' ? 3 : 4);
	};
	const row = (label, log) => [label, ...SCREEN_EPOCHS.flatMap((n) => [cell(log, n, 'd_a'), cell(log, n, 'val')])];
	const plain = ctx.log(`${PLAIN_DIR}/asae-delta.log`);
	const standard = ctx.log(shipped_log('asae-delta'));
	const sae = ctx.log(shipped_log('sae'));
	const w = (log) => weight(log.config.loss_weights[1]);
	const rows = [
		...screen_logs(ctx).map(({ log }) => row(`${w(log)}`, log)),
		row(`${w(plain)} (table 8.7), plain code`, plain),
		row(`${w(standard)} (table 8.7), standardised code (shipped)`, standard),
		row('SAE (no adversary)', sae),
	];
	return [
		table(['D_a weight', ...SCREEN_EPOCHS.flatMap((n) => [`epoch ${n}: d_a`, `epoch ${n}: val rec`])], rows),
		'',
		source(`${SCREEN_DIR}/*.log`, `${PLAIN_DIR}/asae-delta.log`, shipped_log('asae-delta'), shipped_log('sae')),
	].join('\n');
}

function weight_screen_notes(ctx) {
	const screen = screen_logs(ctx).map(({ log }) => log);
	const plain = ctx.log(`${PLAIN_DIR}/asae-delta.log`);
	const standard = ctx.log(shipped_log('asae-delta'));
	const sae = ctx.log(shipped_log('sae'));
	const w = (log) => weight(log.config.loss_weights[1]);
	const da = (log) => log.epochs.map((e) => e.train.d_a);
	const gap = (a, b) => (a - b) / b;
	const lines = [];
	const won = screen.filter((log) => last(log).train.d_a < DISCRIMINATOR_WON);
	const e12 = SCREEN_EPOCHS.at(-1);
	const sae12 = at(sae, e12)?.val.rec;
	const reach12 = screen.filter((log) => at(log, e12));
	if (won.length) {
		lines.push(
			`With ${won.length === 1 ? 'a D_a weight' : 'D_a weights'} of ${list(won.map(w))} the discriminator wins outright (d_a ${range(won.map((log) => last(log).train.d_a), 3)} at the last epoch logged): ` +
				'the codes no longer look like N(0, I), so sampling the prior stops meaning anything.' +
				(reach12.length && sae12 !== undefined
					? ` The screen runs that reached epoch ${e12} (${list(reach12.map(w))}) reconstruct ${range(reach12.map((log) => 100 * gap(at(log, e12).val.rec, sae12)), 0, ' %')} worse than SAE there.`
					: ''),
		);
	}
	lines.push(
		'',
		`At table 8.7's weight with the plain code the discriminator ${adversary(da(plain))} (d_a ${range(da(plain), 2)} over the run)` +
			(at(plain, e12) && sae12 !== undefined
				? ` and the gap to SAE ${best_val(plain) / best_val(sae) - 1 > gap(at(plain, e12).val.rec, sae12) ? 'grows' : 'shrinks'} with training (${fixed(100 * gap(at(plain, e12).val.rec, sae12), 0)} % at epoch ${e12}): `
				: ': ') +
			`after ${fixed(last(sae).minutes, 0)} minutes SAE's best validation loss is ${fixed(best_val(sae), 4)} (${last(sae).epoch} epochs), ` +
			`ASAE-Δ's ${fixed(best_val(plain), 4)} (${last(plain).epoch} epochs), ${fixed(best_val(plain) / best_val(sae), 2)}× SAE's.`,
		'',
		`With the content code standardised the discriminator ${adversary(da(standard))} (d_a ${range(da(standard), 2)} over the run), ` +
			(at(standard, e12) && sae12 !== undefined
				? `reconstruction ${Math.abs(gap(at(standard, e12).val.rec, sae12)) <= SAME_PACE ? 'keeps pace with' : 'trails'} SAE's (${fixed(at(standard, e12).val.rec, 4)} against ${fixed(sae12, 4)} at epoch ${e12}) `
				: '') +
			`and after ${fixed(last(standard).minutes, 0)} minutes ASAE-Δ's best is ${fixed(best_val(standard), 4)} (${last(standard).epoch} epochs), ` +
			`${fixed(100 * Math.abs(gap(best_val(standard), best_val(sae))), 0)} % ${best_val(standard) >= best_val(sae) ? 'above' : 'below'} SAE's ${fixed(best_val(sae), 4)}.`,
		'',
		source(`${SCREEN_DIR}/*.log`, `${PLAIN_DIR}/asae-delta.log`, shipped_log('asae-delta'), shipped_log('sae')),
	);
	return lines.join('\n');
}

/** The plain-code runs against SAE: best validation loss (z-scored MSE) of each log. */
function plain_code(ctx) {
	const sae = ctx.log(shipped_log('sae'));
	const dir = join(ctx.root, PLAIN_DIR);
	const runs = readdirSync(dir)
		.filter((f) => f.endsWith('.log'))
		.sort()
		.map((f) => ctx.log(`${PLAIN_DIR}/${f}`))
		.filter((log) => log.config.time_budget_minutes === sae.config.time_budget_minutes);
	return [
		`Before the code was standardised the adversarial models' ${fixed(sae.config.time_budget_minutes, 0)}-minute runs ended with a best validation loss ` +
			`${range(runs.map((log) => best_val(log) / best_val(sae)), 2)}× SAE's (${list(runs.map((log) => `${log.config.name} ${fixed(best_val(log), 4)}`))}; SAE ${fixed(best_val(sae), 4)}).`,
		'',
		source(`${PLAIN_DIR}/*.log`, shipped_log('sae')),
	].join('\n');
}

// ---------------------------------------------------------------------------------------------
// Dataset (docs/results/dataset.json, python -m training prepare).

const DATASET = 'docs/results/dataset.json';
const PREPARE = 'python -m training prepare --data <dataset> --out .cache/bn2';
const missing_dataset = `*\`${DATASET}\` has not been written yet: \`${PREPARE}\` writes it.*`;
const share = (x) => (x > 1 ? x / 100 : x);

/** The prepare report as `prepare` prints it (training/data/dataset.py format_report), from its JSON. */
function dataset_report(ctx) {
	const d = ctx.maybe_json(DATASET);
	if (!d) return missing_dataset;
	const width = Math.max(...d.contents.map((c) => c.length)) + 2;
	const r = (x, n) => String(x).padStart(n);
	const lines = [
		'clips per content × style',
		`${' '.repeat(width)}${d.styles.map((s) => r(s.slice(0, 9), 9)).join(' ')} ${r('total', 7)}`,
		...d.contents.map((c) => {
			const row = d.styles.map((s) => d.counts[c][s]);
			return `${c.padEnd(width)}${row.map((n) => r(n, 9)).join(' ')} ${r(row.reduce((a, b) => a + b, 0), 7)}`;
		}),
		`${'total'.padEnd(width)}${d.styles.map((s) => r(d.contents.reduce((a, c) => a + d.counts[c][s], 0), 9)).join(' ')} ${r(d.clips, 7)}`,
		'',
		'split   clips  share   frames',
		...Object.entries(d.splits).map(([name, s]) => `${name.padEnd(6)} ${r(s.clips, 6)}  ${r(fixed(100 * share(s.share), 1), 4)} % ${r(s.frames, 8)}`),
		'',
		`largest rotation from the reference: ${fixed(d.largest_rotation_deg, 1)}° (exp-map is continuous below 180°)`,
		`skipped ${d.skipped.length} file(s)${d.skipped.length ? ':' : ''}`,
		...d.skipped.map((s) => `  ${s.file}: ${s.reason}`),
	];
	return [
		'```',
		...lines,
		'```',
		'',
		`\`prepare\` kept ${int(d.clips)} clips of \`${d.source}\` and skipped ${d.skipped.length}, in ${fixed(d.seconds, 0)} s; split file hash \`${String(d.split_hash).slice(0, 12)}…\`.`,
		'',
		source(DATASET),
	].join('\n');
}

function largest_rotation(ctx) {
	const d = ctx.maybe_json(DATASET);
	if (!d) return missing_dataset;
	return [
		`Relative to the mean, the largest rotation in the prepared dataset is ${fixed(d.largest_rotation_deg, 1)}° ` +
			`(${d.largest_rotation_deg < 180 ? 'below 180°, so every channel is continuous' : '**180° or more: an exp-map channel wraps**'}).`,
		'',
		source(DATASET),
	].join('\n');
}

// ---------------------------------------------------------------------------------------------
// README headline.

function headline(ctx) {
	const rows = [];
	const d = ctx.maybe_json(DECODE);
	if (d) {
		const models = Object.values(d.models);
		const g = decode_goals(d);
		rows.push(
			[`Decode one 120-frame sequence, p50 (${models.length} shipped decoders)`, range(models.map((m) => m.p50_ms_seq120), 2, ' ms'), `≤ ${DECODE_GOALS.seq_p50_ms} ms: ${g[0].met ? 'met' : '**missed**'}`],
			['Decode a 5 × 5 grid, p50', range(models.map((m) => m.p50_ms_grid25), 1, ' ms'), `≤ ${DECODE_GOALS.grid_p50_ms} ms: ${g[1].met ? 'met' : '**missed**'}`],
			...(g[2] && !ctx.exists(FIRST_FRAME) ? [['First decoded frame after page load', g[2].value, `${g[2].goal}: ${g[2].met ? 'met' : '**missed**'}`]] : []),
		);
	}
	rows.push(...speed_headline_rows(ctx));
	const r = ctx.maybe_json(IK);
	if (r) {
		const M = r.methods;
		const mg = ['MGIK-10', 'MGIK-100'].filter((k) => M[k]);
		const peerName = strongest_of(r), peer = M[peerName];
		const met = mg.every((k) => M[k].ms_per_frame / M.JDLS.ms_per_frame <= MGIK_COST_GOALS[k]);
		rows.push(
			[`IK joint error on ${int(r.clips.length)} test clips, × the strongest peer (${peerName})`, list(mg.map((k) => `${k} ${fixed(M[k].joint_mse_rad2 / peer.joint_mse_rad2, 2)}×`)), `target ${same_or_list(mg.map((k) => fixed(rms_mm(M[k]), 2)), ' mm RMS')}`],
			['IK ms per frame', list(['JDLS', ...mg].map((k) => `${k} ${fixed(M[k].ms_per_frame, 3)}`)), `${list(mg.map((k) => `${k} ≤ ${MGIK_COST_GOALS[k]}×`))} JDLS: ${met ? 'met' : '**missed**'}`],
		);
	}
	const s = ctx.maybe_json(SANITY);
	if (s) {
		const shipped = shipped_ids(ctx);
		const ship = Object.entries(s.models).filter(([id]) => shipped.has(id));
		const styled = ship.filter(([, m]) => m.restyle_accuracy !== null);
		rows.push(
			['Validation reconstruction, shipped models', range(ship.map(([, m]) => m.cm_per_joint), 2, ' cm / joint'), `${range(ship.map(([, m]) => m.rad_vs_sae), 2)}× SAE`],
			['Restyle accuracy (style classifier)', list(styled.map(([id, m]) => `${id} ${pct(m.restyle_accuracy)}`)), `real windows ${pct(s.style_classifier_val_accuracy)}`],
		);
	}
	return [
		table(['measured', 'value', 'goal / reference'], rows),
		'',
		source(...[DECODE, ...speed_headline_sources(ctx), IK, SANITY].filter((p) => ctx.exists(p))),
	].join('\n');
}

// ---------------------------------------------------------------------------------------------
// The rig corpus (npm run check:rigs): other-performers clips retargeted in both languages.

const RIGS_PYTHON = 'docs/results/rigs-python.json';
const RIGS_WEB = 'docs/results/rigs-web.json';

function rig_families(ctx) {
	const py = ctx.json(RIGS_PYTHON, 'npm run check:rigs');
	const web = ctx.json(RIGS_WEB, 'npm run check:rigs');
	const worst = (rows, key) => Math.max(...rows.map((r) => r[key]));
	const rows = Object.entries(py.families).map(([family, f]) => {
		const page = web.rows.filter((r) => r.family === family);
		const tpose = f.first_frame_t_poses === undefined ? '' : `; ${f.first_frame_t_poses} of ${f.clips} start with a T-pose frame`;
		const rates = [...new Set(f.fps.map((r) => fixed(r, 0)))]; // a 0.016667 s frame time is 59.999 fps
		return [f.rig + tpose, String(f.clips), same_or_list(f.joints, ''), same_or_list(rates, ' fps'), list(f.units),
			`${fixed(f.worst_limb_median_deg, 2)}° / ${fixed(f.worst_limb_p95_deg, 2)}°`,
			page.length ? `${fixed(worst(page, 'limb_median_deg'), 2)}° / ${fixed(worst(page, 'limb_p95_deg'), 2)}°` : 'not run',
			`${int(f.contacts)}, ≤ ${fixed(f.max_drift_cm, 2)} cm`];
	});
	const failed = py.failures.length + web.failures.length;
	const finite = [py, web].every((d) => d.rows.length === d.clips && d.rows.every((r) => r.finite));
	return [
		table(['rig family (other-performers)', 'clips', 'joints', 'rate', 'units', 'limb directions, Python: worst median / p95',
			'the page', 'foot contacts, drift'], rows),
		'',
		`${py.clips} of ${py.of} clips, ${finite ? 'every one retargeted by both languages with finite pose vectors' : 'not all retargeted to finite pose vectors'}; ` +
			`${failed === 0 ? 'none misses' : `${failed} miss`} the goals (≤ ${py.goals.limb_median_deg}° median, ≤ ${py.goals.limb_p95_deg}° p95 ` +
			`per clip, judged by an FK that is not the retargeter's). The check took ${fixed(py.seconds / 60, 1)} min (Python) and ` +
			`${fixed(web.seconds / 60, 1)} min (the page) on ${py.cpu}.`,
		'',
		source(RIGS_PYTHON, RIGS_WEB),
	].join('\n');
}

// ---------------------------------------------------------------------------------------------

/** Block name → renderer. */
export const BLOCKS = {
	headline,
	'decode-run': decode_run,
	'decode-table': decode_table,
	'decode-goals': decode_goals_block,
	'decode-limits': decode_limits,
	'ik-run': ik_run,
	'ik-table': ik_table,
	'ik-summary': ik_summary,
	'ik-prior': ik_prior,
	'generative-table': generative_table,
	'generative-notes': generative_notes,
	'generative-shipped': generative_shipped,
	'dasae-style-size': dasae_style_size,
	'weight-screen-table': weight_screen_table,
	'weight-screen-notes': weight_screen_notes,
	'plain-code': plain_code,
	'dataset-report': dataset_report,
	'largest-rotation': largest_rotation,
	'rig-families': rig_families,
	...CHMM_BLOCKS,
	...EVAL_BLOCKS,
	...SPEED_BLOCKS,
};

/**
 * The blocks whose committed text differs from the rendering: [{file, block, line}].
 * @param {string} root
 */
export function differences(root) {
	const out = [];
	for (const [file, expected] of Object.entries(render_all(root))) {
		const actual = readFileSync(join(root, file), 'utf8');
		if (actual === expected) continue;
		const want = blocks_of(expected, file);
		const have = blocks_of(actual, file);
		want.forEach((b, i) => {
			if (have[i]?.body !== b.body) out.push({ file, block: b.name, line: have[i]?.line ?? b.line });
		});
		if (!out.some((d) => d.file === file)) out.push({ file, block: '(outside the blocks)', line: 0 });
	}
	return out;
}

function main() {
	const root = fileURLToPath(new URL('..', import.meta.url));
	const check = process.argv.includes('--check');
	if (check) {
		const diff = differences(root);
		for (const d of diff) console.error(`${d.file}:${d.line}: block render:${d.block} differs from its results file; run \`npm run docs\``);
		process.exit(diff.length ? 1 : 0);
	}
	const rendered = render_all(root);
	for (const [file, text] of Object.entries(rendered)) {
		const path = join(root, file);
		if (readFileSync(path, 'utf8') !== text) {
			writeFileSync(path, text);
			console.log(`rendered ${relative(root, path).split(sep).join('/')}`);
		}
	}
	console.log(`${Object.keys(rendered).length} file(s) with render blocks up to date`);
}

if (process.argv[1] && fileURLToPath(import.meta.url) === process.argv[1]) main();
