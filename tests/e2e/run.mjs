/**
 * End-to-end tests in a real headless Chromium (Debian's /usr/bin/chromium driven by
 * playwright-core; nothing is downloaded). Builds the app, serves it as a static host does
 * (scripts/built_app.mjs: precompressed files, cross-origin-isolation headers) on a free
 * port, and checks what a person would: the page loads cleanly, a BVH file
 * draws a skeleton (counted in screenshot pixels), a broken file shows its file and line
 * while the previous clip keeps playing.
 *
 *   npm run test:e2e            (CHROMIUM=/path/to/chromium to use another build)
 *
 * Screenshots go to $E2E_ARTIFACTS (default: a temp folder, printed at the end).
 */
import { existsSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { mkdir, writeFile } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { CHROMIUM_ARGS, serve_built_app } from '../../scripts/built_app.mjs';

const ROOT = fileURLToPath(new URL('../..', import.meta.url));
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const SYNTHETIC = join(ROOT, 'tests/fixtures/synthetic.bvh');
const ARTIFACTS = process.env.E2E_ARTIFACTS ?? join(tmpdir(), 'motion-lab-e2e');
// A hang guard, not a speed limit: every wait is for a state of the page (`until`), and on a slow
// machine (one core shared with pytest, or a busy one) that state only comes later.
const WAIT_MS = 120_000;

/** A small BVH that is not the dataset's skeleton: a Hips-rooted chain with CMU-like names. */
const OTHER_SKELETON =
	[
		'HIERARCHY',
		'ROOT Hips',
		'{',
		'\tOFFSET 0 0 0',
		'\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation',
		'\tJOINT Chest',
		'\t{',
		'\t\tOFFSET 0 20 0',
		'\t\tCHANNELS 3 Zrotation Yrotation Xrotation',
		'\t\tJOINT Head',
		'\t\t{',
		'\t\t\tOFFSET 0 30 0',
		'\t\t\tCHANNELS 3 Zrotation Yrotation Xrotation',
		'\t\t\tEnd Site',
		'\t\t\t{',
		'\t\t\t\tOFFSET 0 12 0',
		'\t\t\t}',
		'\t\t}',
		'\t\tJOINT LeftArm',
		'\t\t{',
		'\t\t\tOFFSET 18 25 0',
		'\t\t\tCHANNELS 3 Zrotation Yrotation Xrotation',
		'\t\t\tEnd Site',
		'\t\t\t{',
		'\t\t\t\tOFFSET 45 0 0',
		'\t\t\t}',
		'\t\t}',
		'\t}',
		'\tJOINT LeftLeg',
		'\t{',
		'\t\tOFFSET 10 -5 0',
		'\t\tCHANNELS 3 Zrotation Yrotation Xrotation',
		'\t\tEnd Site',
		'\t\t{',
		'\t\t\tOFFSET 0 -85 0',
		'\t\t}',
		'\t}',
		'\tJOINT RightLeg',
		'\t{',
		'\t\tOFFSET -10 -5 0',
		'\t\tCHANNELS 3 Zrotation Yrotation Xrotation',
		'\t\tEnd Site',
		'\t\t{',
		'\t\t\tOFFSET 0 -85 0',
		'\t\t}',
		'\t}',
		'}',
		'MOTION',
		'Frames: 30',
		'Frame Time: 0.0333333',
		...Array.from({ length: 30 }, (_, f) => {
			const swing = 30 * Math.sin(f / 5);
			return [f, 92, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, swing, 0, 0, 0, 0, swing, 0, 0, -swing]
				.map((v) => v.toFixed(4))
				.join(' ');
		}),
	].join('\n') + '\n';

/** The synthetic clip with one non-numeric value on line 150 (a MOTION row). */
function broken_bvh() {
	const lines = readFileSync(SYNTHETIC, 'utf8').split('\n');
	const values = lines[149].split(' ');
	values[7] = 'abc';
	lines[149] = values.join(' ');
	return lines.join('\n');
}

// ---------------------------------------------------------------------------- harness

const tests = [];
/**
 * `options.expectedConsole`: console errors a test provokes on purpose (e.g. a 404 it serves), as regexps;
 * `options.skip`: why the test cannot run here (e.g. no dataset archive), printed instead of running it.
 */
const test = (name, fn, options = {}) => tests.push({ name, fn, ...options });

function assert(condition, message) {
	if (!condition) throw new Error(message);
}

/**
 * Waits until `predicate(arg)` holds in the page, where `lab` is the app's test hook
 * (window.__motionLab, ui/hooks/test_hook.ts); the message says what did not happen.
 */
async function until(page, predicate, arg, message) {
	try {
		await page.waitForFunction(predicate, arg, { timeout: WAIT_MS, polling: 50 });
	} catch {
		const lab = await page.evaluate(() => JSON.parse(JSON.stringify(window.__motionLab ?? null)));
		throw new Error(`${message} (app state: ${JSON.stringify(lab)})`);
	}
}

const lab = (page) => page.evaluate(() => ({ ...window.__motionLab }));

/**
 * Counts the viewport's pixels by colour class: the loaded clip's orange bones and joints,
 * the reference pose's blue-grey. Decoded by the page itself, so no PNG code is needed here.
 */
async function pixels(page, name) {
	const png = await page.locator('.viewport canvas').screenshot();
	await mkdir(ARTIFACTS, { recursive: true });
	await writeFile(join(ARTIFACTS, `${name}.png`), png);
	return page.evaluate(async (base64) => {
		const blob = await (await fetch(`data:image/png;base64,${base64}`)).blob();
		const image = await createImageBitmap(blob);
		const canvas = new OffscreenCanvas(image.width, image.height);
		const context = canvas.getContext('2d');
		context.drawImage(image, 0, 0);
		const data = context.getImageData(0, 0, image.width, image.height).data;
		let clip = 0,
			reference = 0;
		for (let i = 0; i < data.length; i += 4) {
			const r = data[i],
				g = data[i + 1],
				b = data[i + 2];
			if (r > 110 && r > 1.25 * g && r > 2 * b)
				clip++; // lit orange, from shadowed to highlight
			else if (b > 90 && b > 1.1 * r && b - r < 70 && g > 0.8 * r) reference++; // muted blue-grey
		}
		return { clip, reference, total: data.length / 4 };
	}, png.toString('base64'));
}

async function open_file(page, file) {
	await page.locator('input[type=file][aria-label="BVH file"]').setInputFiles(file);
}

// ------------------------------------------------------------------------------ tests

test('the page loads without console errors and shows the reference pose', async ({ page }) => {
	await until(page, () => lab.referenceShown && lab.renderedFrames > 0, null, 'the reference pose never rendered');
	const hint = await page.locator('.hint').textContent();
	assert(hint === 'Drop a .bvh file or use Open…', `hint reads ${JSON.stringify(hint)}`);
	const counts = await pixels(page, '1-reference');
	assert(counts.reference > 400, `the reference pose is not visible: ${JSON.stringify(counts)}`);
	assert(counts.clip < 50, `clip-coloured pixels before any clip loaded: ${JSON.stringify(counts)}`);
	// Headless with --disable-gpu, WebGL runs on SwiftShader: the stage detects it and draws without shadows (render/stage.ts).
	const { softwareRendering, viewerShadows } = await lab(page);
	assert(
		softwareRendering && !viewerShadows,
		`software rasteriser detected: ${softwareRendering}, shadows drawn: ${viewerShadows}`,
	);
	await page.getByRole('button', { name: 'About' }).click();
	const about = await page.locator('.about-panel .attribution').textContent();
	assert(
		about.includes('Bandai-Namco-Research-Motiondataset-2') && about.includes('CC BY-NC 4.0'),
		`About reads ${about}`,
	);
	// The sources of other people's motion that models trained on, each with its licence, once the manifest has loaded
	const others =
		JSON.parse(readFileSync(join(ROOT, 'public/models/manifest.json'), 'utf8')).attribution.also_trained_on ?? [];
	if (others.length > 0) {
		await until(
			page,
			() => document.querySelector('.about-panel .also-trained-on') !== null,
			null,
			'About names no other sources',
		);
		const also = await page.locator('.about-panel .also-trained-on').textContent();
		const absent = others.filter((o) => !also.includes(o.license) || !also.includes(o.url));
		assert(absent.length === 0, `About's other sources read ${also}; missing ${JSON.stringify(absent)}`);
	}
});

test('a BVH file picked with Open… renders a skeleton and plays', async ({ page }) => {
	await until(page, () => lab.referenceShown, null, 'the app did not start');
	const before = await pixels(page, '2-before');
	await open_file(page, SYNTHETIC);
	await until(page, () => lab.clipName === 'synthetic.bvh', null, 'synthetic.bvh did not load');
	const rendered = (await lab(page)).renderedFrames;
	await until(page, (n) => lab.renderedFrames > n, rendered, 'no frames rendered after loading');
	const state = await lab(page);
	assert(state.jointCount === 22 && state.frames === 40, `unexpected clip: ${JSON.stringify(state)}`);
	assert(
		state.datasetSkeleton && state.poseDim === 67,
		`the dataset skeleton was not recognised: ${JSON.stringify(state)}`,
	);
	const after = await pixels(page, '2-after');
	assert(after.clip > 1500, `too few skeleton pixels: ${JSON.stringify(after)}`);
	assert(
		after.clip > 10 * (before.clip + 10),
		`the skeleton did not appear: before ${before.clip}, after ${after.clip}`,
	);
	await until(page, (f) => lab.frame !== f, state.frame, 'playback does not advance');
	const notice = await page.locator('.clip-panel .ok').textContent();
	assert(notice.includes('pose vectors (67-D)'), `clip panel reads ${notice}`);

	await page.getByRole('button', { name: 'Pause' }).click();
	await page.locator('.scrub').fill('10');
	await until(page, () => !lab.playing && lab.frame === 10, null, 'scrubbing to frame 10 failed');
	const readout = await page.locator('.readout').textContent();
	assert(readout.startsWith('frame 11 / 40'), `readout reads ${readout}`);
});

test('a malformed BVH names its file and line, and the previous clip keeps playing', async ({ page }) => {
	await until(page, () => lab.referenceShown, null, 'the app did not start');
	await open_file(page, SYNTHETIC);
	await until(page, () => lab.clipName === 'synthetic.bvh' && lab.playing, null, 'synthetic.bvh did not load');
	await open_file(page, { name: 'broken.bvh', mimeType: 'text/plain', buffer: Buffer.from(broken_bvh()) });
	await until(page, () => typeof lab.lastError === 'string', null, 'no error for broken.bvh');
	const banner = page.getByRole('alert');
	const text = await banner.textContent();
	assert(text.includes("broken.bvh:150: value 8 is not a number: 'abc'"), `banner reads ${JSON.stringify(text)}`);
	assert(await banner.isVisible(), 'the banner is not visible');
	const state = await lab(page);
	assert(
		state.clipName === 'synthetic.bvh' && state.playing,
		`the previous clip was dropped: ${JSON.stringify(state)}`,
	);
	await until(page, (f) => lab.frame !== f, state.frame, 'the previous clip stopped playing');
	const counts = await pixels(page, '3-after-error');
	assert(counts.clip > 1500, `the previous clip is no longer drawn: ${JSON.stringify(counts)}`);
	await banner.getByRole('button', { name: 'Dismiss error' }).click();
	assert(!(await banner.isVisible()), 'the banner did not close');
});

test('a dropped BVH of another skeleton plays, with dataset features marked disabled', async ({ page }) => {
	await until(page, () => lab.referenceShown, null, 'the app did not start');
	await page.evaluate((text) => {
		const transfer = new DataTransfer();
		transfer.items.add(new File([text], 'other-skeleton.bvh', { type: 'text/plain' }));
		for (const type of ['dragenter', 'dragover', 'drop']) {
			document
				.querySelector('.app')
				.dispatchEvent(new DragEvent(type, { dataTransfer: transfer, bubbles: true, cancelable: true }));
		}
	}, OTHER_SKELETON);
	await until(page, () => lab.clipName === 'other-skeleton.bvh', null, 'the dropped file did not load');
	const state = await lab(page);
	assert(
		state.jointCount === 6 && !state.datasetSkeleton && state.poseDim === 0,
		`unexpected state: ${JSON.stringify(state)}`,
	);
	const notice = await page.locator('.clip-panel .notice').textContent();
	assert(
		notice.includes('Not the dataset skeleton') && notice.includes('disabled'),
		`notice reads ${JSON.stringify(notice)}`,
	);
	const rendered = state.renderedFrames;
	await until(page, (n) => lab.renderedFrames > n, rendered, 'no frames rendered');
	const counts = await pixels(page, '4-other-skeleton');
	assert(counts.clip > 500, `the other skeleton is not drawn: ${JSON.stringify(counts)}`);
});

// IK mode (tests/e2e/ik.mjs)
(await import('./ik.mjs')).register_ik_tests({ test, until, assert, artifacts: ARTIFACTS });

// The latent explorer (tests/e2e/explorer.mjs)
(await import('./explorer.mjs')).register_explorer_tests({ test, until, assert, artifacts: ARTIFACTS, root: ROOT });

// The Analyse panel (tests/e2e/analyse.mjs)
(await import('./analyse.mjs')).register_analyse_tests({ test, until, assert, root: ROOT, artifacts: ARTIFACTS });

// A user's own skeleton: retargeted, mapped, exported back (tests/e2e/own_motion.mjs)
(await import('./own_motion.mjs')).register_own_motion_tests({ test, until, assert, root: ROOT });

// How familiar an encoded clip is to the model (tests/e2e/familiarity.mjs)
(await import('./familiarity.mjs')).register_familiarity_tests({
	test,
	until,
	assert,
	root: ROOT,
	artifacts: ARTIFACTS,
});

// The same build from a host without the isolation headers (tests/e2e/deploy.mjs)
let plainUrl = null; // set once the build is served
(await import('./deploy.mjs')).register_deploy_tests({ test, until, assert, plainUrl: () => plainUrl });
/** Another Chromium beside the harness's, with `extra` flags (tests/e2e/backend.mjs: one that offers WebGPU). */
const launch = (extra) =>
	chromium.launch({ executablePath: CHROMIUM, headless: true, args: [...CHROMIUM_ARGS, ...extra] });
(await import('./backend.mjs')).register_backend_tests({ test, until, assert, root: ROOT, launch });

// ----------------------------------------------------------------------------- runner

async function main() {
	if (!existsSync(CHROMIUM)) {
		console.error(
			`e2e: no Chromium at ${CHROMIUM}. Install Debian's package (apt-get install -y chromium) ` +
				'or set CHROMIUM to a Chromium binary.',
		);
		console.log(`e2e: 0 passed, ${tests.length} failed`);
		process.exit(1);
	}
	const started = Date.now();
	const profile = mkdtempSync(join(tmpdir(), 'motion-lab-chromium-'));
	const app = await serve_built_app();
	const url = app.url;
	plainUrl = (await app.serve({ isolation: false })).url;
	let context;
	let passed = 0,
		failed = 0,
		skipped = 0;
	try {
		context = await chromium.launchPersistentContext(profile, {
			executablePath: CHROMIUM,
			headless: true,
			viewport: { width: 1100, height: 720 },
			args: CHROMIUM_ARGS,
		});
		context.setDefaultTimeout(WAIT_MS);
		await context.addInitScript(() => {
			Object.defineProperty(window, 'lab', { get: () => window.__motionLab ?? {} });
		});
		const only = process.env.E2E_ONLY; // run just the tests whose names contain this text
		for (const { name, fn, expectedConsole = [], skip } of tests.filter((t) => !only || t.name.includes(only))) {
			if (skip) {
				skipped++;
				console.log(`  - ${name} (skipped: ${skip})`);
				continue;
			}
			const page = await context.newPage();
			const problems = [];
			page.on('console', (message) => {
				if (message.type() === 'error' && !expectedConsole.some((re) => re.test(message.text()))) {
					problems.push(`console error: ${message.text()}`);
				}
			});
			page.on('pageerror', (error) => problems.push(`uncaught: ${error.message}`));
			const t0 = Date.now();
			try {
				const response = await page.goto(url);
				assert(response?.headers()['cross-origin-embedder-policy'] === 'require-corp', 'COEP header missing');
				await fn({ page });
				assert(problems.length === 0, problems.join('\n'));
				passed++;
				console.log(`  ✓ ${name} (${Date.now() - t0} ms)`);
			} catch (error) {
				failed++;
				console.log(`  ✗ ${name} (${Date.now() - t0} ms)\n      ${String(error.message).replace(/\n/g, '\n      ')}`);
				if (problems.length > 0) console.log(`      ${problems.join('\n      ')}`);
			} finally {
				await page.close();
			}
		}
	} finally {
		await context?.close();
		await app.close();
		rmSync(profile, { recursive: true, force: true });
	}
	console.log(`  screenshots: ${ARTIFACTS}`);
	console.log(
		`e2e: ${passed} passed, ${failed} failed, ${skipped} skipped (${((Date.now() - started) / 1000).toFixed(1)} s)`,
	);
	process.exit(failed === 0 && (passed + skipped === tests.length || process.env.E2E_ONLY) ? 0 : 1);
}

main().catch((error) => {
	console.error(error);
	console.log(`e2e: 0 passed, ${tests.length} failed`);
	process.exit(1);
});
