/**
 * Render blocks of the evaluation section of docs/results.md (thesis chapter 8), from the
 * report `python -m training eval` writes. Registered in scripts/render_docs.mjs.
 *
 * The tables follow the thesis's layout with its numbers beside ours, labelled as other data
 * (Emilya, min-max-scaled poses: the scales differ, the rankings are what compares). Every
 * verdict comes from the 95 % intervals by the rule `holds`, never typed.
 */

/** The shipped models' evaluation, kept as the generalisation issue's baseline. */
export const EVAL_SHIPPED = 'docs/results/eval-2d519d9.json';
const report = (ctx) => ctx.json(EVAL_SHIPPED, `python -m training eval --runs runs/empty --out ${EVAL_SHIPPED}`);

/** Thesis tables 8.1–8.4 (Emilya dataset): cited, not measured here. */
const THESIS = {
	parzen: { sae: 1730, svae: 1719, asae: 1781, 'asae-delta': 1797, casae: 1802, 'casae-delta': 1804, 'asfsae-delta': 1805, 'dasae-d3-delta': 1815, 'dasae-d5-delta': 1808, 'dasae-d8-delta': 1762 },
	distances: {
		sae: [0.6925, 0.607, 0.0597, 0.0424], svae: [0.5724, 0.59, 0.1688, 0.0567], asae: [0.5261, 0.5279, 0.0642, 0.0441],
		'asae-delta': [0.5196, 0.5205, 0.0175, 0.0322], casae: [0.5438, 0.5227, 0.0668, 0.0454], 'casae-delta': [0.515, 0.5058, 0.0226, 0.0305],
		'asfsae-delta': [0.4834, 0.499, 0.0176, 0.0322], 'dasae-d3-delta': [0.4528, 0.5145, 0.0144, 0.034],
		'dasae-d5-delta': [0.4715, 0.5225, 0.0149, 0.0337], 'dasae-d8-delta': [0.5, 0.5619, 0.0148, 0.0336],
	},
	forecast_ms: [75, 225, 300, 500, 750, 1000],
	forecast: { lstm3lr: [0.269, 0.401, 0.454, 0.568, 0.678, 0.766], erd: [0.455, 0.534, 0.568, 0.647, 0.719, 0.764], 'asae-delta': [0.429, 0.474, 0.5, 0.567, 0.612, 0.654] },
	style: { real: 0.82, 'casae-delta': 0.4178, 'asfsae-delta': 0.4533, 'dasae-d3-delta': 0.4802, 'dasae-d5-delta': 0.5552, 'dasae-d8-delta': 0.67 },
};

/** A finding holds when the 95 % interval of the difference excludes 0. */
export function holds(difference) {
	if (difference.low > 0) return 'higher';
	if (difference.high < 0) return 'lower';
	return 'no difference';
}

/** The difference a − b of two independent estimates, its interval from the two half-widths. */
export function difference(a, b) {
	const d = a.value - b.value;
	const lower = Math.hypot(a.value - a.low, b.high - b.value);
	const upper = Math.hypot(a.high - a.value, b.value - b.low);
	return { value: d, low: d - lower, high: d + upper };
}

const fixed = (x, digits) => (x === undefined || x === null ? '—' : Number(x).toFixed(digits));
const est = (e, digits) => `${fixed(e.value, digits)} [${fixed(e.low, digits)}, ${fixed(e.high, digits)}]`;
const pct = (e) => `${(100 * e.value).toFixed(1)} % [${(100 * e.low).toFixed(1)}, ${(100 * e.high).toFixed(1)}]`;
const table = (head, rows) =>
	[`| ${head.join(' | ')} |`, `|${head.map(() => '---').join('|')}|`, ...rows.map((r) => `| ${r.join(' | ')} |`)].join('\n');
const source = () => `<sub>Rendered by \`npm run docs\` from \`${EVAL_SHIPPED}\`; do not edit. Thesis columns: its tables 8.1–8.4, on other data (Emilya).</sub>`;

function eval_run(ctx) {
	const r = report(ctx);
	const models = Object.entries(r.models).map(([id, m]) => `${id} (${m.epochs} epochs, ${m.minutes} min${m.steps ? `, ${m.steps} steps` : ''})`);
	const w = r.windows;
	return [
		`Evaluated at commit \`${r.commit.slice(0, 7)}\` on split \`${r.split_hash.slice(0, 12)}\`${r.quick ? ' (quick run: not real numbers)' : ''}: ` +
			`${w.test} test windows of ${w.frames} frames every ${w.test_stride} frames (${w.clips_shorter_than_a_window.test} test clips shorter than a window left out), ` +
			`${w.validation} validation windows (Parzen bandwidth), ${w.train} training windows (memorisation check). ` +
			`${r.sizes.generated} generated windows per model, ${r.sizes.parzen_seeds} seeds.`,
		'',
		`Models: ${models.join('; ')}. Not trained yet: ${r.not_trained.length ? r.not_trained.join(', ') : 'none'}.`,
		'',
		source(),
	].join('\n');
}

