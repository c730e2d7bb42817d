/**
 * The formatting helpers the render blocks share (scripts/render_docs.mjs and scripts/render/*.mjs):
 * numbers as the docs print them, markdown tables, the "rendered from" line under each block.
 * A renderer that prints a value its own way keeps its own helper, named where it is defined.
 */

export const fixed = (x, digits) => Number(x).toFixed(digits);
export const pct = (fraction, digits = 1) =>
	fraction > 0 && fixed(fraction * 100, digits) === fixed(0, digits)
		? `< ${fixed(1 / 10 ** digits, digits)} %`
		: `${fixed(fraction * 100, digits)} %`;
/** "a, b and c", or the one value with "each" when they print alike. */
export const same_or_list = (values, unit) =>
	new Set(values).size === 1 && values.length > 1 ? `${values[0]}${unit} each` : list(values.map((v) => `${v}${unit}`));
/** 81365 → "81,365" (independent of the locale). */
export const int = (n) => String(Math.round(n)).replace(/\B(?=(\d{3})+(?!\d))/g, ',');
export const sci = (x) => {
	const [m, e] = Number(x).toExponential(2).split('e');
	return `${m}e${e.startsWith('+') ? e.slice(1).padStart(2, '0') : `-${e.slice(1).padStart(2, '0')}`}`;
};
export const range = (values, digits, unit = '') => {
	const lo = fixed(Math.min(...values), digits);
	const hi = fixed(Math.max(...values), digits);
	return lo === hi ? `${lo}${unit}` : `${lo}–${hi}${unit}`;
};
export const short_commit = (c) => `\`${String(c).slice(0, 7)}\``;
export const commit_of = (r) => `${short_commit(r.commit)}${r.dirty ? ' plus uncommitted edits' : ''}`;
export const table = (head, rows) =>
	[`| ${head.join(' | ')} |`, `|${head.map(() => '---').join('|')}|`, ...rows.map((r) => `| ${r.join(' | ')} |`)].join(
		'\n',
	);
export const source = (...paths) =>
	`<sub>Rendered by \`npm run docs\` from ${paths.map((p) => `\`${p}\``).join(', ')}; do not edit.</sub>`;
export const list = (items) =>
	items.length <= 1 ? items.join('') : `${items.slice(0, -1).join(', ')} and ${items.at(-1)}`;
