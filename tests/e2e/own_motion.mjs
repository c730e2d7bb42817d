/**
 * A user's own motion in Chromium (issue 13): a Mixamo-named clip retargeted, its mapping
 * dialog, the IK-edited clip exported on the Mixamo skeleton and read back; the dataset's
 * skeleton with other bone lengths loading with every dataset feature. Registered by
 * tests/e2e/run.mjs.
 */
import { readFile } from 'node:fs/promises';
import { join } from 'node:path';

/** Joint names, frame time and each frame's first three channels (the root's position) of a BVH text. */
function read_bvh(text) {
	const lines = text.split('\n');
	const names = lines.filter((l) => /^\s*(ROOT|JOINT) /.test(l)).map((l) => l.trim().split(/\s+/)[1]);
	const motion = lines.findIndex((l) => l.trim() === 'MOTION');
	const frameTime = Number(lines[motion + 2].split(':')[1]);
	const rows = lines.slice(motion + 3).filter((l) => l.trim() !== '').map((l) => l.trim().split(/\s+/).slice(0, 3).map(Number));
	return { names, frameTime, rows };
}

export function register_own_motion_tests({ test, until, assert, root }) {
	const fixture = (name) => join(root, 'tests/fixtures/retarget', name);
	const open = (page, file) => page.locator('input[type=file][aria-label="BVH file"]').setInputFiles(file);

	test('own motion: a Mixamo clip is retargeted, its mapping shown, and the IK-edited clip exported on the Mixamo skeleton', async ({ page }) => {
		await until(page, () => lab.referenceShown, null, 'the app did not start');
		await open(page, fixture('mixamo-tpose.bvh'));
		await until(page, () => lab.clipName === 'mixamo-tpose.bvh' && lab.datasetSkeleton && lab.poseDim === 67, null,
			'the Mixamo clip was not retargeted onto the dataset skeleton');
		await page.keyboard.press('Space'); // paused: a software-rendered playing clip keeps a loaded machine's page busy
		const panel = await page.locator('.clip-panel').textContent();
		assert(panel.includes('Retargeted onto the dataset skeleton') && panel.includes('21 joints mapped'), `clip panel reads ${panel}`);
		assert((await page.evaluate(() => window.__motionLab.jointCount)) === 25, 'the viewport does not show the Mixamo rig');

		await page.getByRole('button', { name: 'Joint mapping…' }).click();
		const dialog = page.getByRole('dialog', { name: 'Joint mapping' });
		await dialog.waitFor();
		const unmapped = await dialog.locator('.mapping-unmapped').textContent();
		assert(unmapped.includes('mixamorig:Spine1') && unmapped.includes('mixamorig:HeadTop_End'), `unmapped reads ${unmapped}`);
		const chest = await dialog.locator('select[data-joint="Chest"]').inputValue();
		assert(chest === 'mixamorig:Spine2', `Chest maps to ${chest}`);
		await dialog.getByRole('button', { name: 'Close' }).click();

		await page.getByRole('button', { name: 'IK' }).click();
		await until(page, () => window.__motionLabIK?.active, null, 'IK mode did not start on the retargeted clip');
		const download = page.waitForEvent('download');
		await page.getByRole('button', { name: 'Export on own skeleton' }).click();
		const file = await download;
		assert(file.suggestedFilename() === 'mixamo-tpose-ik_own-skeleton.bvh', `download named ${file.suggestedFilename()}`);
		const exported = read_bvh(await readFile(await file.path(), 'utf8'));
		const source = read_bvh(await readFile(fixture('mixamo-tpose.bvh'), 'utf8'));
		assert(exported.names.join() === source.names.join(), `exported joints ${exported.names.length}, source ${source.names.length}`);
		assert(Math.abs(exported.frameTime - source.frameTime) < 1e-6, `frame time ${exported.frameTime}, source ${source.frameTime}`);
		const travel = ({ rows }) => rows[rows.length - 1].map((v, k) => v - rows[0][k]);
		const [a, b] = [travel(exported), travel(source)];
		assert(a.every((v, k) => Math.abs(v - b[k]) < 0.01), `root travel ${a} on export, ${b} in the source`);

		await page.getByRole('button', { name: 'Done' }).click();
		await open(page, { name: 'reimported.bvh', mimeType: 'text/plain', buffer: await readFile(await file.path()) });
		await until(page, () => lab.clipName === 'reimported.bvh' && lab.datasetSkeleton, null, 'the export did not load again as a retargeted clip');
	});

	test('own motion: the dataset skeleton with other bone lengths loads with every dataset feature', async ({ page }) => {
		await until(page, () => lab.referenceShown, null, 'the app did not start');
		await open(page, fixture('other-body-5pc.bvh'));
		await until(page, () => lab.clipName === 'other-body-5pc.bvh' && lab.datasetSkeleton && lab.poseDim === 67, null,
			'the clip of other bone lengths got no pose vectors');
		await page.keyboard.press('Space');
		const panel = await page.locator('.clip-panel').textContent();
		assert(panel.includes('Other body: bone lengths differ') && panel.includes('IK\'s learned prior reads the targets scaled'),
			`clip panel reads ${panel}`);
		assert(await page.getByRole('button', { name: 'Joint mapping…' }).isHidden(), 'the mapping dialog is offered for the dataset skeleton');
		await page.getByRole('button', { name: 'IK' }).click();
		await until(page, () => window.__motionLabIK?.active && window.__motionLabIK.frames === 24, null, 'IK mode did not start on the clip');
		await page.getByRole('button', { name: 'Done' }).click();
		await until(page, () => window.__motionLabAnalyse?.status === 'ready', null, 'the CHMMs did not load');
		await page.getByRole('button', { name: 'Analyse' }).click();
		await until(page, () => window.__motionLabAnalyse.result?.clip === 'other-body-5pc.bvh', null, 'Analyse did not classify the clip');
	});
}
