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

/**
 * A benchmark's machine (bench/conditions.mjs machine_record) in words: "2 × AMD EPYC …, 1-minute
 * load average 0.4 before, 0.9 as it measured and 1.0 after; WASM GEMM 21 GFLOP/s". Files written
 * before machine_record name the same numbers differently (`cores`, `load_average_1min` as a number
 * or { before, after }); they read the same. A `loaded` run says so first.
 */
export const cores_of = (m) => m.cpus ?? m.cores;
const nested_load = (m) => (typeof m.load_average_1min === 'object' ? m.load_average_1min : null);
/** The 1-minute load average as a benchmark run started, in any machine record's spelling. */
export const load_before = (m) => m.load_average_1min_before ?? nested_load(m)?.before ?? m.load_average_1min;

export function machine_text(m) {
	const cores = cores_of(m);
	const before = load_before(m);
	const after = m.load_average_1min_after ?? nested_load(m)?.after;
	const during = m.load_average_1min_measuring;
	// Busy is judged before and as it measured (sampled once the build is done, before the
	// browser's work): the load after the run is mostly the run's own browser
	const peak = Math.max(before, during ?? 0);
	const probes = [
		m.wasm_gemm ? `WASM GEMM ${fixed(m.wasm_gemm.gflops, 1)} GFLOP/s in the page` : null,
		m.js_gemm ? `JavaScript GEMM ${fixed(m.js_gemm.gflops, 2)} GFLOP/s` : null,
	].filter(Boolean);
	return (
		(m.loaded ? '**measured on a loaded machine (--loaded): not representative**; ' : '') +
		`${cores} × ${m.cpu}, 1-minute load average ${fixed(before, 2)} before` +
		(during !== undefined ? `, ${fixed(during, 2)} as it measured` : '') +
		(after !== undefined ? ` and ${fixed(after, 2)} after` : '') +
		(peak > cores / 2
			? ` (busy: other jobs were running, up to ${fixed(peak / cores, 1)} runnable processes per core, so every time here is inflated by waiting for a core)`
			: after !== undefined && after > cores / 2
				? " (the load after is the benchmark's own browser and build: quiet before and as it measured)"
				: '') +
		(m.nice ? `; the benchmark and its browser ran at nice ${m.nice}` : '') +
		(probes.length ? `; ${probes.join(', ')}` : '')
	);
}
