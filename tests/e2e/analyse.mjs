/**
 * Browser tests of the Analyse panel (ui/analyse/, model/chmm.ts), registered into the harness
 * of tests/e2e/run.mjs. `window.__motionLabAnalyse` is its test hook (ui/hooks/analyse_hook.ts).
 * The expected numbers are Python's, computed while the test runs (`python -m training
 * chmm-score`, training/chmm/export.py) on the very clip the page scores: a real test-split clip
 * unpacked from the dataset archive (named in tests/fixtures/chmm_golden.json; dataset clips are
 * never committed, so the test is skipped, saying why, without the archive) and the pose
 * vectors of the explorer's DASAE transfer.
 */
import { execFileSync } from 'node:child_process';
import { readFileSync } from 'node:fs';
import { mkdir, mkdtemp, rm, writeFile } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { archive_missing, unpack_clips } from '../../scripts/dataset_archive.mjs';

const analyse = (page) =>
	page.evaluate(() => {
		const h = window.__motionLabAnalyse;
		return h
			? {
					open: h.open,
					status: h.status,
					reason: h.reason,
					result: h.result,
					error: h.error,
					buttonDisabled: h.buttonDisabled,
				}
			: null;
	});

const TOLERANCE = 1e-6; // the issue's: posteriors, and log-likelihoods relative

