#!/usr/bin/env node
/**
 * `npm run docs`: renders every measured number in the README and the docs from the results
 * files that the benchmarks and the training commands write. Nothing measured is typed by hand.
 *
 *   node scripts/render_docs.mjs            # rewrite the blocks in place
 *   node scripts/render_docs.mjs --check    # exit 1, naming file and block, if anything differs
 *
 * A block is the text between two marker comments on lines of their own:
 *
 *   <!-- render:decode-table -->
 *   … generated, replaced on every run …
 *   <!-- /render:decode-table -->
 *
 * Its name picks the renderer in BLOCKS below, gathered from the modules in scripts/render/
 * (their shared formatting in render/format.mjs); each renderer reads its results files only:
 *
 *   bench/results/decode.json          npm run bench:decode (render/decode.mjs)
 *   bench/results/ik.json              npm run bench:ik (render/ik.mjs)
 *   bench/results/latent-ik.json       npm run bench:latent-ik (render/latent_ik.mjs)
 *   bench/results/interactive.json, first-frame.json   npm run bench:interactive, bench:first-frame (render/speed.mjs)
 *   docs/results/generative-sanity.json   python -m training sanity --runs runs/finetune (the shipped models; render/generative.mjs)
 *   docs/results/thesis-recipe/generative-sanity.json, dasae-style-size-12min.json   python -m training sanity --out docs/results/thesis-recipe (render/generative.mjs)
 *   docs/results/dataset.json          python -m training prepare (render/dataset.mjs)
 *   docs/results/weight-screen/*.log, plain-code-logs/*.log, checkpoints/<id>/train.log   python -m training train (render/generative.mjs)
 *   public/ik/gp-*.json, public/models/manifest.json   python -m training ikprior / export (render/ik.mjs, render/generative.mjs)
 *   docs/results/rigs-python.json, rigs-web.json   npm run check:rigs (render/rigs.mjs)
 *   docs/results/chmm.json             python -m training chmm (render/chmm.mjs)
 *   docs/results/chmm-missing-pairs.json   python -m training chmm-missing (render/chmm.mjs)
 *   the README's headline              several of the above (render/headline.mjs)
 *
 * Verdicts ("met", "within", "× JDLS") are computed by the renderers from those numbers by the
 * rules written next to them; a goal or threshold is a named constant, never a measurement.
 * The test tests/web/docs_rendered.test.ts calls render_all() and compares with the files.
 */
import { existsSync, readdirSync, readFileSync, writeFileSync } from 'node:fs';
import { join, relative, sep } from 'node:path';
import { fileURLToPath } from 'node:url';
import { CHMM_BLOCKS } from './render/chmm.mjs';
import { DATASET_BLOCKS } from './render/dataset.mjs';
import { DECODE_BLOCKS } from './render/decode.mjs';
import { EVAL_BLOCKS } from './render/eval.mjs';
import { GENERATIVE_BLOCKS } from './render/generative.mjs';
import { HEADLINE_BLOCKS } from './render/headline.mjs';
import { IK_BLOCKS } from './render/ik.mjs';
import { LATENT_IK_BLOCKS } from './render/latent_ik.mjs';
import { RIG_BLOCKS } from './render/rigs.mjs';
import { SPEED_BLOCKS } from './render/speed.mjs';

// ---------------------------------------------------------------------------------------------
// Markdown blocks.

const OPEN = /^<!-- render:([a-z0-9-]+) -->$/;
const CLOSE = /^<!-- \/render:([a-z0-9-]+) -->$/;

/**
 * The render blocks of a markdown text, in order: name, the body between the markers (without
 * the marker lines) and the 1-based line of the opening marker. Throws on unbalanced markers.
 * @param {string} text
 * @param {string} [file] for messages
 * @returns {{ name: string, body: string, line: number }[]}
 */
export function blocks_of(text, file = '(text)') {
	const lines = text.split('\n');
	const blocks = [];
	let open = null;
	lines.forEach((line, i) => {
		const o = OPEN.exec(line);
		const c = CLOSE.exec(line);
		if (o) {
			if (open)
				throw new Error(`${file}:${i + 1}: render:${o[1]} opens inside render:${open.name} (line ${open.line})`);
			open = { name: o[1], line: i + 1, start: i + 1 };
		} else if (c) {
			if (!open || open.name !== c[1]) throw new Error(`${file}:${i + 1}: /render:${c[1]} closes nothing open`);
			blocks.push({ name: open.name, body: lines.slice(open.start, i).join('\n'), line: open.line });
			open = null;
		}
	});
	if (open) throw new Error(`${file}:${open.line}: render:${open.name} is never closed`);
	return blocks;
}

/** Every markdown file that may hold blocks: README.md, docs/**, web/src/ik/README.md. */
export function doc_files(root) {
	const files = ['README.md'];
	const walk = (dir) => {
		for (const entry of readdirSync(join(root, dir), { withFileTypes: true }).sort((a, b) =>
			a.name.localeCompare(b.name),
		)) {
			const path = `${dir}/${entry.name}`;
			if (entry.isDirectory()) walk(path);
			else if (entry.name.endsWith('.md')) files.push(path);
		}
	};
	if (existsSync(join(root, 'docs'))) walk('docs');
	if (existsSync(join(root, 'web/src/ik/README.md'))) files.push('web/src/ik/README.md');
	return files.filter((f) => existsSync(join(root, f)));
}

/**
 * The expected text of every markdown file that holds render blocks, keyed by its path
 * relative to root ('/' separators), with each block's body rendered from the results files.
 * @param {string} root the repository root
 * @returns {Record<string, string>}
 */
