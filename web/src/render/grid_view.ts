/**
 * The explorer's skeletons in the shared stage: one, a row side by side (styles,
 * interpolation A / blend / B, style transfer), or a 5 × 5 grid of small ones (thesis
 * fig. 8.3), all at the same frame. Views are pooled: a new decode re-uses the skeletons
 * (and so their geometries) of the last one; only a change of layout re-frames the camera.
 * Labels are HTML over the canvas, placed above each skeleton's head.
 *
 *   const view = new GridView(stage, labelParent);
 *   view.setScene(scene);        // after each decode
 *   view.show(frame, follow);    // every animation frame; marks the stage for rendering when it changed
 *   view.dispose();
 */
import { Group, Vector3 } from 'three';
import type { Clip } from '../skeleton/clip';
import { RootPath } from './root_path';
import { SkeletonView } from './skeleton_view';
import { CHARACTER_CM, type Stage } from './stage';

export interface GridScene {
	layout: 'single' | 'row' | 'grid';
	layoutKey: string;
	views: { label: string; sideLabel: string; clip: Clip; look: 'main' | 'other' }[];
	main: number;
}

const GRID_VIEW = new Vector3(0, 1.15, 1).normalize(); // from the front and above, so rows behind stay visible
const _p = new Vector3();
const _center = new Vector3();
const _delta = new Vector3();

export class GridView {
	readonly object = new Group();
	private readonly views: SkeletonView[] = [];
	private readonly labels: HTMLElement[] = []; // above each head
	private readonly sideLabels: HTMLElement[] = []; // left of each skeleton
	private readonly path = new RootPath();
	private readonly labelLayer: HTMLElement;
	private scene: GridScene | null = null;
	private layoutKey = '';
	private frame = -1;
	private headJoint = -1;
	private visible = true;
	private readonly anchor = new Vector3(); // camera target minus the main view's start, kept while following
	/** performance.now() when a decoded scene was first drawn (the benchmark's time to first frame). */
	firstShownAt: number | null = null;

	/** `insetRight`: CSS pixels of the viewport's right side covered by a panel, kept clear when framing. */
	constructor(
		private readonly stage: Stage,
		labelParent: HTMLElement,
		private readonly insetRight: () => number = () => 0,
	) {
		this.labelLayer = document.createElement('div');
		this.labelLayer.className = 'explorer-labels';
		labelParent.append(this.labelLayer);
		this.object.add(this.path.object);
		stage.scene.add(this.object);
		this.setVisible(false);
	}

	setVisible(visible: boolean): void {
		if (visible === this.visible) return;
		this.visible = visible;
		this.object.visible = visible;
		this.labelLayer.hidden = !visible;
		this.stage.needsRender = true;
		if (visible) this.layoutKey = ''; // coming back re-frames the camera
	}

	setScene(scene: GridScene | null): void {
		this.scene = scene;
		this.frame = -1;
		this.stage.needsRender = true;
		if (scene === null) {
			this.resize(0);
			this.path.object.visible = false;
			return;
		}
		this.resize(scene.views.length);
		scene.views.forEach((view, i) => {
			this.views[i].setClip(view.clip, view.look === 'main' ? 'clip' : 'reference', CHARACTER_CM);
			this.labels[i].textContent = view.label;
			this.labels[i].hidden = view.label === '';
			this.labels[i].classList.toggle('main', view.look === 'main' && scene.layout !== 'grid');
			this.sideLabels[i].textContent = view.sideLabel;
			this.sideLabels[i].hidden = view.sideLabel === '';
		});
		const main = scene.views[scene.main].clip;
		this.headJoint = main.skeleton.names.indexOf('Head');
		this.path.object.visible = scene.layout !== 'grid' && main.frames > 1;
		if (this.path.object.visible) this.path.setClip(main, CHARACTER_CM);
	}

	/** Draws frame `frame` of every view (views shorter than it loop). */
	show(frame: number, follow: boolean): void {
		const scene = this.scene;
		if (!this.visible || scene === null) return;
		if (scene.layoutKey !== this.layoutKey) {
			this.layoutKey = scene.layoutKey;
			this.frameCamera(scene, follow);
		}
		if (frame !== this.frame) {
			scene.views.forEach((view, i) => {
				this.views[i].showFrame(frame % view.clip.frames);
			});
			if (this.path.object.visible) this.path.showFrame(Math.min(frame, scene.views[scene.main].clip.frames - 1));
			this.frame = frame;
			this.stage.needsRender = true;
			if (this.firstShownAt === null) this.firstShownAt = performance.now();
		}
		if (follow && scene.layout !== 'grid') this.follow(scene.views[scene.main].clip, frame);
		if (this.stage.needsRender) this.placeLabels(scene, frame);
	}

	dispose(): void {
		this.resize(0);
		this.path.dispose();
		this.stage.scene.remove(this.object);
		this.labelLayer.remove();
	}

