/**
 * Analyse at any frame rate: the CHMMs were trained at the dataset's 30 fps, so the Analyse
 * controller scores a 120 fps clip resampled to 30 (the clip itself plays at its own rate),
 * and it gets the verdict the same motion at 30 fps gets.
 */
import { readFileSync } from 'node:fs';
import { afterEach, beforeEach, describe, expect, it, vi } from 'vitest';
import { read_manifest } from '../../web/src/model/manifest';
import { parse_bvh, write_bvh } from '../../web/src/skeleton/bvh';
import { bvh_to_local } from '../../web/src/skeleton/fk';
import { local_to_bvh } from '../../web/src/skeleton/pose';
import { resample_local } from '../../web/src/skeleton/resample';
import { AnalyseController } from '../../web/src/ui/analyse/controller';
import type { AnalyseResult } from '../../web/src/ui/analyse/analyse_state';
import { initial_state } from '../../web/src/ui/state';
import { Store } from '../../web/src/ui/store';
import { datasetSkeleton, readJson, readText, repo, until_state } from './fixtures';

const MANIFEST_URL = new URL('http://motion-lab.test/models/manifest.json');
const synthetic = readText('tests/fixtures/synthetic.bvh');

/** The synthetic clip at `fps`, slerped, through a BVH file. */
function at_rate(fps: number): string {
	const bvh = parse_bvh(synthetic, 'synthetic.bvh');
	const [rotations, translations] = bvh_to_local(bvh);
	const [rot, pos] = resample_local(rotations, translations, bvh.names.length, bvh.frameTime, fps);
	return write_bvh(local_to_bvh(bvh, rot, pos, 1 / fps));
}

async function analysed(text: string, name: string): Promise<{ result: AnalyseResult; frames: number }> {
	const store = new Store(initial_state());
	const manifest = read_manifest(readJson('public/models/manifest.json'), MANIFEST_URL);
	const controller = new AnalyseController(store, Promise.resolve(manifest));
	store.dispatch('setDataset', { dataset: datasetSkeleton(), attribution: manifest.attribution });
	store.dispatch('loadBvh', { text, source: name });
	await until_state(store, (state) => state.analyse.model.status !== 'loading');
	expect(store.getState().analyse.model).toMatchObject({ status: 'ready' });
	store.dispatch('toggleAnalyse');
	const { result, error } = store.getState().analyse;
	controller.dispose();
	expect(error).toBeNull();
	return { result: result!, frames: store.getState().clip!.frames };
}

describe('Analyse at another frame rate', () => {
	beforeEach(() =>
		vi.stubGlobal(
			'fetch',
			async (url: URL | string) => new Response(readFileSync(repo(`public${new URL(String(url)).pathname}`))),
		),
	);
	afterEach(() => vi.unstubAllGlobals());

	it('scores a 120 fps clip at 30 fps: the same posteriors and log-likelihoods as the 30 fps clip, the clip played at 120', async () => {
		const slow = await analysed(synthetic, 'synthetic.bvh');
		const fast = await analysed(at_rate(120), 'synthetic-120fps.bvh');
		expect(fast.frames).toBe(4 * (slow.frames - 1) + 1);
		expect(fast.result.contents.map((c) => c.name)).toEqual(slow.result.contents.map((c) => c.name));
		fast.result.contents.forEach((c, i) => {
			expect(Math.abs(c.posterior - slow.result.contents[i].posterior)).toBeLessThan(1e-3);
			expect(Math.abs(c.logLikelihood - slow.result.contents[i].logLikelihood)).toBeLessThan(
				0.05 * Math.abs(slow.result.contents[i].logLikelihood),
			);
		});
	});
});
