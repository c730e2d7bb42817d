/**
 * Render blocks of the generative models (docs/results.md): `python -m training sanity`'s
 * reports of the shipped models, fine-tuned with the generalisation recipe (sanity --runs
 * runs/finetune --out docs/results), and of the thesis-recipe runs they started from with the
 * DASAE style-size sweep (sanity --out docs/results/thesis-recipe); and the training logs of
 * the D_a weight screen and the plain-code runs. Registered in scripts/render_docs.mjs; the
 * README's headline (render/headline.mjs) reads the shipped models' rows too.
 */

import { readdirSync } from 'node:fs';
import { join } from 'node:path';
import { fixed, int, list, pct, range, short_commit, source, table } from './format.mjs';

/** `python -m training sanity` ships the DASAE with the best restyle accuracy among those within this × SAE's error (training/eval/sanity.py). */
export const RECONSTRUCTION_TOLERANCE = 1.15;
/** A discriminator whose loss is below this has won: it tells the codes from N(0, I) almost always. */
export const DISCRIMINATOR_WON = 0.1;
/** A discriminator whose loss stays above this is near chance (2 ln 2 ≈ 1.39 when it cannot tell at all). */
export const DISCRIMINATOR_NEAR_CHANCE = 1.0;
/** Two validation losses within this fraction of each other "keep pace". */
export const SAME_PACE = 0.05;

export const SANITY = 'docs/results/generative-sanity.json';
/** The release's sanity report (`sanity --runs` of the shipped weights: the release's runs and DASAE-d8-Δ's), once there is one. */
export const RELEASE_SANITY = 'docs/results/release/generative-sanity.json';
/** The sanity report of the shipped weights: the release's when it exists. */
export const shipped_sanity_path = (ctx) => (ctx.exists(RELEASE_SANITY) ? RELEASE_SANITY : SANITY);
const THESIS_SANITY = 'docs/results/thesis-recipe/generative-sanity.json';
const STYLE_SIZE_12 = 'docs/results/dasae-style-size-12min.json';
const MANIFEST = 'public/models/manifest.json';
const sanity = (ctx) => ctx.json(SANITY, 'python -m training sanity --runs runs/finetune');
const thesis_sanity = (ctx) => ctx.json(THESIS_SANITY, 'python -m training sanity --out docs/results/thesis-recipe');
export const shipped_ids = (ctx) => new Set((ctx.maybe_json(MANIFEST)?.models ?? []).map((m) => m.id));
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
const restyle = (m) =>
	m.restyle_accuracy === null || m.restyle_accuracy === undefined ? '—' : pct(m.restyle_accuracy);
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
		table(
			[
				'model',
				'fine-tuned into the shipped model',
				'init',
				'train min',
				'epochs',
				'val rad / joint',
				'val cm / joint',
				'× SAE (rad)',
				'sample speed ratio',
				'restyle accuracy',
			],
			rows,
		),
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
		table(
			[
				'model',
				'fine-tune min',
				'epochs',
				'val rad / joint',
				'val cm / joint',
				'× before (rad)',
				'× SAE (rad)',
				'sample speed ratio',
				'restyle accuracy',
			],
			rows,
		),
		'',
		source(SANITY, THESIS_SANITY),
	].join('\n');
}

/** The shipped adversarial models against the reconstruction tolerance (RECONSTRUCTION_TOLERANCE × SAE's error), by rule. */
function adversarial_within(adversarial) {
	const over = adversarial.filter(([, m]) => m.rad_vs_sae > RECONSTRUCTION_TOLERANCE);
	if (!over.length)
		return `Every shipped adversarial model reconstructs within ${RECONSTRUCTION_TOLERANCE}× SAE's error`;
	return `${adversarial.length - over.length} of ${adversarial.length} shipped adversarial models reconstruct within ${RECONSTRUCTION_TOLERANCE}× SAE's error; ${list(over.map(([id]) => id))} ${over.length === 1 ? 'does' : 'do'} not`;
}

