/**
 * A user's own motion in Chromium (issue 13): a Mixamo-named clip retargeted, its mapping
 * dialog, the IK-edited clip exported on the Mixamo skeleton and read back; the same clip
 * restyled by DASAE and exported on the Mixamo skeleton; the dataset's skeleton with other
 * bone lengths loading with every dataset feature; a real walk of someone else (the
 * other-performers archive's test part, unpacked when the test runs: never committed)
 * restyled residually, its numbers checked against Python's (`python -m training
 * transfer-clip`, training/eval/page_transfer.py). Registered by tests/e2e/run.mjs.
 */
import { execFileSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { mkdtemp, readFile, rm, writeFile } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { archive_missing, OTHER_PERFORMERS, unpack_clips } from '../../scripts/dataset_archive.mjs';
import { set_strength, until_classified } from './classified.mjs';
import { drop_file } from './drop.mjs';
import { open_explorer } from './explorer.mjs';
import { edit_done, enter_ik } from './ik.mjs';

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
	/** Closes the explorer and opens an exported BVH `text` as `name`: it loads as a retargeted clip of `joints` joints. */
	const reimport = async (page, text, name, joints) => {
		await page.getByRole('button', { name: 'Close the explorer' }).click();
		await open(page, { name, mimeType: 'text/plain', buffer: Buffer.from(text) });
		await until(
			page,
			(n) => lab.clipName === n && lab.datasetSkeleton && lab.poseDim === 67,
			name,
			`${name}: the export did not load again as a retargeted clip`,
		);
		const shown = await page.evaluate(() => window.__motionLab.jointCount);
		assert(shown === joints, `the re-imported ${name} shows ${shown} joints, the source has ${joints}`);
	};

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

	test("own motion: a Mixamo clip's code solved through the model in IK mode (latent-space IK) is exported on the Mixamo skeleton", async ({
		page,
	}) => {
		const id = 'dasae-plus-d8-delta';
		const sourceText = await readFile(fixture('mixamo-tpose.bvh'), 'utf8');
		const source = read_bvh(sourceText);
		const request = () => page.evaluate(() => window.__motionLabExplorer.sceneRequest);
		const decoded = (n, what) =>
			until(
				page,
				(k) => window.__motionLabExplorer.sceneRequest > k && window.__motionLabExplorer.idle,
				n,
				`no new decode after ${what}`,
			);
		await open_explorer(page, until, id);
		let n = await request();
		await drop_file(page, '[data-slot=current]', 'mixamo-tpose.bvh', sourceText);
		await decoded(n, 'dropping the Mixamo clip on "start from"');
		n = await request();
		await page.getByLabel('Keep my clip (residual edits)').uncheck(); // the plain decode of its code: a motion of the model
		await decoded(n, 'turning residual edits off');
		if (await page.evaluate(() => window.__motionLab.playing))
			await page.getByRole('button', { name: 'Pause' }).click();
		await enter_ik(page, until);
		await page.getByLabel('pin left hand').check();
		await page.getByRole('button', { name: 'Solve through the model' }).click();
		await edit_done(page, until, 'latent', 'solving through the model did not finish');
		const download = page.waitForEvent('download');
		await page.getByRole('button', { name: 'Export on own skeleton' }).click();
		const file = await download;
		assert(
			/^[A-Za-z0-9._-]+_own-skeleton\.bvh$/.test(file.suggestedFilename()),
			`download named ${file.suggestedFilename()}`,
		);
		const exported = read_bvh(await readFile(await file.path(), 'utf8'));
		assert(
			exported.names.join() === source.names.join(),
			`exported joints ${exported.names.length}, source ${source.names.length}`,
		);
		assert(Math.abs(exported.frameTime - source.frameTime) < 1e-6, `frame time ${exported.frameTime}`);
		const frames = await page.evaluate(() => window.__motionLabIK.frames);
		assert(exported.rows.length === frames, `${exported.rows.length} frames exported, the solved motion has ${frames}`);
		console.log(`      ${file.suggestedFilename()}: ${exported.names.length} Mixamo joints, ${frames} frames`);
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

		await reimport(page, text, 'restyled.bvh', source.names.length);
	});

	// CMU subject 7 walking, on the Character Creator rig at 60 fps: a test-part clip of a content the training data has.
	const OTHER_WALK = 'cmu-on-cc-rig/007_05.bvh';
	const PARITY = { poses: 1e-3, probability: 2e-3, code: 1e-3 }; // ONNX (float32, WASM) against PyTorch over a decode
	test(
		"own motion: someone else's walk (other-performers test part) restyled residually moves toward the target style, with Python's numbers, and exported on its own rig loads again",
		async ({ page }) => {
			const model =
				manifest.models.find((m) => m.kind === 'dasae' && m.label === 'DASAE+') ??
				manifest.models.find((m) => m.kind === 'dasae');
			assert(model, 'no DASAE model in the manifest');
			const {
				files: [bvh],
				remove,
			} = unpack_clips([OTHER_WALK], OTHER_PERFORMERS);
			const work = await mkdtemp(join(tmpdir(), 'motion-lab-transfer-'));
			try {
				const sourceText = await readFile(bvh, 'utf8');
				const source = read_bvh(sourceText);
				const explorer = () =>
					page.evaluate(() => {
						const h = window.__motionLabExplorer;
						return {
							request: h.sceneRequest,
							views: h.views,
							frames: h.frames,
							styleCode: h.styleCode,
							code: h.code,
							probabilities: h.recognisedProbabilities,
						};
					});
				/** After `act`, the new scene decoded and both classifiers' reading of it. */
				const settled = async (act, what) => {
					const { request } = await explorer();
					await act();
					await until_classified(until, page, request, what);
					return explorer();
				};
				await page.goto(`${page.url().split('?')[0]}?explore=${model.id}`);
				await until(
					page,
					(id) => window.__motionLabExplorer?.ready && window.__motionLabExplorer.modelId === id,
					model.id,
					`the explorer did not decode ${model.id}`,
				);
				await settled(() => page.getByRole('tab', { name: 'Transfer' }).click(), 'opening Transfer');
				if (await page.evaluate(() => window.__motionLab.playing))
					await page.getByRole('button', { name: 'Pause' }).click();
				await settled(() => drop_file(page, '[data-slot=content]', '007_05.bvh', sourceText), 'dropping the walk');
				await page.getByLabel('Style clip: content', { exact: true }).selectOption('walk');
				await page.getByLabel('Style clip: style', { exact: true }).selectOption('elderly');
				const full = await settled(
					() => page.getByRole('button', { name: 'Use as style' }).click(),
					'choosing the style clip',
				);
				assert(
					full.views[0].includes('007_05.bvh') &&
						full.views[0].includes('your clip') &&
						full.views[1].includes('your clip + the change'),
					`not a residual transfer of the dropped clip: ${JSON.stringify(full.views)}`,
				);
				const setStrength = (value) => settled(() => set_strength(page, value), `setting the strength to ${value}`);
				const none = await setStrength(0);
				await setStrength(1);

				// Python's transfer of the very pose vectors the page encoded (the retargeted clip at the model's rate).
				const anchor = await page.evaluate(() => window.__motionLabExplorer.anchorPoses());
				const mainPoses = await page.evaluate(() => window.__motionLabExplorer.mainPoses);
				const D = manifest.pose_dim;
				const request = {
					poses: Array.from({ length: anchor.poses.length / D }, (_, f) => anchor.poses.slice(f * D, (f + 1) * D)),
					target_style_code: full.styleCode,
					strength: 1,
					frames: full.frames,
				};
				await writeFile(join(work, 'clip.json'), JSON.stringify(request));
				const python = JSON.parse(
					execFileSync(
						join(root, '.venv/bin/python'),
						['-m', 'training', 'transfer-clip', join(work, 'clip.json'), '--model', model.id],
						{ cwd: root, encoding: 'utf8', env: { ...process.env, OMP_NUM_THREADS: '1' } },
					),
				);
				assert(
					python.start === anchor.start,
					`the page encodes from frame ${anchor.start}, Python from ${python.start}`,
				);
				const worst = (a, b) => a.reduce((m, v, i) => Math.max(m, Math.abs(v - b[i])), 0);
				const flat = python.poses.flat();
				assert(
					flat.length === mainPoses.length,
					`${mainPoses.length / D} frames on the page, ${flat.length / D} in Python`,
				);
				const gaps = {
					code: worst(full.code, python.content_code),
					poses: worst(mainPoses, flat),
					style: worst(
						Object.values(full.probabilities.style),
						Object.keys(full.probabilities.style).map((k) => python.probabilities.style[k]),
					),
					content: worst(
						Object.values(full.probabilities.content),
						Object.keys(full.probabilities.content).map((k) => python.probabilities.content[k]),
					),
				};
				assert(
					gaps.code <= PARITY.code &&
						gaps.poses <= PARITY.poses &&
						gaps.style <= PARITY.probability &&
						gaps.content <= PARITY.probability,
					`page vs Python: ${JSON.stringify(gaps)}`,
				);
				// The content classifier (trained on the 3 actors) reads this walk, as it is, as a wave: what it says
				// is logged, not asserted, until a judge reads other people's walks (docs/results.md, the release's transfer).
				const best = (p) => Object.entries(p).reduce((a, b) => (b[1] > a[1] ? b : a));
				const [content, pContent] = best(full.probabilities.content);
				const [before, after] = [none.probabilities.style.elderly, full.probabilities.style.elderly];
				assert(after > before, `elderly at strength 0: ${before.toFixed(3)}, at strength 1: ${after.toFixed(3)}`);
				console.log(
					`      ${OTHER_WALK} by ${model.id}: elderly ${before.toFixed(3)} → ${after.toFixed(3)}; content classifier ${content} ` +
						`${pContent.toFixed(3)} (strength 0: ${best(none.probabilities.content).join(' ')}); page vs Python ${JSON.stringify(gaps)}`,
				);

				// On its own rig: the Character Creator skeleton's joints and frame rate, and it loads again.
				const download = page.waitForEvent('download');
				await page.getByRole('button', { name: 'Export on own skeleton' }).click();
				const text = await readFile(await (await download).path(), 'utf8');
				const exported = read_bvh(text);
				assert(
					exported.names.join() === source.names.join() && Math.abs(exported.frameTime - source.frameTime) < 1e-6,
					`exported ${exported.names.length} joints at ${exported.frameTime} s, the source ${source.names.length} at ${source.frameTime} s`,
				);
				await reimport(page, text, 'restyled-007_05.bvh', source.names.length);
			} finally {
				remove();
				await rm(work, { recursive: true, force: true });
			}
		},
		{
			skip: archive_missing(OTHER_PERFORMERS) && `${archive_missing(OTHER_PERFORMERS)}; its clips are never committed`,
		},
	);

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
