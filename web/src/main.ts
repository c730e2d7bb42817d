/** Wiring: the store, the panels, the viewer, and the dataset assets loaded in the background. */
import './ui/style.css'; // first: each feature's stylesheet, imported by its module, refines these rules
import { load_dataset_skeleton, load_manifest } from './model/manifest';
import { Viewer } from './render/viewer';
import { AboutPanel } from './ui/about_panel';
import { ClipPanel } from './ui/clip_panel';
import { ErrorBanner } from './ui/error_banner';
import { Explorer, explorer_controller } from './ui/explorer/explorer';
import { FileOpener } from './ui/file_open';
import { IK } from './ui/ik/ik';
import { Analyse } from './ui/analyse/analyse';
import { install_analyse_hook } from './ui/hooks/analyse_hook';
import { create_layout } from './ui/layout';
import { MappingDialog } from './ui/mapping/mapping_dialog';
import { PlaybackBar } from './ui/playback_bar';
import { Shortcuts } from './ui/shortcuts';
import { initial_state, current_frame, shown_clip } from './ui/state';
import { Store } from './ui/store';
import { install_latency_hook } from './ui/hooks/latency_hook';
import { install_test_hooks } from './ui/hooks/test_hook';

const store = new Store(initial_state());
const manifest = load_manifest(new URL('models/manifest.json', document.baseURI));
const explorerController = explorer_controller(store, manifest); // first: with ?explore its worker starts loading now
const layout = create_layout(document.getElementById('app')!);
const viewer = new Viewer(layout.viewport);
const opener = new FileOpener(layout.toolbar, layout.root, store);
const parts: { dispose(): void }[] = [
	viewer,
	opener,
	new AboutPanel(layout.toolbar, layout.overlay, store),
	new ErrorBanner(layout.overlay, store),
	new ClipPanel(layout.side, store),
	new MappingDialog(layout, store),
	new PlaybackBar(layout.bottom, store),
	new Shortcuts(store, () => opener.open()),
];
// IK solves through the explorer's decoders (latent-space IK) once both exist: the closure runs on a click, after both are made
const ik = new IK(layout, store, viewer.stage, manifest, (model) => explorer.controller.batch_decode(model));
const explorer = new Explorer(layout, store, viewer.stage, explorerController);
parts.push(
	ik,
	explorer,
	{ dispose: install_test_hooks(store, viewer, explorer, ik) },
	{ dispose: install_latency_hook(store, viewer.stage, explorer, ik) },
);
const analyse = new Analyse(layout, store, manifest);
parts.push(analyse, { dispose: install_analyse_hook(store, analyse) });

let last: number | null = null;
viewer.setAnimationLoop((now) => {
	store.dispatch('tick', { dt: last === null ? 0 : (now - last) / 1000 });
	last = now;
	const state = store.getState();
	// In IK mode the IK view draws the edited pose itself; the viewer keeps the camera.
	// The latent explorer draws its own skeletons (one, a row, or a 5 × 5 grid) in the same stage.
	if (state.ik.active) {
		explorer.render(0, false, true);
		viewer.show(null, 0, 'clip', false);
	} else if (explorer.render(current_frame(state), state.follow, false)) viewer.show(null, 0, 'clip', false);
	else viewer.show(shown_clip(state), current_frame(state), state.clip === null ? 'reference' : 'clip', state.follow);
});

async function load_dataset(): Promise<void> {
	const read = await manifest;
	store.dispatch('setDataset', { dataset: await load_dataset_skeleton(read), attribution: read.attribution });
}

load_dataset().catch((error: Error) => store.dispatch('showError', { message: error.message }));

// Editing this module in `npm run dev` re-runs it: the old app lets go of its GPU and DOM first.
import.meta.hot?.accept();
import.meta.hot?.dispose(() => {
	for (const part of parts) part.dispose();
});
