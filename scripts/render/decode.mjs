/**
 * Render blocks of the decode benchmark (docs/benchmarks.md): bench/results/decode.json,
 * written by `npm run bench:decode`. Registered in scripts/render_docs.mjs; the README's
 * headline (render/headline.mjs) reads its goals too.
 */

import { commit_of, fixed, int, machine_text, range, source, table } from './format.mjs';

/** The decode benchmark's goals: per decoder p50 of session.run for one 120-frame sequence and for a 25-sequence grid. */
export const DECODE_GOALS = { seq_p50_ms: 5, grid_p50_ms: 60 };
/** The first-frame goal of decode.json files written before bench:first-frame (render/speed.mjs has today's). */
export const OLD_FIRST_FRAME_GOAL_MS = 2000;

export const DECODE = 'bench/results/decode.json';
const decode = (ctx) => ctx.json(DECODE, 'npm run bench:decode');

export function decode_goals(d) {
	const models = Object.entries(d.models);
	const worst = (key) => models.reduce((a, b) => (b[1][key] > a[1][key] ? b : a));
	const [seq_id, seq] = worst('p50_ms_seq120');
	const [grid_id, grid] = worst('p50_ms_grid25');
	return [
		{
			what: 'one 120-frame sequence, p50 (slowest decoder)',
			value: `${fixed(seq.p50_ms_seq120, 2)} ms (${seq_id})`,
			goal: `≤ ${DECODE_GOALS.seq_p50_ms} ms`,
			met: seq.p50_ms_seq120 <= DECODE_GOALS.seq_p50_ms,
		},
		{
			what: '5 × 5 grid of 120-frame sequences, p50 (slowest decoder)',
			value: `${fixed(grid.p50_ms_grid25, 1)} ms (${grid_id})`,
			goal: `≤ ${DECODE_GOALS.grid_p50_ms} ms`,
			met: grid.p50_ms_grid25 <= DECODE_GOALS.grid_p50_ms,
		},
		// Files written before bench:first-frame existed carry the first frame (goal 2 s then); bench/results/first-frame.json has it now.
		...(d.first_frame_ms === undefined
			? []
			: [
					{
						what: 'first decoded frame after navigation (median of cold loads)',
						value: `${int(d.first_frame_ms)} ms`,
						goal: `≤ ${OLD_FIRST_FRAME_GOAL_MS / 1000} s`,
						met: d.first_frame_ms <= OLD_FIRST_FRAME_GOAL_MS,
					},
				]),
	];
}

function decode_run(ctx) {
	const d = decode(ctx);
	return [
		`Measured with \`npm run bench:decode\` on ${d.date.slice(0, 10)} at commit ${commit_of(d)}: Chromium ${d.chromium} headless, ` +
			`${d.versions ? `onnxruntime-web ${d.versions['onnxruntime-web']} ` : ''}WASM + SIMD, ${d.threads} thread${d.threads === 1 ? '' : 's'}${d.cross_origin_isolated ? ', cross-origin isolated' : ''}, ` +
			(d.protocol
				? `the models interleaved (${d.protocol.rounds} rounds of ${d.protocol.per_round.seq120} sequences and ${d.protocol.per_round.grid25} grids each); `
				: '') +
			`${machine_text(d.machine)}.`,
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
		m.p50_ms_seq120_answer === undefined
			? `${fixed(m.p50_ms_seq120_round_trip, 2)} / ${fixed(m.p50_ms_grid25_round_trip, 1)} (no FK)`
			: `${fixed(m.p50_ms_seq120_answer, 2)} / ${fixed(m.p50_ms_grid25_answer, 1)}`,
		m.p50_ms_seq120_fk === undefined ? '—' : `${fixed(m.p50_ms_seq120_fk, 2)} / ${fixed(m.p50_ms_grid25_fk, 1)}`,
		m.p50_ms_seq120_assembly === undefined
			? '—'
			: `${fixed(m.p50_ms_seq120_assembly, 2)} / ${fixed(m.p50_ms_grid25_assembly, 1)}`,
		one[id] ? `${fixed(one[id].p50_ms_seq120, 2)} / ${fixed(one[id].p50_ms_grid25, 1)}` : '—',
		fixed(m.decoder_mflop_seq120, 1),
		`${fixed(m.gflops_seq120, 1)} / ${fixed(m.gflops_grid25, 1)}`,
	]);
	return [
		table(
			[
				'decoder',
				'session.run, 120-frame sequence p50 / p95 (ms)',
				'session.run, 25-sequence grid p50 / p95 (ms)',
				"worker's answer incl. FK, sequence / grid p50 (ms)",
				'of it FK',
				'scene assembly after it',
				'1 thread: session.run sequence / grid p50 (ms)',
				'MFLOP / sequence',
				'GFLOP/s sequence / grid',
			],
			rows,
		),
		'',
		"The worker's answer is what the explorer waits for: session.run, forward kinematics of the decoded clips in the worker and both postMessages, as the page receives it; the page then assembles the scene.",
		'',
		source(DECODE),
	].join('\n');
}

function decode_goals_block(ctx) {
	const d = decode(ctx);
	const goals = decode_goals(d);
	const met = goals.filter((g) => g.met).length;
	return [
		table(
			['goal', 'measured', 'target', 'verdict'],
			goals.map((g) => [g.what, g.value, g.goal, g.met ? 'met' : '**missed**']),
		),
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
		`A decoder costs ${range(
			models.map((m) => m.decoder_mflop_seq120),
			1,
		)} MFLOP per 120-frame sequence. ` +
			`The grid runs at ${range(grid, 1)} GFLOP/s, ${range(
				grid.map((g) => (100 * g) / gemm),
				0,
			)} % of the ${fixed(gemm, 1)} GFLOP/s ` +
			`that a 512³ MatMul reaches in the same WASM build and run; single sequences run at ${range(
				models.map((m) => m.gflops_seq120),
				1,
			)} GFLOP/s, ` +
			`against ${fixed(p.chain_240_matmul_b1_100x400.gflops, 1)} GFLOP/s for a chain of 240 dependent [1, 100] × [100, 400] MatMuls ` +
			`(the shape of a 2-layer LSTM's 120 steps) and ${fixed(p.chain_240_matmul_b25_100x400.gflops, 1)} GFLOP/s for the same chain at batch 25.`,
		'',
		source(DECODE),
	].join('\n');
}

// ---------------------------------------------------------------------------------------------

/** Block name → renderer. */
export const DECODE_BLOCKS = {
	'decode-run': decode_run,
	'decode-table': decode_table,
	'decode-goals': decode_goals_block,
	'decode-limits': decode_limits,
};
