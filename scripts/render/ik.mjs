/**
 * Render blocks of the IK benchmark (bench/results/ik.json, `npm run bench:ik`) and of the IK
 * prior tables (public/ik/gp-*.json, `python -m training ikprior`). Registered in
 * scripts/render_docs.mjs; the README's headline (render/headline.mjs) reads the goals too.
 */

import { commit_of, fixed, int, list, machine_text, pct, range, same_or_list, sci, source, table } from './format.mjs';

/** What MGIK was aimed to cost per frame, as a multiple of the speed-tuned JDLS (issue 14; the thesis: 1.1 / 0.55 ms = 2× for MGIK-10). */
export const MGIK_COST_GOALS = { 'MGIK-10': 2.5, 'MGIK-100': 5 };
/** Thesis table 5.1 (C++, one core of a Xeon of its day), ms per frame: cited, not measured here. */
export const THESIS_IK_MS = { JDLS: 0.55, 'MGIK-10': 1.1, 'MGIK-100': 3.1 };

export const IK = 'bench/results/ik.json';
const ik = (ctx) => ctx.json(IK, 'npm run bench:ik');
export const rms_mm = (m) => Math.sqrt(m.target_mse_m2) * 1000;

function ik_run(ctx) {
	const r = ik(ctx);
	const m = r.machine;
	const v = r.versions ?? {};
	const sel = r.selection ?? {};
	const grid = (name, unit) =>
		sel[name]
			? `${sel[name].chosen}${unit} (${sel[name].criterion}, from ${sel[name].grid.map((g) => g.value).join(', ')})`
			: 'the default';
	return [
		`Measured with \`npm run bench:ik\` on ${r.date.slice(0, 10)} at commit ${commit_of(r)}, Node ${m.node}, ${machine_text(m)}; ` +
			`${int(r.clips.length)} clips, ${int(r.frames)} frames (${r.source.replace(/^.*split /, 'split ')}); stop at < ${r.protocol.tolerance_mm} mm or ${r.protocol.max_iterations} iterations. ` +
			(v.three ? `three ${v.three}, closed-chain-ik ${v['closed-chain-ik']}. ` : '') +
			'Accuracy is deterministic; timings are wall-clock on one core.',
		'',
		`Chosen on validation clips: JDLS damping λ = ${grid('JDLS', ' cm²')}; JDLS-accurate λ = ${grid('JDLS-accurate', ' cm²')}; closed-chain-ik restPoseFactor ${grid('closed-chain-ik', '')}, its rest pose the training mean.`,
		'',
		source(IK),
	].join('\n');
}

/** The peer the MGIK claims are made against: the results file names it (lowest joint error among the peers reaching the stop). */
export const strongest_of = (r) => r.strongest_peer ?? 'JDLS';

function ik_table(ctx) {
	const r = ik(ctx);
	const jd = r.methods.JDLS;
	const peerName = strongest_of(r),
		peer = r.methods[peerName];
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
	rows.push([
		'ground truth',
		'',
		'',
		'',
		'',
		'',
		'',
		'',
		'',
		fixed(gt.pose_change_rad, 4),
		fixed(gt.jerk_rad, 4),
		'',
		'',
	]);
	return [
		table(
			[
				'method',
				'ms / frame',
				'× JDLS',
				'target MSE (m²)',
				'target RMS (mm)',
				'joint MSE (rad²)',
				`× ${peerName}`,
				`linked joint MSE (rad²)`,
				`× ${peerName}`,
				'mean \\|Δθ\\| (rad / frame)',
				'mean \\|Δ³θ\\| (rad / frame³)',
				'iterations',
				`frames not within 1 mm (${r.protocol.max_iterations}-iteration cap)`,
			],
			rows,
		),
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
	const peerName = strongest_of(r),
		peer = M[peerName];
	const x = (m, key, base = jd) => m[key] / base[key];
	const mg = ['MGIK-10', 'MGIK-100'].filter((k) => M[k]);
	const gp = ['GP-10', 'GP-100'].filter((k) => M[k]);
	const reach = mg.every((k) => rms_mm(M[k]) <= tol);
	const peersReaching = (r.peers ?? []).filter((p) => M[p] && rms_mm(M[p]) <= tol);
	const belowAll = mg.every((k) => peersReaching.every((p) => M[k].joint_mse_rad2 < M[p].joint_mse_rad2));
	const lines = [];
	lines.push(
		`${list(mg)} ${
			reach
				? `reach the targets (${same_or_list(
						mg.map((k) => fixed(rms_mm(M[k]), 2)),
						' mm RMS',
					)}, within the ${tol} mm stop)`
				: `end ${same_or_list(
						mg.map((k) => fixed(rms_mm(M[k]), 2)),
						' mm RMS',
					)} from the targets`
		} ` +
			`with a joint error ${list(mg.map((k) => `${fixed(x(M[k], 'joint_mse_rad2', peer), 2)}×`))} that of the strongest peer, ${peerName} ` +
			`(${list(mg.map((k) => `${fixed(x(M[k], 'linked_joint_mse_rad2', peer), 2)}×`))} over the coordinates that move a pinned effector), ` +
			`${belowAll ? 'below every peer that reaches the stop' : '**not** below every peer that reaches the stop'}` +
			`; GP alone (no iteration) misses the targets by ${range(
				gp.map((k) => rms_mm(M[k]) / 10),
				1,
			)} cm RMS with a joint error ${range(
				gp.map((k) => x(M[k], 'joint_mse_rad2', peer)),
				2,
			)}× ${peerName}'s` +
			(M.CCD
				? `; CCD takes ${fixed(M.CCD.mean_iterations, 1)} iterations per frame, stops at the cap on ${pct(M.CCD.unconverged_fraction, 0)} of frames and has ${fixed(x(M.CCD, 'joint_mse_rad2', peer), 2)}× ${peerName}'s joint error.`
				: '.'),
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

/** Block name → renderer. */
export const IK_BLOCKS = {
	'ik-run': ik_run,
	'ik-table': ik_table,
	'ik-summary': ik_summary,
	'ik-prior': ik_prior,
};
