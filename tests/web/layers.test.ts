/**
 * The layers of web/src (DESIGN.md §1), read from every import of every file:
 *
 *   math, fields  ←  io  ←  skeleton  ←  model, ik, retarget  ←  render  ←  ui  ←  main
 *
 * A file may import only from its own layer or from layers to its left; `model`, `ik` and
 * `retarget` sit side by side and do not import each other. Type-only imports count (they
 * are still a dependency of the design), and so do `new URL('…', import.meta.url)` references (the
 * explorer's worker) and dynamic `import()`.
 */
import { readdirSync, readFileSync, statSync } from 'node:fs';
import { dirname, join, posix, relative, sep } from 'node:path';
import { describe, expect, it } from 'vitest';
import { repo } from './fixtures';

const SRC = repo('web/src');

/** Rank of each layer: a file may import layers of its rank or lower. */
const RANK: Record<string, number> = { math: 0, fields: 0, io: 1, skeleton: 2, model: 3, ik: 3, retarget: 3, render: 4, ui: 5, main: 6 };
/** Layers of one rank that still must not import each other. */
const APART: [string, string][] = [['model', 'ik'], ['retarget', 'model'], ['retarget', 'ik']];

function files(folder: string): string[] {
	return readdirSync(folder).flatMap((name) => {
		const path = join(folder, name);
		return statSync(path).isDirectory() ? files(path) : /\.ts$/.test(name) ? [path] : [];
	});
}

/** The layer of a path under web/src: its first folder, or the file's stem at the top (main.ts, fields.ts). */
function layer_of(path: string): string {
	const parts = relative(SRC, path).split(sep);
	return parts.length === 1 ? parts[0].replace(/\.[^.]+$/, '') : parts[0];
}

/** Every module specifier a source file refers to. */
function specifiers(source: string): string[] {
	const text = source.replace(/\/\*[\s\S]*?\*\//g, '').replace(/^\s*\/\/.*$/gm, '');
	const patterns = [
		/^\s*(?:import|export)\s+(?:type\s+)?[^'";]*?\bfrom\s*['"]([^'"]+)['"]/gm, // import … from '…', export … from '…'
		/^\s*import\s*['"]([^'"]+)['"]/gm, // import './style.css'
		/\bimport\s*\(\s*['"]([^'"]+)['"]\s*\)/g, // import('…')
		/\bnew\s+URL\s*\(\s*['"]([^'"]+)['"]\s*,\s*import\.meta\.url\s*\)/g, // new URL('…', import.meta.url)
	];
	return patterns.flatMap((re) => Array.from(text.matchAll(re), (m) => m[1]));
}

interface Edge {
	file: string; // relative to web/src
	spec: string;
	from: string;
	to: string;
}

function edges(): Edge[] {
	return files(SRC).flatMap((file) => specifiers(readFileSync(file, 'utf8'))
		.filter((spec) => spec.startsWith('.'))
		.map((spec) => ({
			file: relative(SRC, file).split(sep).join(posix.sep), spec,
			from: layer_of(file), to: layer_of(join(dirname(file), spec)),
		})));
}

/** Why an import breaks the layering, or null. */
function violation(e: Edge): string | null {
	const what = `web/src/${e.file} imports '${e.spec}' (layer ${e.to})`;
	if (!(e.from in RANK)) return `web/src/${e.file}: '${e.from}' is not a layer (${Object.keys(RANK).join(', ')})`;
	if (!(e.to in RANK)) return `${what}: '${e.to}' is not a layer`;
	if (e.from === e.to) return null;
	if (APART.some(([a, b]) => (e.from === a && e.to === b) || (e.from === b && e.to === a))) {
		return `${what}: ${e.from} and ${e.to} must not import each other`;
	}
	if (RANK[e.to] > RANK[e.from]) return `${what}: ${e.from} may import only ${Object.keys(RANK).filter((k) => RANK[k] <= RANK[e.from] && k !== e.from).join(', ') || 'nothing else'}`;
	return null;
}

describe('the layers of web/src', () => {
	const all = edges();

	it('reads the imports it checks', () => {
		expect(all.length).toBeGreaterThan(100);
		for (const name of ['math', 'io', 'skeleton', 'model', 'ik', 'render', 'ui', 'main']) expect(all.some((e) => e.from === name), name).toBe(true);
		expect(specifiers("import type { A } from './a';\nimport { b,\n  c } from '../b';\nexport { d } from './d';\nimport './e.css';\n" +
			"const w = new URL('../w.ts', import.meta.url);\n// import { x } from './commented';\nconst f = import('./f');"))
			.toEqual(['./a', '../b', './d', './e.css', './f', '../w.ts']);
	});

	it('every import goes to the same layer or one to its left (math, fields ← io ← skeleton ← model, ik ← render ← ui ← main)', () => {
		expect(all.map(violation).filter((v) => v !== null)).toEqual([]);
	});

	it('math and fields import nothing of the project but each other', () => {
		const low = all.filter((e) => RANK[e.from] === 0);
		expect(low.filter((e) => RANK[e.to] !== 0).map((e) => `${e.file} → ${e.spec}`)).toEqual([]);
	});
});
