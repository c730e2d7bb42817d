/** scripts/results_json.mjs: `doc` as indented JSON with a final newline; throws naming `where` and the key path of a NaN or infinity. */
export function results_json(doc: unknown, where: string): string;
