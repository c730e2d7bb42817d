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
	const contents = JSON.parse(readFileSync(join(root, golden.model), 'utf8')).contents;

	// A clip of the dataset skeleton with the project's own synthetic motion: dataset clips are
	// never committed, so the ranking against Python's numbers is checked by tests/web/chmm.test.ts
	// on the golden fixture's poses; here the page's path from an opened file to the panel.
	const clip = { file: 'tests/fixtures/synthetic.bvh', name: 'synthetic.bvh' };

	test('Analyse: a BVH opened by the user is classified: posteriors over every content and a fitted style vector', async ({ page }) => {
		await until(page, () => window.__motionLabAnalyse?.status === 'ready', null, 'the CHMMs did not load');
		await page.getByRole('button', { name: 'Analyse' }).click();
		await page.locator('input[type=file]').setInputFiles(join(root, clip.file));
		await until(page, (name) => window.__motionLabAnalyse.result?.clip === name || window.__motionLabAnalyse.error !== null, clip.name, `${clip.name} was not analysed`);
		const { result, error } = await analyse(page);
		assert(error === null, `analysis failed: ${error}`);
		const total = result.contents.reduce((a, c) => a + c.posterior, 0);
		assert(Math.abs(total - 1) < 1e-9 && result.contents.length === contents.length, `posteriors: ${JSON.stringify(result.contents)}`);
		assert(result.theta.length === golden.clips[0].theta.length && result.theta.every(Number.isFinite), `fitted θ ${JSON.stringify(result.theta)}`);
		const top = await page.locator('.analyse-content').first().textContent();
		assert(top.startsWith(result.contents[0].name), `the panel's first row reads ${JSON.stringify(top)}`);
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
		await page.locator('input[type=file]').setInputFiles(join(root, clip.file));
		await until(page, (name) => lab.clipName === name && lab.playing, clip.name, 'a BVH no longer loads');
	}, { expectedConsole: [/404/] });
}
