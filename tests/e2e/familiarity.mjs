/**
 * Browser test of the explorer's familiarity readout (model/familiarity.ts), registered into the
 * harness of tests/e2e/run.mjs: for ASAE-Δ and CASAE-Δ (the style select's path), the test clip that
 * tests/fixtures/models/familiarity.json names (unpacked from the dataset archive at test time;
 * dataset clips are never committed, so without the archive the test is skipped, saying why)
 * is dropped on the explorer and reads "typical" with PyTorch's numbers, and the same clip with
 * its frames shuffled in time reads "far outside what it learned".
 */
import { readFileSync } from 'node:fs';
import { mkdir, writeFile } from 'node:fs/promises';
import { join } from 'node:path';
import { archive_missing, unpack_clips } from '../../scripts/dataset_archive.mjs';
import { drop_file } from './drop.mjs';

const READOUT_WAIT_MS = 120_000;
// Two models keep the suite inside its time budget: the page's window errors of every model are
// checked against PyTorch's in tests/web/familiarity.test.ts; here the drop-to-verdict path.
const MODELS = ['asae-delta', 'casae-delta'];
const PARITY_CM = 0.01; // the page's clip is parsed from the BVH, PyTorch's read from the cache; both decode within 1e-4 cm of each other

/** The BVH with its MOTION rows in a shuffled order (a seeded Fisher–Yates, the same every run). */
function shuffled_frames(text) {
	const lines = text.split('\n');
	const first = lines.findIndex((line) => line.startsWith('Frame Time:')) + 1;
	const rows = lines.slice(first).filter((line) => line.trim() !== '');
	let seed = 2018;
	const next = () => {
		seed = (Math.imul(seed, 1664525) + 1013904223) >>> 0;
		return seed / 2 ** 32;
	};
	for (let i = rows.length - 1; i > 0; i--) {
		const j = Math.floor(next() * (i + 1));
		[rows[i], rows[j]] = [rows[j], rows[i]];
	}
	return [...lines.slice(0, first), ...rows, ''].join('\n');
}

export function register_familiarity_tests({ test, until, assert, root, artifacts }) {
	const manifest = JSON.parse(readFileSync(join(root, 'public/models/manifest.json'), 'utf8'));
	const fixture = JSON.parse(readFileSync(join(root, 'tests/fixtures/models/familiarity.json'), 'utf8'));
	const missing = archive_missing();

	const models = manifest.models.filter((m) => MODELS.includes(m.id));

	test(
		'Explorer: a test clip dropped on "start from" reads typical for ASAE-Δ and CASAE-Δ (PyTorch\'s numbers), the same clip shuffled in time reads far outside',
		async ({ page }) => {
			assert(
				models.length === MODELS.length,
				`the manifest lacks ${MODELS.filter((id) => !models.some((m) => m.id === id))}`,
			);
			const names = [...new Set(models.map((m) => fixture.models[m.id]?.test_clip.name))];
			assert(
				!names.includes(undefined),
				`models without a familiarity fixture: ${models.filter((m) => !fixture.models[m.id]).map((m) => m.id)}`,
			);
			const { files, remove } = unpack_clips(names);
			try {
				const texts = Object.fromEntries(names.map((n, i) => [n, readFileSync(files[i], 'utf8')]));
				await page.goto(`${page.url().split('?')[0]}?explore=${models[0].id}`);
				await page.waitForFunction(() => window.__motionLabExplorer?.ready, null, {
					timeout: READOUT_WAIT_MS,
					polling: 100,
				});
				const lines = [],
					times = [];
				for (const model of models) {
					const expected = fixture.models[model.id].test_clip;
					await page.getByLabel('Model', { exact: true }).selectOption(model.id);
					await until(
						page,
						(m) =>
							window.__motionLabExplorer?.modelId === m &&
							window.__motionLabExplorer.ready &&
							window.__motionLabExplorer.idle,
						model.id,
						`${model.id} did not load`,
					);
					if (model.kind === 'casae' || model.kind === 'asfsae')
						await page.getByLabel('Style', { exact: true }).selectOption({ label: expected.style });
					const read = async (name, text) => {
						const t0 = Date.now();
						await drop_file(page, '[data-slot=current]', name, text);
						// Longer than `until` waits: the first drop on a model also loads its encoder, on a machine that may be training.
						await page
							.waitForFunction(
								(n) =>
									document.querySelector('.explorer-panel .origin')?.textContent === n &&
									window.__motionLabExplorer.familiarity !== null,
								name,
								{ timeout: READOUT_WAIT_MS, polling: 100 },
							)
							.catch(async () => {
								const notice = await page.evaluate(() => window.__motionLabExplorer.notice);
								throw new Error(
									`${model.id}: no familiarity readout for ${name} after ${Date.now() - t0} ms (explorer notice: ${notice})`,
								);
							});
						times.push(Date.now() - t0);
						const readout = page.locator('.code-section .familiarity');
						return {
							...(await page.evaluate(() => window.__motionLabExplorer.familiarity)),
							text: await readout.textContent(),
							title: await readout.getAttribute('title'),
						};
					};
					const typical = await read(expected.name, texts[expected.name]);
					assert(
						typical.verdict === 'typical' && typical.text.endsWith(': typical'),
						`${model.id}, ${expected.name}: ${typical.text}`,
					);
					assert(
						typical.windowErrorsCm.length === expected.window_errors_cm.length,
						`${model.id}: ${typical.windowErrorsCm.length} windows, PyTorch ${expected.window_errors_cm.length}`,
					);
					const off = Math.max(...typical.windowErrorsCm.map((e, n) => Math.abs(e - expected.window_errors_cm[n])));
					assert(
						off <= PARITY_CM,
						`${model.id}, ${expected.name}: window errors ${typical.windowErrorsCm} cm, PyTorch ${expected.window_errors_cm} cm`,
					);
					assert(
						typical.title.includes('test split') && typical.title.includes('90th percentile'),
						`the readout's title: ${typical.title}`,
					);
					const name = `shuffled-${expected.name}`;
					const shuffled = await read(name, shuffled_frames(texts[expected.name]));
					assert(
						shuffled.verdict === 'far-outside' && shuffled.text.endsWith(': far outside what it learned'),
						`${model.id}, ${name}: ${shuffled.text}`,
					);
					lines.push(
						`${model.id} ${expected.name}: ${typical.medianCm.toFixed(2)} / ${typical.worstCm.toFixed(2)} cm (max |Δ| PyTorch ${off.toExponential(1)}), ` +
							`shuffled ${shuffled.medianCm.toFixed(2)} / ${shuffled.worstCm.toFixed(2)} cm`,
					);
				}
				console.log(
					`      median / worst window: ${lines.join('\n      ')}\n      drop to readout: ${times.map((t) => `${t} ms`).join(', ')}`,
				);
				await mkdir(artifacts, { recursive: true });
				await writeFile(
					join(artifacts, 'explorer-familiarity.png'),
					await page.locator('.explorer-panel').screenshot(),
				);
			} finally {
				remove();
			}
		},
		{ skip: missing && `${missing}; its clips are never committed` },
	);
}
