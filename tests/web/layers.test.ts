/**
 * The layers of web/src (docs/architecture.md, "The layers"), read from every import of every file:
 *
 *   math, fields  ←  io  ←  skeleton  ←  model, ik, retarget  ←  render  ←  ui  ←  main
 *
 * A file may import only from its own layer or from layers to its left; `model`, `ik` and
 * `retarget` sit side by side and do not import each other. Type-only imports count (they
 * are still a dependency of the design), and so do `new URL('…', import.meta.url)` references (the
 * explorer's worker) and dynamic `import()`. No file reaches itself through its imports (no import
 * circles, type-only ones included); the test hooks (ui/hooks/) are installed by main.ts and
 * imported by nothing else; the layers below render hold no DOM code (no document, window,
 * localStorage or HTML elements: that is render's and ui's).
 */
import { readdirSync, readFileSync, statSync } from 'node:fs';
import { dirname, extname, join, posix, relative, sep } from 'node:path';
import { describe, expect, it } from 'vitest';
import { repo } from './fixtures';

const SRC = repo('web/src');

/** Rank of each layer: a file may import layers of its rank or lower. */
const RANK: Record<string, number> = {
	math: 0,
	fields: 0,
	io: 1,
	skeleton: 2,
	model: 3,
	ik: 3,
	retarget: 3,
	render: 4,
	ui: 5,
	main: 6,
};
/** Layers of one rank that still must not import each other. */
const APART: [string, string][] = [
	['model', 'ik'],
	['retarget', 'model'],
	['retarget', 'ik'],
];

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
	target: string; // the imported file, relative to web/src ('ui/state.ts')
	from: string;
	to: string;
}

const posix_path = (path: string): string => relative(SRC, path).split(sep).join(posix.sep);

function edges(): Edge[] {
	return files(SRC).flatMap((file) =>
		specifiers(readFileSync(file, 'utf8'))
			.filter((spec) => spec.startsWith('.'))
			.map((spec) => {
				const path = join(dirname(file), spec);
				return {
					file: posix_path(file),
					spec,
					target: posix_path(extname(path) === '' ? `${path}.ts` : path),
					from: layer_of(file),
					to: layer_of(path),
				};
			}),
	);
}

/** The import circles a depth-first walk meets, each as a → b → … → a. */
function circles(graph: Map<string, string[]>): string[][] {
	const done = new Set<string>(),
		path: string[] = [],
		found: string[][] = [];
	const visit = (v: string): void => {
		if (path.includes(v)) found.push([...path.slice(path.indexOf(v)), v]);
		if (done.has(v) || path.includes(v)) return;
		path.push(v);
		for (const w of graph.get(v) ?? []) visit(w);
		path.pop();
		done.add(v);
	};
	for (const v of [...graph.keys()].sort()) visit(v);
	return found;
}

/** What a file holds once its comments are gone (blanked, so lines keep their numbers). */
const code_of = (source: string): string =>
	source.replace(/\/\*[\s\S]*?\*\//g, (c) => c.replace(/[^\n]/g, '')).replace(/(^|[^:'"`])\/\/.*$/gm, '$1');

/** Why an import breaks the layering, or null. */
function violation(e: Edge): string | null {
	const what = `web/src/${e.file} imports '${e.spec}' (layer ${e.to})`;
	if (!(e.from in RANK)) return `web/src/${e.file}: '${e.from}' is not a layer (${Object.keys(RANK).join(', ')})`;
	if (!(e.to in RANK)) return `${what}: '${e.to}' is not a layer`;
	if (e.from === e.to) return null;
	if (APART.some(([a, b]) => (e.from === a && e.to === b) || (e.from === b && e.to === a))) {
		return `${what}: ${e.from} and ${e.to} must not import each other`;
	}
	if (RANK[e.to] > RANK[e.from])
		return `${what}: ${e.from} may import only ${
			Object.keys(RANK)
				.filter((k) => RANK[k] <= RANK[e.from] && k !== e.from)
				.join(', ') || 'nothing else'
		}`;
	return null;
}

describe('the layers of web/src', () => {
	const all = edges();

	it('reads the imports it checks', () => {
		expect(all.length).toBeGreaterThan(100);
		for (const name of ['math', 'io', 'skeleton', 'model', 'ik', 'render', 'ui', 'main'])
			expect(
				all.some((e) => e.from === name),
				name,
			).toBe(true);
		expect(
			specifiers(
				"import type { A } from './a';\nimport { b,\n  c } from '../b';\nexport { d } from './d';\nimport './e.css';\n" +
					"const w = new URL('../w.ts', import.meta.url);\n// import { x } from './commented';\nconst f = import('./f');",
			),
		).toEqual(['./a', '../b', './d', './e.css', './f', '../w.ts']);
	});

	it('every import goes to the same layer or one to its left (math, fields ← io ← skeleton ← model, ik ← render ← ui ← main)', () => {
		expect(all.map(violation).filter((v) => v !== null)).toEqual([]);
	});

	it('math and fields import nothing of the project but each other', () => {
		const low = all.filter((e) => RANK[e.from] === 0);
		expect(low.filter((e) => RANK[e.to] !== 0).map((e) => `${e.file} → ${e.spec}`)).toEqual([]);
	});

	it('no file reaches itself through its imports (no import circles)', () => {
		const graph = new Map<string, string[]>();
		for (const e of all) graph.set(e.file, [...(graph.get(e.file) ?? []), e.target]);
		expect(circles(graph).map((c) => c.map((f) => `web/src/${f}`).join(' → '))).toEqual([]);
		expect(
			circles(
				new Map([
					['a', ['b']],
					['b', ['c']],
					['c', ['a']],
					['d', ['a']],
				]),
			),
		).toEqual([['a', 'b', 'c', 'a']]);
		expect(all.find((e) => e.file === 'ui/state.ts' && e.spec === './mapping/mapping_state')?.target).toBe(
			'ui/mapping/mapping_state.ts',
		);
	});

	it('the test hooks (ui/hooks/) are installed by main.ts and imported by nothing else', () => {
		const hooks = all.filter((e) => e.target.startsWith('ui/hooks/'));
		expect(hooks.length).toBeGreaterThanOrEqual(3);
		expect(
			hooks
				.filter((e) => e.file !== 'main.ts' && !e.file.startsWith('ui/hooks/'))
				.map((e) => `web/src/${e.file} imports '${e.spec}'`),
		).toEqual([]);
	});

	it('the layers below render hold no DOM code', () => {
		const dom = /\b(?:document|window|localStorage)\s*\.|\bHTML\w*Element\b/;
		const found = files(SRC)
			.filter((file) => RANK[layer_of(file)] < RANK.render)
			.flatMap((file) =>
				code_of(readFileSync(file, 'utf8'))
					.split('\n')
					.map((line, i) => (dom.test(line) ? `web/src/${posix_path(file)}:${i + 1}: ${line.trim()}` : null))
					.filter((v) => v !== null),
			);
		expect(found).toEqual([]);
		expect(code_of('const a = 1; // window.x\n/* document.body */ const u = "http://x";')).toBe(
			'const a = 1; \n const u = "http://x";',
		);
	});
});
