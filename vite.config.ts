import { fileURLToPath } from 'node:url';
import { defineConfig } from 'vite';
import { ort_assets, ort_wasm_bytes, ort_wasm_entry, ort_webgpu_entry } from './scripts/ort_assets.mjs';
import { precompress } from './scripts/precompress.mjs';

// Cross-origin isolation lets onnxruntime-web use threads (SharedArrayBuffer) once models
// land; set in dev and preview alike so both behave as the deployed app will.
const isolation = {
	'Cross-Origin-Opener-Policy': 'same-origin',
	'Cross-Origin-Embedder-Policy': 'require-corp',
};

export default defineConfig({
	root: 'web',
	publicDir: '../public',
	build: {
		outDir: '../dist',
		emptyOutDir: true,
		chunkSizeWarningLimit: 1024, // three.js alone minifies to ~600 kB
	},
	// onnxruntime-web: the WASM runtimes are served by the app itself (scripts/ort_assets.mjs), and
	// the worker imports the ORT builds that load them from there (the WebGPU one lazily). The build writes brotli and
	// gzip copies of its files for static hosts (scripts/precompress.mjs).
	plugins: [
		ort_assets(isolation),
		precompress(fileURLToPath(new URL('node_modules/.cache/motion-lab-precompress', import.meta.url))),
	],
	resolve: { alias: { 'onnxruntime-web/wasm': ort_wasm_entry(), 'onnxruntime-web/webgpu': ort_webgpu_entry() } },
	define: { __ORT_WASM_BYTES__: JSON.stringify(ort_wasm_bytes()) },
	worker: { format: 'es' },
	server: { headers: isolation },
	preview: { headers: isolation },
});
