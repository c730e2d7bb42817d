/**
 * Render blocks of the CHMM section of docs/results.md (thesis chapter 4), from
 * docs/results/chmm.json (`python -m training chmm`) and docs/results/chmm-missing-pairs.json
 * (`python -m training chmm-missing`). Registered in scripts/render_docs.mjs.
 *
 * Accuracies are pooled over the cross-validation splits and shown with 95 % Wilson score
 * intervals; every verdict is computed from those intervals by the rules below, never typed.
 */

import { list, table } from './format.mjs';

export const CHMM = 'docs/results/chmm.json';
export const CHMM_MISSING = 'docs/results/chmm-missing-pairs.json';
export const CHMM_PERFORMERS = 'docs/results/chmm-performers.json';
const chmm = (ctx) => ctx.json(CHMM, 'python -m training chmm');

/** z of a two-sided 95 % interval. */
const Z95 = 1.959964;

// pct and source are this module's own: format.mjs's pct writes "< 0.1 %" for a tiny share, and
// every block here names the one file CHMM.
const pct = (x) => `${(100 * x).toFixed(1)} %`;
const source = () => `<sub>Rendered by \`npm run docs\` from \`${CHMM}\`; do not edit.</sub>`;
const size_name = (size) => (size === 1 ? 'full' : `${size === 0.25 ? '¼' : size}`);
const model_name = (model) =>
	({ 'hmm-pairs': 'HMM per (content, style)', 'hmm-content': 'HMM per content', 'chmm-onehot': 'CHMM, one-hot θ' })[
		model
	] ?? `CHMM, learned ${model.replace('chmm-d', '')}-D θ`;

/** Pooled counts of one group ("test", "missing", "val", "style_test", …) over the splits of a result row. */
export function pooled(row, group) {
	const correct = row.splits.reduce((a, s) => a + s[group].correct, 0);
	const total = row.splits.reduce((a, s) => a + s[group].total, 0);
	return { correct, total };
}

/** 95 % Wilson score interval of a proportion: {p, lo, hi}. */
export function wilson({ correct, total }) {
	if (total === 0) return { p: NaN, lo: 0, hi: 1 };
	const p = correct / total;
	const z2 = Z95 * Z95;
	const centre = (p + z2 / (2 * total)) / (1 + z2 / total);
	const half = (Z95 * Math.sqrt((p * (1 - p)) / total + z2 / (4 * total * total))) / (1 + z2 / total);
	return { p, lo: Math.max(0, centre - half), hi: Math.min(1, centre + half) };
}

/** The drop a − b of two proportions with Newcombe's hybrid score interval (from the two Wilson intervals). */
export function drop(a, b) {
	const d = a.p - b.p;
	return { p: d, lo: d - Math.hypot(a.p - a.lo, b.hi - b.p), hi: d + Math.hypot(a.hi - a.p, b.p - b.lo) };
}

/**
 * The rule for every comparison: x is "higher" than y when x's interval lies wholly above y's,
 * "lower" when wholly below, and "indistinguishable" when the intervals overlap.
 */
export function compare(x, y) {
	if (x.lo > y.hi) return 'higher';
	if (x.hi < y.lo) return 'lower';
	return 'indistinguishable';
}

const RELATION = { higher: 'higher than', lower: 'lower than', indistinguishable: 'indistinguishable from' };
const interval = (w) => `${pct(w.p)} (${pct(w.lo)}–${pct(w.hi)})`;
const row_of = (setting, model, size) => setting.results.find((r) => r.model === model && r.size === size);
const chosen = (setting, size) => `chmm-d${setting.chosen_theta_dim[String(size)]}`;
const sizes_of = (setting) => [...new Set(setting.results.map((r) => r.size))].sort((a, b) => b - a);
const setting_title = (name, setting) =>
	name === 'pair'
		? `${setting.contents.join(' vs ')} (the confusable pair)`
		: `all ${setting.contents.length} contents`;

/** Provenance: command, commit, data, features, run time. */
export function chmm_run(ctx) {
	const d = chmm(ctx);
	const c = d.config;
	return [
		`\`${d.command}\` at commit \`${String(d.commit).slice(0, 7)}\` on the split \`${d.split_hash.slice(0, 12)}…\`` +
			`${d.quick ? ' — **a --quick smoke run on a tiny subset, not a result**' : ''}; its stages took ${(d.seconds / 60).toFixed(1)} min on one core of a shared machine.`,
		`Features: ${d.features.columns}, PCA to ${d.features.pca_dim} dimensions (${pct(d.features.explained_variance)} of the variance of ` +
			`${d.features.train_frames.toLocaleString('en-US')} training frames), whitened. ${c.em.states} states, full covariances ` +
			`(eigenvalues floored at ${c.em.covariance_floor}), ≤ ${c.em.hmm_iterations} Baum–Welch iterations, ≤ ${c.em.chmm_rounds} rounds ` +
			`of algorithm 2; ${c.splits} split(s), ${c.missing_per_content} missing styles per content, |θ| ∈ {${c.theta_dims.join(', ')}}.`,
		'',
		source(),
	].join('\n');
}

