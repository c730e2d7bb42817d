/**
 * The built site from a static host that sends no cross-origin-isolation headers
 * (scripts/static_server.mjs with `isolation: false`), registered into the harness of
 * tests/e2e/run.mjs: the precompressed files arrive with Content-Encoding, the page is not
 * cross-origin isolated, and the explorer still decodes a motion, on one WASM thread.
 */
export function register_deploy_tests({ test, until, assert, plainUrl }) {
	test('deploy: a host without COOP/COEP serves the precompressed site and the explorer decodes on one thread', async ({
		page,
	}) => {
		const responses = [];
		page.on('response', (r) => responses.push(r));
		const document = await page.goto(`${plainUrl()}?explore`);
		const headers = document.headers();
		assert(
			!('cross-origin-embedder-policy' in headers) && !('cross-origin-opener-policy' in headers),
			`isolation headers sent: ${JSON.stringify(headers)}`,
		);
		await until(
			page,
			() => window.__motionLabExplorer?.ready && window.__motionLabExplorer.idle,
			null,
			'the explorer did not decode',
		);
		const h = await page.evaluate(() => ({
			isolated: window.__motionLabExplorer.isolated,
			threads: window.__motionLabExplorer.threads,
			views: window.__motionLabExplorer.views,
			frames: window.__motionLabExplorer.frames,
			positions: window.__motionLabExplorer.positions(),
		}));
		assert(
			!h.isolated && h.threads === 1,
			`expected one thread without isolation: ${JSON.stringify({ isolated: h.isolated, threads: h.threads })}`,
		);
		assert(
			h.views.length === 1 && h.positions.length > 0 && h.positions.every(Number.isFinite),
			`no decoded motion: ${h.views.length} views, ${h.positions.length} numbers`,
		);
		const wasm = responses.find((r) => r.url().endsWith('/ort/ort-wasm-simd-threaded.wasm'));
		assert(wasm !== undefined, 'the WASM runtime was not fetched');
		const encoding = (await wasm.allHeaders())['content-encoding'];
		assert(encoding === 'br', `the WASM runtime came with Content-Encoding ${encoding}, not br`);
		const decoder = responses.find((r) => r.url().endsWith('.decoder.onnx'));
		assert(
			decoder && (await decoder.allHeaders())['content-encoding'] === 'br',
			'the decoder was not sent precompressed',
		);
	});

	test('deploy: a visit that only views does not download the model runtime; the pointer on the toolbar starts it', async ({
		page,
	}) => {
		const requested = [];
		page.on('request', (r) => requested.push(new URL(r.url()).pathname));
		await page.goto(plainUrl());
		await until(page, () => lab.referenceShown && lab.renderedFrames > 0, null, 'the reference pose never rendered');
		await page.waitForLoadState('networkidle'); // anything started at load has been requested by now
		const early = requested.filter((p) => p.includes('/ort/') || p.endsWith('.onnx') || p.includes('.atlas.'));
		assert(early.length === 0, `a viewer-only visit fetched ${early.join(', ')}`);
		await page.getByRole('button', { name: 'Explore' }).hover();
		await until(
			page,
			() => performance.getEntriesByType('resource').some((e) => e.name.endsWith('.decoder.onnx')),
			null,
			'the pointer on the toolbar did not start loading the default model',
		);
		await page.getByRole('button', { name: 'Explore' }).click();
		await until(
			page,
			() => window.__motionLabExplorer?.ready && window.__motionLabExplorer.idle,
			null,
			'the explorer did not decode after warming',
		);
		const fetched = requested.filter((p) => p.endsWith('/ort/ort-wasm-simd-threaded.wasm'));
		assert(fetched.length === 1, `the WASM runtime was fetched ${fetched.length} times`);
	});
}
