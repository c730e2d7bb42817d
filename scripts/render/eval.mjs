/**
 * Render blocks of the evaluation section of docs/results.md (thesis chapter 8) and the
 * README's model rows, from the report `python -m training eval` writes. Registered in
 * scripts/render_docs.mjs.
 *
 * The tables follow the thesis's layout with its numbers beside ours, labelled as other data
 * (Emilya, min-max-scaled poses: the scales differ, the rankings are what compares). Every
 * table names its space: cm per joint with the body in place (the one verdicts are decided
 * in) or the thesis's z-scores. Every verdict comes from the 95 % intervals (by clip) by the
 * rule `holds`, never typed.
 */

import { int, list, table } from './format.mjs';

/** The evaluation of the models in the tree: docs/results.md's evaluation section and the README's rows. */
export const EVAL_REPORT = 'docs/results/eval.json';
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
const est = (e, digits) => (e ? `${fixed(e.value, digits)} [${fixed(e.low, digits)}, ${fixed(e.high, digits)}]` : '—');
const pct = (e) =>
	e ? `${(100 * e.value).toFixed(1)} % [${(100 * e.low).toFixed(1)}, ${(100 * e.high).toFixed(1)}]` : '—';
const share = (x) => `${(100 * x).toFixed(1)} %`;
const source = () =>
	`<sub>Rendered by \`npm run docs\` from \`${EVAL_REPORT}\`; do not edit. Thesis columns: its tables 8.1–8.4, on other data (Emilya).</sub>`;
/** A verdict cell: does the finding hold at 95 %? `better` is the direction that supports it. */
const mark = (d, better) =>
	holds(d) === better ? '**holds**' : holds(d) === 'no difference' ? 'no difference' : '**reversed**';
/** An interval against a fixed value (1 for a ratio to the floor): below, above or neither at 95 %. */
const against = (e, x) => (e.high < x ? 'below' : e.low > x ? 'above' : 'not separable from');
const ADVERSARIAL = ['asae', 'casae', 'asfsae', 'dasae'];
const SPACE_CM = 'cm per joint, the body in place';
const JUDGE_NAMES = {
	a: 'judge pair a (the shipped style classifier, LSTM 100-100, and its content twin)',
	b: 'judge pair b (seed 1, LSTM 64-64)',
};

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
	const missing = r.missing_judges.length ? ` Judges not promoted: ${r.missing_judges.join(', ')}.` : '';
	return [
		`Evaluated at commit \`${r.commit.slice(0, 7)}\` on split \`${r.split_hash.slice(0, 12)}\`${r.quick ? ' (quick run: not real numbers)' : ''}: ` +
			`${w.test} test windows of ${w.frames} frames every ${w.test_stride} frames (${w.clips_shorter_than_a_window.test} test clips shorter than a window left out), ` +
			`${w.validation} validation windows (the distances' reference row and Parzen's bandwidth), ${w.train} training windows (memorisation check, SAE's code Gaussian, DASAE's style codes). ` +
			`${r.sizes.generated} generated windows per model (${r.sizes.distance_windows} of them for the distances, as many as the reference row).`,
		'',
		`**Spaces.** Every verdict is decided in ${SPACE_CM}: forward kinematics of each frame with the root trajectory zeroed and the root height taken from the true frame, so a model's error is what a viewer sees of the body whichever pose numbers it came from; the root's height, planar velocity and heading rate are rows of their own. ` +
			"The thesis's z-scored measures stand beside them, with one normaliser for every model: the training split's spread, each rotation channel's floored at 5° (the knee twists move by ~0.04° in the training data, so without the floor they dominate every z-scored number). " +
			"Intervals are 95 % and by clip: a block bootstrap over the clips the windows are cut from, since a clip's overlapping windows are not independent draws.",
		'',
		table(['model', 'kind', 'epochs', 'steps', 'minutes trained (of budget)', 'rows measured at'], rows),
		'',
		"Every model had a budget of 30 minutes on one thread (15 for the fold runs). The baselines' minutes are CPU time of the training process, so a busy machine did not shorten them; " +
			"the shipped models were trained before budgets counted CPU time, so theirs are wall-clock minutes on a shared machine: at most the baselines' compute (their checkpoints did not record steps: —). " +
			`Not trained in this report: ${r.not_trained.length ? r.not_trained.join(', ') : 'none'}.${missing}` +
			' Rows measured at another commit were carried from the previous report: run folders are not committed, and those checkpoints are not in this tree.',
		'',
		source(),
	].join('\n');
}

function eval_reconstruction(ctx) {
	const t = report(ctx).tables.reconstruction;
	const rows = [
		['training-mean pose (floor)', est(t.mean_pose_cm, 2), '1.00', '—', '—', '—', est(t.mean_pose_z_mse, 3)],
	];
	for (const [id, m] of Object.entries(t.models))
		rows.push([
			id,
			est(m.cm_per_joint, 2),
			est(m.ratio_to_mean_pose, 3),
			est(m.root.height_cm, 2),
			est(m.root.planar_velocity_cm_s, 1),
			est(m.root.heading_rate_deg_s, 1),
			est(m.z_mse, 3),
		]);
	return [
		table(
			[
				'model',
				`test error, ${SPACE_CM} [95 %]`,
				'× mean-pose floor',
				'root height (cm)',
				'root planar velocity (cm/s)',
				'heading rate (°/s)',
				'z-scored MSE (secondary)',
			],
			rows,
		),
		'',
		"Each test window encoded and decoded (algorithms 3 and 6; CASAE and ASFSAE with the window's own style, DASAE with its own style code). The root columns are mean absolute differences over frames.",
		'',
		source(),
	].join('\n');
}

function eval_generalisation(ctx) {
	const r = report(ctx);
	const folds = Object.values(r.generalisation?.folds ?? {});
	if (!folds.length)
		return [
			'No leave-family-out fold has been measured in this report (`python -m training train-folds`, then `eval --folds`).',
			'',
			source(),
		].join('\n');
	const cell = (g) => `${fixed(g.cm_per_joint.value, 2)} (${fixed(g.ratio_to_mean_pose.value, 2)} ×)`;
	const rows = folds.map((f) => [
		f.fold.replace(/^fold-[a-c]-/, ''),
		f.model,
		cell(f.held_out),
		cell(f.held_out_main_test),
		f.shipped_on_held_out_main_test ? cell(f.shipped_on_held_out_main_test) : '—',
		cell(f.seen_contents_test),
	]);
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
		`Reconstruction error on test-stride windows, ${SPACE_CM} (× that model's training-mean pose). Each fold model is trained on the other contents, its reference rotations and normalisation refit without the family (\`python -m training train-folds\`); the shipped model has seen the family's other clips, so the gap between the two middle columns is what not having seen a content costs.`,
		'',
		source(),
	].join('\n');
}

const FOLDERS = {
	'cmu-on-cc-rig': 'CMU on Character Creator',
	reactidle: 'ReActIdle (Blender)',
	'cmu-dance-on-daz-rig': 'dances on Daz',
};