/** Which two contents the pair setting uses, and why. */
export function chmm_pair(ctx) {
	const p = chmm(ctx).confusable_pair;
	return [
		`The per-pair HMMs (split 0, full training set) confuse **${p.contents[0]}** and **${p.contents[1]}** most on validation: ` +
			`${p.val_confused_clips} of their ${p.val_clips} validation clips go to the other one (summed rates ${pct(p.val_confusion_rate)}).`,
		'',
		source(),
	].join('\n');
}

function accuracy_table(d, prefix) {
	const rows = [];
	for (const [name, setting] of Object.entries(d.settings)) {
		for (const size of sizes_of(setting)) {
			for (const r of setting.results.filter((x) => x.size === size && x.model !== 'hmm-content')) {
				const mark = r.model === chosen(setting, size) ? ' ★' : '';
				rows.push([
					name === 'pair' ? 'pair' : 'all',
					size_name(size),
					`${model_name(r.model)}${mark}`,
					String(r.splits.length),
					...(prefix ? [] : [interval(wilson(pooled(r, 'val')))]),
					interval(wilson(pooled(r, `${prefix}test`))),
					interval(wilson(pooled(r, `${prefix}missing`))),
				]);
			}
		}
	}
	const head = [
		'setting',
		'training set',
		'model',
		'splits',
		...(prefix ? [] : ['validation']),
		'test (seen pairs)',
		'test (missing pairs)',
	];
	return table(head, rows);
}

/** Content accuracy with the style unknown (eq. 4.5), every model, both settings and sizes. */
export function chmm_accuracy(ctx) {
	const d = chmm(ctx);
	return [
		accuracy_table(d, ''),
		'',
		'Pooled over the splits, with 95 % Wilson intervals. Every |θ| runs on split 0; ★ marks the one with the best validation accuracy there, which the other splits run and the verdicts use.',
		'',
		source(),
	].join('\n');
}

/** Style accuracy (§4.4.5): the style of the best-scoring (content, style) model. */
export function chmm_style(ctx) {
	return [accuracy_table(chmm(ctx), 'style_'), '', source()].join('\n');
}

/** The thesis's findings, checked by the interval rule. */
export function chmm_verdict(ctx) {
	const d = chmm(ctx);
	const lines = [];
	for (const [name, setting] of Object.entries(d.settings)) {
		const sizes = sizes_of(setting);
		for (const size of sizes) {
			const hmm = row_of(setting, 'hmm-pairs', size);
			const best = row_of(setting, chosen(setting, size), size);
			const label = `${setting_title(name, setting)}, ${size_name(size)} training set, ${model_name(best.model)}`;
			const hmm_drop = drop(wilson(pooled(hmm, 'test')), wilson(pooled(hmm, 'missing')));
			const chmm_drop = drop(wilson(pooled(best, 'test')), wilson(pooled(best, 'missing')));
			const by_drop = compare(chmm_drop, hmm_drop);
			const loses = {
				lower: '**loses less** than',
				higher: '**loses more** than',
				indistinguishable: 'loses **no measurably different** amount from',
			}[by_drop];
			lines.push(
				`- ${label}: on missing pairs the CHMM ${loses} the per-pair HMMs (drop from seen to missing pairs ` +
					`${pct(chmm_drop.p)} [${pct(chmm_drop.lo)}, ${pct(chmm_drop.hi)}] vs ${pct(hmm_drop.p)} [${pct(hmm_drop.lo)}, ${pct(hmm_drop.hi)}]); ` +
					`its missing-pair accuracy is ${RELATION[compare(wilson(pooled(best, 'missing')), wilson(pooled(hmm, 'missing')))]} the HMMs'.`,
			);
		}
		const small = Math.min(...sizes);
		if (sizes.length > 1) {
			const hmm = row_of(setting, 'hmm-pairs', small);
			const best = row_of(setting, chosen(setting, small), small);
			lines.push(
				`- ${setting_title(name, setting)}, ${size_name(small)} training set: CHMM test accuracy on seen pairs is ` +
					`**${RELATION[compare(wilson(pooled(best, 'test')), wilson(pooled(hmm, 'test')))]}** the per-pair HMMs' ` +
					`(${interval(wilson(pooled(best, 'test')))} vs ${interval(wilson(pooled(hmm, 'test')))}).`,
			);
		}
		for (const size of sizes) {
			// every |θ| ran on split 0 only: compare them there
			const learned = setting.results.filter((r) => r.size === size && r.model.startsWith('chmm-d'));
			const intervals = learned.map((r) => wilson(pooled({ splits: r.splits.filter((s) => s.split === 0) }, 'test')));
			const top = intervals.reduce((a, b) => (b.p > a.p ? b : a));
			const flat = intervals.every((w) => compare(w, top) === 'indistinguishable');
			const span = `${pct(Math.min(...intervals.map((w) => w.p)))}–${pct(Math.max(...intervals.map((w) => w.p)))}`;
			lines.push(
				`- ${setting_title(name, setting)}, ${size_name(size)} training set: across |θ| (split 0) the test accuracy ` +
					`${flat ? 'is **flat** (every interval overlaps the best one)' : '**varies** (some interval lies wholly below the best one)'}: ${span}.`,
			);
		}
	}
	const thesis =
		"The thesis (§4.4.3, fig. 4.4) found the CHMM drop on missing pairs significantly smaller than the HMMs', CHMMs ahead on ¼ of the data, and little effect of |θ|.";
	return [
		thesis,
		'',
		...lines,
		'',
		'Rule: an interval wholly above (below) the other is higher (lower); overlapping intervals are indistinguishable.',
		'',
		source(),
	].join('\n');
}

