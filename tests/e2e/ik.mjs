/**
 * Browser tests of the IK mode (ui/ik/, render/ik_view.ts), registered into the
 * harness of tests/e2e/run.mjs. `window.__motionLabIK` is the IK mode's test hook.
 */
import { mkdir, readFile, writeFile } from 'node:fs/promises';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { runnerImport } from 'vite';
import { open_explorer } from './explorer.mjs';

const SYNTHETIC = fileURLToPath(new URL('../fixtures/synthetic.bvh', import.meta.url));
const GOLDEN = fileURLToPath(new URL('../fixtures/latent_ik_golden.json', import.meta.url));
const HAND_JOINT = 9; // Hand_L in the dataset skeleton (public/skeleton.json)
const RIGHT_HAND_JOINT = 13; // Hand_R

const ik = (page) =>
	page.evaluate(() => {
		const h = window.__motionLabIK;
		return h
			? {
					active: h.active,
					selected: h.selected,
					mask: h.mask,
					solver: h.solver,
					solves: h.solves,
					stats: h.stats,
					logDensity: h.logDensity,
					error: h.error,
					priorsLoaded: h.priorsLoaded,
					choices: h.choices,
					targets: h.targets(),
					effectors: h.effectors(),
				}
			: null;
	});

/** The Hand_L joint's distance (cm) in `joints` [J * 3] from `point` [3]. */
const hand_from = (joints, point) => Math.hypot(...[0, 1, 2].map((c) => joints[3 * HAND_JOINT + c] - point[c]));
const distance = (a, b, i) => Math.hypot(a[3 * i] - b[3 * i], a[3 * i + 1] - b[3 * i + 1], a[3 * i + 2] - b[3 * i + 2]);

/** Drags effector i's gizmo (its centre handle moves in the view plane) by (dx, dy) pixels. */
async function drag_gizmo(page, i, dx, dy) {
	const box = await page.locator('.viewport canvas').boundingBox();
	const at = await page.evaluate((k) => window.__motionLabIK.screenOf(k), i);
	const x = box.x + at.x,
		y = box.y + at.y;
	await page.mouse.move(x, y);
	await page.mouse.move(x + 1, y); // TransformControls picks its handle on hover
	await page.mouse.down();
	for (let s = 1; s <= 12; s++) await page.mouse.move(x + 1 + (dx * s) / 12, y + (dy * s) / 12);
	await page.mouse.up();
}

const joints = (page, frame) => page.evaluate((f) => window.__motionLabIK.shownJoints(f), frame);
const worst_difference = (a, b) => {
	if (a.length !== b.length || a.length === 0) return Infinity;
	let worst = 0;
	for (let i = 0; i < a.length; i++) worst = Math.max(worst, Math.abs(a[i] - b[i]));
	return worst;
};
const lab_state = (page) => page.evaluate(() => ({ ...window.__motionLab }));

/** synthetic.bvh's first frame held for 40 frames while the Hips sway ±3 cm sideways: both feet slide on the floor. */
async function swaying_bvh() {
	const lines = (await readFile(SYNTHETIC, 'utf8')).split('\n');
	const motion = lines.indexOf('MOTION');
	const first = lines[motion + 3].trim().split(/\s+/).map(Number);
	const rows = Array.from({ length: 40 }, (_, t) => {
		const row = first.slice();
		row[6] += 3 * Math.sin((2 * Math.PI * t) / 40); // Hips Xposition (joint_Root's 6 channels come first)
		return row.map((v) => v.toFixed(6)).join(' ');
	});
	return [...lines.slice(0, motion), 'MOTION', 'Frames: 40', 'Frame Time: 0.0333333', ...rows].join('\n') + '\n';
}

const open_bvh = (page, file) => page.locator('input[type=file][aria-label="BVH file"]').setInputFiles(file);

/** Clicks IK and waits for the mode to start with its priors loaded (`until`: the harness's). */
export async function enter_ik(page, until, message = 'IK mode did not start') {
	await page.getByRole('button', { name: 'IK' }).click();
	await until(page, () => window.__motionLabIK?.active && window.__motionLabIK.priorsLoaded, null, message);
}

