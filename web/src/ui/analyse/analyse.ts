/** The Analyse panel, assembled: controller (the CHMMs, the scoring) and panel. main.ts creates one. */
import type { Manifest } from '../../model/manifest';
import type { Layout } from '../layout';
import type { Store } from '../store';
import { AnalyseController } from './controller';
import { AnalysePanel } from './panel';

export class Analyse {
	readonly controller: AnalyseController;
	readonly panel: AnalysePanel;

	constructor(layout: Layout, store: Store, manifest: Promise<Manifest>) {
		this.controller = new AnalyseController(store, manifest);
		this.panel = new AnalysePanel(layout.toolbar, layout.overlay, store);
	}

	dispose(): void {
		this.panel.dispose();
		this.controller.dispose();
	}
}
