/**
 * The docs quote no number by hand: every measured number in README.md, docs/**.md and
 * web/src/ik/README.md sits in a render block that scripts/render_docs.mjs (`npm run docs`)
 * fills from its results file (bench/results/, docs/results/, public/). These tests fail
 * when the committed text differs from the rendering, and when a relative link points to a
 * file or heading that does not exist.
 */
import { existsSync, readFileSync, statSync } from 'node:fs';
import { dirname, join, posix } from 'node:path';
import { fileURLToPath } from 'node:url';
import { describe, expect, it } from 'vitest';
import { BLOCKS, blocks_of, doc_files, render_all, render_markdown } from '../../scripts/render_docs.mjs';

const ROOT = fileURLToPath(new URL('../../', import.meta.url));
const read = (file: string): string => readFileSync(join(ROOT, file), 'utf8');

describe('render blocks (npm run docs)', () => {
	const rendered = render_all(ROOT);

	it('every block in the docs matches what its results file renders', () => {
		const problems: string[] = [];
		for (const [file, expected] of Object.entries(rendered)) {
			const actual = read(file);
			if (actual === expected) continue;
			const have = blocks_of(actual, file);
			const want = blocks_of(expected, file);
			want.forEach((block, i) => {
				if (have[i]?.body !== block.body) {
					const got = (have[i]?.body ?? '').split('\n');
					const line = block.body.split('\n').findIndex((l, j) => l !== got[j]);
					problems.push(
						`${file}:${have[i]?.line ?? block.line}: block render:${block.name} differs from what its results file renders; run \`npm run docs\`\n` +
							`    committed: ${got[line] ?? '(missing)'}\n    rendered:  ${block.body.split('\n')[line]}`,
					);
				}
			});
			if (!problems.some((p) => p.startsWith(`${file}:`)))
				problems.push(`${file}: differs outside its render blocks; run \`npm run docs\``);
		}
		expect(problems, problems.join('\n')).toEqual([]);
	});

	it('finds blocks in the README and the docs, and a renderer for every block', () => {
		expect(Object.keys(rendered)).toContain('README.md');
		for (const file of doc_files(ROOT)) {
			for (const block of blocks_of(read(file), file))
				expect(Object.keys(BLOCKS), `${file}:${block.line}`).toContain(block.name);
		}
	});

	it('is idempotent: rendering the rendered text changes nothing', () => {
		for (const [file, text] of Object.entries(rendered)) expect(render_markdown(ROOT, text, file), file).toBe(text);
	});

	it('names the file and the block when a rendered number is edited by hand', () => {
		const [file, text] = Object.entries(rendered).find(([, t]) => /\d/.test(blocks_of(t)[0]?.body ?? ''))!;
		const block = blocks_of(text, file)[0];
		const edited = text.replace(
			block.body,
			block.body.replace(/\d/, (d) => String((Number(d) + 1) % 10)),
		);
		expect(edited).not.toBe(text);
		expect(render_markdown(ROOT, edited, file)).toBe(text);
	});
});

/** GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens. */
function slug(heading: string): string {
	return heading
		.trim()
		.toLowerCase()
		.replace(/[`*_]/g, '')
		.replace(/\[([^\]]*)\]\([^)]*\)/g, '$1')
		.replace(/[^\p{L}\p{N}\s-]/gu, '')
		.replace(/\s/g, '-');
}

function anchors(markdown: string): Set<string> {
	const seen = new Map<string, number>();
	const out = new Set<string>();
	for (const line of strip_code(markdown).split('\n')) {
		const m = /^#{1,6}\s+(.*?)\s*#*\s*$/.exec(line);
		if (!m) continue;
		const base = slug(m[1]);
		const n = seen.get(base) ?? 0;
		seen.set(base, n + 1);
		out.add(n === 0 ? base : `${base}-${n}`);
	}
	return out;
}

/** The text without fenced code blocks and inline code, where link syntax means nothing. */
function strip_code(markdown: string): string {
	return markdown.replace(/^(```|~~~)[\s\S]*?^\1[^\n]*$/gm, '').replace(/`[^`\n]*`/g, '');
}

describe('links in the docs', () => {
	const files = [...doc_files(ROOT), ...['public/README.md'].filter((f) => existsSync(join(ROOT, f)))];

	it('every relative link in README.md, docs/**.md, web/src/ik/README.md and public/README.md points to an existing file (and heading)', () => {
		const broken: string[] = [];
		let checked = 0;
		for (const file of files) {
			const text = strip_code(read(file));
			const targets = [
				...[...text.matchAll(/!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+"[^"]*")?\s*\)/g)].map((m) => m[1]),
				...[...text.matchAll(/^\s*\[[^\]]+\]:\s*(\S+)/gm)].map((m) => m[1]),
			];
			for (const target of targets) {
				if (/^[a-z][a-z0-9+.-]*:/i.test(target)) continue; // http:, https:, mailto:
				const [path, anchor] = target.split('#');
				const resolved = path === '' ? file : posix.normalize(posix.join(posix.dirname(file), decodeURI(path)));
				checked++;
				if (resolved.startsWith('..') || !existsSync(join(ROOT, resolved))) {
					broken.push(`${file}: link to ${target} → ${resolved} does not exist`);
					continue;
				}
				if (
					anchor &&
					resolved.endsWith('.md') &&
					statSync(join(ROOT, resolved)).isFile() &&
					!anchors(read(resolved)).has(anchor)
				) {
					broken.push(`${file}: link to ${target}: ${resolved} has no heading #${anchor}`);
				}
			}
		}
		expect(checked).toBeGreaterThan(0);
		expect(broken, broken.join('\n')).toEqual([]);
	});

	it('checks the files it should', () => {
		expect(files).toContain('README.md');
		expect(files).toContain('docs/training.md');
		expect(dirname(files[0])).toBe('.');
	});
});
