/**
 * A user's own motion in Chromium (issue 13): a Mixamo-named clip retargeted, its mapping
 * dialog, the IK-edited clip exported on the Mixamo skeleton and read back; the same clip
 * restyled by DASAE and exported on the Mixamo skeleton; the dataset's skeleton with other
 * bone lengths loading with every dataset feature. Registered by tests/e2e/run.mjs.
 */
import { readFileSync } from 'node:fs';
import { readFile } from 'node:fs/promises';
import { join } from 'node:path';
import { drop_file } from './drop.mjs';

/** Joint names, their offsets, frame time and each frame's first three channels (the root's position) of a BVH text. */
function read_bvh(text) {
	const lines = text.split('\n');
	const names = lines.filter((l) => /^\s*(ROOT|JOINT) /.test(l)).map((l) => l.trim().split(/\s+/)[1]);
	const offsets = lines
		.filter((l, i) => /^\s*OFFSET /.test(l) && /^\s*(ROOT|JOINT) /.test(lines[i - 2]))
		.map((l) => l.trim().split(/\s+/).slice(1).map(Number));
	const motion = lines.findIndex((l) => l.trim() === 'MOTION');
	const frameTime = Number(lines[motion + 2].split(':')[1]);
	const rows = lines
		.slice(motion + 3)
		.filter((l) => l.trim() !== '')
		.map((l) => l.trim().split(/\s+/).slice(0, 3).map(Number));
	return { names, offsets, frameTime, rows };
}

/** Hip → knee → ankle at rest, both legs' mean, as the retargeter scales by: `joints` are both knees and both ankles. */
function leg_length(names, offsets, joints) {
	return joints.reduce((sum, joint) => sum + Math.hypot(...offsets[names.indexOf(joint)]), 0) / 2;
}

/** The root's world position in the last frame minus the first's, for a BVH whose root is the Hips (every fixture's). */
const travel = ({ rows }) => rows[rows.length - 1].map((v, k) => v - rows[0][k]);

