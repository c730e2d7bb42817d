/**
 * The latent explorer, assembled: controller (models, decoding), panel (controls) and grid
 * view (skeletons in the shared stage), plus `window.__motionLabExplorer` for the browser
 * tests and the benchmark. main.ts creates one and calls render() each animation frame
 * while it is showing.
 *
 * URL options: `?explore` opens it at start, `?explore=<model id>` with that model;
 * `?threads=N` sets onnxruntime-web's WASM threads (default: the cores, when the page is
 * cross-origin isolated).
 */
import type { Manifest } from '../../model/manifest';
import { GridView } from '../../render/grid_view';
import type { Stage } from '../../render/stage';
import type { Layout } from '../layout';
import type { Store } from '../store';
import { decoder_macs_per_frame } from '../../model/onnx_models';
import { ExplorerController } from './controller';
import { explorer_model } from './explorer_state';
import { ExplorerPanel } from './panel';
import './explorer.css';

export interface ExplorerHook {
	readonly active: boolean;
	readonly modelId: string | null;
	readonly models: string[];
	readonly kinds: Record<string, string>;
	readonly idle: boolean; // no decode running or waiting
	readonly unavailable: Record<string, string>;
	readonly loading: boolean;
	readonly ready: boolean; // a model is loaded and a scene decoded
	readonly mode: string;
	readonly frames: number;
	readonly code: number[] | null;
	readonly styleCode: number[] | null;
	readonly style: number;
	readonly sceneRequest: number; // the decode request the shown scene answers
	readonly views: string[];
	readonly notice: string | null;
	readonly recognised: string | null;
	readonly decodes: number;
	readonly threads: number;
	readonly liveTensors: number;
	readonly sessions: number;
	readonly geometries: number;
	readonly textures: number;
	readonly firstFrameMs: number | null;
	readonly isolated: boolean;
	/** World joint positions [F * J * 3] of a view (default: the main one). */
	positions(view?: number): number[];
	/** World joint positions of the clip loaded with Open… (to compare a re-imported export). */
	loadedPositions(): number[] | null;
	exportBvh(): { text: string; name: string } | null;
	codeText(): string;
	applyCode(text: string): void;
	scatterMarker(): { x: number; y: number } | null;
	scatterPixel(x: number, y: number): { x: number; y: number };
	decodeRaw(feeds: Record<string, { data: number[]; dims: number[] }>): Promise<Record<string, { data: number[]; dims: number[] }>>;
	readonly decoderMacsPerFrame: number; // multiply-adds of the current model's decoder per generated frame
	benchOnnx(bytes: number[], inputs: string[], outputs: string[], feeds: Record<string, { data: number[]; dims: number[] }>, reps: number): Promise<number[]>;
	benchDecode(batch: number, frames: number, reps: number): Promise<{ worker: number[]; roundTrip: number[] }>;
}

declare global {
	interface Window {
		__motionLabExplorer?: ExplorerHook;
	}
}

function url_options(): { open: boolean; preferred: string | null; threads: number } {
	const params = new URLSearchParams(location.search);
	const explore = params.get('explore');
	const cores = Math.max(1, Math.min(4, navigator.hardwareConcurrency || 1));
	const threads = Number(params.get('threads') ?? (crossOriginIsolated ? cores : 1));
	return { open: explore !== null, preferred: explore || null, threads: Number.isFinite(threads) && threads >= 1 ? threads : 1 };
}

export class Explorer {
	readonly controller: ExplorerController;
	readonly panel: ExplorerPanel;
	readonly view: GridView;
	private readonly unsubscribe: () => void;

	constructor(layout: Layout, private readonly store: Store, private readonly stage: Stage, manifest: Promise<Manifest>) {
		const options = url_options();
		this.controller = new ExplorerController(store, manifest, {
			preferred: options.preferred, threads: options.threads, wasmBase: new URL('ort/', document.baseURI).href,
		});
		this.panel = new ExplorerPanel(layout.toolbar, layout.overlay, store, this.controller);
		this.view = new GridView(stage, layout.viewport, () => (this.panel.element.hidden ? 0 : this.panel.element.offsetWidth + 24));
		this.unsubscribe = store.subscribe((state, previous) => {
			if (state.explorer.scene !== previous.explorer.scene) this.view.setScene(state.explorer.scene);
		});
		this.installHook();
		if (options.open) store.dispatch('toggleExplorer');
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
		this.unsubscribe();
		this.view.dispose();
		this.panel.dispose();
		this.controller.dispose();
		if (window.__motionLabExplorer !== undefined) delete window.__motionLabExplorer;
	}

	private installHook(): void {
		const store = this.store, controller = this.controller, panel = this.panel, view = this.view, stage = this.stage;
		const e = () => store.getState().explorer;
		window.__motionLabExplorer = {
			get active() { return e().active; },
			get modelId() { return e().modelId; },
			get models() { return e().models.map((m) => m.id); },
			get kinds() { return Object.fromEntries(e().models.map((m) => [m.id, m.kind])); },
			get idle() { return controller.idle; },
			get unavailable() { return { ...e().unavailable }; },
			get loading() { return e().loading; },
			get ready() { return e().atlas !== null && e().scene !== null && !e().loading; },
			get mode() { return e().mode; },
			get frames() { return e().frames; },
			get code() { const c = e().code; return c === null ? null : Array.from(c); },
			get styleCode() { const c = e().styleCode; return c === null ? null : Array.from(c); },
			get style() { return e().style; },
			get sceneRequest() { return e().scene?.request ?? 0; },
			get views() { return e().scene?.views.map((v) => v.label) ?? []; },
			get notice() { return e().notice; },
			get recognised() { const r = e().recognised; return r === null ? null : r.style; },
			get decodes() { return controller.decodes; },
			get threads() { return controller.threads; },
			get liveTensors() { return controller.client.liveTensors; },
			get sessions() { return controller.client.sessions; },
			get geometries() { return stage.renderer.info.memory.geometries; },
			get textures() { return stage.renderer.info.memory.textures; },
			get firstFrameMs() { return view.firstShownAt; },
			get isolated() { return crossOriginIsolated; },
			positions(index) {
				const scene = e().scene;
				if (scene === null) return [];
				return Array.from(scene.views[index ?? scene.main].clip.positions);
			},
			loadedPositions() {
				const clip = store.getState().clip;
				return clip === null ? null : Array.from(clip.positions);
			},
			exportBvh: () => panel.exportText(),
			codeText: () => panel.codeAsText(),
			applyCode: (text) => panel.applyCode(text),
			scatterMarker: () => panel.scatterView.markerAt(),
			scatterPixel: (x, y) => panel.scatterView.toPixel(x, y),
			decodeRaw: (feeds) => controller.decodeRaw(Object.fromEntries(Object.entries(feeds).map(([name, t]) => [name, { data: Float32Array.from(t.data), dims: t.dims }]))),
			get decoderMacsPerFrame() { const m = explorer_model(e()); return m === null ? NaN : decoder_macs_per_frame(m); },
			benchOnnx: (bytes, inputs, outputs, feeds, reps) => controller.benchOnnx(Uint8Array.from(bytes), inputs, outputs,
				Object.fromEntries(Object.entries(feeds).map(([name, t]) => [name, { data: Float32Array.from(t.data), dims: t.dims }])), reps),
			benchDecode: (batch, frames, reps) => controller.benchDecode(batch, frames, reps),
		};
	}
}