function eval_reconstruction(ctx) {
	const t = report(ctx).tables.reconstruction;
	const rows = [['training-mean pose (floor)', est(t.mean_pose, 4), '1.00']];
	for (const [id, m] of Object.entries(t.models)) rows.push([id, est(m.rad_per_joint, 4), est(m.ratio_to_mean_pose, 3)]);
	return [table(['model', 'test rad / joint [95 %]', '× mean-pose floor'], rows), '', source()].join('\n');
}

function eval_parzen(ctx) {
	const t = report(ctx).tables.parzen;
	const rows = Object.entries(t.models).map(([id, m]) => [id, est(m.log_likelihood, 0), THESIS.parzen[id] ?? '—']);
	return [
		table(['model', `Parzen log-likelihood of ${t.test_windows} test windows (nats, mean over seeds [95 %])`, 'thesis table 8.1'], rows),
		'', 'Parzen estimates in 3,400 dimensions rank models but are not calibrated likelihoods (Theis et al. 2016).', '', source(),
	].join('\n');
}

function eval_distances(ctx) {
	const t = report(ctx).tables.distances;
	const four = (m) => [est(m.g2t, 2), est(m.t2g, 2), est(m.g2t_delta, 3), est(m.t2g_delta, 3)];
	const rows = [['validation windows (real motion)', ...four(t.validation_vs_test), '—', '—']];
	for (const [id, m] of Object.entries(t.models)) {
		const thesis = THESIS.distances[id];
		rows.push([id, ...four(m), fixed(m.memorisation_ratio, 2), thesis ? thesis.join(' / ') : '—']);
	}
	return [
		table(['generated from', 'G2T', 'T2G', 'G2T-Δ', 'T2G-Δ', 'memorisation ratio', 'thesis table 8.2 (G2T / T2G / G2T-Δ / T2G-Δ)'], rows),
		'',
		`Per-frame squared distances on z-scored pose vectors. *Memorisation ratio*: a generated window's mean distance to its nearest training window over a test window's (${fixed(t.test_to_train.value, 2)}); well below 1 means samples copy training windows.`,
		'', source(),
	].join('\n');
}

function eval_forecast(ctx) {
	const t = report(ctx).tables.forecast;
	const rows = Object.entries(t.models).map(([id, m]) => [id, ...m.mse.map((e) => est(e, 3))]);
	const thesis = Object.entries(THESIS.forecast).map(([id, v]) => [`${id} (thesis, at ${THESIS.forecast_ms.join('/')} ms)`, ...v.map(String)]);
	return [
		table(['model', ...t.horizons_ms.map((ms) => `${ms} ms`)], [...rows, ...thesis]),
		'', `Mean squared error per frame (z-scored pose vectors) after a 0.5 s prefix, ${t.windows} test windows; the thesis's horizons fall between our frames at 30 fps.`,
		'', source(),
	].join('\n');
}

function eval_style(ctx) {
	const t = report(ctx).tables.style;
	const rows = [['real test windows', pct(t.real), '—', `${(100 * THESIS.style.real).toFixed(0)} %`]];
	for (const [id, m] of Object.entries(t.models)) {
		rows.push([`${id}, restyled (${m.windows} windows)`, pct(m.restyle_accuracy), fixed(m.frechet_to_real, 2),
			THESIS.style[id] !== undefined ? `${(100 * THESIS.style[id]).toFixed(1)} %` : '—']);
	}
	return [
		table(['windows', 'style classifier accuracy [95 %]', 'Fréchet distance to real (classifier features)', 'thesis table 8.4'], rows),
		'', `Every test window restyled to each of the other styles; chance is ${(100 * t.chance).toFixed(1)} %. The content classifier of the issue is not trained yet, so whether restyling keeps the content is not measured here.`,
		'', source(),
	].join('\n');
}

