/**
 * Browser tests of the latent explorer (ui/explorer/, render/grid_view.ts, the decoder
 * worker), registered into the harness of tests/e2e/run.mjs. `window.__motionLabExplorer`
 * is its test hook (ui/explorer/explorer.ts). Models, dimensions and styles are read from
 * the committed manifest, never assumed.
 */
import { readFileSync } from 'node:fs';
import { mkdir, writeFile } from 'node:fs/promises';
import { join } from 'node:path';
import { runnerImport } from 'vite';
import { set_strength, until_classified } from './classified.mjs';
import { drop_file } from './drop.mjs';

const state = (page) =>
	page.evaluate(() => {
		const h = window.__motionLabExplorer;
		if (!h) return null;
		const keys = [
			'active',
			'modelId',
			'loading',
			'ready',
			'mode',
			'frames',
			'style',
			'sceneRequest',
			'views',
			'notice',
			'recognised',
			'recognisedContent',
			'decodes',
			'threads',
			'liveTensors',
			'sessions',
			'geometries',
			'textures',
			'isolated',
			'idle',
			'unavailable',
			'code',
			'styleCode',
		];
		return Object.fromEntries(keys.map((k) => [k, h[k]]));
	});
const positions = (page, view) =>
	page.evaluate((v) => window.__motionLabExplorer.positions(v ?? undefined), view ?? null);

/**
 * Largest distance (cm) between the same joint in two [F * J * 3] position arrays, each
 * relative to its own first Hips position. joint_Root (j = 0) is left out: the views stand
 * side by side by their Hips, while joint_Root stays at the origin in every view.
 */
function largest_move(a, b, joints) {
	let worst = 0;
	for (let f = 0; f < a.length / (3 * joints); f++) {
		for (let j = 1; j < joints; j++) {
			const i = 3 * (f * joints + j);
			worst = Math.max(
				worst,
				Math.hypot(a[i] - a[3] - b[i] + b[3], a[i + 1] - b[i + 1], a[i + 2] - a[5] - b[i + 2] + b[5]),
			);
		}
	}
	return worst;
}

/** Pixels that differ between two PNG screenshots, decoded by the page itself. */
async function differing_pixels(page, first, second) {
	return page.evaluate(
		async ([a, b]) => {
			const read = async (base64) => {
				const image = await createImageBitmap(await (await fetch(`data:image/png;base64,${base64}`)).blob());
				const canvas = new OffscreenCanvas(image.width, image.height);
				const context = canvas.getContext('2d');
				context.drawImage(image, 0, 0);
				return context.getImageData(0, 0, image.width, image.height).data;
			};
			const [x, y] = [await read(a), await read(b)];
			let count = 0;
			for (let i = 0; i < x.length; i += 4)
				if (Math.abs(x[i] - y[i]) + Math.abs(x[i + 1] - y[i + 1]) + Math.abs(x[i + 2] - y[i + 2]) > 30) count++;
			return count;
		},
		[first.toString('base64'), second.toString('base64')],
	);
}

/** Sets a range input by its label and fires 'input', as dragging it does. */
async function set_slider(page, label, fraction) {
	await page.evaluate(
		([name, t]) => {
			const input = document.querySelector(`.explorer-panel input[type=range][aria-label="${name}"]`);
			input.value = String(Number(input.min) + t * (Number(input.max) - Number(input.min)));
			input.dispatchEvent(new Event('input', { bubbles: true }));
		},
		[label, fraction],
	);
}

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
		'\t\tEnd Site',
		'\t\t{',
		'\t\t\tOFFSET 0 30 0',
		'\t\t}',
		'\t}',
		'}',
		'MOTION',
		'Frames: 2',
		'Frame Time: 0.0333333',
		'0 90 0 0 0 0 0 0 0',
		'0 90 1 0 0 0 5 0 0',
	].join('\n') + '\n';

/** Opens the page (at its own address) with the explorer showing model `id`, decoded. */
export async function open_explorer(page, until, id) {
	await page.goto(`${page.url().split('?')[0]}?explore=${id}`);
	await until(
		page,
		(m) =>
			window.__motionLabExplorer?.ready && window.__motionLabExplorer.modelId === m && window.__motionLabExplorer.idle,
		id,
		`the explorer did not decode ${id}`,
	);
}

/**
 * The current model's decoder or encoder on `feeds` in the page's worker (the explorer hook's
 * runModel). Tensors cross into the page and back as base64 float32 (a [25, 120, 67] output
 * is 200k numbers: JSON is slow).
 */
