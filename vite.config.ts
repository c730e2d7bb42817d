import { defineConfig } from 'vite';
import { ort_assets, ort_wasm_entry } from './scripts/ort_assets.mjs';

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
	// onnxruntime-web: the WASM runtime is served by the app itself (scripts/ort_assets.mjs), and
	// the worker imports the ORT build that loads it from there.
	plugins: [ort_assets(isolation)],
	resolve: { alias: { 'onnxruntime-web/wasm': ort_wasm_entry() } },
	worker: { format: 'es' },
	server: { headers: isolation },
	preview: { headers: isolation },
});
