/** The Analyse panel, assembled: controller (the CHMMs, the scoring) and panel. main.ts creates one. */
import type { Manifest } from '../../model/manifest';
import type { Layout } from '../layout';
import { Lifecycle } from '../lifecycle';
import type { Store } from '../store';
import { AnalyseController } from './controller';
import { AnalysePanel } from './panel';

export class Analyse {
	readonly controller: AnalyseController;
	readonly panel: AnalysePanel;
	private readonly life = new Lifecycle();

	constructor(layout: Layout, store: Store, manifest: Promise<Manifest>) {
		this.controller = this.life.own(new AnalyseController(store, manifest));
		this.panel = this.life.own(new AnalysePanel(layout.toolbar, layout.overlay, store));
	}

	dispose(): void {
		this.life.dispose();
	}
}