function generative_notes(ctx) {
	const s = ctx.json(shipped_sanity_path(ctx), 'python -m training sanity');
	const shipped = shipped_ids(ctx);
	const all = ordered(ctx, s);
	const adversarial = all.filter(([id, m]) => shipped.has(id) && m.kind !== 'sae');
	const best = all.reduce((a, b) => (b[1].rad_per_joint < a[1].rad_per_joint ? b : a));
	const casae = all.find(([, m]) => m.kind === 'casae');
	const disentangled = all.filter(
		([id, m]) => shipped.has(id) && (m.kind === 'asfsae' || m.kind === 'dasae') && m.restyle_accuracy !== null,
	);
	const lines = [
		`The style classifier recognises the style of ${pct(s.style_classifier_val_accuracy)} of real validation windows.`,
		'',
		`${adversarial_within(adversarial)} ` +
			`(${list(adversarial.map(([id, m]) => `${id} ${fixed(m.rad_vs_sae, 2)}×`))}); ${best[0]} reconstructs best (${fixed(best[1].rad_per_joint, 4)} rad / joint).`,
	];
	if (
		casae &&
		disentangled.length &&
		casae[1].restyle_accuracy < Math.min(...disentangled.map(([, m]) => m.restyle_accuracy))
	) {
		lines.push(
			'',
			`${casae[0]} restyles only ${pct(casae[1].restyle_accuracy)} of windows against ${list(disentangled.map(([id, m]) => `${pct(m.restyle_accuracy)} for ${id}`))}: ` +
				"its code carries the clip's style itself and the decoder follows the code over the label, the entanglement that ASFSAE and DASAE are built to remove.",
		);
	}
	lines.push('', source(shipped_sanity_path(ctx), MANIFEST));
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
		`At ${range(
			dasae.map(([, m]) => m.minutes),
			0,
		)} minutes the style code transfers at ${range(
			dasae.map(([, m]) => 100 * m.restyle_accuracy),
			1,
			' %',
		)} for every DASAE tried ` +
			`(${list(dasae.map(([id, m]) => `${id} ${pct(m.restyle_accuracy)}`))}), while reconstruction ranges over ${range(
				dasae.map(([, m]) => m.rad_vs_sae),
				2,
			)}× SAE's error. ` +
			`${within.length} of ${dasae.length} ${within.length === 1 ? 'is' : 'are'} within ${RECONSTRUCTION_TOLERANCE}× SAE's error` +
			(best
				? `; \`sanity\` picks the best transfer among those within, ${s.best_dasae} (d${size(s.best_dasae)}, ${init_of(ctx, s.best_dasae, best)} initialisation, ${fixed(best.rad_vs_sae, 2)}× SAE, ${pct(best.restyle_accuracy)}${best.restyle_accuracy === top ? ', the best transfer of all' : ''})` +
					(shipped_ids(ctx).has(s.best_dasae)
						? ', and the shipped DASAE is it, fine-tuned.'
						: `, but the manifest ships ${[...shipped_ids(ctx)].filter((id) => id.startsWith('dasae')).join(', ') || 'no DASAE'}.`)
				: '.'),
	];
	const short = ctx.maybe_json(STYLE_SIZE_12);
	if (short) {
		const runs = Object.entries(short.models);
		lines.push(
			'',
			`An earlier comparison at ${range(
				runs.map(([, m]) => m.minutes),
				0,
			)} minutes, before the content code was standardised ` +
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
	Math.max(...values) < DISCRIMINATOR_WON
		? 'wins outright'
		: Math.min(...values) >= DISCRIMINATOR_NEAR_CHANCE
			? 'stays near chance'
			: 'stays engaged';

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
			`With ${won.length === 1 ? 'a D_a weight' : 'D_a weights'} of ${list(won.map(w))} the discriminator wins outright (d_a ${range(
				won.map((log) => last(log).train.d_a),
				3,
			)} at the last epoch logged): ` +
				'the codes no longer look like N(0, I), so sampling the prior stops meaning anything.' +
				(reach12.length && sae12 !== undefined
					? ` The screen runs that reached epoch ${e12} (${list(reach12.map(w))}) reconstruct ${range(
							reach12.map((log) => 100 * gap(at(log, e12).val.rec, sae12)),
							0,
							' %',
						)} worse than SAE there.`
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
			`${range(
				runs.map((log) => best_val(log) / best_val(sae)),
				2,
			)}× SAE's (${list(runs.map((log) => `${log.config.name} ${fixed(best_val(log), 4)}`))}; SAE ${fixed(best_val(sae), 4)}).`,
		'',
		source(`${PLAIN_DIR}/*.log`, shipped_log('sae')),
	].join('\n');
}

// ---------------------------------------------------------------------------------------------

/** Block name → renderer. */
export const GENERATIVE_BLOCKS = {
	'generative-table': generative_table,
	'generative-notes': generative_notes,
	'generative-shipped': generative_shipped,
	'dasae-style-size': dasae_style_size,
	'weight-screen-table': weight_screen_table,
	'weight-screen-notes': weight_screen_notes,
	'plain-code': plain_code,
};