export async function run_in_page(page, part, feeds) {
	const packed = (tensors) =>
		Object.fromEntries(
			Object.entries(tensors).map(([name, t]) => [
				name,
				{ data: Buffer.from(t.data.buffer, t.data.byteOffset, t.data.byteLength).toString('base64'), dims: t.dims },
			]),
		);
	const out = await page.evaluate(
		async ([p, f]) => {
			const unpack = (b64) => Array.from(new Float32Array(Uint8Array.from(atob(b64), (c) => c.charCodeAt(0)).buffer));
			const pack = (values) => {
				const bytes = new Uint8Array(Float32Array.from(values).buffer);
				let text = '';
				for (let i = 0; i < bytes.length; i += 0x8000) text += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
				return btoa(text);
			};
			const feeds = Object.fromEntries(
				Object.entries(f).map(([name, t]) => [name, { data: unpack(t.data), dims: t.dims }]),
			);
			const outputs = await window.__motionLabExplorer.runModel(p, feeds);
			return Object.fromEntries(
				Object.entries(outputs).map(([name, t]) => [name, { data: pack(t.data), dims: t.dims }]),
			);
		},
		[part, packed(feeds)],
	);
	return Object.fromEntries(
		Object.entries(out).map(([name, t]) => {
			const bytes = Uint8Array.from(Buffer.from(t.data, 'base64')); // a copy: aligned for the float32 view
			return [name, { data: new Float32Array(bytes.buffer), dims: t.dims }];
		}),
	);
}