/** Out-of-set rejection: ROC AUC of the best log-likelihood per frame, pair models on the other contents' test clips. */
export function chmm_rejection(ctx) {
	const d = chmm(ctx);
	const r = d.rejection;
	const rows = Object.entries(r.models).map(([model, m]) => [
		model_name(model),
		m.auc.toFixed(3),
		String(m.in_set),
		String(m.out_of_set),
	]);
	return [
		`Models of the pair setting (${r.task}) score every test clip; a clip of a content they were not trained on should have a low best log-likelihood per frame.`,
		'',
		table(['model', 'ROC AUC', 'in-set clips', 'out-of-set clips'], rows),
		'',
		source(),
	].join('\n');
}

const of = ({ correct, total }) => `${correct} of ${total}`;

/**
 * Why the confusable pair scores near 0 % on missing pairs, by rule: the finding is "a property
 * of the data" when (a) in every split the two contents miss different styles, (b) ≥ 90 % of
 * the per-pair HMMs' missing-pair clips go to the other content's model of their own style, and
 * (c) with the clip's own style taken from both contents, seen-pair clips fall to chance (their
 * Wilson interval holds 50 %) — the content signal is in the (content, style) model. Otherwise it
 * says that style does not explain it.
 */
export function chmm_missing(ctx) {
	const d = chmm(ctx);
	const m = ctx.json(CHMM_MISSING, 'python -m training chmm-missing');
	const setting = d.settings.pair;
	const hmm = row_of(setting, 'hmm-pairs', 1);
	const missed = (split, content) => split.missing_pairs.filter(([c]) => c === content).map(([, s]) => s);
	const disjoint = hmm.splits.every(
		(split) => !missed(split, setting.contents[0]).some((s) => missed(split, setting.contents[1]).includes(s)),
	);
	const split0 = hmm.splits.find((split) => split.split === 0);
	const h = m.models['hmm-pairs'],
		c = m.models['chmm-onehot'];
	const handed = h.missing.to_other_content_own_style.correct / h.missing.to_other_content_own_style.total;
	const control = wilson(h.seen.control_content);
	const chance = control.lo <= 0.5 && control.hi >= 0.5;
	const real = disjoint && handed >= 0.9 && chance;
	const rows = Object.entries(m.models).map(([model, r]) => [
		model_name(model),
		of(r.missing.content),
		of(r.missing.style),
		of(r.missing.to_other_content_own_style),
		`${of(r.missing.control_content)} / ${of(r.seen.control_content)} (${pct(wilson(r.seen.control_content).p)})`,
		r.missing.median_margin_per_frame.toFixed(0),
	]);
	const [a, b] = m.contents;
	return [
		`In ${disjoint ? 'every' : 'not every'} split the two contents miss different styles (split 0: ${a} misses ${list(missed(split0, a))}, ` +
			`${b} ${list(missed(split0, b))}), so a missing-pair test clip's style was trained for the other content. Pooled over the ` +
			`${hmm.splits.length} splits, the per-pair HMMs name the style of missing-pair clips right in ${interval(wilson(pooled(hmm, 'style_missing')))} ` +
			`and their content in ${interval(wilson(pooled(hmm, 'missing')))}; on seen pairs the content is right in ${interval(wilson(pooled(hmm, 'test')))}, ` +
			'so the labels are not inverted.',
		'',
		`\`${m.command}\` (${m.task}, at commit \`${String(m.commit).slice(0, 7)}\`) follows the test clips of that task:`,
		'',
		table(
			[
				'model',
				'missing pairs: content right',
				'style right',
				'to the other content, own style',
				'own style taken from both contents: content right, missing / seen pairs',
				'median margin of that model, nats per frame',
			],
			rows,
		),
		'',
		real
			? `**A property of the data, not a bug.** ${pct(handed)} of the missing-pair clips go to the other content's model of their own style, ` +
				`which beats the best model of their own content by a median ${h.missing.median_margin_per_frame.toFixed(0)} nats per model frame; with their own style ` +
				`taken from both contents the per-pair HMMs put even seen-pair clips at ${interval(control)}, chance for two contents. Walking straight and ` +
				`turning left differ less than two styles of one walk: the content is told apart only by a model of the same style, and a style ` +
				`missing from one content hands its clips to the other. The one-hot CHMMs do no better: with the clip's own θ taken from both ` +
				`contents they still name ${of(c.missing.control_content)} missing-pair clips right, against ${of(c.seen.control_content)} seen-pair ones — the ` +
				"states of a content that never saw a style do not cover its frames, whatever θ, and that style's θ is learned from the other content alone."
			: "**Style does not explain it** (the rule: disjoint missing styles in every split, ≥ 90 % of missing-pair clips to the other content's " +
				'model of their own style, seen-pair clips at chance without their own style): look for a bug in the labels or eq. 4.5.',
		'',
		`<sub>Rendered by \`npm run docs\` from \`${CHMM}\`, \`${CHMM_MISSING}\`; do not edit.</sub>`,
	].join('\n');
}