	/** Keeps exactly `count` pooled skeleton views and labels. */
	private resize(count: number): void {
		while (this.views.length > count) {
			const view = this.views.pop()!;
			this.object.remove(view.object);
			view.dispose();
			this.labels.pop()!.remove();
			this.sideLabels.pop()!.remove();
		}
		while (this.views.length < count) {
			const view = new SkeletonView();
			this.views.push(view);
			this.object.add(view.object);
			for (const list of [this.labels, this.sideLabels]) {
				const label = document.createElement('span');
				label.className = 'explorer-label';
				list.push(label);
				this.labelLayer.append(label);
			}
		}
	}

	private frameCamera(scene: GridScene, follow: boolean): void {
		let minX = Infinity,
			maxX = -Infinity,
			minZ = Infinity,
			maxZ = -Infinity;
		for (const { clip } of scene.views) {
			const last = follow && scene.layout !== 'grid' ? 0 : clip.frames - 1;
			for (let f = 0; f <= last; f += Math.max(1, Math.floor(last / 20))) {
				const at = 3 * (f * clip.skeleton.names.length + clip.pathJoint);
				minX = Math.min(minX, clip.positions[at]);
				maxX = Math.max(maxX, clip.positions[at]);
				minZ = Math.min(minZ, clip.positions[at + 2]);
				maxZ = Math.max(maxZ, clip.positions[at + 2]);
			}
		}
		_center.set((minX + maxX) / 2, CHARACTER_CM * 0.5, (minZ + maxZ) / 2);
		const width = Math.max(1, this.stage.renderer.domElement.clientWidth);
		const covered = Math.min(0.6, Math.max(0, this.insetRight()) / width); // share of the width behind the panel
		const extent =
			scene.layout === 'grid'
				? Math.max(maxX - minX, maxZ - minZ) / 2 + CHARACTER_CM * 0.45 // viewed from above
				: Math.hypot(maxX - minX, maxZ - minZ) / 2 + CHARACTER_CM * 0.5;
		const radius = Math.max(CHARACTER_CM * 0.75, extent) / (1 - covered);
		this.stage.setScale(CHARACTER_CM);
		this.stage.frame(_center, radius);
		const camera = this.stage.camera,
			target = this.stage.controls.target;
		if (scene.layout === 'grid') {
			// Stage.frame looks from the front-right; a grid reads best from the front and above.
			const distance = camera.position.distanceTo(target);
			camera.position.copy(_center).addScaledVector(GRID_VIEW, distance * 0.9);
			this.stage.controls.update();
		}
		if (covered > 0) {
			camera.updateMatrixWorld();
			// Slide the picture left so its centre sits in the middle of the uncovered part.
			const distance = camera.position.distanceTo(target);
			const visible = 2 * distance * Math.tan((camera.fov * Math.PI) / 360) * camera.aspect;
			_delta
				.setFromMatrixColumn(camera.matrixWorld, 0)
				.setY(0)
				.normalize()
				.multiplyScalar((covered / 2) * visible);
			this.stage.pan(_delta);
		}
		const main = scene.views[scene.main].clip,
			at = 3 * main.pathJoint;
		this.anchor.set(target.x - main.positions[at], 0, target.z - main.positions[at + 2]);
		this.stage.needsRender = true;
	}

	/** Keeps the camera on the main view as it travels, at the offset the framing gave it. */
	private follow(clip: Clip, frame: number): void {
		const at = 3 * (Math.min(frame, clip.frames - 1) * clip.skeleton.names.length + clip.pathJoint);
		const target = this.stage.controls.target;
		_delta.set(clip.positions[at] + this.anchor.x - target.x, 0, clip.positions[at + 2] + this.anchor.z - target.z);
		if (_delta.lengthSq() > 1e-6) this.stage.pan(_delta);
	}

	private placeLabels(scene: GridScene, frame: number): void {
		const canvas = this.stage.renderer.domElement,
			width = canvas.clientWidth,
			height = canvas.clientHeight;
		const place = (label: HTMLElement, clip: Clip, joint: number, lift: number, side: number, anchor: string): void => {
			if (label.hidden) return;
			const at = 3 * ((frame % clip.frames) * clip.skeleton.names.length + joint);
			_p.set(clip.positions[at] - side, clip.positions[at + 1] + lift, clip.positions[at + 2]).project(
				this.stage.camera,
			);
			label.style.visibility = _p.z > 1 ? 'hidden' : 'visible'; // behind the camera
			label.style.transform = `translate(${((_p.x + 1) / 2) * width}px, ${((1 - _p.y) / 2) * height}px) ${anchor}`;
		};
		scene.views.forEach(({ clip }, i) => {
			place(
				this.labels[i],
				clip,
				this.headJoint >= 0 ? this.headJoint : clip.pathJoint,
				28,
				0,
				'translate(-50%, -100%)',
			);
			place(this.sideLabels[i], clip, clip.pathJoint, 0, 45, 'translate(-100%, -50%)');
		});
	}
}
