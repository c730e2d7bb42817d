/**
 * Browser tests of the decoding backend's choice (model/backend.ts, the worker's 'probe'),
 * registered into the harness of tests/e2e/run.mjs. The harness's Chromium has no GPU and
 * offers no WebGPU adapter: there the page must stay on WASM without fetching the WebGPU
 * runtime, and a WebGPU asked for by ?backend=webgpu must fail into WASM with a working
 * page. A second Chromium started with --enable-unsafe-webgpu offers SwiftShader's software
 * adapter, so the probe and a forced WebGPU session really run here: the probe must start
 * only after the first frame, time both backends and keep the faster, and decoders on
 * WebGPU must match PyTorch as the WASM ones do.
 */
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { runnerImport } from 'vite';
import { run_in_page } from './explorer.mjs';

const WEBGPU_FILES = /webgpu|asyncify/i; // the lazily imported ORT build and the WASM runtime it runs on

export function register_backend_tests({ test, until, assert, root, launch }) {
	const manifest = JSON.parse(readFileSync(join(root, 'public/models/manifest.json'), 'utf8'));
	const first = manifest.models[0];
	const base = (page) => page.url().split('?')[0];

	const chosen = (page, what) =>
		until(
			page,
			() =>
				window.__motionLabExplorer?.ready &&
				window.__motionLabExplorer.idle &&
				window.__motionLabExplorer.backend.phase === 'chosen',
			null,
			`no decoding backend was chosen ${what}`,
		);
	const choice = async (page) => (await page.evaluate(() => window.__motionLabExplorer.backend)).choice;
	const about_text = async (page) => {
		await page.getByRole('button', { name: 'About' }).click();
		return (await page.locator('.about-panel .backend').textContent()) ?? '';
	};

	/** The shown model's (`model`, a manifest entry) decoder fixture cases (both shapes) run in the page's worker, against PyTorch's outputs. */
	async function decoder_matches_pytorch(page, how, model = first) {
		const { module: fx } = await runnerImport(join(root, 'tests/web/model_fixtures.ts'));
		const fixture = JSON.parse(readFileSync(join(root, `tests/fixtures/models/${model.id}.json`), 'utf8'));
		fx.check_fixture(fixture, model.id);
		let worst = 0;
		for (const c of fixture.decoder) {
			const out = (await run_in_page(page, 'decoder', fx.generate_inputs(c, model.decoder.inputs)))[c.output.name];
			const diff = fx.compare_output(out, c.output),
				D = c.output.dims[2];
			assert(
				diff.dims && diff.sampled <= fx.TOLERANCE && diff.sums <= fx.TOLERANCE * D && diff.absSums <= fx.TOLERANCE * D,
				`${model.id} decoder [${c.batch}, ${c.frames}] ${how} differs from PyTorch: ${JSON.stringify(diff)}`,
			);
			worst = Math.max(worst, diff.sampled);
		}
		return worst;
	}

	/** A page of a Chromium that offers a WebGPU adapter (SwiftShader's), with its errors collected. */
	async function webgpu_page(url) {
		const browser = await launch(['--enable-unsafe-webgpu']);
		const page = await browser.newPage({ viewport: { width: 1100, height: 720 } });
		page.setDefaultTimeout(120_000);
		const problems = [];
		page.on('console', (m) => m.type() === 'error' && problems.push(`console error: ${m.text()}`));
		page.on('pageerror', (error) => problems.push(`uncaught: ${error.message}`));
		const requested = [];
		page.on('request', (r) => requested.push(new URL(r.url()).pathname));
		await page.goto(url);
		return { browser, page, problems, requested };
	}

	test('backend: without a WebGPU adapter the explorer stays on WASM, says why in About, and never fetches the WebGPU runtime', async ({
		page,
	}) => {
		const requested = [];
		page.on('request', (r) => requested.push(new URL(r.url()).pathname));
		await page.goto(`${base(page)}?explore`);
		await chosen(page, 'without an adapter');
		const c = await choice(page);
		assert(
			c.backend === 'wasm' && /no WebGPU adapter/.test(c.failure ?? ''),
			`expected WASM for want of an adapter: ${JSON.stringify(c)}`,
		);
		const text = await about_text(page);
		assert(
			/^Decoding on WASM \(\d+ threads?\)/.test(text) && text.includes('no WebGPU adapter'),
			`the About panel says: ${text}`,
		);
		const gpu = requested.filter((p) => WEBGPU_FILES.test(p));
		assert(gpu.length === 0, `fetched the WebGPU runtime without an adapter: ${gpu.join(', ')}`);
	});

	test('backend: ?backend=webgpu without an adapter falls back to WASM, names the failure, and the decoders still match PyTorch', async ({
		page,
	}) => {
		await page.goto(`${base(page)}?explore&backend=webgpu`);
		await chosen(page, 'for ?backend=webgpu without an adapter');
		const c = await choice(page);
		assert(
			c.backend === 'wasm' && c.requested === 'webgpu' && (c.failure ?? '').length > 0,
			`expected a failed WebGPU and WASM: ${JSON.stringify(c)}`,
		);
		const text = await about_text(page);
		assert(
			text.startsWith('Decoding on WASM') && text.includes('?backend=webgpu') && text.includes(c.failure),
			`the About panel does not name the failure: ${text}`,
		);
		const worst = await decoder_matches_pytorch(page, 'on WASM after the failed WebGPU');
		console.log(`      WebGPU failed with "${c.failure}"; WASM decodes within ${worst.toExponential(1)} of PyTorch`);
	});

	test('backend: with a WebGPU adapter the probe starts after the first frame, times both backends and keeps the faster', async ({
		page,
	}) => {
		const gpu = await webgpu_page(`${base(page)}?explore`);
		try {
			await until(
				gpu.page,
				() => window.__motionLabExplorer?.firstFrameMs != null,
				null,
				'no first frame on the WebGPU browser',
			);
			const early = gpu.requested.filter((p) => WEBGPU_FILES.test(p));
			assert(early.length === 0, `the WebGPU runtime was fetched before the first frame: ${early.join(', ')}`);
			await chosen(gpu.page, 'with an adapter');
			const c = await choice(gpu.page);
			assert(c.adapter !== null && c.failure === null, `the probe did not run: ${JSON.stringify(c)}`);
			const { module: backend } = await runnerImport(join(root, 'web/src/model/backend.ts'));
			const { module: service } = await runnerImport(join(root, 'web/src/model/onnx_service.ts'));
			const [sequence, grid] = c.timings;
			// The grid is timed unless WebGPU was already hopeless on the sequence (onnx_service.ts HOPELESS)
			const hopeless = sequence !== undefined && sequence.webgpuMs > service.HOPELESS * sequence.wasmMs;
			assert(
				sequence?.name === 'sequence' &&
					(hopeless ? c.timings.length === 1 : grid?.name === 'grid') &&
					c.timings.every((t) => t.wasmMs > 0 && t.webgpuMs > 0),
				`expected the sequence, and the grid unless WebGPU was hopeless, timed on both: ${JSON.stringify(c.timings)}`,
			);
			const wins = c.timings.length === 2 && backend.webgpu_wins(c.timings, c.maxDifference);
			assert(c.backend === (wins ? 'webgpu' : 'wasm'), `chose ${c.backend} on ${JSON.stringify(c)}`);
			assert(c.maxDifference <= backend.SAME_POSES, `WebGPU decoded other poses: ${c.maxDifference}`);
			assert(
				gpu.requested.some((p) => p.endsWith('/ort/ort-wasm-simd-threaded.asyncify.wasm')),
				'the WebGPU build’s runtime was not fetched from the app',
			);
			const text = await about_text(gpu.page);
			assert(
				text.includes(c.adapter) &&
					text.includes('a 120-frame sequence') &&
					text.includes('the 25-sequence grid') === c.timings.length > 1,
				`the About panel does not give the timings: ${text}`,
			);
			assert(gpu.problems.length === 0, gpu.problems.join('\n'));
			console.log(`      ${text}`);
		} finally {
			await gpu.browser.close();
		}
	});

	test('backend: ?backend=webgpu on a WebGPU adapter decodes there, matching PyTorch, and so does a model chosen after', async ({
		page,
	}) => {
		const gpu = await webgpu_page(`${base(page)}?explore&backend=webgpu`);
		try {
			await chosen(gpu.page, 'for ?backend=webgpu with an adapter');
			const c = await choice(gpu.page);
			assert(c.backend === 'webgpu' && c.failure === null, `WebGPU was not used: ${JSON.stringify(c)}`);
			const worst = await decoder_matches_pytorch(gpu.page, 'on WebGPU');
			// a decoder loaded after the switch opens on WebGPU too
			const next = manifest.models[1];
			await gpu.page.getByLabel('Model', { exact: true }).selectOption(next.id);
			await until(
				gpu.page,
				(m) =>
					window.__motionLabExplorer.modelId === m &&
					window.__motionLabExplorer.ready &&
					window.__motionLabExplorer.idle,
				next.id,
				`selecting ${next.id} did not finish`,
			);
			const worstNext = await decoder_matches_pytorch(gpu.page, 'on WebGPU, loaded after the switch', next);
			assert(gpu.problems.length === 0, gpu.problems.join('\n'));
			console.log(
				`      WebGPU (${c.adapter}) decodes within ${worst.toExponential(1)} of PyTorch (${next.id}, loaded after: ${worstNext.toExponential(1)})`,
			);
		} finally {
			await gpu.browser.close();
		}
	});
}
