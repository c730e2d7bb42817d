/**
 * Render blocks of the latent-space IK benchmark (bench/results/latent-ik.json, `npm run
 * bench:latent-ik`): the run, a row per shipped model, and the issue's goals, each verdict by
 * its rule. Registered in scripts/render_docs.mjs.
 */

import { commit_of, fixed, int, machine_text, pct, source, table } from './format.mjs';

export const LATENT_IK = 'bench/results/latent-ik.json';
const results = (ctx) => ctx.json(LATENT_IK, 'npm run bench:latent-ik');

/**
 * The issue's goals: the share met within 2 cm after 500 ms; jerk and skating at most 1.2 × the
 * unedited decode's and below per-frame MGIK's on the same drags; the style classifier's
 * agreement with the source style at most 5 points below the unedited decode's.
 */
export const LATENT_IK_GOALS = { met_rate: 0.8, quality_ratio: 1.2, style_points: 5 };

function latent_ik_run(ctx) {
	const r = results(ctx);
	const p = r.protocol;
	return [
		`Measured with \`npm run bench:latent-ik\` on ${r.date.slice(0, 10)} at commit ${commit_of(r)}, Node ${r.machine.node}, ${machine_text(r.machine)}; ` +
			`${int(p.codes_per_model)} ${r.split}-split codes per model, frames ${p.frames}, drags of ${p.drag_cm[0]}–${p.drag_cm[1]} cm ${p.reach}; ` +
			`per-frame comparison: ${p.mgik}. Timings are wall-clock on one thread.`,
		'',
		source(LATENT_IK),
	].join('\n');
}

const ratio = (x) => `${fixed(x, 2)}×`;

function latent_ik_table(ctx) {
	const r = results(ctx);
	const rows = Object.entries(r.models).map(([id, m]) => {
		const q = m.quality;
		return [
			id,
			pct(m.shipped.met_rate, 0),
			pct(m.central.met_rate, 0),
			pct(m.forward.met_rate, 0),
			pct(m.shipped_contacts.met_rate, 0),
			`${fixed(m.shipped.median_cm_100, 1)} / ${fixed(m.shipped.median_cm_500, 1)}`,
			fixed(m.shipped.median_tries_ms, 1),
			`${ratio(q.latent_jerk_ratio)} / ${ratio(q.contacts_jerk_ratio)} / ${ratio(q.mgik_jerk_ratio)}`,
			`${pct(q.unedited_skating, 0)} → ${pct(q.latent_skating, 0)} / ${pct(q.contacts_skating, 0)} / ${pct(q.mgik_skating, 0)}`,
			`${pct(q.unedited_style_agreement, 0)} → ${pct(q.latent_style_agreement, 0)} / ${pct(q.contacts_style_agreement, 0)} / ${pct(q.mgik_style_agreement, 0)}`,
			`${pct(q.unedited_typical, 0)} → ${pct(q.latent_typical, 0)} / ${pct(q.contacts_typical, 0)} / ${pct(q.mgik_typical, 0)}`,
		];
	});
	return [
		table(
			[
				'model',
				'met ≤ 2 cm, 500 ms (the page’s differences)',
				'(central throughout)',
				'(forward throughout)',
				'(the page’s, contacts kept)',
				'median cm at 100 / 500 ms',
				'ms per try',
				'jerk vs unedited: latent / contacts kept / MGIK',
				'skating: unedited → latent / contacts kept / MGIK',
				'style read as the source: unedited → latent / contacts kept / MGIK',
				'familiarity readout typical: unedited → latent / contacts kept / MGIK',
			],
			rows,
		),
		'',
		source(LATENT_IK),
	].join('\n');
}

/** The quality goals' verdicts for one edited motion of the run's summary (`which`: latent, locked). */
function quality_verdicts(q, which) {
	const g = LATENT_IK_GOALS,
		jerk = q[`${which}_jerk_ratio`],
		skating = q[`${which}_skating`];
	return {
		jerk: jerk <= g.quality_ratio && jerk < q.mgik_jerk_ratio,
		skating: skating <= g.quality_ratio * q.unedited_skating && skating < q.mgik_skating,
		style: q[`${which}_style_agreement`] >= q.unedited_style_agreement - g.style_points / 100,
	};
}

function latent_ik_goals(ctx) {
	const r = results(ctx);
	const g = LATENT_IK_GOALS;
	const verdict = (ok) => (ok ? 'met' : 'not met');
	const lines = Object.entries(r.models).map(([id, m]) => {
		const q = m.quality;
		const misses = m.shipped.misses_cm.map((x) => fixed(x, 2)).join(', ');
		const latent = quality_verdicts(q, 'latent');
		// IK mode's Foot lock after the solve (bench/latent_ik.ts), where the run measured it (files before it did not)
		const lock = q.locked_jerk_ratio === undefined ? null : quality_verdicts(q, 'locked');
		const locked =
			lock === null
				? ''
				: ` Then Foot lock: ${pct(q.locked_met_rate, 0)} still met, jerk ${ratio(q.locked_jerk_ratio)} (${verdict(lock.jerk)}), ` +
					`skating ${pct(q.locked_skating, 0)} (${verdict(lock.skating)}), style ${pct(q.locked_style_agreement, 0)} (${verdict(lock.style)}).`;
		return (
			`- ${id}: ${pct(m.shipped.met_rate, 0)} met within 2 cm after 500 ms (goal ≥ ${pct(g.met_rate, 0)}: ${verdict(m.shipped.met_rate >= g.met_rate)})` +
			`${misses ? `; the misses end ${misses} cm away` : ''}. Jerk ${ratio(q.latent_jerk_ratio)} the unedited decode's ` +
			`(MGIK ${ratio(q.mgik_jerk_ratio)}; ${verdict(latent.jerk)}), skating ${pct(q.latent_skating, 0)} of contact steps against ${pct(q.unedited_skating, 0)} ` +
			`unedited (MGIK ${pct(q.mgik_skating, 0)}; ${verdict(latent.skating)}), the source style read in ${pct(q.latent_style_agreement, 0)} ` +
			`against ${pct(q.unedited_style_agreement, 0)} (${verdict(latent.style)}). With the contacts kept: ${pct(m.shipped_contacts.met_rate, 0)} met, ` +
			`skating ${pct(q.contacts_skating, 0)}, jerk ${ratio(q.contacts_jerk_ratio)}, style ${pct(q.contacts_style_agreement, 0)}.${locked}`
		);
	});
	return [...lines, '', source(LATENT_IK)].join('\n');
}

/** Block name → renderer. */
export const LATENT_IK_BLOCKS = {
	'latent-ik-run': latent_ik_run,
	'latent-ik-table': latent_ik_table,
	'latent-ik-goals': latent_ik_goals,
};
