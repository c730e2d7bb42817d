/**
 * Browser tests of the IK mode (ui/ik_panel.ts, render/ik_view.ts), registered into the
 * harness of tests/e2e/run.mjs. `window.__motionLabIK` is the IK mode's test hook.
 */
import { mkdir, writeFile } from 'node:fs/promises';
import { join } from 'node:path';

const ik = (page) => page.evaluate(() => {
	const h = window.__motionLabIK;
	return h ? { active: h.active, selected: h.selected, mask: h.mask, solver: h.solver, solves: h.solves, stats: h.stats,
		logDensity: h.logDensity, error: h.error, priorsLoaded: h.priorsLoaded, choices: h.choices, targets: h.targets(),
		effectors: h.effectors() } : null;
});

const distance = (a, b, i) => Math.hypot(a[3 * i] - b[3 * i], a[3 * i + 1] - b[3 * i + 1], a[3 * i + 2] - b[3 * i + 2]);

/** Drags effector i's gizmo (its centre handle moves in the view plane) by (dx, dy) pixels. */
async function drag_gizmo(page, i, dx, dy) {
	const box = await page.locator('.viewport canvas').boundingBox();
	const at = await page.evaluate((k) => window.__motionLabIK.screenOf(k), i);
	const x = box.x + at.x, y = box.y + at.y;
	await page.mouse.move(x, y);
	await page.mouse.move(x + 1, y); // TransformControls picks its handle on hover
	await page.mouse.down();
	for (let s = 1; s <= 12; s++) await page.mouse.move(x + 1 + (dx * s) / 12, y + (dy * s) / 12);
	await page.mouse.up();
}

export function register_ik_tests({ test, until, assert, artifacts }) {
	test('IK: dragging the hand gizmo moves the hand with it (within 1 cm) and updates the solver stats', async ({ page }) => {
		await until(page, () => lab.referenceShown && lab.renderedFrames > 0, null, 'the app did not start');
		await page.getByRole('button', { name: 'IK' }).click();
		await until(page, () => window.__motionLabIK?.active && window.__motionLabIK.priorsLoaded, null, 'IK mode did not start');
		await mkdir(artifacts, { recursive: true });
		let state = await ik(page);
		assert(state.selected === 1, `the left hand is not selected: ${JSON.stringify(state)}`);
		assert(state.choices.every((c) => c.available), `solvers unavailable with the priors loaded: ${JSON.stringify(state.choices)}`);
		const start = state.targets;

		for (const [solver, dx, dy] of [['JDLS', 60, -40], ['MGIK-100', -70, 50]]) {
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
			assert(gap <= 1.0, `${solver}: the hand is ${gap.toFixed(3)} cm from its target (${JSON.stringify(state.stats)})`);
			assert(state.stats && state.stats.targetErrorCm <= 1.0 && state.stats.ms >= 0, `${solver}: stats ${JSON.stringify(state.stats)}`);
			const shown = await page.locator('.ik-stats .ik-target').textContent();
			assert(shown.endsWith('cm') && Number.parseFloat(shown) <= 1.0, `${solver}: the panel shows target error ${JSON.stringify(shown)}`);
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
}
