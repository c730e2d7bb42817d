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
import { datasetSkeleton, readJson, readText, repo } from './fixtures';

const MANIFEST_URL = new URL('http://motion-lab.test/models/manifest.json');
const wait = (ms: number) => new Promise((resolve) => setTimeout(resolve, ms));

describe('the explorer verdict', () => {
	beforeEach(() => vi.stubGlobal('fetch', async (url: URL | string) => new Response(readFileSync(repo(`public${new URL(String(url)).pathname}`)))));
	afterEach(() => vi.unstubAllGlobals());

	it('waits for a scene no newer input waited behind', async () => {
		const store = new Store(initial_state());
		const manifest = read_manifest(readJson('public/models/manifest.json'), MANIFEST_URL);
		const controller = new AnalyseController(store, Promise.resolve(manifest));
		store.dispatch('setDataset', { dataset: datasetSkeleton(), attribution: manifest.attribution });
		store.dispatch('loadBvh', { text: readText('tests/fixtures/synthetic.bvh'), source: 'synthetic.bvh' });
		for (let i = 0; i < 400 && store.getState().analyse.model.status !== 'ready'; i++) await wait(5);
		expect(store.getState().analyse.model.status).toBe('ready');
		const clip = store.getState().clip!;
		const scene = (request: number, latest: boolean, name: string): ExplorerScene => ({
			request, latest, layout: 'single', layoutKey: 'single', main: 0, columns: 1,
			views: [{ label: '', sideLabel: '', look: 'main', clip: { ...clip, name } }],
		});
		store.dispatch('toggleExplorer');

		store.dispatch('explorerDecoded', { scene: scene(1, false, 'mid-drag') });
		await wait(3 * SETTLE_MS);
		expect(store.getState().analyse.explorerVerdict).toBeNull();

		store.dispatch('explorerDecoded', { scene: scene(2, true, 'drag end') });
		await wait(3 * SETTLE_MS);
		const verdict = store.getState().analyse.explorerVerdict;
		expect(verdict?.clip).toBe('drag end');
		expect(verdict?.error).toBeNull();
		controller.dispose();
	});
});
