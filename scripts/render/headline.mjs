/**
 * The README's headline block: one row per measured goal, from the decode, interactive,
 * first-frame, IK and sanity results files, each through the module that renders that file's
 * own blocks. Registered in scripts/render_docs.mjs.
 */

import { DECODE, DECODE_GOALS, decode_goals } from './decode.mjs';
import { cores_of, fixed, int, list, load_before, pct, range, same_or_list, source, table } from './format.mjs';
import { shipped_ids, shipped_sanity_path } from './generative.mjs';
import { IK, MGIK_COST_GOALS, rms_mm, strongest_of } from './ik.mjs';
import { FIRST_FRAME, INTERACTIVE, speed_headline_rows, speed_headline_sources } from './speed.mjs';

function headline(ctx) {
	const rows = [];
	const d = ctx.maybe_json(DECODE);
	if (d) {
		const models = Object.values(d.models);
		const g = decode_goals(d);
		rows.push(
			[
				`Decode one 120-frame sequence, p50 (${models.length} shipped decoders)`,
				range(
					models.map((m) => m.p50_ms_seq120),
					2,
					' ms',
				),
				`≤ ${DECODE_GOALS.seq_p50_ms} ms: ${g[0].met ? 'met' : '**missed**'}`,
			],
			[
				'Decode a 5 × 5 grid, p50',
				range(
					models.map((m) => m.p50_ms_grid25),
					1,
					' ms',
				),
				`≤ ${DECODE_GOALS.grid_p50_ms} ms: ${g[1].met ? 'met' : '**missed**'}`,
			],
			...(g[2] && !ctx.exists(FIRST_FRAME)
				? [['First decoded frame after page load', g[2].value, `${g[2].goal}: ${g[2].met ? 'met' : '**missed**'}`]]
				: []),
		);
	}
	rows.push(...speed_headline_rows(ctx));
	const r = ctx.maybe_json(IK);
	if (r) {
		const M = r.methods;
		const mg = ['MGIK-10', 'MGIK-100'].filter((k) => M[k]);
		const peerName = strongest_of(r),
			peer = M[peerName];
		const met = mg.every((k) => M[k].ms_per_frame / M.JDLS.ms_per_frame <= MGIK_COST_GOALS[k]);
		rows.push(
			[
				`IK joint error on ${int(r.clips.length)} test clips, × the strongest peer (${peerName})`,
				list(mg.map((k) => `${k} ${fixed(M[k].joint_mse_rad2 / peer.joint_mse_rad2, 2)}×`)),
				`target ${same_or_list(
					mg.map((k) => fixed(rms_mm(M[k]), 2)),
					' mm RMS',
				)}`,
			],
			[
				'IK ms per frame',
				list(['JDLS', ...mg].map((k) => `${k} ${fixed(M[k].ms_per_frame, 3)}`)),
				`${list(mg.map((k) => `${k} ≤ ${MGIK_COST_GOALS[k]}×`))} JDLS: ${met ? 'met' : '**missed**'}`,
			],
		);
	}
	const s = ctx.maybe_json(shipped_sanity_path(ctx));
	if (s) {
		const shipped = shipped_ids(ctx);
		const ship = Object.entries(s.models).filter(([id]) => shipped.has(id));
		const styled = ship.filter(([, m]) => m.restyle_accuracy !== null);
		rows.push(
			[
				'Validation reconstruction, shipped models',
				range(
					ship.map(([, m]) => m.cm_per_joint),
					2,
					' cm / joint',
				),
				`${range(
					ship.map(([, m]) => m.rad_vs_sae),
					2,
				)}× SAE`,
			],
			[
				'Restyle accuracy (style classifier)',
				list(styled.map(([id, m]) => `${id} ${pct(m.restyle_accuracy)}`)),
				`real windows ${pct(s.style_classifier_val_accuracy)}`,
			],
		);
	}
	return [
		table(['measured', 'value', 'goal / reference'], rows),
		'',
		speed_machines(ctx),
		'',
		source(...[DECODE, ...speed_headline_sources(ctx), IK, shipped_sanity_path(ctx)].filter((p) => ctx.exists(p))),
	].join('\n');
}

// ---------------------------------------------------------------------------------------------

/** Block name → renderer. */
export const HEADLINE_BLOCKS = { headline };

/** The machines the speed rows were measured on (bench/conditions.mjs's record): CPU, cores, the load as each run started, any loaded mark. */
function speed_machines(ctx) {
	const runs = [
		['decode', DECODE],
		['interactive', INTERACTIVE],
		['first frame', FIRST_FRAME],
		['IK', IK],
	]
		.map(([name, path]) => [name, ctx.maybe_json(path)?.machine])
		.filter(([, m]) => m);
	const cpus = [...new Set(runs.map(([, m]) => `${cores_of(m)} × ${m.cpu}`))];
	const loaded = runs.filter(([, m]) => m.loaded).map(([name]) => name);
	return (
		`Speed measured on ${cpus.join(' and ')}, the 1-minute load average as each run started: ${runs.map(([name, m]) => `${name} ${fixed(load_before(m), 2)}`).join(', ')}` +
		(loaded.length ? `; **measured on a loaded machine: ${loaded.join(', ')}**` : '') +
		'. Other CPUs give other times: rerun the benchmarks to compare.'
	);
}
