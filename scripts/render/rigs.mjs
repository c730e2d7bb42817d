/**
 * The rig-families block (docs/results.md): the other-performers clips retargeted in both
 * languages, from docs/results/rigs-python.json and docs/results/rigs-web.json (`npm run
 * check:rigs`). Registered in scripts/render_docs.mjs.
 */

import { fixed, int, list, same_or_list, source, table } from './format.mjs';

const RIGS_PYTHON = 'docs/results/rigs-python.json';
const RIGS_WEB = 'docs/results/rigs-web.json';

function rig_families(ctx) {
	const py = ctx.json(RIGS_PYTHON, 'npm run check:rigs');
	const web = ctx.json(RIGS_WEB, 'npm run check:rigs');
	const worst = (rows, key) => Math.max(...rows.map((r) => r[key]));
	const rows = Object.entries(py.families).map(([family, f]) => {
		const page = web.rows.filter((r) => r.family === family);
		const tpose =
			f.first_frame_t_poses === undefined ? '' : `; ${f.first_frame_t_poses} of ${f.clips} start with a T-pose frame`;
		const rates = [...new Set(f.fps.map((r) => fixed(r, 0)))]; // a 0.016667 s frame time is 59.999 fps
		return [
			f.rig + tpose,
			String(f.clips),
			same_or_list(f.joints, ''),
			same_or_list(rates, ' fps'),
			list(f.units),
			`${fixed(f.worst_limb_median_deg, 2)}° / ${fixed(f.worst_limb_p95_deg, 2)}°`,
			page.length
				? `${fixed(worst(page, 'limb_median_deg'), 2)}° / ${fixed(worst(page, 'limb_p95_deg'), 2)}°`
				: 'not run',
			`${int(f.contacts)}, ≤ ${fixed(f.max_drift_cm, 2)} cm`,
		];
	});
	const failed = py.failures.length + web.failures.length;
	const finite = [py, web].every((d) => d.rows.length === d.clips && d.rows.every((r) => r.finite));
	return [
		table(
			[
				'rig family (other-performers)',
				'clips',
				'joints',
				'rate',
				'units',
				'limb directions, Python: worst median / p95',
				'the page',
				'foot contacts, drift',
			],
			rows,
		),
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
export const RIG_BLOCKS = { 'rig-families': rig_families };
