/**
 * The latent explorer, assembled: controller (models, decoding), panel (controls) and grid
 * view (skeletons in the shared stage). main.ts creates one and calls render() each
 * animation frame while it is showing; ui/hooks/test_hook.ts reads it for the browser tests.
 *
 * URL options: `?explore` opens it at start, `?explore=<model id>` with that model, and the
 * WASM runtime and that model load at once, beside the skeleton and the manifest: main.ts makes
 * the controller (explorer_controller) before the page builds its panels and WebGL context, so
 * the decoder worker fetches and compiles the runtime while the page does. Otherwise
 * they start loading when the pointer enters the toolbar or Explore gets the focus, so a
 * visit that only views BVH files never downloads them (15 MB).
 * `?threads=N` sets onnxruntime-web's WASM threads (default: the cores, when the page is
 * cross-origin isolated). `?backend=wasm|webgpu` skips the WebGPU probe or asks for WebGPU
 * (model/backend.ts; default: probe once the first motion is shown).
 */
import { type BackendRequest, read_backend_request } from '../../model/backend';
import type { Manifest } from '../../model/manifest';
import { GridView } from '../../render/grid_view';
import type { Stage } from '../../render/stage';
import type { Layout } from '../layout';
import { Lifecycle } from '../lifecycle';
import type { Store } from '../store';
import { ExplorerController } from './controller';
import { ExplorerPanel } from './panel';
import './explorer.css';

function url_options(): { open: boolean; preferred: string | null; threads: number; backend: BackendRequest } {
	const params = new URLSearchParams(location.search);
	const explore = params.get('explore');
	const cores = Math.max(1, Math.min(4, navigator.hardwareConcurrency || 1));
	const threads = Number(params.get('threads') ?? (crossOriginIsolated ? cores : 1));
	return {
		open: explore !== null,
		preferred: explore || null,
		threads: Number.isFinite(threads) && threads >= 1 ? threads : 1,
		backend: read_backend_request(params.get('backend')),
	};
}

/** The explorer's controller for the page's URL options; with `?explore` it starts loading at once (ExplorerController.warm). */
export function explorer_controller(store: Store, manifest: Promise<Manifest>): ExplorerController {
	const options = url_options();
	const controller = new ExplorerController(store, manifest, {
		preferred: options.preferred,
		threads: options.threads,
		wasmBase: new URL('ort/', document.baseURI).href,
		backend: options.backend,
	});
	if (options.open) controller.warm();
	return controller;
}

export class Explorer {
	readonly controller: ExplorerController;
	readonly panel: ExplorerPanel;
	readonly view: GridView;
	private readonly life = new Lifecycle();

	constructor(
		layout: Layout,
		private readonly store: Store,
		stage: Stage,
		controller: ExplorerController, // explorer_controller's
	) {
		const options = url_options();
		this.controller = this.life.own(controller);
		this.panel = this.life.own(new ExplorerPanel(layout.toolbar, layout.overlay, store, this.controller));
		this.view = this.life.own(
			new GridView(stage, layout.viewport, () => (this.panel.element.hidden ? 0 : this.panel.element.offsetWidth + 24)),
		);
		this.life.subscribe(store, (state, previous) => {
			if (state.explorer.scene !== previous.explorer.scene) this.view.setScene(state.explorer.scene);
		});
		if (options.open) store.dispatch('toggleExplorer');
		else {
			const triggers = this.life.own(new Lifecycle()); // until the first one fires
			const warm = () => {
				this.controller.warm();
				triggers.dispose();
			};
			triggers.listen(layout.toolbar, 'pointerenter', warm);
			triggers.listen(this.panel.button, 'focus', warm);
		}
	}

	/** True while the explorer owns the viewport (open, with decoded motion to show). */
	get showing(): boolean {
		const e = this.store.getState().explorer;
		return e.active && e.scene !== null;
	}

	/** Each animation frame: draw (or hide) the explorer's skeletons. */
	render(frame: number, follow: boolean, suspended: boolean): boolean {
		const show = this.showing && !suspended;
		this.panel.setSuspended(suspended);
		this.view.setVisible(show);
		if (show) this.view.show(frame, follow);
		return show;
	}

	dispose(): void {
		this.life.dispose();
	}
}
