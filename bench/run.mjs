#!/usr/bin/env node
// Runs a TypeScript entry point of bench/ in Node: `node bench/run.mjs bench/ik.ts [args]`.
// Node 20 cannot strip types itself, so the entry is bundled first with Vite (Rolldown, the
// bundler of `npm run build`) into bench/.cache/<name>.mjs and imported from there: one
// scope-hoisted module, as the browser runs it. (Vite's module runner, used here before,
// turns every imported binding into a getter on a module object, so a loop bound like
// EFFECTOR_COUNT costs a property read per iteration; the IK kernels ran up to 2× slower
// than bundled code, unevenly across solvers.) Packages (three, closed-chain-ik) stay
// imports from node_modules; each module keeps its own import.meta.url. The entry exports
// `main(args: string[])`.
import { basename, dirname, extname, join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
import { build } from 'vite';

const [entry, ...args] = process.argv.slice(2);
if (!entry) {
	console.error('usage: node bench/run.mjs <entry.ts> [args]');
	process.exit(2);
}
const source = resolve(entry);
const outDir = join(dirname(source), '.cache');
const file = `${basename(source, extname(source))}.mjs`;

/** import.meta.url of every bundled module stays the URL of its source file (bench/ik.ts finds the repository by it). */
const own_import_meta_url = {
	name: 'own-import-meta-url',
	transform(code, id) {
		if (!code.includes('import.meta.url') || id.includes('/node_modules/')) return null;
		return {
			code: code.replaceAll('import.meta.url', JSON.stringify(pathToFileURL(id.split('?')[0]).href)),
			map: null,
		};
	},
};

await build({
	configFile: false,
	logLevel: 'warn',
	root: dirname(source),
	plugins: [own_import_meta_url],
	build: {
		ssr: source,
		outDir,
		emptyOutDir: false,
		minify: false,
		sourcemap: false,
		rollupOptions: { output: { entryFileNames: file, format: 'es' } },
	},
});
const module = await import(pathToFileURL(join(outDir, file)).href);
try {
	process.exitCode = (await module.main(args)) ?? 0;
} catch (error) {
	console.error(`error: ${error instanceof Error ? error.message : error}`);
	process.exitCode = 2;
}