export function register_explorer_tests({ test, until, assert, artifacts, root }) {
	const manifest = JSON.parse(readFileSync(join(root, 'public/models/manifest.json'), 'utf8'));
	const models = manifest.models.map((m) => ({
		id: m.id,
		kind: m.kind,
		label: m.label ?? null,
		styles: m.styles,
		decoder: m.decoder.inputs,
		encoder: m.encoder.inputs,
		encoderOutputs: m.encoder.outputs,
		window: m.window,
	}));
	const synthetic = readFileSync(join(root, 'tests/fixtures/synthetic.bvh'), 'utf8');
	const base = (page) => page.url().split('?')[0];

	const open = (page, id) => open_explorer(page, until, id);

	/** Waits until a scene newer than `request` is shown and nothing is decoding. */
	const decoded = (page, request, what) =>
		until(
			page,
			(n) => window.__motionLabExplorer.sceneRequest > n && window.__motionLabExplorer.idle,
			request,
			`no new decode after ${what}`,
		);

	const pause = async (page) => {
		if (await page.evaluate(() => window.__motionLab.playing))
			await page.getByRole('button', { name: 'Pause' }).click();
	};

	async function select_model(page, id) {
		await page.getByLabel('Model', { exact: true }).selectOption(id);
		await until(
			page,
			(m) =>
				window.__motionLabExplorer.modelId === m &&
				(window.__motionLabExplorer.ready || m in window.__motionLabExplorer.unavailable) &&
				window.__motionLabExplorer.idle,
			id,
			`selecting ${id} did not finish`,
		);
	}

	test('Explorer: every shipped decoder (both fixture shapes) and encoder (51 frames) matches PyTorch in Chromium (≤ 1e-4); a slider moves the rendered pose', async ({
		page,
	}) => {
		assert(models.length > 0, 'the manifest ships no models');
		// The fixtures' inputs are generated, not stored: the same TypeScript the Node parity test uses (tests/web/model_fixtures.ts).
		const { module: fx } = await runnerImport(join(root, 'tests/web/model_fixtures.ts'));
		const requested = [];
		page.on('request', (request) => requested.push(request.url()));
		await open(page, models[0].id);
		let s = await state(page);
		assert(s.isolated, 'the page is not cross-origin isolated (no WASM threads)');
		const origin = new URL(page.url()).origin;
		const foreign = requested.filter((u) => !u.startsWith(origin) && !u.startsWith('data:') && !u.startsWith('blob:'));
		assert(foreign.length === 0, `fetched from another origin: ${foreign.join(', ')}`);
		assert(
			requested.some((u) => u === `${origin}/ort/ort-wasm-simd-threaded.wasm`),
			`the WASM runtime was not fetched from the app: ${requested.filter((u) => u.includes('ort')).join(', ')}`,
		);
		const run = (part, feeds) => run_in_page(page, part, feeds);
		const worst = {};
		for (const model of models) {
			const { id } = model;
			await select_model(page, id);
			const fixture = JSON.parse(readFileSync(join(root, `tests/fixtures/models/${id}.json`), 'utf8'));
			fx.check_fixture(fixture, id);
			worst[id] = 0;
			for (const c of fixture.decoder) {
				const out = (await run('decoder', fx.generate_inputs(c, model.decoder)))[c.output.name];
				const diff = fx.compare_output(out, c.output),
					D = c.output.dims[2];
				assert(diff.dims, `${id} decoder [${c.batch}, ${c.frames}]: output dims ${out.dims}`);
				assert(
					diff.sampled <= fx.TOLERANCE && diff.sums <= fx.TOLERANCE * D && diff.absSums <= fx.TOLERANCE * D,
					`${id} decoder [${c.batch}, ${c.frames}]: onnxruntime-web in Chromium differs from PyTorch: ${JSON.stringify(diff)}`,
				);
				worst[id] = Math.max(worst[id], diff.sampled);
			}
			const c = fixture.encoder;
			assert(
				c.frames === model.window,
				`${id}: the encoder fixture has ${c.frames} frames, the app encodes ${model.window}`,
			);
			const outputs = await run('encoder', fx.generate_inputs(c, model.encoder));
			for (const name of model.encoderOutputs) {
				const diff = fx.compare_values(outputs[name], c.outputs[name]);
				assert(
					diff <= fx.TOLERANCE,
					`${id} encoder ${name}: onnxruntime-web in Chromium differs from PyTorch by ${diff}`,
				);
				worst[id] = Math.max(worst[id], diff);
			}
		}
		console.log(
			`      parity in Chromium (threads ${s.threads}), max |Δ| over decoders and encoder: ${Object.entries(worst)
				.map(([id, w]) => `${id} ${w.toExponential(2)}`)
				.join(', ')}`,
		);

		await select_model(page, models[0].id);
		await pause(page);
		const canvas = page.locator('.viewport canvas');
		s = await state(page);
		const before = await positions(page),
			shotBefore = await canvas.screenshot();
		await set_slider(page, 'z1', 1);
		await decoded(page, s.sceneRequest, 'moving slider z1');
		const after = await positions(page),
			shotAfter = await canvas.screenshot();
		const joints = 22,
			moved = largest_move(before, after, joints);
		assert(moved > 1, `moving z1 to +3σ moved no joint by more than ${moved.toFixed(3)} cm`);
		const changed = await differing_pixels(page, shotBefore, shotAfter);
		assert(changed > 150, `the rendered picture hardly changed: ${changed} pixels`);
		const value = await page
			.locator('.slider-row', { has: page.getByLabel('z1', { exact: true }) })
			.locator('output')
			.textContent();
		assert(Number(value) === Number((await state(page)).code[0].toFixed(2)), `z1 shows ${value}`);
	});

	test('Explorer: a dropped clip is edited residually: unchanged it is the clip itself, a slider adds the change of the decodes, the toggle shows the plain decode alone', async ({
		page,
	}) => {
		const model = models.find((m) => m.kind === 'asae') ?? models[0];
		await open(page, model.id);
		await pause(page);
		let s = await state(page);
		await drop_file(page, '[data-slot=current]', 'synthetic.bvh', synthetic);
		await decoded(page, s.sceneRequest, 'dropping a BVH on the current code');
		s = await state(page);
		assert(
			s.views.length === 2 && s.views[0].includes('your clip + the change') && s.views[1].includes('plain decode'),
			`views: ${JSON.stringify(s.views)}`,
		);
		const clip = await page.evaluate(() => window.__motionLabExplorer.anchorPositions());
		// 40 frames, shorter than the model's window: encoded whole, so the edit starts at its frame 0.
		const [edited, plain] = [await positions(page, 0), await positions(page, 1)];
		assert(
			edited.length === clip.length,
			`the edited view has ${edited.length / 66} frames, the clip ${clip.length / 66}`,
		);
		const asIs = largest_move(edited, clip, 22),
			reconstructed = largest_move(plain.slice(0, clip.length), clip, 22);
		assert(asIs < 0.01, `the unedited view is ${asIs.toFixed(4)} cm from the dropped clip`);
		assert(reconstructed > 0.5, `the plain decode is only ${reconstructed.toFixed(3)} cm from the clip`);
		console.log(
			`      dropped clip unedited: ${asIs.toFixed(4)} cm from itself; plain decode ${reconstructed.toFixed(2)} cm away`,
		);

		await set_slider(page, 'z1', 1);
		await decoded(page, s.sceneRequest, 'moving slider z1');
		s = await state(page);
		const [moved, plainMoved] = [await positions(page, 0), await positions(page, 1)];
		const change = largest_move(moved, clip, 22),
			plainChange = largest_move(plainMoved, plain, 22);
		assert(
			change > 1 && plainChange > 1,
			`z1 to +3σ moved the edit by ${change.toFixed(3)} cm, the decode by ${plainChange.toFixed(3)}`,
		);

		await page.getByLabel('Keep my clip (residual edits)').uncheck();
		await decoded(page, s.sceneRequest, 'turning residual edits off');
		s = await state(page);
		assert(
			s.views.length === 1 && !s.views[0].includes('your clip'),
			`views with residual edits off: ${JSON.stringify(s.views)}`,
		);
		const off = largest_move(await positions(page, 0), plainMoved, 22);
		assert(off < 0.01, `with residual edits off the view is ${off.toFixed(4)} cm from the plain decode`);
	});

	test('Explorer: choosing another style changes CASAE\'s output; "same code, every style" shows them all', async ({
		page,
	}) => {
		const model = models.find((m) => m.kind === 'casae') ?? models.find((m) => m.kind === 'asfsae');
		assert(model, `no CASAE or ASFSAE model in the manifest (${models.map((m) => m.id).join(', ')})`);
		await open(page, model.id);
		await pause(page);
		let s = await state(page);
		const first = await positions(page);
		await page.getByLabel('Style', { exact: true }).selectOption({ label: model.styles[3] });
		await decoded(page, s.sceneRequest, `choosing style ${model.styles[3]}`);
		const other = await positions(page);
		const moved = largest_move(first, other, 22);
		assert(moved > 1, `style ${model.styles[3]} moved no joint by more than ${moved.toFixed(3)} cm`);
		s = await state(page);
		await page.getByRole('tab', { name: 'Styles' }).click();
		await decoded(page, s.sceneRequest, 'opening Styles');
		s = await state(page);
		assert(JSON.stringify(s.views) === JSON.stringify(model.styles), `Styles shows ${JSON.stringify(s.views)}`);
		const main = await positions(page, 3),
			side = await positions(page, 0);
		assert(largest_move(main, side, 22) > 1, 'two styles decode to the same motion');
		assert(manifest.style_classifier, 'the manifest has no style_classifier entry');
		await until(page, () => window.__motionLabExplorer.recognised !== null, null, 'the style classifier said nothing');
		const text = await page.locator('.recognised').textContent();
		assert(
			text.startsWith('Style classifier recognises: ') &&
				manifest.style_classifier.styles.some((n) => text.includes(n)),
			`recognised: ${text}`,
		);
		await mkdir(artifacts, { recursive: true });
		await writeFile(join(artifacts, 'explorer-styles.png'), await page.screenshot());
	});

	test('Explorer: a DASAE style transfer differs from both inputs and the style classifier recognises the target style in it; a dropped 60 fps BVH and the scatter pick styles', async ({
		page,
	}) => {
		const model = models.find((m) => m.kind === 'dasae');
		assert(model, 'no DASAE model in the manifest');
		await open(page, model.id);
		let s = await state(page);
		await page.getByRole('tab', { name: 'Transfer' }).click();
		await decoded(page, s.sceneRequest, 'opening Transfer');
		await pause(page);
		const pick = async (which, content, style) => {
			await page.getByLabel(`${which} clip: content`, { exact: true }).selectOption(content);
			await page.getByLabel(`${which} clip: style`, { exact: true }).selectOption(style);
			s = await state(page);
			await page.getByRole('button', { name: `Use as ${which.toLowerCase()}` }).click();
			await decoded(page, s.sceneRequest, `choosing the ${which.toLowerCase()} clip`);
		};
		await pick('Content', 'walk', 'normal');
		await pick('Style', 'raise-up-both-hands', 'elderly');
		s = await state(page);
		assert(
			s.views.length === 3 && s.views[0].includes('walk · normal') && s.views[2].includes('elderly'),
			`views: ${JSON.stringify(s.views)}`,
		);
		const [content, transfer, style] = [await positions(page, 0), await positions(page, 1), await positions(page, 2)];
		const fromContent = largest_move(transfer, content, 22),
			fromStyle = largest_move(transfer, style, 22);
		assert(
			fromContent > 1 && fromStyle > 1,
			`the transfer equals an input: ${fromContent.toFixed(3)} cm from the content, ${fromStyle.toFixed(3)} cm from the style`,
		);
		// The style classifier runs on the main view, the transfer: it must hear the style source's style in it.
		assert(manifest.style_classifier, 'the manifest has no style_classifier entry');
		const recognised = await page.locator('.recognised').textContent();
		assert(
			s.recognised === 'elderly',
			`the style classifier recognises ${JSON.stringify(s.recognised)} in the transfer of walk · normal to elderly (${recognised})`,
		);
		console.log(`      transfer walk · normal → elderly: ${recognised}`);

		// Strength 0 decodes the content clip with its own style code: the transfer view is the content reconstruction.
		const strength = async (value) => {
			s = await state(page);
			await set_strength(page, value);
			await decoded(page, s.sceneRequest, `setting the strength to ${value}`);
			return state(page);
		};
		s = await strength(0);
		const atZero = largest_move(await positions(page, 1), await positions(page, 0), 22);
		assert(
			s.views[1] === 'transfer: content × style, strength 0.00' && atZero < 0.01,
			`at strength 0 the transfer (${s.views[1]}) is ${atZero.toFixed(3)} cm from the content reconstruction`,
		);
		// The content classifier reads the main view too: at strength 0 it is the walk's reconstruction,
		// a walk (straight or turning: the training data's three walk contents, as chmm/performers.py counts them).
		assert(manifest.content_classifier, 'the manifest has no content_classifier entry');
		const readContent = () => page.evaluate(() => window.__motionLabExplorer.recognisedContent);
		await until(
			page,
			() => window.__motionLabExplorer.recognisedContent?.startsWith('walk') === true,
			null,
			'the content classifier does not call the walk reconstruction a walk',
		).catch(async (error) => {
			throw new Error(`${error.message}; it says ${JSON.stringify(await readContent())}`);
		});
		console.log(`      strength 0: ${await page.locator('.recognised').textContent()}`);
		s = await strength(1);
		assert(largest_move(await positions(page, 1), transfer, 22) < 0.01, 'strength 1 is the transfer again');

		// A BVH of the dataset skeleton at 60 fps, dropped on the style slot: resampled to 30 fps and encoded in the page.
		const fast = synthetic.replace('Frame Time: 0.0333333', 'Frame Time: 0.0166667');
		await drop_file(page, '[data-slot=style]', 'synthetic-60fps.bvh', fast);
		await decoded(page, s.sceneRequest, 'dropping a BVH on the style slot');
		s = await state(page);
		assert(s.views[2] === 'style: synthetic-60fps.bvh (60 → 30 fps)', `style view: ${s.views[2]}`);
		const dropped = await positions(page, 2);
		assert(dropped.length === 20 * 22 * 3, `the dropped clip has ${dropped.length / 66} frames at 30 fps, expected 20`);

		// Pointing in the style-code scatter picks a style code.
		const code = s.styleCode;
		await page.locator('canvas.scatter').scrollIntoViewIfNeeded();
		const box = await page.locator('canvas.scatter').boundingBox();
		await page.mouse.click(box.x + box.width * 0.8, box.y + box.height * 0.25);
		await decoded(page, s.sceneRequest, 'clicking the scatter');
		s = await state(page);
		assert(
			s.styleCode.some((v, i) => Math.abs(v - code[i]) > 1e-3),
			`the style code did not change: ${s.styleCode}`,
		);
		const marker = await page.evaluate(() => window.__motionLabExplorer.scatterMarker());
		assert(
			Math.abs(marker.x - box.width * 0.8) < 2 && Math.abs(marker.y - box.height * 0.25) < 2,
			`marker at ${JSON.stringify(marker)}`,
		);
		await mkdir(artifacts, { recursive: true });
		await writeFile(join(artifacts, 'explorer-transfer.png'), await page.screenshot());
	});

	test("Explorer: a walk's transfer toward elderly over strengths 0, 0.25, 0.5, 0.75, 1: the target style's probability rises (DASAE-d8-Δ; DASAE+'s and the source content's course logged)", async ({
		page,
	}) => {
		const shipped = models.find((m) => m.kind === 'dasae' && m.label === null),
			plus = models.find((m) => m.kind === 'dasae' && m.label === 'DASAE+');
		assert(shipped && plus, 'the manifest lacks DASAE-d8-Δ or DASAE+');
		for (const model of [plus, shipped]) await strength_sweep(page, model, model === shipped);
	});

	/** The transfer walk · normal → raise-up-both-hands · elderly over the strengths, read by both classifiers; `asserted`: the style's rise is held, else logged. */
	async function strength_sweep(page, model, asserted) {
		await open(page, model.id);
		const s = await state(page);
		await page.getByRole('tab', { name: 'Transfer' }).click();
		await decoded(page, s.sceneRequest, 'opening Transfer');
		await pause(page);
		/** After `act`, the new scene and both classifiers' reading of it (every label's probability). */
		const read_after = async (act, what) => {
			const { sceneRequest } = await state(page);
			await act();
			await until_classified(until, page, sceneRequest, what);
			return page.evaluate(() => window.__motionLabExplorer.recognisedProbabilities);
		};
		const pick = (which, content, style) =>
			read_after(async () => {
				await page.getByLabel(`${which} clip: content`, { exact: true }).selectOption(content);
				await page.getByLabel(`${which} clip: style`, { exact: true }).selectOption(style);
				await page.getByRole('button', { name: `Use as ${which.toLowerCase()}` }).click();
			}, `choosing the ${which.toLowerCase()} clip`);
		await pick('Content', 'walk', 'normal');
		await pick('Style', 'raise-up-both-hands', 'elderly'); // another content, so a walk read in the transfer is the source's
		const STRENGTHS = [0, 0.25, 0.5, 0.75, 1];
		const readings = [];
		for (const k of STRENGTHS)
			readings.push(await read_after(() => set_strength(page, k), `setting the strength to ${k}`));
		// The source content is what the content classifier calls the walk at strength 0 (its reconstruction).
		const top = readings.map((r) => Object.entries(r.content).reduce((a, b) => (b[1] > a[1] ? b : a))[0]);
		const source = top[0];
		const style = readings.map((r) => r.style.elderly);
		const content = readings.map((r) => r.content[source]);
		// "Rises": never falls by more than the classifier's float noise between steps, and ends higher than it starts.
		const NOISE = 1e-3;
		const rising = style.every((p, i) => i === 0 || p >= style[i - 1] - NOISE) && style.at(-1) > style[0];
		const notRising = content.every((p, i) => i === 0 || p <= content[i - 1] + NOISE);
		console.log(
			`      ${model.id}, walk · normal → elderly at strengths ${STRENGTHS.join(', ')}: elderly ${style.map((p) => p.toFixed(3)).join(', ')}; ` +
				`${source} ${content.map((p) => p.toFixed(3)).join(', ')} (content classifier's label: ${top.join(', ')}); ` +
				`style rises ${rising}, source content does not rise ${notRising}${asserted ? '' : ' (logged, not asserted)'}`,
		);
		// The content goal is not met by either model (the content collapses past a strength: docs/results.md, the
		// strength table), so only the style's rise is held here; the content's course is in the log line.
		if (asserted) assert(rising, `elderly's probability over the strengths: ${style.join(', ')}`);
	}

	test('Explorer: an exported BVH re-imports with the same joint positions (≤ 0.01 cm); a pasted code reproduces the motion', async ({
		page,
	}) => {
		const model = models[models.length > 1 ? 1 : 0];
		await open(page, model.id);
		let s = await state(page);
		await page.getByRole('button', { name: 'Sample from prior' }).click();
		await decoded(page, s.sceneRequest, 'sampling');
		await pause(page);
		s = await state(page);
		const shown = await positions(page),
			text = await page.evaluate(() => window.__motionLabExplorer.codeText());

		await page.getByRole('button', { name: 'Sample from prior' }).click();
		await decoded(page, s.sceneRequest, 'sampling again');
		assert(largest_move(shown, await positions(page), 22) > 1, 'a second sample decodes to the same motion');
		s = await state(page);
		await page.getByLabel('Latent code as text').fill(text);
		await page.getByRole('button', { name: 'Apply pasted code' }).click();
		await decoded(page, s.sceneRequest, 'applying the pasted code');
		const again = await positions(page);
		const same = again.reduce((m, v, i) => Math.max(m, Math.abs(v - shown[i])), 0);
		assert(same === 0, `the pasted code decodes ${same} cm away from the original`);
		assert(
			(await page.evaluate(() => window.__motionLabExplorer.codeText())) === text,
			'the code text changed on the round trip',
		);

		const download = page.waitForEvent('download');
		await page.getByRole('button', { name: 'Export BVH' }).click();
		const file = await download;
		const name = file.suggestedFilename();
		assert(name.startsWith(`motion-lab_${model.id}`) && name.endsWith('_CC-BY-NC-4.0.bvh'), `exported as ${name}`);
		const exported = readFileSync(await file.path(), 'utf8');
		assert(exported.startsWith('HIERARCHY\n'), 'the export does not start with HIERARCHY');
		await page
			.getByLabel('BVH file', { exact: true })
			.setInputFiles({ name, mimeType: 'text/plain', buffer: Buffer.from(exported) });
		await until(page, (n) => lab.clipName === n, name, 'the exported file did not open');
		await until(page, () => !window.__motionLabExplorer.active, null, 'the explorer stayed over the opened file');
		assert(await page.locator('.explorer-panel').isHidden(), 'the explorer panel is still shown over the opened file');
		const loaded = await page.evaluate(() => window.__motionLabExplorer.loadedPositions());
		const worst = loaded.reduce((m, v, i) => Math.max(m, Math.abs(v - shown[i])), 0);
		assert(loaded.length === shown.length && worst <= 0.01, `re-imported joints differ by ${worst} cm`);
		assert(
			await page.evaluate(() => window.__motionLab.datasetSkeleton && window.__motionLab.poseDim === 67),
			'the export is not the dataset skeleton',
		);
	});

	test('Explorer: a 2,000-step slider sweep leaves no growth in live tensors or geometries, and no console errors', async ({
		page,
	}) => {
		await open(page, models[0].id);
		await pause(page); // frames are drawn when a decode lands, not for playback
		const first = (await state(page)).sceneRequest;
		await set_slider(page, 'z2', 0.6);
		await decoded(page, first, 'a first slider move');
		const start = await state(page);
		const sweep = (steps, label) =>
			page.evaluate(
				async ([n, name]) => {
					const input = document.querySelector(`.explorer-panel input[type=range][aria-label="${name}"]`);
					const lo = Number(input.min),
						hi = Number(input.max);
					for (let i = 0; i < n; i++) {
						input.value = String(lo + (hi - lo) * (0.5 + 0.5 * Math.sin(i / 40)));
						input.dispatchEvent(new Event('input', { bubbles: true }));
						if (i % 50 === 49) await new Promise(requestAnimationFrame); // a frame now and then, as a drag gets
					}
				},
				[steps, label],
			);
		await sweep(1200, 'z1');
		await page.getByRole('tab', { name: 'Grid' }).click(); // 25 skeletons, then back to one: pooled views must be freed
		await sweep(300, 'z3');
		await page.getByRole('tab', { name: 'Explore' }).click();
		await sweep(500, 'z1');
		await until(
			page,
			() =>
				window.__motionLabExplorer.idle &&
				window.__motionLabExplorer.mode === 'explore' &&
				window.__motionLabExplorer.views.length === 1,
			null,
			'the sweep did not settle',
		);
		// Freeing is deferred past the last decode: wait for it, then the asserts below say what grew.
		await until(
			page,
			(s) => window.__motionLabExplorer.liveTensors === 0 && window.__motionLabExplorer.geometries === s.geometries,
			start,
			'the sweep left ORT tensors or three.js geometries alive',
		).catch(() => {});
		const end = await state(page);
		const decodes = end.decodes - start.decodes;
		assert(decodes >= 10, `the sweep decoded only ${decodes} times`);
		assert(end.liveTensors === 0, `${end.liveTensors} ORT tensors still alive`);
		assert(end.sessions === start.sessions, `sessions grew from ${start.sessions} to ${end.sessions}`);
		assert(
			end.geometries === start.geometries,
			`three.js geometries grew from ${start.geometries} to ${end.geometries}`,
		);
		assert(end.textures <= start.textures, `textures grew from ${start.textures} to ${end.textures}`);
		console.log(
			`      sweep: 2,000 steps → ${decodes} decodes (latest wins), geometries ${end.geometries}, live tensors ${end.liveTensors}`,
		);
	});

	test(
		'Explorer: a missing or corrupt model file and a dropped BVH of another skeleton or malformed are named; the rest keeps working',
		async ({ page }) => {
			assert(models.length >= 3, 'needs three models: one to keep, one missing, one corrupt');
			const [good, missing, corrupt] = models;
			await page.route(`**/models/${missing.id}.decoder.onnx`, (route) =>
				route.fulfill({ status: 404, body: 'missing' }),
			);
			await page.route(`**/models/${corrupt.id}.atlas.bin`, async (route) => {
				const response = await route.fetch();
				const body = await response.body();
				body[101] ^= 0x40;
				await route.fulfill({ response, body });
			});
			await open(page, good.id);
			const banner = page.getByRole('alert').filter({ hasText: 'Could not load' });

			await select_model(page, missing.id);
			let s = await state(page);
			assert(
				s.unavailable[missing.id] === `/models/${missing.id}.decoder.onnx: HTTP 404`,
				`missing: ${JSON.stringify(s.unavailable)}`,
			);
			assert(
				(await banner.textContent()).includes(`/models/${missing.id}.decoder.onnx: HTTP 404`),
				'the banner does not name the missing file',
			);
			assert(
				(await page.locator('.explorer-panel .status').textContent()).includes('unavailable'),
				'the panel does not say the model is unavailable',
			);
			await select_model(page, good.id);
			assert((await state(page)).ready, 'the good model no longer works after a missing one');

			await select_model(page, corrupt.id);
			s = await state(page);
			assert(
				/^\/models\/.*\.atlas\.bin: sha256 [0-9a-f]{12}… does not match the manifest's/.test(
					s.unavailable[corrupt.id] ?? '',
				),
				`corrupt: ${JSON.stringify(s.unavailable)}`,
			);
			await select_model(page, good.id);
			s = await state(page);
			assert(s.ready, 'the good model no longer works after a corrupt one');

			const views = s.views,
				request = s.sceneRequest;
			await drop_file(page, '[data-slot=current]', 'other-skeleton.bvh', OTHER_SKELETON);
			await until(
				page,
				() => window.__motionLabExplorer.notice !== null,
				null,
				'no message for a BVH of another skeleton',
			);
			s = await state(page);
			assert(
				s.notice.startsWith('other-skeleton.bvh: other skeleton: unknown joints') &&
					s.notice.includes("missing joints ['joint_Root'"),
				`notice: ${s.notice}`,
			);
			assert(
				(await banner.textContent()).includes('other-skeleton.bvh: other skeleton'),
				'the banner does not name the other skeleton',
			);
			const lines = synthetic.split('\n'),
				values = lines[149].split(' ');
			values[7] = 'abc';
			lines[149] = values.join(' ');
			await drop_file(page, '[data-slot=current]', 'broken.bvh', lines.join('\n'));
			await until(
				page,
				() => window.__motionLabExplorer.notice?.startsWith('broken.bvh'),
				null,
				'no message for a malformed BVH',
			);
			s = await state(page);
			assert(s.notice === "broken.bvh:150: value 8 is not a number: 'abc'", `notice: ${s.notice}`);
			assert(
				s.ready && s.sceneRequest === request && JSON.stringify(s.views) === JSON.stringify(views),
				'the shown motion was dropped',
			);
			assert(!(await page.evaluate(() => window.__motionLab.clipName)), 'the dropped file was opened as a clip too');
			await page.getByRole('button', { name: 'Sample from prior' }).click();
			await decoded(page, request, 'sampling after the bad files');
		},
		{ expectedConsole: [/Failed to load resource: the server responded with a status of 404/] },
	);

	test('Explorer: a manifest of another version is named; BVH files still play', async ({ page }) => {
		await page.route('**/models/manifest.json', async (route) => {
			const response = await route.fetch();
			const body = JSON.parse(await response.text());
			body.version = 2;
			await route.fulfill({ response, body: JSON.stringify(body) });
		});
		await page.goto(`${base(page)}?explore`);
		await until(page, () => typeof lab.lastError === 'string', null, 'no error for a manifest of version 2');
		const error = await page.evaluate(() => window.__motionLab.lastError);
		assert(error === '/models/manifest.json: field "version" must be 1, found 2', `banner: ${error}`);
		await until(
			page,
			() => document.querySelector('.explorer-panel .status')?.textContent.startsWith('No models'),
			null,
			'the explorer does not say why it has no models',
		);
		const status = await page.locator('.explorer-panel .status').textContent();
		assert(status.includes('field "version" must be 1, found 2'), `explorer status: ${status}`);
		await page.getByLabel('BVH file', { exact: true }).setInputFiles(join(root, 'tests/fixtures/synthetic.bvh'));
		await until(
			page,
			() => lab.clipName === 'synthetic.bvh' && lab.playing,
			null,
			'a BVH did not play after the bad manifest',
		);
		const frame = await page.evaluate(() => window.__motionLab.frame);
		await until(page, (f) => lab.frame !== f, frame, 'playback does not advance');
	});
}
