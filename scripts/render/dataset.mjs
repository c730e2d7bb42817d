/**
 * Render blocks of the prepared dataset (docs/results/dataset.json, written by
 * `python -m training prepare`). Registered in scripts/render_docs.mjs.
 */

import { fixed, int, source } from './format.mjs';

const DATASET = 'docs/results/dataset.json';
const PREPARE = 'python -m training prepare --data <dataset> --out .cache/bn2';
const missing_dataset = `*\`${DATASET}\` has not been written yet: \`${PREPARE}\` writes it.*`;
const share = (x) => (x > 1 ? x / 100 : x);

/** The prepare report as `prepare` prints it (training/data/dataset.py format_report), from its JSON. */
function dataset_report(ctx) {
	const d = ctx.maybe_json(DATASET);
	if (!d) return missing_dataset;
	const width = Math.max(...d.contents.map((c) => c.length)) + 2;
	const r = (x, n) => String(x).padStart(n);
	const lines = [
		'clips per content × style',
		`${' '.repeat(width)}${d.styles.map((s) => r(s.slice(0, 9), 9)).join(' ')} ${r('total', 7)}`,
		...d.contents.map((c) => {
			const row = d.styles.map((s) => d.counts[c][s]);
			return `${c.padEnd(width)}${row.map((n) => r(n, 9)).join(' ')} ${r(
				row.reduce((a, b) => a + b, 0),
				7,
			)}`;
		}),
		`${'total'.padEnd(width)}${d.styles
			.map((s) =>
				r(
					d.contents.reduce((a, c) => a + d.counts[c][s], 0),
					9,
				),
			)
			.join(' ')} ${r(d.clips, 7)}`,
		'',
		'split   clips  share   frames',
		...Object.entries(d.splits).map(
			([name, s]) => `${name.padEnd(6)} ${r(s.clips, 6)}  ${r(fixed(100 * share(s.share), 1), 4)} % ${r(s.frames, 8)}`,
		),
		'',
		`largest rotation from the reference: ${fixed(d.largest_rotation_deg, 1)}° (exp-map is continuous below 180°)`,
		`skipped ${d.skipped.length} file(s)${d.skipped.length ? ':' : ''}`,
		...d.skipped.map((s) => `  ${s.file}: ${s.reason}`),
	];
	return [
		'```',
		...lines,
		'```',
		'',
		`\`prepare\` kept ${int(d.clips)} clips of \`${d.source}\` and skipped ${d.skipped.length}, in ${fixed(d.seconds, 0)} s; split file hash \`${String(d.split_hash).slice(0, 12)}…\`.`,
		'',
		source(DATASET),
	].join('\n');
}

function largest_rotation(ctx) {
	const d = ctx.maybe_json(DATASET);
	if (!d) return missing_dataset;
	return [
		`Relative to the mean, the largest rotation in the prepared dataset is ${fixed(d.largest_rotation_deg, 1)}° ` +
			`(${d.largest_rotation_deg < 180 ? 'below 180°, so every channel is continuous' : '**180° or more: an exp-map channel wraps**'}).`,
		'',
		source(DATASET),
	].join('\n');
}

// ---------------------------------------------------------------------------------------------

/** Block name → renderer. */
export const DATASET_BLOCKS = {
	'dataset-report': dataset_report,
	'largest-rotation': largest_rotation,
};
