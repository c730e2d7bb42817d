/** scripts/results_json.mjs: `doc` as JSON with a final newline (`indent` spaces per level, 0 for one line); throws naming `where` and the key path of a NaN or infinity. */
export function results_json(doc: unknown, where: string, indent?: number): string;
