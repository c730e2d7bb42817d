#!/usr/bin/env node
// Runs a TypeScript entry point of bench/ in Node: `node bench/run.mjs bench/ik.ts [args]`.
// Node 20 cannot strip types itself, so the entry goes through Vite's module runner (the
// TypeScript is transformed once on load; the hot loops then run as plain JavaScript, at
// the same speed as bundled code). The entry exports `main(args: string[])`.
import { resolve } from 'node:path';
import { runnerImport } from 'vite';

const [entry, ...args] = process.argv.slice(2);
if (!entry) {
	console.error('usage: node bench/run.mjs <entry.ts> [args]');
	process.exit(2);
}
const { module } = await runnerImport(resolve(entry));
try {
	process.exitCode = (await module.main(args)) ?? 0;
} catch (error) {
	console.error(`error: ${error instanceof Error ? error.message : error}`);
	process.exitCode = 2;
}