export function render_all(root) {
	const ctx = context(root);
	const out = {};
	for (const file of doc_files(root)) {
		const text = readFileSync(join(root, file), 'utf8');
		if (blocks_of(text, file).length === 0) continue;
		out[file] = render_text(text, ctx, file);
	}
	return out;
}

/**
 * One markdown text with its blocks rendered (what render_all does to each file).
 * @param {string} root the repository root
 * @param {string} text
 * @param {string} [file] for messages
 */
export function render_markdown(root, text, file = '(text)') {
	return render_text(text, context(root), file);
}

function render_text(text, ctx, file) {
	const lines = text.split('\n');
	const result = [];
	let inside = null;
	lines.forEach((line, i) => {
		const o = OPEN.exec(line);
		const c = CLOSE.exec(line);
		if (o) {
			const render = BLOCKS[o[1]];
			if (!render)
				throw new Error(`${file}:${i + 1}: no renderer for render:${o[1]} (known: ${Object.keys(BLOCKS).join(', ')})`);
			inside = o[1];
			result.push(line, ...render(ctx).replace(/\n+$/, '').split('\n'));
		} else if (c) {
			inside = null;
			result.push(line);
		} else if (!inside) {
			result.push(line);
		}
	});
	return result.join('\n');
}

// ---------------------------------------------------------------------------------------------
// Results files.

function context(root) {
	const cache = new Map();
	const read = (path, parse) => {
		if (!cache.has(path)) {
			const full = join(root, path);
			cache.set(path, existsSync(full) ? parse(readFileSync(full, 'utf8')) : null);
		}
		return cache.get(path);
	};
	return {
		root,
		/** A JSON file, or null when it does not exist. */
		maybe_json: (path) => read(path, JSON.parse),
		/** A JSON file; throws, naming it and the command that writes it, when missing. */
		json(path, command) {
			const value = read(path, JSON.parse);
			if (value === null) throw new Error(`${path} is missing: it is written by \`${command}\``);
			return value;
		},
		/** A training log (`python -m training train` writes `train.log` in its run folder), parsed. */
		log(path) {
			const value = read(path, parse_log);
			if (value === null) throw new Error(`${path} is missing (a training log)`);
			return value;
		},
		exists: (path) => existsSync(join(root, path)),
	};
}

/**
 * A train.log: the config line and one entry per epoch.
 *   … training <name>: {config json}
 *   … epoch   5    3.9 min  d_a 0.0118  rec 0.4441  delta 0.0862  fool 5.6143  | val rec 0.4631 delta 0.0871
 *   … stopped <name> after epoch 41 (30.0 min); best val rec 0.4219
 */
export function parse_log(text) {
	let config = null;
	const epochs = [];
	for (const line of text.split('\n')) {
		const head = / training [^:]+: (\{.*\})$/.exec(line);
		if (head) {
			config = JSON.parse(head[1]);
			continue;
		}
		const e = / epoch +(\d+) +([\d.]+) min +(.*)\| val (.*)$/.exec(line);
		if (!e) continue;
		const pairs = (s) =>
			Object.fromEntries(
				[...s.matchAll(/([a-z_]+(?: [a-z]+)?) (-?[\d.]+(?:e-?\d+)?)/g)].map((m) => [m[1], Number(m[2])]),
			);
		epochs.push({ epoch: Number(e[1]), minutes: Number(e[2]), train: pairs(e[3]), val: pairs(e[4]) });
	}
	if (!config) throw new Error('not a training log: no "training <name>: {config}" line');
	return { config, epochs };
}

// ---------------------------------------------------------------------------------------------

/** Block name → renderer. */
export const BLOCKS = {
	...HEADLINE_BLOCKS,
	...DECODE_BLOCKS,
	...IK_BLOCKS,
	...LATENT_IK_BLOCKS,
	...GENERATIVE_BLOCKS,
	...DATASET_BLOCKS,
	...RIG_BLOCKS,
	...CHMM_BLOCKS,
	...EVAL_BLOCKS,
	...SPEED_BLOCKS,
};

/**
 * The blocks whose committed text differs from the rendering: [{file, block, line}].
 * @param {string} root
 */
export function differences(root) {
	const out = [];
	for (const [file, expected] of Object.entries(render_all(root))) {
		const actual = readFileSync(join(root, file), 'utf8');
		if (actual === expected) continue;
		const want = blocks_of(expected, file);
		const have = blocks_of(actual, file);
		want.forEach((b, i) => {
			if (have[i]?.body !== b.body) out.push({ file, block: b.name, line: have[i]?.line ?? b.line });
		});
		if (!out.some((d) => d.file === file)) out.push({ file, block: '(outside the blocks)', line: 0 });
	}
	return out;
}

function main() {
	const root = fileURLToPath(new URL('..', import.meta.url));
	const check = process.argv.includes('--check');
	if (check) {
		const diff = differences(root);
		for (const d of diff)
			console.error(`${d.file}:${d.line}: block render:${d.block} differs from its results file; run \`npm run docs\``);
		process.exit(diff.length ? 1 : 0);
	}
	const rendered = render_all(root);
	for (const [file, text] of Object.entries(rendered)) {
		const path = join(root, file);
		if (readFileSync(path, 'utf8') !== text) {
			writeFileSync(path, text);
			console.log(`rendered ${relative(root, path).split(sep).join('/')}`);
		}
	}
	console.log(`${Object.keys(rendered).length} file(s) with render blocks up to date`);
}

if (process.argv[1] && fileURLToPath(import.meta.url) === process.argv[1]) main();
