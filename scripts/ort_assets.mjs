/**
 * A Vite plugin that serves onnxruntime-web's WASM runtimes from the app's own origin:
 * `ort/ort-wasm-simd-threaded.{wasm,mjs}` (the WASM build the decoders start on) and
 * `ort/ort-wasm-simd-threaded.asyncify.{wasm,mjs}` (what the WebGPU build runs on, fetched
 * only when the page probes WebGPU, model/backend.ts) are emitted into the build and
 * answered by the dev server from node_modules, so the page never fetches code from another
 * origin. The decoder worker points both builds' `env.wasm.wasmPaths` at `<base>ort/`.
 * Plain JavaScript so vite.config.ts can import it with its extension (types: ort_assets.d.mts).
 */
import { readFileSync, statSync } from 'node:fs';
import { createRequire } from 'node:module';
import { dirname, join } from 'node:path';

export const ORT_FILES = [
	'ort-wasm-simd-threaded.wasm',
	'ort-wasm-simd-threaded.mjs',
	'ort-wasm-simd-threaded.asyncify.wasm',
	'ort-wasm-simd-threaded.asyncify.mjs',
];
const TYPES = { wasm: 'application/wasm', mjs: 'text/javascript' };

/** node_modules/onnxruntime-web/dist (found through an exported path; package.json is not one). */
export function ort_dist() {
	return dirname(createRequire(import.meta.url).resolve('onnxruntime-web/ort-wasm-simd-threaded.wasm'));
}

/** Bytes of the WASM runtime (the worker reports its download against this: a compressed response does not say). */
export function ort_wasm_bytes() {
	return statSync(join(ort_dist(), ORT_FILES[0])).size;
}

/** The ORT entries that load their WASM glue from wasmPaths (the package's default entries inline it). */
export function ort_wasm_entry() {
	return join(ort_dist(), 'ort.wasm.min.mjs');
}

export function ort_webgpu_entry() {
	return join(ort_dist(), 'ort.webgpu.min.mjs');
}

/** @param {Record<string, string>} headers sent with the dev server's answers (COOP/COEP) */
export function ort_assets(headers) {
	const dist = ort_dist();
	return {
		name: 'motion-lab-ort-assets',
		configureServer(server) {
			server.middlewares.use((request, response, next) => {
				const path = (request.url ?? '').split('?')[0];
				const file = ORT_FILES.find((name) => path.endsWith(`/ort/${name}`));
				if (file === undefined) return next();
				for (const [name, value] of Object.entries(headers)) response.setHeader(name, value);
				response.setHeader('Content-Type', TYPES[file.split('.').pop()]);
				response.end(readFileSync(join(dist, file)));
			});
		},
		generateBundle() {
			for (const file of ORT_FILES)
				this.emitFile({ type: 'asset', fileName: `ort/${file}`, source: readFileSync(join(dist, file)) });
		},
	};
}