/** Other performers' validation and test parts: reconstruction beside the floor, per rig folder, and the readout. */
function eval_performers(ctx) {
	const r = report(ctx);
	const t = r.tables.performers;
	if (!t.archive) return ['The other-performers archive was not given to this run.', '', source()].join('\n');
	const out = [];
	for (const part of Object.keys(t.parts)) {
		const models = Object.entries(t.models);
		if (!models.length) continue;
		const first = models[0][1][part];
		const cell = (g) => (g.windows ? `${fixed(g.error_cm.value, 2)} (${fixed(g.ratio_to_mean_pose.value, 2)} ×)` : '—');
		const floor = (g) => (g.windows ? `${fixed(g.mean_pose_cm.value, 2)} (${g.clips} clips)` : '—');
		const groups = (row) => [row.overall, ...Object.keys(FOLDERS).map((f) => row.folders[f]), row.walks];
		const rows = [['training-mean pose (floor)', ...groups(first).map(floor), '—']];
		for (const [id, m] of models) {
			const f = m[part].familiarity.overall;
			rows.push([
				id,
				...groups(m[part]).map(cell),
				`${f.counts.typical} / ${f.counts.unusual} / ${f.counts['far-outside']} of ${f.clips}`,
			]);
		}
		const left = t.parts[part].left_out;
		out.push(
			`**${part} part**: ${t.parts[part].clips.length} clips, ${t.parts[part].windows} windows${left.length ? `; left out: ${left.map((l) => `${l.name.split('/').slice(-2).join('/')} (${l.reason})`).join(', ')}` : ''}.`,
			'',
			table(
				[
					'model',
					`all clips: ${SPACE_CM} (× floor)`,
					...Object.values(FOLDERS),
					'walks (CMU subjects 2 and 7)',
					'familiarity readout: typical / unusual / far outside',
				],
				rows,
			),
			'',
		);
	}
	const test = r.tables.reconstruction;
	const split = Object.entries(test.models)
		.filter(([id]) => t.models[id])
		.map(([id, m]) => `${id} ${fixed(m.cm_per_joint.value, 2)} (${fixed(m.ratio_to_mean_pose.value, 2)} ×)`);
	out.push(
		`Clips of people the training data never saw, on three real rigs (\`other-performers.tar.xz\`, split by person: \`training/data/performers.py\`), reach each model through the retargeter exactly as a user's clip does (\`training/eval/performers.py\`); the Character Creator clips' first frame is dropped (the archive's README calls it a T-pose). They carry no style label, so the conditional models read them with style 0, the readout's default. The same measure on the training data's own test split: ${split.join(', ')}; floor ${fixed(test.mean_pose_cm.value, 2)}. The validation part is for choosing recipes and epochs, the test part for reporting only.`,
		'',
		source(),
	);
	return out.join('\n');
}

const SCREEN = 'docs/results/transfer-screen.json';

/** What the content-code probes say across the screened runs, by rule (≥ 90 % in every run: the style is still there). */
function held(d) {
	const probes = Object.values(d.runs)
		.map((r) => r.codes?.content_code?.style?.value)
		.filter((v) => v !== undefined);
	if (!probes.length) return '';
	const low = Math.min(...probes);
	return low >= 0.9
		? `In every run the probe still reads the style from the content code (at least ${share(low)} of windows): no weight screened here removes it.`
		: `The probe reads the style from the content code in ${share(low)} of windows at the least.`;
}

/** A screened run's transfer losses and weights: D_s (loss_weights[2]), cycle consistency, D_k, the loss classifiers. */
function screened_losses(r) {
	const parts = [`D_s ${r.loss_weights[2]}`];
	if (r.cycle_weight) parts.push(`cycle ${r.cycle_weight}`);
	if (r.content_adversary_weight) parts.push(`D_k ${r.content_adversary_weight}`);
	if (r.transfer_content_weight) parts.push(`content classifier ${r.transfer_content_weight}`);
	if (r.transfer_style_weight) parts.push(`style classifier ${r.transfer_style_weight}`);
	return parts.join(' + ');
}

/** Each screened run against the thesis's weights (D_s 5e-4, nothing added), under judges a, in points. */
function transfer_versus(d) {
	const thesis = ([, r]) =>
		r.loss_weights[2] === 0.0005 &&
		!r.cycle_weight &&
		!r.content_adversary_weight &&
		!r.transfer_content_weight &&
		!r.transfer_style_weight;
	const points = (x, y) => {
		const v = 100 * (x.value - y.value);
		return `${v >= 0 ? '+' : '−'}${Math.abs(v).toFixed(1)} points`;
	};
	// Each run against the thesis-weights run of its own style-code size (runs screened before the
	// size was recorded are d8's)
	const size = (r) => r.style_code_dim ?? 8;
	const versus = (b, runs) =>
		runs.map(
			([id, r]) =>
				`${id}: content kept ${points(r.transfer.a.content_accuracy, b.transfer.a.content_accuracy)}, target style ${points(r.transfer.a.style_accuracy, b.transfer.a.style_accuracy)}`,
		);
	// Runs trained from fresh weights against the thesis-weights run of their style-code size;
	// fine-tunes (a warm start) against the fine-tune of the same weights without the classifier losses
	const fresh = Object.entries(d.runs).filter(([, r]) => !r.warm_start);
	const parts = fresh.filter(thesis).map(([baseId, b]) => {
		const lines = versus(
			b,
			fresh.filter((e) => !thesis(e) && size(e[1]) === size(b)),
		);
		return lines.length
			? ` Against ${baseId} (the thesis's weights, style code d${size(b)}), judges a: ${lines.join('; ')}.`
			: '';
	});
	const plain = (r) => !r.transfer_content_weight && !r.transfer_style_weight;
	for (const [baseId, b] of Object.entries(d.runs).filter(([, r]) => r.warm_start && plain(r))) {
		const lines = versus(
			b,
			Object.entries(d.runs).filter(([, r]) => r.warm_start === b.warm_start && !plain(r)),
		);
		if (lines.length)
			parts.push(
				` Against ${baseId} (fine-tuned from ${b.warm_start} for as long, without the classifier losses), judges a: ${lines.join('; ')}.`,
			);
	}
	return parts.join('');
}

/** Transfer losses screened on the validation split at an equal budget. */
function transfer_screen(ctx) {
	const d = ctx.json(SCREEN, 'python -m training screen-transfer');
	const probe = (row, part, label) => (row.codes?.[part]?.[label] ? pct(row.codes[part][label]) : '—');
	const rows = Object.entries(d.runs).map(([id, r]) => [
		id,
		screened_losses(r),
		`${fixed(r.minutes, 1)} min, ${r.epochs} epochs`,
		est(r.reconstruction_cm, 2),
		...d.judges.flatMap((pair) => [pct(r.transfer[pair].style_accuracy), pct(r.transfer[pair].content_accuracy)]),
		`${pct(r.transfer.residual.a.style_accuracy)} / ${pct(r.transfer.residual.a.content_accuracy)}`,
		probe(r, 'content_code', 'style'),
		probe(r, 'style_code', 'content'),
	]);
	return [
		`${d.quick ? '**A --quick smoke run, not a result.** ' : ''}${d.windows} validation windows (the test split is not looked at), each run trained for the same CPU-minutes.`,
		'',
		table(
			[
				'run',
				'losses beyond reconstruction, D_a, MMD and D_c',
				'trained',
				`validation reconstruction, ${SPACE_CM} [95 %]`,
				...d.judges.flatMap((pair) => [`judges ${pair}: target style`, `judges ${pair}: content kept`]),
				'residual, judges a: style / content',
				'content code → style (probe)',
				'style code → content (probe)',
			],
			rows,
		),
		'',
		`\`python -m training screen-transfer\` (\`training/eval/screen.py\`, at commit \`${String(d.commit).slice(0, 7)}\`): the evaluation's transfer protocol and code probes on the validation split. The adversary D_s (§7.1.3) reads the style from the content code and its gradient is reversed into the encoder; a larger weight asks the content code to hold less of the style. Cycle consistency (not in the thesis) decodes each window's content code with another window's style code, re-encodes the transfer and asks for both codes back; D_k (not in the thesis) reads the content from the style code, its gradient reversed into the encoder, so the style code cannot carry what was done. ${held(d)}${transfer_versus(d)}`,
		'',
		`<sub>Rendered by \`npm run docs\` from \`${SCREEN}\`; do not edit.</sub>`,
	].join('\n');
}

const PEOPLE = 'docs/results/people-screen.json';

