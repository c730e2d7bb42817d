import { defineConfig } from 'vite';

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
	server: { headers: isolation },
	preview: { headers: isolation },
});
