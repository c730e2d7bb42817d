/**
 * Browser tests of the Analyse panel (ui/analyse/, model/chmm.ts), registered into the harness
 * of tests/e2e/run.mjs. `window.__motionLabAnalyse` is its test hook (ui/analyse/test_hook.ts).
 * The expected numbers are Python's, from tests/fixtures/chmm_golden.json
 * (`python -m training chmm-fixtures`).
 */
import { readFileSync } from 'node:fs';
import { mkdir, writeFile } from 'node:fs/promises';
import { join } from 'node:path';

const analyse = (page) => page.evaluate(() => {
	const h = window.__motionLabAnalyse;
	return h ? { open: h.open, status: h.status, reason: h.reason, result: h.result, error: h.error, buttonDisabled: h.buttonDisabled } : null;
});

export function register_analyse_tests({ test, until, assert, root, artifacts }) {
	const golden = JSON.parse(readFileSync(join(root, 'tests/fixtures/chmm_golden.json'), 'utf8'));
	const manifest = JSON.parse(readFileSync(join(root, 'public/models/manifest.json'), 'utf8'));
	const bvh = golden.bvh;
	const contents = JSON.parse(readFileSync(join(root, golden.model), 'utf8')).contents;

	test('Analyse: a test clip opened as BVH ranks its true content first, with Python\'s posteriors', async ({ page }) => {
		await until(page, () => window.__motionLabAnalyse?.status === 'ready', null, 'the CHMMs did not load');
		await page.getByRole('button', { name: 'Analyse' }).click();
		await page.locator('input[type=file]').setInputFiles(join(root, bvh.file));
		await until(page, (name) => window.__motionLabAnalyse.result?.clip === name, bvh.name, `${bvh.name} was not analysed`);
		const { result } = await analyse(page);
		assert(result.contents[0].name === bvh.content, `ranked first: ${result.contents[0].name}, expected ${bvh.content}`);
		for (const c of result.contents) {
			const want = bvh.posterior[contents.indexOf(c.name)];
			assert(Math.abs(c.posterior - want) <= 1e-6, `${c.name}: posterior ${c.posterior}, Python ${want}`);
		}
		bvh.theta.forEach((want, i) => assert(Math.abs(result.theta[i] - want) <= 1e-6 * Math.max(1, Math.abs(want)),
			`fitted θ ${JSON.stringify(result.theta)}, Python ${JSON.stringify(bvh.theta)}`));
		const top = await page.locator('.analyse-content').first().textContent();
		assert(top.startsWith(bvh.content), `the panel's first row reads ${JSON.stringify(top)}`);
		assert(!result.outOfSet, `a test clip of a trained content was flagged unfamiliar: ${result.bestPerFrame} < ${result.threshold}`);
		await mkdir(artifacts, { recursive: true });
		await writeFile(join(artifacts, 'analyse.png'), await page.screenshot());
	});

	test('Analyse: classifies the explorer\'s DASAE transfer on screen', async ({ page }) => {
		const model = manifest.models.find((m) => m.kind === 'dasae');
		assert(model, 'no DASAE model in the manifest');
		await page.goto(new URL(`?explore=${model.id}`, page.url()).href);
		await until(page, () => window.__motionLabExplorer?.ready, null, 'the explorer did not open');
		await page.getByRole('tab', { name: 'Transfer' }).click();
		await until(page, () => window.__motionLabExplorer.views.length === 3 && window.__motionLabExplorer.idle, null, 'Transfer did not decode');
		await until(page, () => window.__motionLabAnalyse?.status === 'ready', null, 'the CHMMs did not load');
		await page.getByRole('button', { name: 'Analyse' }).click();
		await until(page, () => window.__motionLabAnalyse.result !== null || window.__motionLabAnalyse.error !== null, null, 'the transfer was not analysed');
		const { result, error } = await analyse(page);
		assert(error === null, `analysis failed: ${error}`);
		const total = result.contents.reduce((a, c) => a + c.posterior, 0);
		assert(Math.abs(total - 1) < 1e-9 && result.contents.length === 10, `posteriors: ${JSON.stringify(result.contents)}`);
		console.log(`      transfer on screen (${result.clip}): ${result.contents[0].name} ${(100 * result.contents[0].posterior).toFixed(1)} %, best style ${result.contents[0].bestStyle}`);
	});

	test('Analyse: a missing or corrupt CHMM file disables Analyse with the reason, and the rest of the app works', async ({ page }) => {
		const unavailable = async (body, status) => {
			await page.unroute('**/chmm/chmm-d2.json');
			await page.route('**/chmm/chmm-d2.json', (route) => route.fulfill({ status, contentType: 'application/json', body }));
			await page.reload();
			await until(page, () => window.__motionLabAnalyse?.status === 'unavailable', null, `Analyse stayed available with HTTP ${status}`);
			const state = await analyse(page);
			const title = await page.getByRole('button', { name: 'Analyse' }).getAttribute('title');
			assert(state.buttonDisabled && title.startsWith('Analyse is unavailable: '), `state: ${JSON.stringify(state)}, title ${JSON.stringify(title)}`);
			return state.reason;
		};
		const missing = await unavailable('not found', 404);
		assert(missing.includes('chmm-d2.json: HTTP 404'), `reason for a missing file: ${missing}`);
		const corrupt = await unavailable('{"corrupt": true}', 200);
		assert(/chmm-d2\.json: sha256 .* does not match/.test(corrupt), `reason for a corrupt file: ${corrupt}`);
		await page.locator('input[type=file]').setInputFiles(join(root, bvh.file));
		await until(page, (name) => lab.clipName === name && lab.playing, bvh.name, 'a BVH no longer loads');
	}, { expectedConsole: [/404/] });
}