function eval_prior(ctx) {
	const r = report(ctx);
	const t = r.tables.prior_fit;
	const q = r.tables.quality;
	const rows = Object.entries(t).map(([id, m]) => [
		id, m.prior === 'code_gaussian' ? 'Gaussian fitted to training codes' : 'N(0, I)', fixed(m.gaussian_kl_nats, 2),
		`${fixed(m.mmd.mmd2, 4)} (p = ${fixed(m.mmd.p_value, 3)})`, `${fixed(m.covariance_eigenvalues[0], 3)}–${fixed(m.covariance_eigenvalues[1], 2)}`,
		fixed(q.models[id]?.frechet_to_real, 2), fixed(q.models[id]?.foot_skating_cm_s, 1),
	]);
	return [
		table(['model', 'samples from', 'Gaussian KL (nats)', 'MMD² test vs prior samples', 'code covariance eigenvalues', 'Fréchet to real', 'foot skating (cm/s)'], rows),
		'', `Encoded test codes (${Object.values(t)[0]?.codes ?? 0} per model) against as many prior samples; the MMD test uses a Gaussian kernel with the median-heuristic bandwidth and ${r.sizes.permutations} permutations. Real test windows skate at ${fixed(q.real_foot_skating_cm_s, 1)} cm/s by the same measure.`,
		'', source(),
	].join('\n');
}

/** The findings the thesis makes, each decided by `holds` on the intervals of this report. */
function eval_verdicts(ctx) {
	const r = report(ctx);
	const t = r.tables;
	const lines = [];
	const sae = t.parzen.models.sae?.log_likelihood;
	for (const id of Object.keys(t.parzen.models).filter((id) => id !== 'sae' && r.models[id]?.kind !== 'svae')) {
		const v = holds(difference(t.parzen.models[id].log_likelihood, sae));
		lines.push(`- Parzen likelihood, ${id} vs SAE: ${v === 'higher' ? '**higher** (the thesis\'s finding holds)' : v === 'lower' ? '**lower** (the thesis\'s finding does not hold)' : 'no difference at 95 %'}.`);
	}
	const g2tSae = t.distances.models.sae?.g2t;
	for (const id of Object.keys(t.distances.models).filter((id) => id !== 'sae')) {
		const v = holds(difference(t.distances.models[id].g2t, g2tSae));
		lines.push(`- G2T, ${id} vs SAE: ${v === 'lower' ? '**closer to real motion**' : v === 'higher' ? '**farther from real motion**' : 'no difference at 95 %'}.`);
	}
	const fc = t.forecast.models;
	const last = t.forecast.horizons_ms.length - 1;
	if (fc['asae-delta']) {
		const beyond = t.forecast.horizons_ms.map((ms, k) => [ms, k]).filter(([ms]) => ms > 500);
		const vs0 = beyond.map(([ms, k]) => `${ms} ms ${holds(fc['asae-delta'].minus_zero_velocity[k]) === 'lower' ? 'better' : holds(fc['asae-delta'].minus_zero_velocity[k]) === 'higher' ? 'worse' : 'no difference'}`);
		lines.push(`- Forecasting, ASAE-Δ against zero-velocity beyond 500 ms: ${vs0.join(', ')}.` +
			(fc.lstm3lr ? '' : ' LSTM3LR and ERD are not trained yet, so the thesis\'s ASAE-vs-LSTM3LR finding is not tested here.'));
		if (fc.lstm3lr) {
			const v = holds(difference(fc['asae-delta'].mse[last], fc.lstm3lr.mse[last]));
			lines.push(`- Forecasting at ${t.forecast.horizons_ms[last]} ms, ASAE-Δ vs LSTM3LR: ${v === 'lower' ? '**ASAE-Δ better**' : v === 'higher' ? '**LSTM3LR better**' : 'no difference at 95 %'}.`);
		}
	}
	const style = Object.entries(t.style.models).sort((a, b) => b[1].restyle_accuracy.value - a[1].restyle_accuracy.value);
	if (style.length > 1) {
		const [best, second] = style;
		const v = holds(difference(best[1].restyle_accuracy, second[1].restyle_accuracy));
		lines.push(`- Style transfer: ${best[0]} is recognised most often (${pct(best[1].restyle_accuracy)})` +
			(v === 'higher' ? `, ahead of ${second[0]} at 95 %.` : `; not separable from ${second[0]} at 95 %.`));
	}
	const rejected = Object.entries(t.prior_fit).filter(([, m]) => m.mmd.p_value < 0.01).map(([id]) => id);
	lines.push(`- Prior fit: the MMD test separates encoded test codes from prior samples (p < 0.01) for ${rejected.length ? rejected.join(', ') : 'no model'}.`);
	return [...lines, '', source()].join('\n');
}

export const EVAL_BLOCKS = {
	'eval-run': eval_run,
	'eval-reconstruction': eval_reconstruction,
	'eval-parzen': eval_parzen,
	'eval-distances': eval_distances,
	'eval-forecast': eval_forecast,
	'eval-style': eval_style,
	'eval-prior': eval_prior,
	'eval-verdicts': eval_verdicts,
};