/** Waits until the clip edit asked for has finished as an edit of `kind`. */
export function edit_done(page, until, kind, message) {
	return until(page, (k) => !window.__motionLabIK.busy && window.__motionLabIK.lastEdit?.kind === k, kind, message);
}

export function register_ik_tests({ test, until, assert, artifacts }) {
	const start_ik = (page, message) => enter_ik(page, until, message);
	const finished = (page, kind, message) => edit_done(page, until, kind, message);
	/** IK mode on the explorer's decode of `model`, paused at frame `key`. */
	const ik_on_decode = async (page, model, key) => {
		await open_explorer(page, until, model);
		if (await page.evaluate(() => window.__motionLab.playing))
			await page.getByRole('button', { name: 'Pause' }).click();
		await page.locator('.scrub').fill(String(key));
		await until(page, (f) => !lab.playing && lab.frame === f, key, `scrubbing to frame ${key} failed`);
		await start_ik(page);
	};

	/** Foot lock pressed and finished: the clip status it printed (logged) and its edit record. */
	const foot_lock = async (page, failure) => {
		await page.getByRole('button', { name: 'Foot lock' }).click();
		await finished(page, 'foot-lock', failure);
		const lock = await page.evaluate(() => ({
			status: window.__motionLabIK.clipStatus,
			edit: window.__motionLabIK.lastEdit,
		}));
		console.log(`      ${lock.status}`);
		return lock;
	};

	/**
	 * IK mode on DASAE+'s decode posed at frame 30 (`live`: drags solve through the model), and
	 * what the latent tests compare with: the joints there and at frame 100, a frame the drag
	 * does not touch (the model's motion changes there too), and the IK state before the drag.
	 */
	const latent_start = async (page, { live }) => {
		const key = 30,
			far = 100;
		await ik_on_decode(page, 'dasae-plus-d8-delta', key);
		if (live) await page.getByLabel('live: drags solve through the model').check();
		const original = { key: await joints(page, key), far: await joints(page, far) };
		return { key, far, original, before: await ik(page) };
	};

	test('IK: dragging the hand gizmo moves the hand with it (within 1 cm) and updates the solver stats', async ({
		page,
	}) => {
		await until(page, () => lab.referenceShown && lab.renderedFrames > 0, null, 'the app did not start');
		await start_ik(page);
		await mkdir(artifacts, { recursive: true });
		let state = await ik(page);
		assert(state.selected === 1, `the left hand is not selected: ${JSON.stringify(state)}`);
		assert(
			state.choices.every((c) => c.available),
			`solvers unavailable with the priors loaded: ${JSON.stringify(state.choices)}`,
		);
		const start = state.targets;

		for (const [solver, dx, dy] of [
			['JDLS', 60, -40],
			['MGIK-100', -70, 50],
		]) {
			await page.locator('.ik-solver').selectOption(solver);
			const before = await ik(page);
			await drag_gizmo(page, 1, dx, dy);
			await until(page, (n) => window.__motionLabIK.solves > n, before.solves + 3, `${solver}: dragging did not solve`);
			state = await ik(page);
			assert(state.solver === solver, `solver is ${state.solver}, not ${solver}`);
			assert(state.mask & 0b10, `the hand was not pinned by the drag: mask ${state.mask}`);
			const moved = distance(state.targets, before.targets, 1);
			assert(moved > 5, `${solver}: the hand target moved only ${moved.toFixed(2)} cm`);
			const gap = distance(state.targets, state.effectors, 1);
			if (gap > 1.0) await writeFile(join(artifacts, `ik-${solver}-failed.png`), await page.screenshot());
			assert(
				gap <= 1.0,
				`${solver}: the hand is ${gap.toFixed(3)} cm from its target (${JSON.stringify(state.stats)})`,
			);
			assert(
				state.stats && state.stats.targetErrorCm <= 1.0 && state.stats.ms >= 0,
				`${solver}: stats ${JSON.stringify(state.stats)}`,
			);
			const shown = await page.locator('.ik-stats .ik-target').textContent();
			assert(
				shown.endsWith('cm') && Number.parseFloat(shown) <= 1.0,
				`${solver}: the panel shows target error ${JSON.stringify(shown)}`,
			);
			const solve = await page.locator('.ik-stats .ik-solve').textContent();
			assert(solve.includes(solver), `${solver}: the panel shows solve ${JSON.stringify(solve)}`);
			assert(Number.isFinite(state.logDensity), `prior log-density ${state.logDensity}`);
		}
		const png = await page.locator('.viewport canvas').screenshot();
		await writeFile(join(artifacts, 'ik.png'), await page.screenshot());
		assert(png.length > 1000, 'no screenshot');

		// two drags, two undos: back to the start; redo replays one
		await page.getByRole('button', { name: 'Undo' }).click();
		await page.getByRole('button', { name: 'Undo' }).click();
		state = await ik(page);
		assert(distance(state.targets, start, 1) < 1e-9, 'undo did not restore the start targets');
		await page.getByRole('button', { name: 'Redo' }).click();
		state = await ik(page);
		assert(distance(state.targets, start, 1) > 5, 'redo did not replay the first drag');

		const download = page.waitForEvent('download');
		await page.getByRole('button', { name: 'Export BVH' }).click();
		const file = await download;
		assert(file.suggestedFilename() === 'ik-pose.bvh', `download named ${file.suggestedFilename()}`);
		await page.getByRole('button', { name: 'Done' }).click();
		await until(page, () => !window.__motionLabIK.active && lab.referenceShown, null, 'IK mode did not end');
	});

	test('IK on a clip: drag a hand at one frame, apply to the clip, undo/redo, export the clip and re-import it, foot lock', async ({
		page,
	}) => {
		await until(page, () => lab.referenceShown && lab.renderedFrames > 0, null, 'the app did not start');
		await open_bvh(page, SYNTHETIC);
		await until(page, () => lab.clipName === 'synthetic.bvh' && lab.frames === 40, null, 'synthetic.bvh did not load');
		await page.getByRole('button', { name: 'Pause' }).click();
		await page.locator('.scrub').fill('20');
		await until(page, () => !lab.playing && lab.frame === 20, null, 'scrubbing to frame 20 failed');
		const key = 20,
			outside = [2, 37],
			inside = 24; // the window below: frames 12–28
		const original = {
			key: await joints(page, key),
			inside: await joints(page, inside),
			outside: await Promise.all(outside.map((f) => joints(page, f))),
		};

		await start_ik(page);
		const state = await page.evaluate(() => ({
			frame: window.__motionLabIK.frame,
			frames: window.__motionLabIK.frames,
		}));
		assert(state.frame === key && state.frames === 40, `IK is not posing frame ${key} of 40: ${JSON.stringify(state)}`);
		assert(await page.locator('.ik-clip').isVisible(), 'no clip section for a 40-frame clip');
		await page.locator('.ik-before').fill('8');
		await page.locator('.ik-after').fill('8');
		const before = await ik(page);
		await drag_gizmo(page, 1, 40, 45);
		await until(page, (n) => window.__motionLabIK.solves > n, before.solves + 3, 'dragging did not solve');
		const dragged = await ik(page);
		const target = dragged.targets.slice(3, 6);
		assert(
			distance(dragged.targets, before.targets, 1) > 5,
			`the hand target moved only ${distance(dragged.targets, before.targets, 1).toFixed(2)} cm`,
		);
		assert(
			distance(dragged.targets, dragged.effectors, 1) <= 1.0,
			`the drag did not reach its target: ${JSON.stringify(dragged.stats)}`,
		);

		await page.getByRole('button', { name: 'Apply to clip' }).click();
		await finished(page, 'sequence', 'apply to clip did not finish');
		await until(
			page,
			() => lab.clipName === 'synthetic.bvh (IK edit)',
			null,
			'the edited clip did not replace the shown one',
		);
		const edit = await page.evaluate(() => window.__motionLabIK.lastEdit);
		assert(edit.first === 12 && edit.last === 28 && edit.frames === 17, `edit spans ${JSON.stringify(edit)}`);
		const status = await page.locator('.ik-clip-status').textContent();
		assert(status.startsWith('Applied to frames 13–29'), `clip status reads ${JSON.stringify(status)}`);
		const edited = {
			key: await joints(page, key),
			inside: await joints(page, inside),
			outside: await Promise.all(outside.map((f) => joints(page, f))),
		};
		const hand = hand_from(edited.key, target);
		await writeFile(join(artifacts, 'ik-clip.png'), await page.screenshot());
		assert(hand <= 1.0, `the key frame's hand is ${hand.toFixed(3)} cm from the dragged target`);
		outside.forEach((f, n) => {
			const d = worst_difference(edited.outside[n], original.outside[n]);
			assert(d <= 1e-6, `frame ${f}, outside the window, moved by ${d} cm`);
		});
		const moved = Math.hypot(
			...[0, 1, 2].map((c) => edited.inside[3 * HAND_JOINT + c] - original.inside[3 * HAND_JOINT + c]),
		);
		assert(moved > 0.5, `frame ${inside}, inside the window, did not change (hand moved ${moved.toFixed(3)} cm)`);

		// undo: the previous clip is back; redo: the edit again
		await page.getByRole('button', { name: 'Undo' }).click();
		await until(page, () => lab.clipName === 'synthetic.bvh', null, 'undo did not restore the previous clip');
		const undone = worst_difference(await joints(page, key), original.key);
		assert(undone <= 1e-6, `undo left the key frame ${undone} cm off the original`);
		assert((await page.evaluate(() => window.__motionLab.frame)) === key, 'undo moved the playhead off the key frame');
		await page.getByRole('button', { name: 'Redo' }).click();
		await until(page, () => lab.clipName === 'synthetic.bvh (IK edit)', null, 'redo did not bring the edit back');
		assert(worst_difference(await joints(page, key), edited.key) <= 1e-9, 'redo did not restore the edited key frame');

		// export the whole clip, re-import it: the same joint positions (≤ 0.01 cm)
		const frames = [];
		for (let f = 0; f < 40; f++) frames.push(await joints(page, f));
		const download = page.waitForEvent('download');
		await page.getByRole('button', { name: 'Export clip BVH' }).click();
		const file = await download;
		assert(file.suggestedFilename() === 'synthetic-ik.bvh', `download named ${file.suggestedFilename()}`);
		const text = await readFile(await file.path(), 'utf8');
		await open_bvh(page, { name: 'reimported.bvh', mimeType: 'text/plain', buffer: Buffer.from(text) });
		await until(
			page,
			() => lab.clipName === 'reimported.bvh' && !window.__motionLabIK.active,
			null,
			'the exported clip did not load (or IK mode stayed on)',
		);
		let reimport = 0;
		for (let f = 0; f < 40; f++) reimport = Math.max(reimport, worst_difference(await joints(page, f), frames[f]));
		assert(reimport <= 0.01, `the re-imported clip is ${reimport} cm off the edited one`);

		// foot lock: synthetic.bvh's feet travel with its root at 4 cm/frame, so no contacts…
		await start_ik(page, 'IK mode did not start again');
		await page.getByRole('button', { name: 'Foot lock' }).click();
		await until(
			page,
			() => /Foot lock: 0 contacts found/.test(window.__motionLabIK.clipStatus),
			null,
			'foot lock did not report 0 contacts',
		);
		assert((await lab_state(page)).clipName === 'reimported.bvh', 'a foot lock without contacts changed the clip');
		await page.getByRole('button', { name: 'Done' }).click();
		// …while its first pose swaying sideways on the spot (≤ 0.5 cm/frame) slides both feet along the floor
		await open_bvh(page, { name: 'sway.bvh', mimeType: 'text/plain', buffer: Buffer.from(await swaying_bvh()) });
		await until(page, () => lab.clipName === 'sway.bvh', null, 'sway.bvh did not load');
		await page.getByRole('button', { name: 'Pause' }).click();
		await start_ik(page, 'IK mode did not start on sway.bvh');
		await page.locator('.ik-solver').selectOption('MGIK-100');
		const lock = await foot_lock(page, 'foot lock did not finish');
		const count = Number(/Foot lock: (\d+) contacts? locked/.exec(lock.status)?.[1]);
		assert(count >= 1 && lock.edit.contacts === count, `foot lock reports ${JSON.stringify(lock)}`);
		assert(
			lock.edit.slideAfterCm < 0.1 * lock.edit.slideBeforeCm,
			`foot slide ${lock.edit.slideBeforeCm} → ${lock.edit.slideAfterCm} cm`,
		);
		await until(
			page,
			() => lab.clipName === 'sway.bvh (IK edit)',
			null,
			'the foot-locked clip did not replace the shown one',
		);
		await page.getByRole('button', { name: 'Undo' }).click();
		await until(page, () => lab.clipName === 'sway.bvh', null, 'undo did not restore the clip before the foot lock');
		await page.getByRole('button', { name: 'Done' }).click();
		await until(page, () => !window.__motionLabIK.active, null, 'IK mode did not end');
	});

	test('IK through the model (latent-space IK): a hand dragged on a DASAE+ decode is met within 2 cm by a new code, the whole motion changes with it, Foot lock after it keeps the hand, undo restores it', async ({
		page,
	}) => {
		const { key, far, original, before } = await latent_start(page, { live: false });
		await drag_gizmo(page, 1, 25, -25);
		await until(page, (n) => window.__motionLabIK.solves > n, before.solves + 3, 'dragging did not solve');
		const target = (await ik(page)).targets.slice(3, 6);
		const start = hand_from(original.key, target);
		assert(start > 5, `the hand target moved only ${start.toFixed(2)} cm`);

		await page.getByLabel('beside: the per-frame edit (grey)').check();
		await page.getByRole('button', { name: 'Solve through the model' }).click();
		await finished(page, 'latent', 'solving through the model did not finish');
		await until(
			page,
			() => lab.clipName.endsWith('(IK edit)'),
			null,
			'the re-decoded motion did not replace the shown one',
		);
		// beside it, the per-frame edit of the same pin: met at the key frame too, and frame 101, outside its window, untouched
		const beside = {
			key: await page.evaluate((f) => window.__motionLabIK.besideJoints(f), key),
			far: await page.evaluate((f) => window.__motionLabIK.besideJoints(f), far),
		};
		assert(beside.key !== null, 'no per-frame edit is drawn beside the solved motion');
		const besideHand = hand_from(beside.key, target);
		assert(besideHand <= 2.0, `the per-frame edit's hand is ${besideHand.toFixed(2)} cm from the target`);
		assert(worst_difference(beside.far, original.far) <= 1e-6, 'the per-frame edit changed a frame outside its window');
		const edited = { key: await joints(page, key), far: await joints(page, far) };
		const hand = hand_from(edited.key, target);
		const moved = worst_difference(edited.far, original.far);
		const edit = await page.evaluate(() => window.__motionLabIK.lastEdit);
		const status = await page.locator('.ik-clip-status').textContent();
		console.log(
			`latent IK in the page: the hand ${start.toFixed(1)} → ${hand.toFixed(2)} cm from its target in ${edit.ms.toFixed(0)} ms, ${edit.steps} tries; ` +
				`frame ${far + 1} moved by up to ${moved.toFixed(2)} cm; beside it the per-frame edit's hand ${besideHand.toFixed(2)} cm`,
		);
		await writeFile(join(artifacts, 'ik-latent.png'), await page.screenshot());
		assert(hand <= 2.0, `the re-decoded motion's hand is ${hand.toFixed(2)} cm from the dragged target`);
		assert(moved > 0.1, `frame ${far}, far from the drag, did not change (${moved} cm): the motion was not re-decoded`);
		assert(edit.frames === 120 && edit.first === 0 && edit.last === 119, `edit spans ${JSON.stringify(edit)}`);
		assert(status.startsWith('Solved through DASAE+'), `clip status reads ${JSON.stringify(status)}`);
		// the solved code as the explorer's code text: this model, the motion's frames, the content code moved, the style code held
		const shared = JSON.parse(await page.locator('.ik-code').inputValue());
		assert(
			shared.motion_lab_code === 1 &&
				shared.model === 'dasae-plus-d8-delta' &&
				shared.frames === 120 &&
				shared.latent.length === 50 &&
				shared.style_code.length === 8,
			`the solved code reads ${JSON.stringify(shared).slice(0, 200)}`,
		);

		// Foot lock on the solved motion locks the decode's contacts; the hand stays met; undone, the solved motion is back
		const lock = await foot_lock(page, 'the foot lock after the solve did not finish');
		assert(
			/contacts? of the decode before solving through the model locked/.test(lock.status) && lock.edit.contacts >= 1,
			`the foot lock after the solve reports ${JSON.stringify(lock)}`,
		);
		assert(
			lock.edit.slideAfterCm < lock.edit.slideBeforeCm,
			`foot slide ${lock.edit.slideBeforeCm} → ${lock.edit.slideAfterCm} cm`,
		);
		const lockedHand = hand_from(await joints(page, key), target);
		assert(lockedHand <= 2.0, `after the foot lock the hand is ${lockedHand.toFixed(2)} cm from the target`);
		await page.getByRole('button', { name: 'Undo' }).click();
		await until(
			page,
			() => !/Foot lock/.test(window.__motionLabIK.clipStatus),
			null,
			'undo did not take the foot lock back',
		);
		const unlocked = worst_difference(await joints(page, key), edited.key);
		assert(unlocked <= 1e-6, `undoing the foot lock left frame ${key} ${unlocked} cm off the solved motion`);

		await page.getByRole('button', { name: 'Undo' }).click();
		await until(page, () => !lab.clipName.endsWith('(IK edit)'), null, 'undo did not restore the decoded motion');
		const undone = worst_difference(await joints(page, far), original.far);
		assert(undone <= 1e-6, `undo left frame ${far} ${undone} cm off the decode`);
		await page.getByRole('button', { name: 'Done' }).click();

		// the solved code pasted into Explore decodes the solved motion
		if (!(await page.evaluate(() => window.__motionLabExplorer.active)))
			await page.getByRole('button', { name: 'Explore' }).click();
		await until(
			page,
			() => window.__motionLabExplorer.active && window.__motionLabExplorer.idle,
			null,
			'Explore did not open',
		);
		const request = await page.evaluate(() => window.__motionLabExplorer.sceneRequest);
		await page.getByLabel('Latent code as text').fill(JSON.stringify(shared));
		await page.getByRole('button', { name: 'Apply pasted code' }).click();
		await until(
			page,
			(n) => window.__motionLabExplorer.sceneRequest > n && window.__motionLabExplorer.idle,
			request,
			'the pasted code did not decode',
		);
		const pasted = worst_difference(await joints(page, key), edited.key);
		assert(pasted <= 1e-3, `the pasted solved code decodes frame ${key} ${pasted} cm away from the solved motion`);
	});

	test('IK live through the model: a hand dragged on a DASAE+ decode moves the code as the pointer moves, the motion refreshing mid-drag; released, it is met within 2 cm, one undo step', async ({
		page,
	}) => {
		const { key, far, original, before } = await latent_start(page, { live: true });

		// the drag, slowly enough that the solver keeps up: the motion must change before the release
		const box = await page.locator('.viewport canvas').boundingBox();
		const at = await page.evaluate(() => window.__motionLabIK.screenOf(1));
		const x = box.x + at.x,
			y = box.y + at.y;
		await page.mouse.move(x, y);
		await page.mouse.move(x + 1, y);
		await page.mouse.down();
		for (let step = 1; step <= 12; step++) {
			await page.mouse.move(x + 1 + (25 * step) / 12, y - (25 * step) / 12);
			await page.waitForTimeout(40);
		}
		await until(page, () => window.__motionLabIK.livePreviews > 0, null, 'no decode was shown while dragging');
		const midDrag = await page.evaluate(() => ({
			previews: window.__motionLabIK.livePreviews,
			solving: window.__motionLabIK.liveSolving,
		}));
		const target = (await ik(page)).targets.slice(3, 6);
		await page.mouse.up();
		await until(page, () => !window.__motionLabIK.liveSolving, null, 'the live solve did not finish after release');
		assert(midDrag.solving && midDrag.previews > 0, `mid-drag: ${JSON.stringify(midDrag)}`);
		assert((await ik(page)).solves === before.solves, 'a live drag also posed the frame alone');
		const start = hand_from(original.key, target);
		assert(start > 5, `the hand target moved only ${start.toFixed(2)} cm`);
		await until(
			page,
			() => lab.clipName.endsWith('(IK edit)'),
			null,
			'the decoded motion did not replace the shown one',
		);
		const edited = { key: await joints(page, key), far: await joints(page, far) };
		const hand = hand_from(edited.key, target);
		const moved = worst_difference(edited.far, original.far);
		const edit = await page.evaluate(() => window.__motionLabIK.lastEdit);
		console.log(
			`live latent IK: the hand ${start.toFixed(1)} → ${hand.toFixed(2)} cm from its target; ${midDrag.previews} decodes shown before the release, ` +
				`${edit.steps} tries in ${edit.ms.toFixed(0)} ms from the drag's start; frame ${far + 1} moved by up to ${moved.toFixed(2)} cm`,
		);
		assert(hand <= 2.0, `the live-solved motion's hand is ${hand.toFixed(2)} cm from the dragged target`);
		assert(moved > 0.1, `frame ${far} did not change (${moved} cm): the motion was not re-decoded`);
		assert(edit.kind === 'latent' && edit.frames === 120, `edit: ${JSON.stringify(edit)}`);
		const shared = JSON.parse(await page.locator('.ik-code').inputValue());
		assert(shared.model === 'dasae-plus-d8-delta' && shared.latent.length === 50, 'no code text for the live edit');

		await page.getByRole('button', { name: 'Undo' }).click();
		await until(page, () => !lab.clipName.endsWith('(IK edit)'), null, 'undo did not restore the decoded motion');
		const undone = worst_difference(await joints(page, far), original.far);
		assert(undone <= 1e-6, `one undo left frame ${far} ${undone} cm off the decode`);

		// a press on the handle without a move solves nothing and edits nothing
		const handle = await page.evaluate(() => window.__motionLabIK.screenOf(1));
		await page.mouse.move(box.x + handle.x, box.y + handle.y);
		await page.mouse.move(box.x + handle.x + 1, box.y + handle.y);
		await page.mouse.down();
		await page.mouse.up();
		await until(page, () => !window.__motionLabIK.liveSolving, null, 'a press without a move left the solver running');
		const name = await page.evaluate(() => lab.clipName);
		assert(!name?.endsWith('(IK edit)'), `a press without a move edited the motion: ${name}`);
	});

	test("latent-space IK in Chromium: the page's first step within 1e-2 relative of PyTorch autograd's and its objective after the fixture's steps within 5 %, for every golden case", async ({
		page,
	}) => {
		const golden = JSON.parse(await readFile(GOLDEN, 'utf8'));
		const { module: fixtures } = await runnerImport(fileURLToPath(new URL('../web/fixtures.ts', import.meta.url)));
		const relative = fixtures.relative_error;
		const lines = [];
		for (const c of golden.cases) {
			await open_explorer(page, until, c.model);
			const got = await page.evaluate((problem) => window.__motionLabExplorer.latentSolve(problem), {
				code: c.code,
				cond: c.cond,
				pins: c.pins,
				steps: golden.steps,
			});
			const first = relative(got.firstStep, c.first_step),
				final = c.objective[c.objective.length - 1],
				objective = Math.abs(got.objective - final) / final;
			lines.push(
				`${c.model}: first step ${first.toExponential(1)} relative, objective ${(100 * objective).toFixed(2)} %`,
			);
			assert(first <= 1e-2, `${c.model}: the page's first step is ${first} relative from PyTorch's`);
			assert(
				objective <= 0.05,
				`${c.model}: the objective after ${golden.steps} steps is ${got.objective}, PyTorch's ${final}`,
			);
		}
		console.log(`      ${lines.join('; ')}`);
	});

	test('latent-space IK keeps pins across frames: a second solve at another frame keeps the first, listed; removing it solves again without it; undo brings it back', async ({
		page,
	}) => {
		const first = 30,
			second = 80;
		await ik_on_decode(page, 'dasae-plus-d8-delta', first);
		const solve = async (what) => {
			await page.getByRole('button', { name: 'Solve through the model' }).click();
			await finished(page, 'latent', `${what} did not finish`);
		};
		const scrub = async (frame) => {
			await page.locator('.scrub').fill(String(frame));
			await until(page, (f) => window.__motionLabIK.frame === f, frame, `scrubbing to frame ${frame} failed`);
		};
		const source = await joints(page, second); // the decode before any solve
		const before = await ik(page);
		await drag_gizmo(page, 1, 25, -25); // the left hand at the first frame
		await until(page, (n) => window.__motionLabIK.solves > n, before.solves + 3, 'dragging did not solve');
		const leftTarget = (await ik(page)).targets.slice(3, 6);
		await solve('the first solve');
		await scrub(second);
		const atSecond = await ik(page);
		await page.locator('.ik-select').nth(2).click(); // the drag handle onto the right hand
		await drag_gizmo(page, 2, -20, -20);
		await until(page, (n) => window.__motionLabIK.solves > n, atSecond.solves + 3, 'dragging did not solve');
		const rightTarget = (await ik(page)).targets.slice(6, 9);
		await solve('the second solve');
		const kept = page.locator('.ik-kept li');
		assert((await kept.count()) === 1, `kept pins listed: ${await kept.allTextContents()}`);
		assert(
			(await kept.first().textContent()).startsWith(`Kept at frame ${first + 1}: left hand`),
			`the kept pin reads ${await kept.first().textContent()}`,
		);
		const handAt = async (frame, joint, target) => {
			const j = await joints(page, frame);
			return Math.hypot(...[0, 1, 2].map((c) => j[3 * joint + c] - target[c]));
		};
		const both = {
			left: await handAt(first, HAND_JOINT, leftTarget),
			right: await handAt(second, RIGHT_HAND_JOINT, rightTarget),
		};
		assert(both.left <= 2 && both.right <= 2, `both pins met within 2 cm: ${JSON.stringify(both)}`);

		await page.getByRole('button', { name: `remove the left hand pin at frame ${first + 1}` }).click();
		await finished(page, 'latent', 'solving again without the removed pin did not finish');
		assert((await kept.count()) === 0, 'the removed pin is still listed');
		const without = {
			left: await handAt(first, HAND_JOINT, leftTarget),
			right: await handAt(second, RIGHT_HAND_JOINT, rightTarget),
		};
		// the remaining pin still acts: solved from the decode IK started on, the right hand goes most of the way to it
		const unsolved = Math.hypot(...[0, 1, 2].map((c) => source[3 * RIGHT_HAND_JOINT + c] - rightTarget[c]));
		assert(
			without.right < unsolved / 2,
			`the remaining pin is ${without.right.toFixed(2)} cm off, ${unsolved.toFixed(2)} unsolved`,
		);
		assert(without.left > both.left + 2, `the removed pin still holds: ${JSON.stringify({ both, without })}`);
		console.log(
			`      two pins: left hand ${both.left.toFixed(2)} cm (frame ${first + 1}), right hand ${both.right.toFixed(2)} cm (frame ${second + 1}); ` +
				`the left one removed: ${without.left.toFixed(1)} cm and ${without.right.toFixed(2)} cm (${unsolved.toFixed(1)} cm in the decode before)`,
		);
		await page.getByRole('button', { name: 'Undo' }).click();
		await until(
			page,
			() => document.querySelectorAll('.ik-kept li').length === 1,
			null,
			'undo did not bring the kept pin back',
		);
	});
}
