/**
 * Render blocks of the evaluation section of docs/results.md (thesis chapter 8) and the
 * README's model rows, from the report `python -m training eval` writes. Registered in
 * scripts/render_docs.mjs.
 *
 * The tables follow the thesis's layout with its numbers beside ours, labelled as other data
 * (Emilya, min-max-scaled poses: the scales differ, the rankings are what compares). Every
 * verdict comes from the 95 % intervals by the rule `holds`, never typed.
 */

import { table } from './format.mjs';

/** The evaluation of the models in the tree: docs/results.md's evaluation section and the README's rows. */
export const EVAL_REPORT = 'docs/results/eval.json';
/** The same report as of the models shipped at commit 2d519d9, kept as the generalisation issue's baseline. */
export const EVAL_SHIPPED = 'docs/results/eval-2d519d9.json';
const report = (ctx) => ctx.json(EVAL_REPORT, 'python -m training eval');

/** Thesis tables 8.1–8.4 (Emilya dataset): cited, not measured here. */
const THESIS = {
	parzen: {
		sae: 1730,
		svae: 1719,
		asae: 1781,
		'asae-delta': 1797,
		casae: 1802,
		'casae-delta': 1804,
		'asfsae-delta': 1805,
		'dasae-d3-delta': 1815,
		'dasae-d5-delta': 1808,
		'dasae-d8-delta': 1762,
	},
	distances: {
		sae: [0.6925, 0.607, 0.0597, 0.0424],
		svae: [0.5724, 0.59, 0.1688, 0.0567],
		asae: [0.5261, 0.5279, 0.0642, 0.0441],
		'asae-delta': [0.5196, 0.5205, 0.0175, 0.0322],
		casae: [0.5438, 0.5227, 0.0668, 0.0454],
		'casae-delta': [0.515, 0.5058, 0.0226, 0.0305],
		'asfsae-delta': [0.4834, 0.499, 0.0176, 0.0322],
		'dasae-d3-delta': [0.4528, 0.5145, 0.0144, 0.034],
		'dasae-d5-delta': [0.4715, 0.5225, 0.0149, 0.0337],
		'dasae-d8-delta': [0.5, 0.5619, 0.0148, 0.0336],
	},
	forecast_ms: [75, 225, 300, 500, 750, 1000],
	forecast: {
		lstm3lr: [0.269, 0.401, 0.454, 0.568, 0.678, 0.766],
		erd: [0.455, 0.534, 0.568, 0.647, 0.719, 0.764],
		'asae-delta': [0.429, 0.474, 0.5, 0.567, 0.612, 0.654],
	},
	style: {
		real: 0.82,
		'casae-delta': 0.4178,
		'asfsae-delta': 0.4533,
		'dasae-d3-delta': 0.4802,
		'dasae-d5-delta': 0.5552,
		'dasae-d8-delta': 0.67,
	},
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

// fixed, pct and source are this module's own: fixed writes "—" for a missing value, pct an
// estimate with its interval, and source adds the note on the thesis columns.
const fixed = (x, digits) => (x === undefined || x === null ? '—' : Number(x).toFixed(digits));
const est = (e, digits) => `${fixed(e.value, digits)} [${fixed(e.low, digits)}, ${fixed(e.high, digits)}]`;
const pct = (e) => `${(100 * e.value).toFixed(1)} % [${(100 * e.low).toFixed(1)}, ${(100 * e.high).toFixed(1)}]`;
const source = () =>
	`<sub>Rendered by \`npm run docs\` from \`${EVAL_REPORT}\`; do not edit. Thesis columns: its tables 8.1–8.4, on other data (Emilya).</sub>`;
/** A verdict cell: does the finding hold at 95 %? `better` is the direction that supports it. */
const mark = (d, better) =>
	holds(d) === better ? '**holds**' : holds(d) === 'no difference' ? 'no difference' : '**reversed**';
const ADVERSARIAL = ['asae', 'casae', 'asfsae', 'dasae'];

function eval_run(ctx) {
	const r = report(ctx);
	const rows = Object.entries(r.models).map(([id, m]) => [
		id,
		m.kind,
		String(m.epochs),
		m.steps ? String(m.steps) : '—',
		`${m.minutes} of ${m.budget_minutes}`,
		m.measured_at && m.measured_at !== r.commit ? `\`${m.measured_at.slice(0, 7)}\`` : 'this run',
	]);
	const w = r.windows;
	return [
		`Evaluated at commit \`${r.commit.slice(0, 7)}\` on split \`${r.split_hash.slice(0, 12)}\`${r.quick ? ' (quick run: not real numbers)' : ''}: ` +
			`${w.test} test windows of ${w.frames} frames every ${w.test_stride} frames (${w.clips_shorter_than_a_window.test} test clips shorter than a window left out), ` +
			`${w.validation} validation windows (Parzen bandwidth), ${w.train} training windows (memorisation check, SAE's code Gaussian, DASAE's style codes). ` +
			`${r.sizes.generated} generated windows per model, ${r.sizes.parzen_seeds} seeds for Parzen.`,
		'',
		table(['model', 'kind', 'epochs', 'steps', 'minutes trained (of budget)', 'rows measured at'], rows),
		'',
		"Every model had a budget of 30 minutes on one thread (15 for the fold runs). The baselines' minutes are CPU time of the training process, so a busy machine did not shorten them; " +
			"the shipped models were trained before budgets counted CPU time, so theirs are wall-clock minutes on a shared machine: at most the baselines' compute (their checkpoints did not record steps: —). " +
			`Not trained in this report: ${r.not_trained.length ? r.not_trained.join(', ') : 'none'}` +
			(r.content_classifier ? '.' : '; the content classifier is not trained, so content is not checked.') +
			' Rows measured at another commit were carried from the previous report: run folders are not committed, and those checkpoints are not in this tree.',
		'',
		source(),
	].join('\n');
}

function eval_reconstruction(ctx) {
	const t = report(ctx).tables.reconstruction;
	const rows = [['training-mean pose (floor)', est(t.mean_pose, 4), '1.00']];
	for (const [id, m] of Object.entries(t.models))
		rows.push([id, est(m.rad_per_joint, 4), est(m.ratio_to_mean_pose, 3)]);
	return [table(['model', 'test rad / joint [95 %]', '× mean-pose floor'], rows), '', source()].join('\n');
}

function eval_generalisation(ctx) {
	const r = report(ctx);
	const folds = Object.values(r.generalisation?.folds ?? {});
	if (!folds.length)
		return ['No leave-family-out fold has been trained (`python -m training train-folds`).', '', source()].join('\n');
	const cell = (g) => `${fixed(g.rad_per_joint.value, 3)} (${fixed(g.ratio_to_mean_pose.value, 2)} ×)`;
	const rows = folds.map((f) => [
		f.fold.replace(/^fold-[a-c]-/, ''),
		f.model,
		cell(f.held_out),
		cell(f.held_out_main_test),
		f.shipped_on_held_out_main_test ? cell(f.shipped_on_held_out_main_test) : '—',
		cell(f.seen_contents_test),
	]);
	const fold_models = Object.values(r.fold_models);
	const minutes = Math.max(...fold_models.map((m) => m.budget_minutes));
	// A fine-tuned recipe's fold runs start from the thesis-recipe run of the same fold (train-folds --warm-start).
	const trained = fold_models.some((m) => m.recipe?.warm_start)
		? `fine-tuned for ${minutes} minutes with the shipped recipe from a thesis-recipe run of the same fold (\`python -m training train-folds --warm-start runs/folds\`), both`
		: `trained for ${minutes} minutes`;
	return [
		table(
			[
				'held out',
				'model',
				'fold model, all held-out clips',
				'fold model, their main-test clips',
				'shipped model, the same clips',
				"fold model, other contents' test clips",
			],
			rows,
		),
		'',
		`Reconstruction error on test-stride windows, rad per joint (× that model's training-mean pose). Each fold is ${trained} on the other contents, its reference rotations and normalisation refit without the family (\`python -m training train-folds\`); the shipped model has seen the family's other clips, so the gap between the two middle columns is what not having seen a content costs.`,
		'',
		source(),
	].join('\n');
}

function eval_parzen(ctx) {
	const t = report(ctx).tables.parzen;
	const rows = Object.entries(t.models).map(([id, m]) => [id, est(m.log_likelihood, 0), THESIS.parzen[id] ?? '—']);
	return [
		table(
			[
				'model',
				`Parzen log-likelihood of ${t.test_windows} test windows (nats, mean over seeds [95 %])`,
				'thesis table 8.1',
			],
			rows,
		),
		'',
		'Parzen estimates in 3,400 dimensions rank models but are not calibrated likelihoods (Theis et al. 2016).',
		'',
		source(),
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
		table(
			[
				'generated from',
				'G2T',
				'T2G',
				'G2T-Δ',
				'T2G-Δ',
				'memorisation ratio',
				'thesis table 8.2 (G2T / T2G / G2T-Δ / T2G-Δ)',
			],
			rows,
		),
		'',
		`Per-frame squared distances on z-scored pose vectors. *Memorisation ratio*: a generated window's mean distance to its nearest training window over a test window's (${fixed(t.test_to_train.value, 2)}); well below 1 means samples copy training windows.`,
		'',
		source(),
	].join('\n');
}

function eval_forecast(ctx) {
	const t = report(ctx).tables.forecast;
	const rows = Object.entries(t.models).map(([id, m]) => [id, ...m.mse.map((e) => est(e, 3))]);
	const thesis = Object.entries(THESIS.forecast).map(([id, v]) => [
		`${id} (thesis, at ${THESIS.forecast_ms.join('/')} ms)`,
		...v.map(String),
	]);
	return [
		table(['model', ...t.horizons_ms.map((ms) => `${ms} ms`)], [...rows, ...thesis]),
		'',
		`Mean squared error per frame (z-scored pose vectors) after a 0.5 s prefix, ${t.windows} test windows; the thesis's horizons fall between our frames at 30 fps. ERD and LSTM3LR are table 8.9's predictors scaled to the budget (LSTM3LR: LSTM 3 × 256; ERD: FC 256-256, LSTM 2 × 256, FC 256-256; table 8.9's LSTM 3 × 1000 would get ~50 batches in 30 minutes of one thread here).`,
		'',
		source(),
	].join('\n');
}

function eval_style(ctx) {
	const t = report(ctx).tables.style;
	const content = t.real_content !== undefined;
	const rows = [
		[
			'real test windows',
			pct(t.real),
			content ? pct(t.real_content) : '—',
			'—',
			`${(100 * THESIS.style.real).toFixed(0)} %`,
		],
	];
	for (const [id, m] of Object.entries(t.models)) {
		rows.push([
			`${id}, restyled (${m.windows} windows)`,
			pct(m.restyle_accuracy),
			m.content_kept ? pct(m.content_kept) : '—',
			fixed(m.frechet_to_real, 2),
			THESIS.style[id] !== undefined ? `${(100 * THESIS.style[id]).toFixed(1)} %` : '—',
		]);
	}
	return [
		table(
			[
				'windows',
				'style classifier: target style [95 %]',
				'content classifier: source content kept [95 %]',
				'Fréchet distance to real (style-classifier features)',
				'thesis table 8.4',
			],
			rows,
		),
		'',
		`Every test window restyled to each of the other styles; chance is ${(100 * t.chance).toFixed(1)} % for style` +
			(content
				? ` and ${(100 * t.content_chance).toFixed(1)} % for content. Both classifiers are trained on the training split only.`
				: '. The content classifier is not trained, so whether restyling keeps the content is not measured.'),
		'',
		source(),
	].join('\n');
}

function eval_prior(ctx) {
	const r = report(ctx);
	const t = r.tables.prior_fit;
	const q = r.tables.quality;
	const rows = Object.entries(t.models).map(([id, m]) => [
		id,
		m.prior === 'code_gaussian' ? 'Gaussian fitted to training codes' : 'N(0, I)',
		fixed(m.gaussian_kl_nats, 2),
		`${fixed(m.mmd.mmd2, 4)} (p = ${fixed(m.mmd.p_value, 3)})`,
		`${fixed(m.covariance_eigenvalues[0], 3)}–${fixed(m.covariance_eigenvalues[1], 2)}`,
		fixed(q.models[id]?.frechet_to_real, 2),
		fixed(q.models[id]?.foot_skating_cm_s, 1),
	]);
	return [
		table(
			[
				'model',
				'samples from',
				'Gaussian KL (nats)',
				'MMD² test vs prior samples',
				'code covariance eigenvalues',
				'Fréchet to real',
				'foot skating (cm/s)',
			],
			rows,
		),
		'',
		`Encoded test codes (${t.codes} per model) against as many prior samples; the MMD test uses a Gaussian kernel with the median-heuristic bandwidth and ${t.permutations} permutations. Real test windows skate at ${fixed(q.real_foot_skating_cm_s, 1)} cm/s by the same measure.`,
		'',
		source(),
	].join('\n');
}

/** The generalisation benchmark (training/eval/perturb.py): perturbed test clips. */
function eval_perturbation(ctx) {
	const t = report(ctx).tables.perturbation;
	if (!t)
		return [
			'The generalisation benchmark has not been run on this report (`python -m training eval`).',
			'',
			source(),
		].join('\n');
	const names = t.perturbations;
	const rows = Object.entries(t.models).map(([id, m]) => {
		const worst = Math.max(...names.map((n) => m[n].ratio_to_unperturbed.value));
		return [
			id,
			fixed(m.unperturbed_rad_per_joint, 3),
			...names.map(
				(n) => `${fixed(m[n].ratio_to_unperturbed.value, 2)} × (${fixed(m[n].ratio_to_mean_pose.value, 2)} × floor)`,
			),
			worst <= PERTURBATION_GOAL ? 'yes' : `no (${fixed(worst, 2)} ×)`,
		];
	});
	const offsets = t.settings.calibration.map((o) => `${o.joint} ${o.degrees}°`).join(', ');
	return [
		table(['model', 'unperturbed rad / joint', ...names, `every ratio ≤ ${PERTURBATION_GOAL} ×`], rows),
		'',
		`Test clips perturbed as another performer's or session's clips differ, each cell the reconstruction error over the same clips' unperturbed error (and over the perturbed clips' training-mean floor). Settings fixed in \`training/eval/perturb.py\`: calibration offsets q ⊗ δ of ${offsets} (fixed axes); root height and travel × 1.08 and × 0.92; clips replayed in 0.8 and 1.25 × their duration. Training augmentation stays inside offsets ≤ 15°, time scales 0.87–1.15, bone scales 0.95–1.05. ${t.settings.mirrored[0].toUpperCase()}${t.settings.mirrored.slice(1)}.`,
		'',
		source(),
	].join('\n');
}

const PERTURBATION_GOAL = 1.5;

/** A permutation p-value, '≤ 1/(1 + permutations)' when no permutation reached the observed statistic. */
const p_value = (mmd) =>
	mmd.p_value <= 1 / (1 + mmd.permutations) + 1e-12
		? `≤ ${fixed(1 / (1 + mmd.permutations), 3)}`
		: fixed(mmd.p_value, 3);

/** docs/results/recipes.json: the training recipes compared on the selection fold. */
export const RECIPES_REPORT = 'docs/results/recipes.json';

function recipe_summary(r) {
	const parts = [];
	if (r.std_floor_deg) parts.push(`std floor ${r.std_floor_deg}°`);
	if (r.mirror) parts.push('mirror');
	if (r.offset_max_deg)
		parts.push(`offsets ≤ ${r.offset_max_deg}° (${Math.round(100 * r.offset_joint_fraction)} % of joints)`);
	if (r.time_scale[1] > r.time_scale[0]) parts.push(`time ${r.time_scale.join('–')}`);
	if (r.bone_scale[1] > r.bone_scale[0]) parts.push(`bones ${r.bone_scale.join('–')}`);
	if (r.discriminator_steps > 1 || r.loss_weights[1] !== 1e-3)
		parts.push(`D_a weight ${r.loss_weights[1]}, ${r.discriminator_steps} steps`);
	if (r.mmd_weight) parts.push(`MMD weight ${r.mmd_weight}`);
	return parts.length ? parts.join(', ') : "today's recipe (none)";
}

function recipes(ctx) {
	const r = ctx.json(RECIPES_REPORT, 'python -m training compare-recipes');
	const ratio = (g) => `${fixed(g.rad_per_joint.value, 3)} (${fixed(g.ratio_to_mean_pose.value, 2)} ×)`;
	const rows = Object.entries(r.runs).map(([id, m]) => {
		const p = m.perturbation;
		const names = Object.keys(p).filter((k) => typeof p[k] === 'object');
		const worst = names.reduce(
			(a, n) => (p[n].ratio_to_unperturbed.value > p[a].ratio_to_unperturbed.value ? n : a),
			names[0],
		);
		return [
			id,
			recipe_summary(m.recipe),
			`${m.steps} (${m.epochs})`,
			ratio(m.held_out),
			ratio(m.seen_test),
			`${fixed(p[worst].ratio_to_unperturbed.value, 2)} × (${worst})`,
			m.prior_fit ? fixed(m.prior_fit.gaussian_kl_nats, 1) : '—',
			m.prior_fit ? p_value(m.prior_fit.mmd) : '—',
		];
	});
	const budget = [...new Set(Object.values(r.runs).map((m) => m.budget_minutes))].join(', ');
	return [
		table(
			[
				'run',
				'recipe',
				'steps (epochs)',
				`held-out ${r.held_out_contents.join(' + ')}: rad / joint (× floor)`,
				"seen contents' test clips",
				'worst perturbation × unperturbed',
				'Gaussian KL (nats)',
				'MMD p',
			],
			rows,
		),
		'',
		`ASAE-Δ trained with each recipe on the selection fold \`${r.fold}\` (${r.held_out_contents.join(', ')} held out: none of the evaluation's test folds) for ${budget} minutes of one thread each (CPU time), measured on that fold's clips; the prior columns test 2,000 seen-content test codes against N(0, I) (MMD, 1,000 permutations).`,
		'',
		`<sub>Rendered by \`npm run docs\` from \`${RECIPES_REPORT}\` (\`python -m training compare-recipes\`); do not edit.</sub>`,
	].join('\n');
}

/** The generalisation issue's goals: the report of the models in the tree beside the baseline's. */
function eval_goals(ctx) {
	const now = report(ctx);
	const before = ctx.json(EVAL_SHIPPED, 'python -m training eval --out ' + EVAL_SHIPPED);
	const shipped = Object.keys(now.models).filter((id) => now.models[id].shipped);
	const adversarial = shipped.filter((id) => ADVERSARIAL.includes(now.models[id].kind));
	const folds = (r, id) => {
		const rows = Object.values(r.generalisation?.folds ?? {}).filter((f) => f.model === id);
		if (!rows.length) return null;
		return { value: rows.reduce((a, f) => a + f.held_out.ratio_to_mean_pose.value, 0) / rows.length, n: rows.length };
	};
	const worstPerturbation = (r, id) => {
		const t = r.tables.perturbation;
		return t?.models[id] ? Math.max(...t.perturbations.map((n) => t.models[id][n].ratio_to_unperturbed.value)) : null;
	};
	const yes = (ok) => (ok === null ? '—' : ok ? 'met' : '**not met**');
	const rows = [];
	for (const id of ['asae-delta', 'dasae-d8-delta'].filter((i) => now.models[i])) {
		const a = folds(before, id);
		const b = folds(now, id);
		rows.push([
			`leave-family-out, ${id}: held-out families ≤ 0.6 × floor (mean over 3 folds)`,
			a ? `${fixed(a.value, 2)} × (${a.n} of 3 folds)` : 'not measured',
			b ? `${fixed(b.value, 2)} × (${b.n} of 3 folds)` : 'not measured',
			yes(b ? b.n === 3 && b.value <= 0.6 : null),
		]);
	}
	for (const id of shipped) {
		const a = worstPerturbation(before, id);
		const b = worstPerturbation(now, id);
		rows.push([
			`perturbed clips, ${id}: every perturbation ≤ 1.5 × unperturbed`,
			a === null ? 'not measured' : `worst ${fixed(a, 2)} ×`,
			b === null ? 'not measured' : `worst ${fixed(b, 2)} ×`,
			yes(b === null ? null : b <= 1.5),
		]);
	}
	for (const id of shipped) {
		const a = before.tables.reconstruction.models[id]?.rad_per_joint;
		const b = now.tables.reconstruction.models[id]?.rad_per_joint;
		rows.push([
			`in-distribution, ${id}: test error ≤ 1.15 × today's`,
			a ? fixed(a.value, 4) : '—',
			b ? `${fixed(b.value, 4)} (${fixed(b.value / a.value, 2)} ×)` : '—',
			yes(a && b ? b.value <= 1.15 * a.value : null),
		]);
	}
	for (const id of adversarial) {
		const pa = before.tables.prior_fit.models[id];
		const pb = now.tables.prior_fit.models[id];
		rows.push([
			`prior, ${id}: MMD test p ≥ 0.01; Gaussian KL ≤ 2 nats`,
			`p = ${fixed(pa.mmd.p_value, 3)}, KL ${fixed(pa.gaussian_kl_nats, 1)}`,
			`p = ${fixed(pb.mmd.p_value, 3)}, KL ${fixed(pb.gaussian_kl_nats, 1)}`,
			yes(pb.mmd.p_value >= 0.01 && pb.gaussian_kl_nats <= 2),
		]);
		const beats = (r) =>
			['sae', 'svae']
				.filter((base) => r.tables.parzen.models[base])
				.every(
					(base) =>
						holds(
							difference(r.tables.parzen.models[id].log_likelihood, r.tables.parzen.models[base].log_likelihood),
						) === 'higher' &&
						holds(difference(r.tables.distances.models[id].g2t, r.tables.distances.models[base].g2t)) === 'lower' &&
						holds(difference(r.tables.distances.models[id].t2g, r.tables.distances.models[base].t2g)) === 'lower',
				);
		rows.push([
			`prior samples, ${id}: beat SAE and SVAE on Parzen, G2T and T2G`,
			beats(before) ? 'all' : 'not all',
			beats(now) ? 'all' : 'not all',
			yes(beats(now)),
		]);
	}
	const dasae = shipped.find((id) => now.models[id].kind === 'dasae');
	if (dasae) {
		const cell = (r) => {
			const m = r.tables.style.models[dasae];
			return m ? `style ${pct(m.restyle_accuracy)}, content ${m.content_kept ? pct(m.content_kept) : '—'}` : '—';
		};
		const m = now.tables.style.models[dasae];
		rows.push([
			`transfer, ${dasae}: target style ≥ 90 %, source content kept ≥ 80 %`,
			cell(before),
			cell(now),
			yes(m?.content_kept ? m.restyle_accuracy.value >= 0.9 && m.content_kept.value >= 0.8 : null),
		]);
	}
	// Not a goal of the issue, but what a style-conditioned model is for: kept beside the goals.
	for (const id of shipped.filter((i) => i !== dasae && now.tables.style.models[i] && before.tables.style.models[i])) {
		const cell = (r) => `style ${pct(r.tables.style.models[id].restyle_accuracy)}`;
		rows.push([`restyle, ${id} (no goal): target style recognised`, cell(before), cell(now), '—']);
	}
	return [
		table(
			[
				'goal',
				`thesis-recipe models shipped before (\`${before.commit.slice(0, 7)}\`, ${EVAL_SHIPPED})`,
				`shipped models (\`${now.commit.slice(0, 7)}\`)`,
				'met?',
			],
			rows,
		),
		'',
		"Each model's recipe is in the manifest and in the evaluation report (`models.<id>.recipe`).",
		'',
		`<sub>Rendered by \`npm run docs\` from \`${EVAL_REPORT}\` and \`${EVAL_SHIPPED}\`; do not edit.</sub>`,
	].join('\n');
}

/** The findings the thesis makes, each decided by `holds` on the intervals of this report. */
function eval_verdicts(ctx) {
	const r = report(ctx);
	const t = r.tables;
	const kind = (id) => r.models[id]?.kind;
	const lines = [];

	// 1. Adversarial models against SAE and SVAE (tables 8.1, 8.2).
	const plain = ['sae', 'svae'].filter((id) => t.parzen.models[id]);
	const adversarial = Object.keys(t.parzen.models).filter((id) => ADVERSARIAL.includes(kind(id)));
	const rows = [];
	let held = 0;
	let total = 0;
	for (const id of adversarial) {
		const p = t.parzen.models;
		const d = t.distances.models;
		const cells = plain.flatMap((base) => [
			mark(difference(p[id].log_likelihood, p[base].log_likelihood), 'higher'),
			mark(difference(d[id].g2t, d[base].g2t), 'lower'),
			mark(difference(d[id].t2g, d[base].t2g), 'lower'),
		]);
		total += cells.length;
		held += cells.filter((c) => c === '**holds**').length;
		rows.push([id, ...cells]);
	}
	const head = ['adversarial model', ...plain.flatMap((b) => [`Parzen > ${b}`, `G2T < ${b}`, `T2G < ${b}`])];
	lines.push(
		`**Adversarial models against ${plain.join(' and ')}** (the thesis: they beat SAE and SVAE): holds in ${held} of ${total} comparisons.`,
		'',
		table(head, rows),
		'',
	);

	// 2. The Δ loss and the Δ criteria.
	const pairs = Object.keys(t.distances.models).filter((id) => t.distances.models[`${id}-delta`]);
	for (const id of pairs) {
		const a = t.distances.models[`${id}-delta`];
		const b = t.distances.models[id];
		lines.push(
			`- **Δ loss, ${id}-delta vs ${id}**: G2T-Δ ${mark(difference(a.g2t_delta, b.g2t_delta), 'lower')}, T2G-Δ ${mark(difference(a.t2g_delta, b.t2g_delta), 'lower')} (the thesis: the Δ versions are lower).`,
		);
	}
	if (!pairs.length)
		lines.push(
			"- **Δ loss**: no model is here both with and without the Δ loss, so the thesis's Δ finding is not tested.",
		);

	// 3. Forecasting beyond 500 ms.
	const fc = t.forecast.models;
	const beyond = t.forecast.horizons_ms.map((ms, k) => [ms, k]).filter(([ms]) => ms > 500);
	const vsZero = (id) =>
		beyond
			.map(
				([ms, k]) =>
					`${ms} ms ${{ lower: 'better', higher: 'worse', 'no difference': 'no difference' }[holds(fc[id].minus_zero_velocity[k])]}`,
			)
			.join(', ');
	for (const id of Object.keys(fc).filter((id) => id !== 'zero-velocity'))
		lines.push(`- **Forecasting, ${id} against zero-velocity** beyond 500 ms: ${vsZero(id)}.`);
	if (fc.lstm3lr) {
		for (const id of Object.keys(fc).filter((id) => kind(id) === 'asae')) {
			lines.push(
				`- **${id} vs LSTM3LR** beyond 500 ms (the thesis: ASAE better): ${beyond.map(([ms, k]) => `${ms} ms ${mark(difference(fc[id].mse[k], fc.lstm3lr.mse[k]), 'lower')}`).join(', ')}.`,
			);
		}
	} else lines.push("- LSTM3LR is not trained, so the thesis's ASAE-vs-LSTM3LR finding is not tested here.");

	// 4. Style transfer: who transfers best, and is the content kept?
	const style = Object.entries(t.style.models).sort(
		(a, b) => b[1].restyle_accuracy.value - a[1].restyle_accuracy.value,
	);
	if (style.length > 1) {
		const [best, second] = style;
		const v = holds(difference(best[1].restyle_accuracy, second[1].restyle_accuracy));
		lines.push(
			`- **Style transfer**: ${best[0]} is recognised as the target style most often (${pct(best[1].restyle_accuracy)})` +
				(v === 'higher' ? `, ahead of ${second[0]} at 95 %.` : `; not separable from ${second[0]} at 95 %.`),
		);
	}
	if (t.style.real_content) {
		const against = { lower: 'below real windows', 'no difference': 'as real windows', higher: 'above real windows' };
		const kept = style.map(
			([id, m]) => `${id} ${pct(m.content_kept)} (${against[holds(difference(m.content_kept, t.style.real_content))]})`,
		);
		lines.push(
			`- **Content kept** after restyling (the content classifier on real test windows: ${pct(t.style.real_content)}): ${kept.join('; ')}.`,
		);
	}
	const rejected = Object.entries(t.prior_fit.models)
		.filter(([, m]) => m.mmd.p_value < 0.01)
		.map(([id]) => id);
	lines.push(
		`- **Prior fit**: the MMD test separates encoded test codes from prior samples (p < 0.01) for ${rejected.length ? rejected.join(', ') : 'no model'}.`,
	);
	return [...lines, '', source()].join('\n');
}

/** The README's model rows: the shipped models' headline numbers from the same report. */
function eval_headline(ctx) {
	const r = report(ctx);
	const t = r.tables;
	const rows = Object.keys(t.reconstruction.models)
		.filter((id) => r.models[id].shipped)
		.map((id) => [
			id,
			est(t.reconstruction.models[id].ratio_to_mean_pose, 2),
			est(t.parzen.models[id].log_likelihood, 0),
			est(t.distances.models[id].g2t, 2),
			t.style.models[id] ? pct(t.style.models[id].restyle_accuracy) : '—',
			t.style.models[id]?.content_kept ? pct(t.style.models[id].content_kept) : '—',
		]);
	return [
		table(
			[
				'shipped model',
				'test reconstruction × mean-pose floor',
				'Parzen (nats)',
				'G2T',
				'restyled: target style',
				'restyled: content kept',
			],
			rows,
		),
		'',
		`Test split, 95 % intervals; the full evaluation with the baselines is in [docs/results.md](docs/results.md#evaluation-thesis-chapter-8). <sub>Rendered from \`${EVAL_REPORT}\`.</sub>`,
	].join('\n');
}

export const EVAL_BLOCKS = {
	'eval-run': eval_run,
	'eval-reconstruction': eval_reconstruction,
	'eval-generalisation': eval_generalisation,
	'eval-parzen': eval_parzen,
	'eval-distances': eval_distances,
	'eval-forecast': eval_forecast,
	'eval-style': eval_style,
	'eval-prior': eval_prior,
	'eval-perturbation': eval_perturbation,
	'eval-goals': eval_goals,
	recipes,
	'eval-verdicts': eval_verdicts,
	'eval-headline': eval_headline,
};
