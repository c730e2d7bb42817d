/**
 * The CHMM's verdict on the explorer's motion judges the scene a drag ends on, not the scenes
 * decoded while newer input waited (ExplorerScene.latest): those would score on the main thread
 * between the drag's decodes.
 */
import { readFileSync } from 'node:fs';
import { afterEach, beforeEach, describe, expect, it, vi } from 'vitest';
import { read_manifest } from '../../web/src/model/manifest';
import { AnalyseController } from '../../web/src/ui/analyse/controller';
import type { ExplorerScene } from '../../web/src/ui/explorer/explorer_state';
import { SETTLE_MS } from '../../web/src/ui/settle';
import { initial_state } from '../../web/src/ui/state';
import { Store } from '../../web/src/ui/store';
import { datasetSkeleton, readJson, readText, repo, until_state } from './fixtures';

const MANIFEST_URL = new URL('http://motion-lab.test/models/manifest.json');

describe('the explorer verdict', () => {
	beforeEach(() =>
		vi.stubGlobal(
			'fetch',
			async (url: URL | string) => new Response(readFileSync(repo(`public${new URL(String(url)).pathname}`))),
		),
	);
	afterEach(() => {
		vi.useRealTimers();
		vi.unstubAllGlobals();
	});

	it('waits for a scene no newer input waited behind', async () => {
		const store = new Store(initial_state());
		const manifest = read_manifest(readJson('public/models/manifest.json'), MANIFEST_URL);
		const controller = new AnalyseController(store, Promise.resolve(manifest));
		store.dispatch('setDataset', { dataset: datasetSkeleton(), attribution: manifest.attribution });
		store.dispatch('loadBvh', { text: readText('tests/fixtures/synthetic.bvh'), source: 'synthetic.bvh' });
		await until_state(store, (state) => state.analyse.model.status !== 'loading');
		expect(store.getState().analyse.model.status).toBe('ready');
		const clip = store.getState().clip!;
		const scene = (request: number, latest: boolean, name: string): ExplorerScene => ({
			request,
			latest,
			layout: 'single',
			layoutKey: 'single',
			main: 0,
			columns: 1,
			views: [{ label: '', sideLabel: '', look: 'main', clip: { ...clip, name } }],
		});
		store.dispatch('toggleExplorer');
		// The settle delay on a fake clock: what runs after it runs inside advanceTimersByTime, however slow the machine.
		vi.useFakeTimers();

		store.dispatch('explorerDecoded', { scene: scene(1, false, 'mid-drag') });
		vi.advanceTimersByTime(3 * SETTLE_MS);
		expect(store.getState().analyse.explorerVerdict).toBeNull();

		store.dispatch('explorerDecoded', { scene: scene(2, true, 'drag end') });
		vi.advanceTimersByTime(3 * SETTLE_MS);
		const verdict = store.getState().analyse.explorerVerdict;
		expect(verdict?.clip).toBe('drag end');
		expect(verdict?.error).toBeNull();
		controller.dispose();
	});
});