/** The calibration the screen names `mean-s` / `outside-k`, in words. */
function calibration_name(name) {
	const [kind, n] = name.split('-');
	return kind === 'mean'
		? `clip's mean rotations × ${n}`
		: `the part of the clip's mean rotations outside the training clips' top ${n} components`;
}

/** Each screened run against the baseline run of its budget (the one that trains on the training data alone, one code per window), in relative change. */
function people_versus(d, folders) {
	const [baseId, base] =
		Object.entries(d.models).find(
			([id, r]) => !id.includes('(shipped)') && !r.recipe.unlabelled_fraction && !id.includes('segments'),
		) ?? [];
	if (!base) return '';
	const change = (a, b) => {
		const r = a.value / b.value - 1;
		return `${r >= 0 ? '+' : '−'}${Math.abs(100 * r).toFixed(0)} %`;
	};
	const lines = Object.entries(d.models)
		.filter(
			([id, r]) => id !== baseId && !id.includes('(shipped)') && r.minutes && Math.abs(r.minutes - base.minutes) < 0.5,
		)
		.map(
			([id, r]) =>
				`${id}: other performers ${change(r.performers.overall.error_cm, base.performers.overall.error_cm)} (${folders
					.map((f) => `${f} ${change(r.performers.folders[f].error_cm, base.performers.folders[f].error_cm)}`)
					.join(
						', ',
					)}; walks ${change(r.performers.walks.error_cm, base.performers.walks.error_cm)}), the training data's validation split ${change(r.training_val_cm, base.training_val_cm)}`,
		);
	return lines.length ? `Against ${baseId}, trained as long: ${lines.join('; ')}.` : '';
}

/** Remedies for other people screened on the other-performers validation part: runs at an equal budget and per-clip calibration. */
function people_screen(ctx) {
	const d = ctx.json(PEOPLE, 'python -m training screen-people');
	const folders = Object.keys(Object.values(d.models)[0].performers.folders);
	const cells = (row) => [
		est(row.training_val_cm, 2),
		est(row.performers.overall.error_cm, 2),
		...folders.map((f) => est(row.performers.folders[f].error_cm, 2)),
		est(row.performers.walks.error_cm, 2),
	];
	const heads = [
		"training data's validation split",
		'other performers: all',
		...folders.map((f) => `\`${f}/\``),
		'walks',
	];
	const runs = Object.entries(d.models).map(([id, r]) => [
		id,
		r.recipe.unlabelled_fraction ? `${share(r.recipe.unlabelled_fraction)} of each batch` : 'none',
		`${fixed(r.minutes, 1)} min, ${r.epochs} epochs`,
		...cells(r),
	]);
	const calibrated = Object.entries(d.models).flatMap(([id, r]) =>
		Object.entries(r.calibrated).map(([name, c]) => [`${id}, ${calibration_name(name)}`, ...cells(c)]),
	);
	const floor = Object.values(d.models)[0].performers.overall.mean_pose_cm;
	const versus = people_versus(d, folders);
	return [
		`${d.quick ? '**A --quick smoke run, not a result.** ' : ''}${d.clips} clips (${d.windows} windows) of the other-performers validation part; the training-mean pose's error on them ${fixed(floor.value, 2)} ${SPACE_CM}. Reconstruction error, ${SPACE_CM} [95 % by clip].`,
		'',
		table(['model', "other people's motion trained on (train-allowed part, unlabelled)", 'trained', ...heads], runs),
		'',
		...(versus ? [versus, ''] : []),
		'With per-clip calibration (offsets removed before encoding, restored after decoding):',
		'',
		table(['model, calibration', ...heads], calibrated),
		'',
		`\`python -m training screen-people\` (\`training/eval/screen.py\`, at commit \`${String(d.commit).slice(0, 7)}\`). A run's other people are the archive's train-allowed part, retargeted (\`prepare-performers\`) and mixed into every batch without labels, each folder an equal share; they take part in the reconstruction and prior losses only. A calibration's offsets are per joint and constant over the clip.`,
		'',
		`<sub>Rendered by \`npm run docs\` from \`${PEOPLE}\`; do not edit.</sub>`,
	].join('\n');
}

const DIAGNOSIS = 'docs/results/performer-diagnosis.json';

/** Why other people reconstruct badly: the decoder's reach with optimised codes, and the training poses' linear span. */
function eval_diagnosis(ctx) {
	const d = ctx.json(DIAGNOSIS, 'python -m training diagnose-performers');
	const sets = Object.keys(d.windows);
	const name = {
		test_split: "training data's test split",
		other_performers_validation: 'other performers (validation part)',
	};
	const reach = Object.entries(d.decoder_reach).map(([id, r]) => [
		id,
		...sets.flatMap((set) => [
			`${fixed(r[set].encoded_cm, 2)} → ${fixed(r[set].optimised_cm, 2)}`,
			`${fixed(r[set].code_norm_encoded, 1)} → ${fixed(r[set].code_norm_optimised, 1)}`,
		]),
	]);
	const components = Object.keys(d.pose_span[sets[0]]);
	const span = components.map((k) => [`${k} components`, ...sets.map((set) => fixed(d.pose_span[set][k], 2))]);
	return [
		`${d.quick ? '**A --quick smoke run, not a result.** ' : ''}Windows: ${sets.map((set) => `${d.windows[set]} of the ${name[set] ?? set}`).join(', ')} (seeded); the training-mean pose's error on them ${sets.map((set) => fixed(d.mean_pose_cm[set], 2)).join(' and ')} ${SPACE_CM}.`,
		'',
		table(
			[
				'model',
				...sets.flatMap((set) => [
					`${name[set] ?? set}: encoded → optimised code, ${SPACE_CM}`,
					'code norm, encoded → optimised',
				]),
			],
			reach,
		),
		'',
		table(['per-frame PCA of the training poses', ...sets.map((set) => `${name[set] ?? set}, ${SPACE_CM}`)], span),
		'',
		`\`training/eval/diagnosis.py\` (at commit \`${String(d.commit).slice(0, 7)}\`): each window's code optimised with the decoder frozen (Adam, ${d.sizes.steps} steps at ${d.sizes.learning_rate}, the decoder's own loss) from the encoder's code, conditional models with style 0 as the page reads an unlabelled clip; and each frame's joint rotations rebuilt from the first principal components of ${int(d.sizes.pca_frames)} training frames' rotations (exp-maps; the root's height and travel kept). A gap the optimised codes do not close is the decoder's; a gap the PCA shows is the training poses' own.`,
		'',
		`<sub>Rendered by \`npm run docs\` from \`${DIAGNOSIS}\`; do not edit.</sub>`,
	].join('\n');
}