/** The Analyse panel's CHMMs on other people: what the walks are called, and how often the out-of-set flag fires. */
function chmm_performers(ctx) {
	const d = ctx.json(CHMM_PERFORMERS, 'python -m training chmm-performers');
	const rows = [];
	for (const [id, m] of Object.entries(d.models)) {
		for (const [part, s] of Object.entries(m.parts)) {
			const w = s.walks;
			const called = Object.entries(w.called)
				.map(([content, n]) => `${content} ${n}`)
				.join(', ');
			const walkLl = s.readings.filter((r) => r.walk).map((r) => r.log_likelihood_per_frame);
			rows.push([
				id,
				part,
				`${w.called_a_walk_content} of ${w.clips} (\`walk\` itself: ${w.called_walk})`,
				called || '—',
				`${w.out_of_set} of ${w.clips}`,
				walkLl.length
					? `${Math.max(...walkLl).toFixed(0)} to ${Math.min(...walkLl).toFixed(0)} (threshold ${m.per_frame_threshold.toFixed(1)})`
					: '—',
				`${s.out_of_set} of ${s.clips}`,
			]);
		}
	}
	const others = Object.values(d.models).flatMap((m) =>
		Object.values(m.parts).flatMap((s) => s.readings.filter((r) => !r.walk)),
	);
	const flagged = others.filter((r) => r.out_of_set).length;
	return [
		table(
			[
				'CHMM',
				'part',
				'walks called a walk content',
				'what the walks are called',
				'walks flagged out of set',
				'walks: best log-likelihood per model frame',
				'all clips flagged out of set',
			],
			rows,
		),
		'',
		`Each clip of the other-performers archive's validation and test parts (\`${d.archive}\`), retargeted onto the dataset skeleton as the page reads a user's clip, scored as the Analyse panel scores it (\`training/chmm/performers.py\`, at commit \`${String(d.commit).slice(0, 7)}\`). The walks are CMU subjects 2 and 7, the one content the archive shares with the training data; the rest is climbing, dance, basketball and idling, which the panel should flag as unlike its training data: it flags ${flagged === others.length ? 'every one' : `${flagged} of ${others.length}`} (counted over both models and parts).`,
		'',
		`<sub>Rendered by \`npm run docs\` from \`${CHMM_PERFORMERS}\`; do not edit.</sub>`,
	].join('\n');
}

export const CHMM_BLOCKS = {
	'chmm-performers': chmm_performers,
	'chmm-missing': chmm_missing,
	'chmm-run': chmm_run,
	'chmm-pair': chmm_pair,
	'chmm-accuracy': chmm_accuracy,
	'chmm-style': chmm_style,
	'chmm-verdict': chmm_verdict,
	'chmm-rejection': chmm_rejection,
};