export function register_analyse_tests({ test, until, assert, root, artifacts }) {
	const golden = JSON.parse(readFileSync(join(root, 'tests/fixtures/chmm_golden.json'), 'utf8'));
	const manifest = JSON.parse(readFileSync(join(root, 'public/models/manifest.json'), 'utf8'));
	const { contents, styles } = JSON.parse(readFileSync(join(root, golden.model), 'utf8'));

	/** Python's scores of clip files (BVH, or JSON pose vectors): training/chmm/export.py score_file. */
	const python_scores = (files) =>
		JSON.parse(
			execFileSync(
				join(root, '.venv/bin/python'),
				['-m', 'training', 'chmm-score', '--model', golden.model, ...files],
				{ cwd: root, encoding: 'utf8', env: { ...process.env, OMP_NUM_THREADS: '1' } },
			),
		);

	/** The panel's result against Python's for the same clip: every content's posterior and best log-likelihood, and θ. */
	const assert_matches_python = (result, python) => {
		assert(result.contents.length === contents.length, `${result.contents.length} contents on the panel`);
		let worstPosterior = 0,
			worstLog = 0,
			worstTheta = 0;
		for (const row of result.contents) {
			const c = contents.indexOf(row.name);
			const scores = python.log_likelihood.slice(c * styles.length, (c + 1) * styles.length);
			const best = scores.indexOf(Math.max(...scores));
			assert(
				row.bestStyle === styles[best],
				`${row.name}: best style ${row.bestStyle} on the page, ${styles[best]} in Python`,
			);
			worstPosterior = Math.max(worstPosterior, Math.abs(row.posterior - python.posterior[c]));
			worstLog = Math.max(worstLog, Math.abs(row.logLikelihood - scores[best]) / Math.abs(scores[best]));
		}
		result.theta.forEach((v, i) => {
			worstTheta = Math.max(worstTheta, Math.abs(v - python.theta[i]) / Math.max(1, Math.abs(python.theta[i])));
		});
		assert(
			worstPosterior <= TOLERANCE && worstLog <= TOLERANCE && worstTheta <= TOLERANCE,
			`page vs Python: posteriors differ by ${worstPosterior}, log-likelihoods by ${worstLog} relative, θ by ${worstTheta}`,
		);
		return { worstPosterior, worstLog, worstTheta };
	};

	// The project's own synthetic motion on the dataset skeleton, for what needs no real clip.
	const clip = { file: 'tests/fixtures/synthetic.bvh', name: 'synthetic.bvh' };
	const missing = archive_missing();

	test(
		"Analyse: a real test-split clip opened by the user ranks its true content first, with Python's posteriors, log-likelihoods and θ",
		async ({ page }) => {
			const { file, content } = golden.test_clip;
			const {
				files: [bvh],
				remove,
			} = unpack_clips([file]);
			try {
				const [python] = python_scores([bvh]);
				await until(page, () => window.__motionLabAnalyse?.status === 'ready', null, 'the CHMMs did not load');
				await page.getByRole('button', { name: 'Analyse' }).click();
				// The panel analyses the clip on screen at once (the reference pose, refused for its one
				// frame) and the opened file when it has loaded: only the file's outcome answers.
				await page.locator('input[type=file][aria-label="BVH file"]').setInputFiles(bvh);
				await until(
					page,
					(name) =>
						window.__motionLabAnalyse.result?.clip === name ||
						window.__motionLabAnalyse.error?.startsWith(`cannot analyse ${name}:`),
					file,
					`${file} was not analysed`,
				);
				const { result, error } = await analyse(page);
				assert(error === null, `analysis failed: ${error}`);
				assert(
					result.contents[0].name === content,
					`${file} (${content}) ranks ${result.contents[0].name} first: ${JSON.stringify(result.contents.slice(0, 3))}`,
				);
				const worst = assert_matches_python(result, python);
				const top = await page.locator('.analyse-content').first().textContent();
				assert(top.startsWith(content), `the panel's first row reads ${JSON.stringify(top)}`);
				console.log(
					`      ${file}: ${content} ${(100 * result.contents[0].posterior).toFixed(1)} %; page vs Python ${JSON.stringify(worst)}`,
				);
				await mkdir(artifacts, { recursive: true });
				await writeFile(join(artifacts, 'analyse.png'), await page.screenshot());
			} finally {
				remove();
			}
		},
		{ skip: missing && `${missing}; its clips are never committed` },
	);

	test('Analyse: a BVH of the synthetic motion opened by the user is classified: posteriors over every content and a fitted style vector', async ({
		page,
	}) => {
		await until(page, () => window.__motionLabAnalyse?.status === 'ready', null, 'the CHMMs did not load');
		await page.getByRole('button', { name: 'Analyse' }).click();
		await page.locator('input[type=file][aria-label="BVH file"]').setInputFiles(join(root, clip.file));
		await until(
			page,
			(name) =>
				window.__motionLabAnalyse.result?.clip === name ||
				window.__motionLabAnalyse.error?.startsWith(`cannot analyse ${name}:`),
			clip.name,
			`${clip.name} was not analysed`,
		);
		const { result, error } = await analyse(page);
		assert(error === null, `analysis failed: ${error}`);
		const total = result.contents.reduce((a, c) => a + c.posterior, 0);
		assert(
			Math.abs(total - 1) < 1e-9 && result.contents.length === contents.length,
			`posteriors: ${JSON.stringify(result.contents)}`,
		);
		assert(
			result.theta.length === golden.clips[0].theta.length && result.theta.every(Number.isFinite),
			`fitted θ ${JSON.stringify(result.theta)}`,
		);
		const top = await page.locator('.analyse-content').first().textContent();
		assert(top.startsWith(result.contents[0].name), `the panel's first row reads ${JSON.stringify(top)}`);
	});

	test("Analyse: classifies the explorer's DASAE transfer on screen as Python does, and the explorer shows the CHMM's verdict beside the style classifier's", async ({
		page,
	}) => {
		const model = manifest.models.find((m) => m.kind === 'dasae');
		assert(model, 'no DASAE model in the manifest');
		await page.goto(new URL(`?explore=${model.id}`, page.url()).href);
		await until(page, () => window.__motionLabExplorer?.ready, null, 'the explorer did not open');
		await page.getByRole('tab', { name: 'Transfer' }).click();
		await until(
			page,
			() => window.__motionLabExplorer.views.length === 3 && window.__motionLabExplorer.idle,
			null,
			'Transfer did not decode',
		);
		await until(page, () => window.__motionLabAnalyse?.status === 'ready', null, 'the CHMMs did not load');
		await page.getByRole('button', { name: 'Analyse' }).click();
		await until(
			page,
			() => window.__motionLabAnalyse.result !== null || window.__motionLabAnalyse.error !== null,
			null,
			'the transfer was not analysed',
		);
		const { result, error } = await analyse(page);
		assert(error === null, `analysis failed: ${error}`);
		const shown = await page.evaluate(() => window.__motionLabAnalyse.shownPoses());
		assert(shown.clip === result.clip, `the panel scored ${result.clip}, the screen shows ${shown.clip}`);
		const dir = await mkdtemp(join(tmpdir(), 'motion-lab-transfer-'));
		try {
			const posesFile = join(dir, 'transfer.json');
			await writeFile(posesFile, JSON.stringify(shown));
			const [python] = python_scores([posesFile]);
			const worst = assert_matches_python(result, python);
			// The explorer panel's CHMM line, beside the style classifier's: Python's top content and its best style.
			const top = python.posterior.indexOf(Math.max(...python.posterior));
			const scores = python.log_likelihood.slice(top * styles.length, (top + 1) * styles.length);
			await until(
				page,
				(clip) => window.__motionLabAnalyse.explorerVerdict?.clip === clip,
				result.clip,
				'the explorer has no CHMM verdict on the transfer',
			);
			const verdict = await page.evaluate(() => window.__motionLabAnalyse.explorerVerdict);
			assert(
				verdict?.clip === result.clip &&
					verdict.content === contents[top] &&
					verdict.style === styles[scores.indexOf(Math.max(...scores))] &&
					Math.abs(verdict.posterior - python.posterior[top]) <= TOLERANCE,
				`explorer verdict ${JSON.stringify(verdict)}, Python: ${contents[top]}`,
			);
			await until(
				page,
				() => window.__motionLabExplorer.recognised !== null,
				null,
				'the style classifier said nothing',
			);
			const line = await page.locator('.chmm-verdict').textContent();
			const recognised = await page.evaluate(() => window.__motionLabExplorer.recognised);
			assert(
				line.startsWith(`CHMM, style unknown: ${verdict.content} (`) &&
					line.includes(`best-fitting style ${verdict.style}`) &&
					line.endsWith(
						recognised === verdict.style
							? 'agrees with the style classifier'
							: `the style classifier says ${recognised}`,
					),
				`the CHMM line reads ${JSON.stringify(line)}`,
			);
			console.log(
				`      transfer on screen (${result.clip}): ${JSON.stringify(line)}; page vs Python ${JSON.stringify(worst)}`,
			);
		} finally {
			await rm(dir, { recursive: true, force: true });
		}
	});

	test(
		'Analyse: a missing or corrupt CHMM file disables Analyse with the reason, and the rest of the app works',
		async ({ page }) => {
			const unavailable = async (body, status) => {
				await page.unroute('**/chmm/chmm-d2.json');
				await page.route('**/chmm/chmm-d2.json', (route) =>
					route.fulfill({ status, contentType: 'application/json', body }),
				);
				await page.reload();
				await until(
					page,
					() => window.__motionLabAnalyse?.status === 'unavailable',
					null,
					`Analyse stayed available with HTTP ${status}`,
				);
				const state = await analyse(page);
				const title = await page.getByRole('button', { name: 'Analyse' }).getAttribute('title');
				assert(
					state.buttonDisabled && title.startsWith('Analyse is unavailable: '),
					`state: ${JSON.stringify(state)}, title ${JSON.stringify(title)}`,
				);
				return state.reason;
			};
			const missing = await unavailable('not found', 404);
			assert(missing.includes('chmm-d2.json: HTTP 404'), `reason for a missing file: ${missing}`);
			const corrupt = await unavailable('{"corrupt": true}', 200);
			assert(/chmm-d2\.json: sha256 .* does not match/.test(corrupt), `reason for a corrupt file: ${corrupt}`);
			await page.locator('input[type=file][aria-label="BVH file"]').setInputFiles(join(root, clip.file));
			await until(page, (name) => lab.clipName === name && lab.playing, clip.name, 'a BVH no longer loads');
		},
		{ expectedConsole: [/404/] },
	);
}
