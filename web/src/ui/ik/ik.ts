/**
 * The IK mode, assembled: controller (the session and the priors), panel (controls), and the
 * gizmos in the shared stage (render/ik_view.ts), whose clicks and drags come back here as
 * actions. main.ts creates one; while `state.ik.active` it lets the IK view draw the pose.
 */
import type { Manifest } from '../../model/manifest';
import { IKView } from '../../render/ik_view';
import type { Stage } from '../../render/stage';
import type { Layout } from '../layout';
import { Lifecycle } from '../lifecycle';
import type { AppState } from '../state';
import type { Store } from '../store';
import { IKController, type LatentDecoders } from './controller';
import { IKPanel } from './panel';

export class IK {
	readonly controller: IKController;
	readonly panel: IKPanel;
	private view: IKView | null = null;
	private readonly life = new Lifecycle();

	constructor(
		layout: Layout,
		private readonly store: Store,
		private readonly stage: Stage,
		manifest: Promise<Manifest>,
		decoders: LatentDecoders | null = null, // the explorer's, for latent-space IK on its decoded motion
	) {
		this.controller = this.life.own(new IKController(store, manifest, undefined, decoders));
		this.panel = this.life.own(new IKPanel(layout.toolbar, layout.overlay, store));
		this.life.defer(() => {
			this.view?.dispose();
			this.view = null;
		});
		this.life.subscribe(store, (state) => this.update(state));
	}

	dispose(): void {
		this.life.dispose();
	}

	/** The gizmos follow the session the controller holds; no drag handle while a clip edit solves. */
	private update(state: AppState): void {
		const session = this.controller.session;
		if (!state.ik.active || session === null || state.reference === null) {
			this.view?.dispose();
			this.view = null;
			return;
		}
		if (this.view?.session !== session) {
			this.view?.dispose();
			const dispatch = this.store.dispatch.bind(this.store) as Store['dispatch'];
			this.view = new IKView(this.stage, session, state.reference, {
				select: (effector) => dispatch('ikSelect', { effector }),
				dragStart: (effector) => dispatch('ikDragStart', { effector }),
				drag: (effector, target) => dispatch('ikDrag', { effector, target }),
				dragEnd: () => dispatch('ikDragEnd'),
			});
		}
		const handle = state.ik.job === null || state.ik.job.kind === 'live'; // a live drag keeps the handle it drags
		this.view.show({ selected: handle ? state.ik.selected : -1, ghost: state.ik.ghost });
		const comparison = state.ik.compare ? this.controller.comparison : null;
		this.view.showBeside(comparison, session.frame);
	}
}
