/**
 * Every results file the benchmarks and checks write goes through here: JSON.stringify would
 * write a NaN or an infinity as `null`, so a broken measurement would read as "no value" in the
 * docs. The refusal names the file and the key path, as training/jsonio.py does for Python's:
 *
 *   writeFileSync(file, results_json(result, 'bench/results/decode.json'));   // "{…}\n"
 *   // Error: bench/results/decode.json: seq120.p50_ms is NaN
 */

/** The key path and value of the first non-finite number in `doc`, depth first, or null. */
function non_finite_path(doc, path) {
	if (typeof doc === 'number') return Number.isFinite(doc) ? null : [path, doc];
	if (doc === null || typeof doc !== 'object') return null;
	for (const [key, value] of Object.entries(doc)) {
		const found = non_finite_path(value, Array.isArray(doc) ? `${path}[${key}]` : path ? `${path}.${key}` : key);
		if (found !== null) return found;
	}
	return null;
}

/**
 * `doc` as JSON text with a final newline; throws naming `where` and the key path of a NaN or infinity.
 * @param {unknown} doc
 * @param {string} where the file, for the message
 * @param {number} [indent] spaces per level (0: one line, for long tables of rows)
 * @returns {string}
 */
export function results_json(doc, where, indent = 1) {
	const found = non_finite_path(doc, '');
	if (found !== null) {
		const [path, value] = found;
		throw new Error(
			`${where}: ${path || 'the document'} is ${Number.isNaN(value) ? 'NaN' : value > 0 ? 'Infinity' : '-Infinity'}`,
		);
	}
	return `${JSON.stringify(doc, null, indent)}\n`;
}