export function register_own_motion_tests({ test, until, assert, root }) {
	const fixture = (name) => join(root, 'tests/fixtures/retarget', name);
	const open = (page, file) => page.locator('input[type=file][aria-label="BVH file"]').setInputFiles(file);
	const manifest = JSON.parse(readFileSync(join(root, 'public/models/manifest.json'), 'utf8'));
	const skeleton = JSON.parse(readFileSync(join(root, 'public/skeleton.json'), 'utf8'));

	test('own motion: a Mixamo clip is retargeted, its mapping shown, and the IK-edited clip exported on the Mixamo skeleton', async ({
		page,
	}) => {
		await until(page, () => lab.referenceShown, null, 'the app did not start');
		await open(page, fixture('mixamo-tpose.bvh'));
		await until(
			page,
			() => lab.clipName === 'mixamo-tpose.bvh' && lab.datasetSkeleton && lab.poseDim === 67,
			null,
			'the Mixamo clip was not retargeted onto the dataset skeleton',
		);
		await page.keyboard.press('Space'); // paused: a software-rendered playing clip keeps a loaded machine's page busy
		const panel = await page.locator('.clip-panel').textContent();
		assert(
			panel.includes('Retargeted onto the dataset skeleton') && panel.includes('21 joints mapped'),
			`clip panel reads ${panel}`,
		);
		assert(
			(await page.evaluate(() => window.__motionLab.jointCount)) === 25,
			'the viewport does not show the Mixamo rig',
		);

		await page.getByRole('button', { name: 'Joint mapping…' }).click();
		const dialog = page.getByRole('dialog', { name: 'Joint mapping' });
		await dialog.waitFor();
		const unmapped = await dialog.locator('.mapping-unmapped').textContent();
		assert(
			unmapped.includes('mixamorig:Spine1') && unmapped.includes('mixamorig:HeadTop_End'),
			`unmapped reads ${unmapped}`,
		);
		const chest = await dialog.locator('select[data-joint="Chest"]').inputValue();
		assert(chest === 'mixamorig:Spine2', `Chest maps to ${chest}`);
		await dialog.getByRole('button', { name: 'Close' }).click();

		await page.getByRole('button', { name: 'IK' }).click();
		await until(page, () => window.__motionLabIK?.active, null, 'IK mode did not start on the retargeted clip');
		const download = page.waitForEvent('download');
		await page.getByRole('button', { name: 'Export on own skeleton' }).click();
		const file = await download;
		assert(
			file.suggestedFilename() === 'mixamo-tpose-ik_own-skeleton.bvh',
			`download named ${file.suggestedFilename()}`,
		);
		const exported = read_bvh(await readFile(await file.path(), 'utf8'));
		const source = read_bvh(await readFile(fixture('mixamo-tpose.bvh'), 'utf8'));
		assert(
			exported.names.join() === source.names.join(),
			`exported joints ${exported.names.length}, source ${source.names.length}`,
		);
		assert(
			Math.abs(exported.frameTime - source.frameTime) < 1e-6,
			`frame time ${exported.frameTime}, source ${source.frameTime}`,
		);
		const [a, b] = [travel(exported), travel(source)];
		assert(
			a.every((v, k) => Math.abs(v - b[k]) < 0.01),
			`root travel ${a} on export, ${b} in the source`,
		);

		await page.getByRole('button', { name: 'Done' }).click();
		await open(page, { name: 'reimported.bvh', mimeType: 'text/plain', buffer: await readFile(await file.path()) });
		await until(
			page,
			() => lab.clipName === 'reimported.bvh' && lab.datasetSkeleton,
			null,
			'the export did not load again as a retargeted clip',
		);
	});

	test('own motion: the Mixamo clip restyled by DASAE is exported on the Mixamo skeleton with its joints, frame rate and root travel, and loads again', async ({
		page,
	}) => {
		const model = manifest.models.find((m) => m.kind === 'dasae');
		assert(model, 'no DASAE model in the manifest');
		const sourceText = await readFile(fixture('mixamo-tpose.bvh'), 'utf8');
		const source = read_bvh(sourceText);
		const explorer = (p) =>
			p.evaluate(() => ({ request: window.__motionLabExplorer.sceneRequest, views: window.__motionLabExplorer.views }));
		const decoded = (request, what) =>
			until(
				page,
				(n) => window.__motionLabExplorer.sceneRequest > n && window.__motionLabExplorer.idle,
				request,
				`no new decode after ${what}`,
			);
		await page.goto(`${page.url().split('?')[0]}?explore=${model.id}`);
		await until(
			page,
			(id) =>
				window.__motionLabExplorer?.ready &&
				window.__motionLabExplorer.modelId === id &&
				window.__motionLabExplorer.idle,
			model.id,
			`the explorer did not decode ${model.id}`,
		);
		const own = page.getByRole('button', { name: 'Export on own skeleton' });
		assert(await own.isHidden(), 'Export on own skeleton is offered for the atlas mean');
		let s = await explorer(page);
		await page.getByRole('tab', { name: 'Transfer' }).click();
		await decoded(s.request, 'opening Transfer');
		if (await page.evaluate(() => window.__motionLab.playing))
			await page.getByRole('button', { name: 'Pause' }).click();
		// As long as the source (24 frames at 30 fps), so that its root travel is the one to compare with.
		s = await explorer(page);
		await page.getByLabel('Sequence length (frames)').fill(String(source.rows.length));
		await page.getByLabel('Sequence length (frames)').dispatchEvent('change');
		await decoded(s.request, 'setting the length');
		s = await explorer(page);
		await drop_file(page, '[data-slot=content]', 'mixamo-tpose.bvh', sourceText);
		await decoded(s.request, 'dropping the Mixamo clip on the content slot');
		s = await explorer(page);
		await page.getByLabel('Style clip: content', { exact: true }).selectOption('walk');
		await page.getByLabel('Style clip: style', { exact: true }).selectOption('elderly');
		await page.getByRole('button', { name: 'Use as style' }).click();
		await decoded(s.request, 'choosing the style clip');
		s = await explorer(page);
		assert(
			s.views[0].includes('mixamo-tpose.bvh') && s.views[2].includes('elderly'),
			`views: ${JSON.stringify(s.views)}`,
		);
		assert(await own.isVisible(), 'Export on own skeleton is not offered for the restyled Mixamo clip');

		const download = page.waitForEvent('download');
		await own.click();
		const file = await download;
		assert(
			file.suggestedFilename() === `motion-lab_${model.id}_transfer_on-mixamo-tpose_CC-BY-NC-4.0.bvh`,
			`download named ${file.suggestedFilename()}`,
		);
		const text = await readFile(await file.path(), 'utf8');
		const exported = read_bvh(text);
		assert(
			exported.names.join() === source.names.join(),
			`exported joints ${exported.names.length}, source ${source.names.length}`,
		);
		assert(
			Math.abs(exported.frameTime - source.frameTime) < 1e-6,
			`frame time ${exported.frameTime}, source ${source.frameTime}`,
		);
		assert(
			exported.rows.length === source.rows.length,
			`${exported.rows.length} frames exported, ${source.rows.length} in the source`,
		);
		// The root travels the restyled motion's path on the source's scale: the Hips' travel on screen (dataset skeleton)
		// divided by the legs' ratio, to the file's 6 decimals. The transfer is residual (the source clip + the
		// transfer's change from its reconstruction), so its speed is the source's changed by the style's, its length
		// the model's: it goes the source's way and walks, at least a quarter of the distance.
		const [a, b] = [travel(exported), travel(source)];
		const J = skeleton.names.length,
			hips = skeleton.names.indexOf('Hips');
		const hips_travel = (p) => [0, 1, 2].map((k) => p[3 * ((p.length / (3 * J) - 1) * J + hips) + k] - p[3 * hips + k]);
		const onScreen = hips_travel(await page.evaluate(() => window.__motionLabExplorer.positions(1)));
		const shown = hips_travel(await page.evaluate(() => window.__motionLabExplorer.positions(0))); // the content clip itself
		const scale =
			leg_length(skeleton.names, skeleton.offsets, ['LowerLeg_L', 'Foot_L', 'LowerLeg_R', 'Foot_R']) /
			leg_length(
				source.names,
				source.offsets,
				['LeftLeg', 'LeftFoot', 'RightLeg', 'RightFoot'].map((n) => `mixamorig:${n}`),
			);
		const turn =
			(Math.acos((a[0] * b[0] + a[2] * b[2]) / (Math.hypot(a[0], a[2]) * Math.hypot(b[0], b[2]))) * 180) / Math.PI;
		console.log(
			`      root travel on the Mixamo skeleton: exported (${a.map((v) => v.toFixed(1))}) cm, on screen ÷ ${scale.toFixed(4)} ` +
				`(${onScreen.map((v) => (v / scale).toFixed(1))}), the source's (${b.map((v) => v.toFixed(1))}), ${turn.toFixed(1)}° apart; ` +
				`the content clip's on screen ÷ ${scale.toFixed(4)} (${shown.map((v) => (v / scale).toFixed(1))})`,
		);
		assert(
			a.every((v, k) => Math.abs(v - onScreen[k] / scale) < 1e-3),
			`root travel ${a} on export, ${onScreen.map((v) => v / scale)} on screen ÷ legs`,
		);
		assert(
			turn < 10 && Math.hypot(a[0], a[2]) > 0.25 * Math.hypot(b[0], b[2]),
			`root travel ${a} on export, ${b} in the source`,
		);

		await page.getByRole('button', { name: 'Close the explorer' }).click();
		await open(page, { name: 'restyled.bvh', mimeType: 'text/plain', buffer: Buffer.from(text) });
		await until(
			page,
			() => lab.clipName === 'restyled.bvh' && lab.datasetSkeleton && lab.poseDim === 67,
			null,
			'the export did not load again as a retargeted clip',
		);
		const joints = await page.evaluate(() => window.__motionLab.jointCount);
		assert(
			joints === source.names.length,
			`the re-imported clip shows ${joints} joints, the source has ${source.names.length}`,
		);
	});

	test('own motion: the dataset skeleton with other bone lengths loads with every dataset feature', async ({
		page,
	}) => {
		await until(page, () => lab.referenceShown, null, 'the app did not start');
		await open(page, fixture('other-body-5pc.bvh'));
		await until(
			page,
			() => lab.clipName === 'other-body-5pc.bvh' && lab.datasetSkeleton && lab.poseDim === 67,
			null,
			'the clip of other bone lengths got no pose vectors',
		);
		await page.keyboard.press('Space');
		const panel = await page.locator('.clip-panel').textContent();
		assert(
			panel.includes('Other body: bone lengths differ') &&
				panel.includes("IK's learned prior reads the targets scaled"),
			`clip panel reads ${panel}`,
		);
		assert(
			await page.getByRole('button', { name: 'Joint mapping…' }).isHidden(),
			'the mapping dialog is offered for the dataset skeleton',
		);
		await page.getByRole('button', { name: 'IK' }).click();
		await until(
			page,
			() => window.__motionLabIK?.active && window.__motionLabIK.frames === 24,
			null,
			'IK mode did not start on the clip',
		);
		await page.getByRole('button', { name: 'Done' }).click();
		await until(page, () => window.__motionLabAnalyse?.status === 'ready', null, 'the CHMMs did not load');
		await page.getByRole('button', { name: 'Analyse' }).click();
		await until(
			page,
			() => window.__motionLabAnalyse.result?.clip === 'other-body-5pc.bvh',
			null,
			'Analyse did not classify the clip',
		);
	});
}