/** Residual editing of a user's clip, measured: other performers' walks restyled, plain decode against residual edit. */
function eval_residual(ctx) {
	const t = report(ctx).tables.performers;
	if (!t.archive) return ['The other-performers archive was not given to this run.', '', source()].join('\n');
	const out = [];
	const unread = [];
	for (const part of Object.keys(t.parts)) {
		const models = Object.entries(t.models).filter(([, m]) => m[part].transfer);
		if (!models.length) continue;
		const pairs = Object.keys(models[0][1][part].transfer.plain);
		const identity = models[0][1][part].transfer.identity;
		if (pairs.every((pair) => identity[pair].content_accuracy.high < 0.5))
			unread.push(
				`${part}: ${pairs.map((pair) => `judges ${pair} ${pct(identity[pair].content_accuracy)}`).join(', ')}`,
			);
		const measures = (label, row) => [
			label,
			...pairs.flatMap((pair) => [pct(row[pair].style_accuracy), pct(row[pair].content_accuracy)]),
			fixed(row[pairs[0]].content_fid, 2),
			est(row[pairs[0]].geodesic_rad, 3),
		];
		const rows = [measures('the walks as they are (identity)', models[0][1][part].transfer.identity)];
		for (const [id, m] of models) {
			rows.push(measures(`${id}, plain decode`, m[part].transfer.plain));
			rows.push(measures(`${id}, residual: the clip ⊕ (transfer ⊖ reconstruction)`, m[part].transfer.residual));
		}
		out.push(
			`**${part} part**: ${models[0][1][part].transfer.windows} walk windows, each restyled to every style.`,
			'',
			table(
				[
					'windows',
					...pairs.flatMap((pair) => [`judges ${pair}: target style [95 %]`, `judges ${pair}: read as walk [95 %]`]),
					`content FID (judges ${pairs[0]})`,
					'geodesic distance to the input (rad / joint)',
				],
				rows,
			),
			'',
		);
	}
	out.push(
		...(unread.length
			? [
					`**The judges do not read these walks as walks** (the unchanged walks read as walk: ${unread.join('; ')}): trained on the training data's three actors, they do not recognise other people's walking, so here their style and content columns say more about the judges than about the edits. The geodesic distance to the input is the measure that holds: how far each edit moves the person's own motion.`,
					'',
				]
			: []),
		"What the page does to a user's clip (residual editing, [docs/explorer.md](explorer.md)), measured on the one content the other performers share with the training data, the walks of CMU subjects 2 and 7 (`training/eval/suite.py` performer_transfer): each window, encoded with style 0 as the page encodes an unlabelled clip, restyled to every style as the plain decode and as the residual edit, under the judge pairs of the transfer table. *Read as walk* is the content judge's verdict, the content kept; the identity row is the judges' own reading of the unchanged walks, the ceiling for content and the rate at which a style is found in them unasked. Geodesic distance is to the input walk.",
		'',
		source(),
	);
	return out.join('\n');
}

function eval_parzen(ctx) {
	const t = report(ctx).tables.parzen;
	if (!t)
		return [
			'Not run in this report: Parzen estimates are the costliest stage and a thesis table only (`python -m training eval --thesis-tables`).',
			'',
			source(),
		].join('\n');
	const rows = Object.entries(t.models).map(([id, m]) => [id, est(m.log_likelihood, 0), THESIS.parzen[id] ?? '—']);
	return [
		table(
			[
				'model',
				`Parzen log-likelihood of ${t.test_windows} test windows (nats, z-scored, mean over seeds [95 %])`,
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
	const four = (m) => [
		est(m.g2t_cm, 2),
		est(m.t2g_cm, 2),
		est(m.g2t_delta_cm, 3),
		est(m.t2g_delta_cm, 3),
		`${fixed(m.g2t_z.value, 2)} / ${fixed(m.t2g_z.value, 2)}`,
	];
	const rows = [['validation windows (real motion)', ...four(t.validation_vs_test), '—', '—']];
	for (const [id, m] of Object.entries(t.models)) {
		const thesis = THESIS.distances[id];
		rows.push([id, ...four(m), fixed(m.memorisation_ratio, 2), thesis ? thesis.join(' / ') : '—']);
	}
	return [
		table(
			[
				'generated from',
				'G2T (cm)',
				'T2G (cm)',
				'G2T-Δ (cm)',
				'T2G-Δ (cm)',
				'G2T / T2G, z-scored',
				'memorisation ratio',
				'thesis table 8.2 (G2T / T2G / G2T-Δ / T2G-Δ)',
			],
			rows,
		),
		'',
		`${t.windows} windows in every row, real or generated, against the test windows. In cm: the RMS joint distance (the body in place) of each window to the nearest window of the other set, per frame; Δ: the same of frame-to-frame differences (cm per frame). z-scored: the thesis's squared distance per frame. *Memorisation ratio*: a generated window's distance to its nearest training window over a test window's (${fixed(t.test_to_train_cm.value, 2)} cm); well below 1 means samples copy training windows.`,
		'',
		source(),
	].join('\n');
}

function eval_forecast(ctx) {
	const t = report(ctx).tables.forecast;
	const rows = Object.entries(t.models).map(([id, m]) => [id, ...m.cm.map((e) => est(e, 2))]);
	const z = Object.entries(t.models).map(([id, m]) => [id, ...m.z_mse.map((e) => est(e, 3))]);
	const thesis = Object.entries(THESIS.forecast).map(([id, v]) => [
		`${id} (thesis, at ${THESIS.forecast_ms.join('/')} ms)`,
		...v.map(String),
	]);
	return [
		table(['model', ...t.horizons_ms.map((ms) => `${ms} ms: ${SPACE_CM}`)], rows),
		'',
		table(['model', ...t.horizons_ms.map((ms) => `${ms} ms: z-scored MSE`)], [...z, ...thesis]),
		'',
		`After a 0.5 s prefix, ${t.windows} test windows; the thesis's horizons fall between our frames at 30 fps. ERD and LSTM3LR are table 8.9's predictors scaled to the budget (LSTM3LR: LSTM 3 × 256; ERD: FC 256-256, LSTM 2 × 256, FC 256-256; table 8.9's LSTM 3 × 1000 would get ~50 batches in 30 minutes of one thread here).`,
		'',
		source(),
	].join('\n');
}

function eval_style(ctx) {
	const t = report(ctx).tables.style;
	const out = [];
	for (const pair of t.judges) {
		const real = t.real[pair];
		const rows = [["real source windows (the judges' own accuracy)", pct(real.style), pct(real.content), '—', '—']];
		const measures = (label, row) => [
			label,
			pct(row.style_accuracy),
			pct(row.content_accuracy),
			fixed(row.content_fid, 2),
			est(row.geodesic_rad, 3),
		];
		for (const [id, m] of Object.entries(t.models)) {
			const label =
				id === 'identity'
					? 'identity (output = input)'
					: id === 'replace'
						? 'replace (a real window of the target style)'
						: `${id}, restyled`;
			rows.push(measures(label, m[pair]));
			if (m.residual) rows.push(measures(`${id}, residual: the input ⊕ (transfer ⊖ reconstruction)`, m.residual[pair]));
		}
		if (THESIS.style && pair === 'a')
			rows.push(
				...Object.entries(THESIS.style)
					.filter(([id]) => id !== 'real')
					.map(([id, v]) => [`${id} (thesis table 8.4)`, `${(100 * v).toFixed(1)} %`, '—', '—', '—']),
			);
		out.push(
			`**${JUDGE_NAMES[pair] ?? `judge pair ${pair}`}**`,
			'',
			table(
				[
					'windows',
					'style accuracy: target style [95 %]',
					'content accuracy: source content [95 %]',
					'content FID',
					'geodesic distance to the input (rad / joint)',
				],
				rows,
			),
			'',
		);
	}
	out.push(
		`GenMoStyle's protocol (\`training/eval/transfer.py\`): ${t.source_windows} test windows, each restyled to every other style (chance: ${share(t.chance.style)} for style, ${share(t.chance.content)} for content). The judges are classifiers trained on the training split only and used in no model's loss; content FID is the Fréchet distance of the content judge's features to all real test windows'. *Identity* keeps the content and the source's style (its style accuracy is the judge's rate of calling another style the target); *replace* brings the target style and a random content: a transfer worth having sits between them, near replace on style and near identity on content. A *residual* transfer keeps the input and adds only what the model changed between its reconstruction and its transfer, per joint rotation (q ⊗ q_rec⁻¹ ⊗ q_transfer) and on the root's height, speed and turning (\`residual_edit\` in \`training/data/pose.py\`): what editing a user's own clip will do.`,
		'',
		source(),
	);
	return out.join('\n');
}

/** Why a transfer loses the content: what a linear probe reads from each part of the code. */
function eval_codes(ctx) {
	const t = report(ctx).tables.codes;
	const cell = (part, label) => (part ? pct(part[label]) : '—');
	const rows = Object.entries(t.models).map(([id, m]) => [
		id,
		cell(m.content_code, 'style'),
		cell(m.content_code, 'content'),
		cell(m.style_code, 'style'),
		cell(m.style_code, 'content'),
	]);
	return [
		table(
			['model', 'content code → style', 'content code → content', 'style code → style', 'style code → content'],
			rows,
		),
		'',
		`A multinomial logistic regression on standardised codes, fitted on the ${t.train_windows} training windows' codes and scored on the ${t.test_windows} test windows' (95 % intervals by clip); always naming the commonest label scores ${share(t.chance.style)} for style and ${share(t.chance.content)} for content. A content code that names the style carries it past the decoder's style input; a style code that names the content brings the style clip's content into a transfer.`,
		'',
		source(),
	].join('\n');
}

function eval_prior(ctx) {
	const r = report(ctx);
	const t = r.tables.prior_fit;
	const q = r.tables.quality;
	const s = r.tables.skating;
	const rows = Object.entries(t.models).map(([id, m]) => [
		id,
		m.prior === 'code_gaussian' ? 'Gaussian fitted to training codes' : 'N(0, I)',
		fixed(m.gaussian_kl_nats, 2),
		`${fixed(m.mmd.mmd2, 4)} (p = ${p_value(m.mmd)})`,
		`${fixed(m.covariance_eigenvalues[0], 3)}–${fixed(m.covariance_eigenvalues[1], 2)}`,
		fixed(q.models[id]?.fid?.a, 2),
		s.models[id]
			? `${share(s.models[id].generated.ratio)} (${fixed(s.models[id].generated.mean_speed_cm_s, 0)} cm/s)`
			: '—',
	]);
	return [
		table(
			[
				'model',
				'samples from',
				'Gaussian KL (nats)',
				'MMD² test vs prior samples',
				'code covariance eigenvalues',
				'FID of generated windows (judge a)',
				'generated windows: skating steps of contact steps (their mean speed)',
			],
			rows,
		),
		'',
		`Encoded test codes, one window per clip (${t.codes} per model: the test assumes independent samples), against as many prior samples; the MMD test uses a Gaussian kernel with the median-heuristic bandwidth and ${t.permutations} permutations. Real test windows skate in ${share(s.real.ratio)} of their contact steps by the same rule (next table).`,
		'',
		source(),
	].join('\n');
}

/** Foot skating (GMD's rule) of real, reconstructed and generated windows. */
function eval_skating(ctx) {
	const s = report(ctx).tables.skating;
	const cell = (p) => (p ? `${share(p.ratio)} (${fixed(p.mean_speed_cm_s, 0)} cm/s, ${p.windows} windows)` : '—');
	const contents = Object.keys(s.real_by_content);
	const rows = [['real test windows', cell(s.real), ...contents.map((c) => cell(s.real_by_content[c]))]];
	for (const [id, m] of Object.entries(s.models)) {
		rows.push([
			`${id}: reconstructions`,
			cell(m.reconstructed),
			...contents.map((c) => cell(m.reconstructed_by_content[c])),
		]);
		rows.push([`${id}: generated`, cell(m.generated), ...contents.map(() => '—')]);
	}
	const rule = s.rule;
	return [
		table(['windows', 'all', ...contents], rows),
		'',
		`A foot point (${rule.points.join(', ')}) is in contact on a frame-to-frame step when it is within ${rule.contact_height_cm} cm of its own lowest height in the window on both frames, and skates on that step when its horizontal speed exceeds ${rule.skate_speed_cm_s} cm/s (thresholds for ${rule.fps} fps in cm); each cell is the share of contact steps that skate and their mean speed, pooled over the windows. Ankles and toes both count: a rolling foot moves its ankle forward while its toe is planted, so real walks "skate" at heel strike and toe-off and standing contents near 0 — the real rows are the reference each model is read against, content by content. Restyled windows' skating is in the report (\`tables.style.models.<id>.skating\`).`,
		'',
		source(),
	].join('\n');
}

/** The generalisation benchmark (training/eval/perturb.py): perturbed test clips. */
function eval_perturbation(ctx) {
	const t = report(ctx).tables.perturbation;
	const names = t.perturbations;
	const rows = Object.entries(t.models).map(([id, m]) => {
		const worst = Math.max(...names.map((n) => m[n].ratio_to_unperturbed.value));
		return [
			id,
			fixed(m.unperturbed_cm_per_joint, 2),
			...names.map(
				(n) => `${fixed(m[n].ratio_to_unperturbed.value, 2)} × (${fixed(m[n].ratio_to_mean_pose.value, 2)} × floor)`,
			),
			worst <= PERTURBATION_GOAL ? 'yes' : `no (${fixed(worst, 2)} ×)`,
		];
	});
	const offsets = t.settings.calibration.map((o) => `${o.joint} ${o.degrees}°`).join(', ');
	return [
		table([`model`, `unperturbed, ${SPACE_CM}`, ...names, `every ratio ≤ ${PERTURBATION_GOAL} ×`], rows),
		'',
		`Test clips perturbed as another performer's or session's clips differ, each cell the reconstruction error (cm) over the same clips' unperturbed error (and over the perturbed clips' training-mean floor). Settings fixed in \`training/eval/perturb.py\`: calibration offsets q ⊗ δ of ${offsets} (fixed axes); root height and travel × 1.08 and × 0.92; clips replayed in 0.8 and 1.25 × their duration. Training augmentation stays inside offsets ≤ 15°, time scales 0.87–1.15, bone scales 0.95–1.05. ${t.settings.mirrored[0].toUpperCase()}${t.settings.mirrored.slice(1)}.`,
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
	// Reports of suite version 2 measured radians per joint; version 3 measures cm per joint.
	const first = Object.values(r.runs)[0]?.held_out ?? {};
	const [key, unit, digits] = 'cm_per_joint' in first ? ['cm_per_joint', 'cm', 2] : ['rad_per_joint', 'rad', 3];
	const ratio = (g) => `${fixed(g[key].value, digits)} (${fixed(g.ratio_to_mean_pose.value, 2)} ×)`;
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
				`held-out ${r.held_out_contents.join(' + ')}: ${unit} / joint (× floor)`,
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

/** The findings the thesis makes, and what a user meets, each decided by `holds` on this report's intervals in cm. */
function eval_verdicts(ctx) {
	const r = report(ctx);
	const t = r.tables;
	const kind = (id) => r.models[id]?.kind;
	const lines = [];

	// 1. Adversarial models against SAE and SVAE (tables 8.1, 8.2), in cm (and Parzen when it was run).
	const d = t.distances.models;
	const parzen = t.parzen?.models;
	const plain = ['sae', 'svae'].filter((id) => d[id]);
	const adversarial = Object.keys(d).filter((id) => ADVERSARIAL.includes(kind(id)));
	const rows = [];
	let held = 0;
	let total = 0;
	for (const id of adversarial) {
		const cells = plain.flatMap((base) => [
			...(parzen ? [mark(difference(parzen[id].log_likelihood, parzen[base].log_likelihood), 'higher')] : []),
			mark(difference(d[id].g2t_cm, d[base].g2t_cm), 'lower'),
			mark(difference(d[id].t2g_cm, d[base].t2g_cm), 'lower'),
		]);
		total += cells.length;
		held += cells.filter((c) => c === '**holds**').length;
		rows.push([id, ...cells]);
	}
	const head = [
		'adversarial model',
		...plain.flatMap((b) => [...(parzen ? [`Parzen > ${b}`] : []), `G2T < ${b}`, `T2G < ${b}`]),
	];
	lines.push(
		`**Adversarial models against ${plain.join(' and ')}** (the thesis: they beat SAE and SVAE; G2T and T2G in cm${parzen ? ', Parzen z-scored' : ''}): holds in ${held} of ${total} comparisons.`,
		'',
		table(head, rows),
		'',
	);

	// 2. Generated windows against real ones at the same set size.
	const ref = t.distances.validation_vs_test;
	const near = Object.entries(d).map(
		([id, m]) =>
			`${id} ${fixed(m.g2t_cm.value, 2)} (${{ higher: 'farther than real', lower: 'nearer than real', 'no difference': 'as real' }[holds(difference(m.g2t_cm, ref.g2t_cm))]})`,
	);
	lines.push(
		`- **Generated windows against real ones**: G2T, cm from a window to its nearest test window, is ${fixed(ref.g2t_cm.value, 2)} for real validation windows; ${near.join(', ')}.`,
	);

	// 3. The Δ loss and the Δ criteria.
	const pairs = Object.keys(d).filter((id) => d[`${id}-delta`]);
	// What else two runs of a Δ pair differ in (their training recipes), so a verdict is not read as the Δ loss's alone.
	const confounds = (x, y) => {
		const a = r.models[x]?.recipe ?? {},
			b = r.models[y]?.recipe ?? {};
		return Object.keys({ ...a, ...b }).filter(
			(k) => k !== 'warm_start' && JSON.stringify(a[k]) !== JSON.stringify(b[k]),
		);
	};
	for (const id of pairs) {
		const a = d[`${id}-delta`];
		const b = d[id];
		const other = confounds(`${id}-delta`, id);
		lines.push(
			`- **Δ loss, ${id}-delta vs ${id}**: G2T-Δ ${mark(difference(a.g2t_delta_cm, b.g2t_delta_cm), 'lower')}, T2G-Δ ${mark(difference(a.t2g_delta_cm, b.t2g_delta_cm), 'lower')} (the thesis: the Δ versions are lower)` +
				(other.length
					? `; the two runs also differ in ${other.map((k) => `\`${k}\``).join(', ')}, so this is the shipped recipe against the thesis's, not the Δ loss alone.`
					: '.'),
		);
	}
	if (!pairs.length)
		lines.push(
			"- **Δ loss**: no model is here both with and without the Δ loss, so the thesis's Δ finding is not tested.",
		);

	// 4. Forecasting beyond 500 ms.
	const fc = t.forecast.models;
	const beyond = t.forecast.horizons_ms.map((ms, k) => [ms, k]).filter(([ms]) => ms > 500);
	const vsZero = (id) =>
		beyond
			.map(
				([ms, k]) =>
					`${ms} ms ${{ lower: 'better', higher: 'worse', 'no difference': 'no difference' }[holds(fc[id].cm_minus_zero_velocity[k])]}`,
			)
			.join(', ');
	for (const id of Object.keys(fc).filter((id) => id !== 'zero-velocity'))
		lines.push(`- **Forecasting, ${id} against zero-velocity** beyond 500 ms (cm, paired by window): ${vsZero(id)}.`);
	if (fc.lstm3lr) {
		for (const id of Object.keys(fc).filter((id) => kind(id) === 'asae')) {
			lines.push(
				`- **${id} vs LSTM3LR** beyond 500 ms (the thesis: ASAE better): ${beyond.map(([ms, k]) => `${ms} ms ${mark(difference(fc[id].cm[k], fc.lstm3lr.cm[k]), 'lower')}`).join(', ')}.`,
			);
		}
	} else lines.push("- LSTM3LR is not trained, so the thesis's ASAE-vs-LSTM3LR finding is not tested here.");

	// 5. Style transfer under each judge pair.
	const models = Object.keys(t.style.models).filter((id) => id !== 'identity' && id !== 'replace');
	for (const pair of t.style.judges) {
		const by = models
			.map((id) => [id, t.style.models[id][pair]])
			.sort((a, b) => b[1].style_accuracy.value - a[1].style_accuracy.value);
		if (!by.length) continue;
		const identity = t.style.models.identity[pair];
		const [best, second] = by;
		const ahead = second
			? holds(difference(best[1].style_accuracy, second[1].style_accuracy)) === 'higher'
				? `, ahead of ${second[0]} at 95 %`
				: `; not separable from ${second[0]} at 95 %`
			: '';
		const kept = by.map(
			([id, m]) =>
				`${id} ${pct(m.content_accuracy)} (${{ lower: 'below identity', 'no difference': 'as identity', higher: 'above identity' }[holds(difference(m.content_accuracy, identity.content_accuracy))]})`,
		);
		lines.push(
			`- **Style transfer, judge pair ${pair}**: ${best[0]} reaches the target style most often (${pct(best[1].style_accuracy)}; replace ${pct(t.style.models.replace[pair].style_accuracy)})${ahead}. Content kept: ${kept.join('; ')}; identity ${pct(identity.content_accuracy)}.`,
		);
	}

	// 6. Why the content is lost: what each part of the code carries.
	for (const [id, m] of Object.entries(t.codes.models).filter(([, m]) => m.style_code)) {
		lines.push(
			`- **What ${id}'s codes carry** (linear probes): its style code names the content in ${pct(m.style_code.content)} of test windows (commonest content: ${share(t.codes.chance.content)}) and its content code the style in ${pct(m.content_code.style)} (commonest style: ${share(t.codes.chance.style)}).`,
		);
	}

	// 7. Prior fit.
	const rejected = Object.entries(t.prior_fit.models)
		.filter(([, m]) => m.mmd.p_value < 0.01)
		.map(([id]) => id);
	lines.push(
		`- **Prior fit**: the MMD test (one window per clip) separates encoded test codes from prior samples (p < 0.01) for ${rejected.length ? rejected.join(', ') : 'no model'}.`,
	);

	// 8. Foot skating against real motion.
	const real = t.skating.real.ratio;
	const skate = Object.entries(t.skating.models).map(
		([id, m]) => `${id} ${share(m.generated.ratio)} (${fixed(m.generated.ratio / real, 1)} ×)`,
	);
	lines.push(
		`- **Foot skating** (GMD's rule, ankles and toes): real test windows skate in ${share(real)} of contact steps; generated windows: ${skate.join(', ')}.`,
	);

	// 9. Other performers: does a model beat the mean pose on people it never saw?
	const perf = t.performers;
	if (perf.archive && perf.parts.test) {
		const beat = Object.entries(perf.models).map(([id, m]) => {
			const g = m.test.overall.ratio_to_mean_pose;
			const folders = Object.entries(m.test.folders)
				.filter(([, f]) => f.windows && f.ratio_to_mean_pose.high < 1)
				.map(([f]) => FOLDERS[f]);
			return `${id} ${fixed(g.value, 2)} × (${against(g, 1)} the floor${folders.length ? `; below it on ${folders.join(', ')}` : ''})`;
		});
		lines.push(
			`- **Other performers** (the archive's test part, through the retargeter): reconstruction error over the mean-pose floor: ${beat.join('; ')}.`,
		);
	}
	return [...lines, '', source()].join('\n');
}

/** The README's model rows: the shipped models' headline numbers from the same report. */
function eval_headline(ctx) {
	const r = report(ctx);
	const t = r.tables;
	const perf = t.performers.archive ? t.performers.models : {};
	const rows = Object.keys(t.reconstruction.models)
		.filter((id) => r.models[id].shipped)
		.map((id) => {
			const rec = t.reconstruction.models[id];
			const other = perf[id]?.test.overall;
			const style = t.style.models[id]?.a;
			return [
				id,
				`${est(rec.cm_per_joint, 2)} (${fixed(rec.ratio_to_mean_pose.value, 2)} ×)`,
				other ? `${fixed(other.error_cm.value, 2)} (${fixed(other.ratio_to_mean_pose.value, 2)} ×)` : '—',
				est(t.distances.models[id].g2t_cm, 2),
				style ? `${pct(style.style_accuracy)} / ${pct(style.content_accuracy)}` : '—',
			];
		});
	return [
		table(
			[
				'shipped model',
				'test split: reconstruction, cm per joint (× mean-pose floor)',
				'other performers (test part): the same',
				`G2T, cm (real windows: ${fixed(t.distances.validation_vs_test.g2t_cm.value, 2)})`,
				'restyled: target style / content kept',
			],
			rows,
		),
		'',
		`95 % intervals by clip; the body in place; transfer judged by classifiers trained on the training split only. The full evaluation with the baselines is in [docs/results.md](docs/results.md#evaluation-thesis-chapter-8). <sub>Rendered from \`${EVAL_REPORT}\`.</sub>`,
	].join('\n');
}

const JUDGE_DIAGNOSIS = 'docs/results/judge-diagnosis.json';

/** What the content judges call other people's walks, as they are and calibrated. */
function judge_diagnosis(ctx) {
	const d = ctx.json(JUDGE_DIAGNOSIS, 'python -m training diagnose-judges');
	const pairs = [
		...new Set(
			Object.values(d.parts).flatMap((r) => Object.values(r.calibrations).flatMap((c) => Object.keys(c.judges))),
		),
	];
	const rows = [];
	for (const [part, r] of Object.entries(d.parts)) {
		for (const [strength, c] of Object.entries(r.calibrations)) {
			rows.push([
				`${part} part (${r.clips.length} walk clips, ${c.windows} windows)`,
				Number(strength) === 0 ? 'as the clip is' : `mean rotations × ${strength} removed`,
				...pairs.map((pair) => {
					const j = c.judges[pair];
					if (!j) return '—';
					const read = Object.entries(j.read_as)
						.sort((a, b) => b[1] - a[1])
						.map(([label, n]) => `${label} ${n}`)
						.join(', ');
					return `${pct(j.walk_share)} (${read})`;
				}),
			]);
		}
	}
	return [
		table(
			[
				'windows',
				'the clip',
				...pairs.map((p) => `content judge ${p}: read as a walk content [95 %] (windows by label)`),
			],
			rows,
		),
		'',
		`\`python -m training diagnose-judges\` (\`training/eval/diagnosis.py\`, at commit \`${String(d.commit).slice(0, 7)}\`): the other-performers archive's walks (CMU subjects 2 and 7, retargeted as a user's clip is), windows of ${d.window} frames every ${d.stride}, read by the content judges of the transfer table (trained on the 3 actors of the training split). Removing a clip's mean rotations takes out the rig's calibration and the person's average posture (the people screen's per-clip calibration); what the judges then call the clip is what its motion says to them.`,
		'',
		`<sub>Rendered by \`npm run docs\` from \`${JUDGE_DIAGNOSIS}\`; do not edit.</sub>`,
	].join('\n');
}

// The style-transfer issue's goals for DASAE+ (test split, judge pair a), fixed numbers.
const TRANSFER_GOALS = { style: 0.9, content: 0.8 };

/** DASAE's strength control on the test split, and the style-transfer issue's goals, by rule. */
function eval_strength(ctx) {
	const t = report(ctx).tables.style;
	const out = [];
	const models = Object.entries(t.models).filter(([, m]) => m.strengths);
	if (!models.length) return ['No DASAE in this report has strength rows.', '', source()].join('\n');
	for (const pair of t.judges) {
		const strengths = Object.keys(models[0][1].strengths);
		const rows = models.map(([id, m]) => {
			const at = (k) => (k === '1' ? m[pair] : m.strengths[k][pair]);
			const cells = [...strengths, '1'].map(
				(k) => `${share(at(k).style_accuracy.value)} / ${share(at(k).content_accuracy.value)}`,
			);
			// Strength 0.5 lies between: style above 0's and below 1's, content not below 1's
			const key = (k) => strengths.find((s) => Number(s) === k);
			if (key(0) === undefined || key(0.5) === undefined) return [id, ...cells, '— (no strength 0 or 0.5 rows)'];
			const half = at(key(0.5)),
				none = at(key(0)),
				full = at('1');
			const between =
				holds(difference(half.style_accuracy, none.style_accuracy)) === 'higher' &&
				holds(difference(full.style_accuracy, half.style_accuracy)) === 'higher';
			const kept = holds(difference(half.content_accuracy, full.content_accuracy)) !== 'lower';
			return [
				id,
				...cells,
				between && kept ? '**holds**' : `not met (style between: ${between}, content ≥ strength 1's: ${kept})`,
			];
		});
		out.push(
			`**${JUDGE_NAMES[pair] ?? `judge pair ${pair}`}**: target style recognised / source content kept`,
			'',
			table(
				[
					'model',
					...strengths.map((k) => `strength ${Number(k).toFixed(2)}`),
					'strength 1 (the transfer above)',
					'goal: 0.5 lies between',
				],
				rows,
			),
			'',
		);
	}
	const goal = (id) => {
		const m = t.models[id]?.a;
		if (!m) return null;
		const [identity, replace] = [t.models.identity.a, t.models.replace.a];
		const value = (x) => (typeof x === 'number' ? x : x.value); // FID is a number, geodesic an estimate
		const closer = (key) =>
			Math.abs(value(m[key]) - value(identity[key])) < Math.abs(value(m[key]) - value(replace[key]));
		const checks = [
			[`target style ≥ ${share(TRANSFER_GOALS.style)}`, m.style_accuracy.value >= TRANSFER_GOALS.style],
			[`source content ≥ ${share(TRANSFER_GOALS.content)}`, m.content_accuracy.value >= TRANSFER_GOALS.content],
			['content FID closer to identity than to replace', closer('content_fid')],
			['geodesic distance closer to identity than to replace', closer('geodesic_rad')],
		];
		return `${id}: ${checks.map(([what, ok]) => `${what} ${ok ? '✓' : '✗'}`).join('; ')}`;
	};
	const plus = Object.keys(t.models).filter((id) => id.startsWith('dasae-plus'));
	out.push(
		`The strength moves each transfer's style code from the source window's own (0: its reconstruction) toward the target's, (1 − k)·own + k·target, as the page's *Transfer strength* does; the plain decodes are judged as in the table above (${t.source_windows} test windows, each to every other style). The strength goal: at 0.5 the target style is recognised more often than at 0 and less often than at 1, and the content is kept at least as often as at 1 (each difference of two estimates, its interval combined from their 95 % intervals by clip, as \`difference\` above).`,
		'',
		...(plus.length
			? [`The style-transfer issue's goals (judge pair a, the estimates): ${plus.map(goal).join('. ')}.`, '']
			: []),
		source(),
	);
	return out.join('\n');
}

/** The evaluation of the release before this one (its eval.json, copied when the next release was evaluated). */
export const LAST_RELEASE_REPORT = 'docs/results/last-release/eval.json';
// The other-people issue's goals, as written there; each a fixed number, never a measurement.
const PEOPLE_GOALS = {
	walks_floor: 0.6, // test part walks: ≤ 0.6 × the mean-pose floor …
	walks_split: 2, // … and ≤ 2 × the model's error on the training data's test split
	folder_gain: 0.3, // each folder of the test part: ≥ 30 % lower than the last release's
	split_cost: 1.15, // the training data's test split: ≤ 1.15 × the last release's
	skating: 1.5, // generated windows' skating ≤ 1.5 × real windows'
	g2t: 1.5, // generated-to-test distance ≤ 1.5 × the validation-to-test reference
	familiar: 0.8, // ≥ 80 % of the test part's clips read typical or unusual
};
/**
 * A model new in this release is held against the last release's model it was fine-tuned from:
 * its manifest recipe's warm start, `checkpoints/<id>/weights.pt` of another id.
 */
function predecessors(ctx) {
	const manifest = ctx.maybe_json('public/models/manifest.json');
	const out = {};
	for (const m of manifest?.models ?? []) {
		const from = /^checkpoints\/([^/]+)\/weights\.pt$/.exec(m.recipe?.warm_start ?? '')?.[1];
		if (from && from !== m.id) out[m.id] = from;
	}
	return out;
}

/** The other-people issue's goals, each shipped model of this release against the last release's. */
function release_goals(ctx) {
	const now = report(ctx);
	const last = ctx.json(LAST_RELEASE_REPORT, "the previous release's python -m training eval");
	const perf = now.tables.performers.models;
	const predecessor = predecessors(ctx);
	const cell = (value, goal, text) => `${text} ${value <= goal ? '✓' : '✗'}`;
	const ratio = (a, b) => a.value / b.value;
	const rows = [];
	for (const id of Object.keys(now.models).filter((id) => now.models[id].shipped)) {
		const before = predecessor[id] ?? id;
		const p = perf[id]?.test,
			q = last.tables.performers.models[before]?.test;
		const split = now.tables.reconstruction.models[id]?.cm_per_joint,
			splitBefore = last.tables.reconstruction.models[before]?.cm_per_joint;
		if (!p || !q || !split || !splitBefore) continue;
		const walksFloor = ratio(p.walks.error_cm, p.walks.mean_pose_cm),
			walksSplit = ratio(p.walks.error_cm, split);
		const folders = Object.keys(FOLDERS).map((f) => 1 - ratio(p.folders[f].error_cm, q.folders[f].error_cm));
		const cost = ratio(split, splitBefore);
		const skating = now.tables.skating.models[id]?.generated.ratio / now.tables.skating.real.ratio;
		const g2t = ratio(now.tables.distances.models[id].g2t_cm, now.tables.distances.validation_vs_test.g2t_cm);
		const f = p.familiarity.overall;
		const familiar = (f.counts.typical + f.counts.unusual) / f.clips;
		const checks = [
			walksFloor <= PEOPLE_GOALS.walks_floor && walksSplit <= PEOPLE_GOALS.walks_split,
			...folders.map((g) => g >= PEOPLE_GOALS.folder_gain),
			cost <= PEOPLE_GOALS.split_cost,
			skating <= PEOPLE_GOALS.skating,
			g2t <= PEOPLE_GOALS.g2t,
			familiar >= PEOPLE_GOALS.familiar,
		];
		const met = checks.filter(Boolean).length;
		const gain = (g) => {
			const size = Math.abs(100 * g).toFixed(0);
			return `${size === '0' ? '' : g > 0 ? '−' : '+'}${size} % ${g >= PEOPLE_GOALS.folder_gain ? '✓' : '✗'}`;
		};
		rows.push([
			before === id ? id : `${id} (against ${before})`,
			`${fixed(p.walks.error_cm.value, 2)}: ${fixed(walksFloor, 2)} × floor, ${fixed(walksSplit, 2)} × test split ${checks[0] ? '✓' : '✗'}`,
			...folders.map(gain),
			cell(
				cost,
				PEOPLE_GOALS.split_cost,
				`${fixed(splitBefore.value, 2)} → ${fixed(split.value, 2)} (${fixed(cost, 2)} ×)`,
			),
			cell(skating, PEOPLE_GOALS.skating, `${fixed(skating, 2)} ×`),
			cell(g2t, PEOPLE_GOALS.g2t, `${fixed(g2t, 2)} ×`),
			`${share(familiar)} ${familiar >= PEOPLE_GOALS.familiar ? '✓' : '✗'}`,
			`${met} of ${checks.length}`,
		]);
	}
	const rejected = ctx.maybe_json(REJECTED_REPORT);
	return [
		table(
			[
				'model',
				`test part walks, ${SPACE_CM} (goal ≤ ${PEOPLE_GOALS.walks_floor} × floor and ≤ ${PEOPLE_GOALS.walks_split} × test split)`,
				...Object.values(FOLDERS).map(
					(f) => `${f}: change from last release (goal ≤ −${100 * PEOPLE_GOALS.folder_gain} %)`,
				),
				`training data's test split, last release → now (goal ≤ ${PEOPLE_GOALS.split_cost} ×)`,
				`generated windows' skating ÷ real's (goal ≤ ${PEOPLE_GOALS.skating} ×)`,
				`G2T ÷ validation-to-test (goal ≤ ${PEOPLE_GOALS.g2t} ×)`,
				`test part clips read typical or unusual (goal ≥ ${share(PEOPLE_GOALS.familiar)})`,
				'goals met',
			],
			rows,
		),
		'',
		`This release evaluated at commit \`${now.commit.slice(0, 7)}\`, the last at \`${last.commit.slice(0, 7)}\`; every number is an estimate of the report's (its 95 % interval by clip is in the tables above), ✓ when the estimate meets the goal. Errors are reconstruction in ${SPACE_CM} on the other-performers test part (by rig folder) and the training data's test split; the walks are the test part's clips of a content the training data has. Skating pools all contact steps of ${int(now.sizes.generated)} prior samples (per-content skating needs a content, which a prior sample has not), and G2T is the distances table's, against the validation split's distance to the test split at the same set size.`,
		'',
		...(rejected ? [rejected_text(now, rejected), ''] : []),
		`<sub>Rendered by \`npm run docs\` from ${list([EVAL_REPORT, LAST_RELEASE_REPORT, ...(rejected ? [REJECTED_REPORT] : [])].map((f) => `\`${f}\``))}; do not edit.</sub>`,
	].join('\n');
}

/** The evaluation of the release's fine-tune of the shipped DASAE, which the release does not ship. */
const REJECTED_REPORT = 'docs/results/release/dasae-d8-delta-finetune.json';

/** That fine-tune against the weights shipped under its id: transfer (judge a) and other people's folders. */
function rejected_text(now, rejected) {
	const id = Object.keys(rejected.tables.style.models).find((k) => k.startsWith('dasae'));
	const [mine, shipped] = [rejected.tables.style.models[id]?.a, now.tables.style.models[id]?.a];
	const [p, q] = [rejected.tables.performers.models[id]?.test, now.tables.performers.models[id]?.test];
	if (!mine || !shipped || !p || !q) return '';
	const folders = Object.keys(FOLDERS)
		.map((f) => `${FOLDERS[f]} ${fixed(q.folders[f].error_cm.value, 2)} → ${fixed(p.folders[f].error_cm.value, 2)}`)
		.join(', ');
	return `Not shipped: the release's fine-tune of ${id} (the same recipe with other people's motion, evaluated at commit \`${rejected.commit.slice(0, 7)}\`). On the test split it recognised the target style in ${pct(mine.style_accuracy)} of its transfers and kept the content in ${pct(mine.content_accuracy)}, against ${pct(shipped.style_accuracy)} and ${pct(shipped.content_accuracy)} for the shipped weights (judge pair a); on the other-performers test part, shipped → fine-tune, ${SPACE_CM}: ${folders}.`;
}

export const EVAL_BLOCKS = {
	'eval-run': eval_run,
	'eval-reconstruction': eval_reconstruction,
	'eval-generalisation': eval_generalisation,
	'eval-performers': eval_performers,
	'eval-residual': eval_residual,
	'eval-diagnosis': eval_diagnosis,
	'transfer-screen': transfer_screen,
	'people-screen': people_screen,
	'release-goals': release_goals,
	'judge-diagnosis': judge_diagnosis,
	'eval-parzen': eval_parzen,
	'eval-distances': eval_distances,
	'eval-forecast': eval_forecast,
	'eval-style': eval_style,
	'eval-strength': eval_strength,
	'eval-codes': eval_codes,
	'eval-prior': eval_prior,
	'eval-skating': eval_skating,
	'eval-perturbation': eval_perturbation,
	recipes,
	'eval-verdicts': eval_verdicts,
	'eval-headline': eval_headline,
};
