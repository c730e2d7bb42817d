/**
 * The IK mode's 3-D part: the pose being edited, the prior's mean pose as a ghost, a marker
 * per effector target, and three.js's TransformControls to drag the selected one. It only
 * reads the IKSession (redrawing whenever it changes); what the user does with the markers
 * and the gizmo it reports through `events`, and the UI turns those into actions.
 *
 *   const view = new IKView(stage, session, template, {   // template: any 1-frame clip of the dataset skeleton
 *     select: (i) => …, dragStart: (i) => …, drag: (i, [x, y, z]) => …, dragEnd: () => …,
 *   });
 *   view.show({ selected: 1, ghost: true });              // the gizmo on Hand_L's target, the prior's mean pose drawn
 *   view.showBeside(clip, 30);                            // another motion's frame 30 drawn beside the pose (null: none)
 *   view.dispose();
 */
import { Group, Mesh, MeshBasicMaterial, Raycaster, SphereGeometry, Vector2 } from 'three';
import { TransformControls } from 'three/addons/controls/TransformControls.js';
import { quat_rotate } from '../math/quat';
import { EFFECTOR_COUNT } from '../ik/chain';
import type { IKSession } from '../ik/session';
import type { Clip } from '../skeleton/clip';
import { forward_kinematics } from '../skeleton/fk';
import { SkeletonView } from './skeleton_view';
import { CHARACTER_CM, type Stage } from './stage';

const PINNED = 0x4c8dff;
const FREE = 0x8a93a6;
const SELECTED = 0xffe066;
const MARKER_RADIUS = 0.022; // of the character's height
const BESIDE = 0.75; // of the character's height: how far to the side (+x) showBeside draws its motion

/** What the user does with the markers and the gizmo, reported as it happens. */
export interface IKViewEvents {
	select(effector: number): void; // a click on a marker
	dragStart(effector: number): void; // the gizmo starts moving the selected effector's target
	drag(effector: number, target: [number, number, number]): void; // it moved there (world, clip units)
	dragEnd(): void;
}

/** A one-frame copy of `template` whose world positions are rewritten in place. */
function pose_clip(template: Clip, name: string): Clip {
	return {
		...template,
		name,
		frames: 1,
		positions: template.positions.slice(0, template.positions.length / template.frames),
		sites: template.sites.slice(0, template.sites.length / template.frames),
		encoded: null,
	};
}

export class IKView {
	readonly object = new Group();
	private readonly pose: Clip;
	private readonly ghost: Clip;
	private readonly poseView = new SkeletonView();
	private readonly ghostView = new SkeletonView();
	private readonly besideView = new SkeletonView();
	private beside: { clip: Clip; frame: number } | null = null;
	private readonly markers: Mesh<SphereGeometry, MeshBasicMaterial>[];
	private readonly markerGeometry = new SphereGeometry(1, 16, 12);
	private readonly gizmo: TransformControls;
	private readonly raycaster = new Raycaster();
	private readonly pointer = new Vector2();
	private readonly rotations: Float64Array;
	private readonly translations: Float64Array;
	private readonly worldRot: Float64Array;
	private readonly worldPos: Float64Array;
	private readonly site = new Float64Array(3);
	private readonly unsubscribe: () => void;
	private selectedIndex = -1;
	private dragging = -1;
	private ghostVisible = true;

	constructor(
		private readonly stage: Stage,
		readonly session: IKSession,
		template: Clip,
		private readonly events: IKViewEvents,
		private readonly size = CHARACTER_CM,
	) {
		const joints = template.skeleton.names.length;
		this.rotations = new Float64Array(4 * joints);
		this.translations = new Float64Array(3 * joints);
		this.worldRot = new Float64Array(4 * joints);
		this.worldPos = new Float64Array(3 * joints);
		this.pose = pose_clip(template, 'IK pose');
		this.ghost = pose_clip(template, 'prior mean pose');
		this.poseView.setClip(this.pose, 'clip', size);
		this.ghostView.setClip(this.ghost, 'reference', size * 0.8);
		this.markers = Array.from({ length: EFFECTOR_COUNT }, (_, i) => {
			const marker = new Mesh(
				this.markerGeometry,
				new MeshBasicMaterial({ color: FREE, depthTest: false, transparent: true, opacity: 0.9 }),
			);
			marker.scale.setScalar(MARKER_RADIUS * size);
			marker.renderOrder = 10; // drawn over the bones, so a target inside the body stays visible
			marker.userData.effector = i;
			return marker;
		});
		this.besideView.object.position.x = BESIDE * size;
		this.besideView.object.visible = false;
		this.object.add(this.ghostView.object, this.poseView.object, this.besideView.object, ...this.markers);
		stage.scene.add(this.object);

		this.gizmo = new TransformControls(stage.camera, stage.renderer.domElement);
		this.gizmo.setMode('translate');
		this.gizmo.setSize(0.9);
		stage.scene.add(this.gizmo.getHelper());
		this.gizmo.addEventListener('dragging-changed', this.onDragging);
		this.gizmo.addEventListener('objectChange', this.onMove);
		this.gizmo.addEventListener('change', this.onChange);
		stage.renderer.domElement.addEventListener('pointerdown', this.onPointerDown);
		this.unsubscribe = session.subscribe(() => this.update());
		this.update();
	}

	/** Puts the gizmo on effector `selected`'s target (−1: none) and shows or hides the ghost. */
	show({ selected, ghost }: { selected: number; ghost: boolean }): void {
		if (selected === this.selectedIndex && ghost === this.ghostVisible) return;
		if (selected !== this.selectedIndex) {
			this.selectedIndex = selected;
			if (selected < 0) this.gizmo.detach();
			else this.gizmo.attach(this.markers[selected]);
		}
		this.ghostVisible = ghost;
		this.update();
	}

	/**
	 * Draws frame `frame` of `clip` beside the pose, BESIDE × the character's height to the side
	 * (the per-frame edit a solve through the model is compared with); null hides it.
	 */
	showBeside(clip: Clip | null, frame: number): void {
		const shown = this.beside;
		if (clip === null ? shown === null : clip === shown?.clip && frame === shown.frame) return; // unchanged: no redraw
		if (clip === null) {
			this.beside = null;
			this.besideView.object.visible = false;
		} else {
			if (clip !== shown?.clip) this.besideView.setClip(clip, 'reference', this.size);
			this.beside = { clip, frame };
			this.besideView.showFrame(Math.max(0, Math.min(clip.frames - 1, frame)));
			this.besideView.object.visible = true;
		}
		this.stage.needsRender = true;
	}

	/** Redraws everything from the session (pose, ghost, markers). */
	private update(): void {
		const s = this.session;
		this.write(this.pose, 'pose');
		this.poseView.showFrame(0);
		this.ghostView.object.visible = this.ghostVisible && s.hasPrior();
		if (this.ghostView.object.visible) {
			this.write(this.ghost, 'prior');
			this.ghostView.showFrame(0);
		}
		for (let i = 0; i < EFFECTOR_COUNT; i++) {
			const marker = this.markers[i];
			const from = s.pinned(i) ? s.targets : s.effectors;
			if (i !== this.dragging) marker.position.set(from[3 * i], from[3 * i + 1], from[3 * i + 2]);
			marker.material.color.setHex(i === this.selectedIndex ? SELECTED : s.pinned(i) ? PINNED : FREE);
		}
		this.stage.needsRender = true;
	}

	dispose(): void {
		this.unsubscribe();
		this.stage.renderer.domElement.removeEventListener('pointerdown', this.onPointerDown);
		this.gizmo.removeEventListener('dragging-changed', this.onDragging);
		this.gizmo.removeEventListener('objectChange', this.onMove);
		this.gizmo.removeEventListener('change', this.onChange);
		this.gizmo.detach();
		this.stage.scene.remove(this.gizmo.getHelper(), this.object);
		this.gizmo.dispose();
		this.stage.controls.enabled = true;
		this.poseView.dispose();
		this.ghostView.dispose();
		this.besideView.dispose();
		this.markerGeometry.dispose();
		for (const m of this.markers) m.material.dispose();
		this.stage.needsRender = true;
	}

	/** World joint and End Site positions of the session's pose (or μ*) into a clip. */
	private write(clip: Clip, which: 'pose' | 'prior'): void {
		const { rotations, translations, worldRot, worldPos, site } = this;
		this.session.local(which, rotations, translations);
		forward_kinematics(worldRot, worldPos, clip.skeleton.parents, rotations, translations);
		clip.positions.set(worldPos);
		for (let k = 0; k < clip.siteJoints.length; k++) {
			const j = clip.siteJoints[k];
			quat_rotate(site, worldRot, clip.skeleton.endSites.get(j)!, 0, 4 * j);
			for (let c = 0; c < 3; c++) clip.sites[3 * k + c] = site[c] + worldPos[3 * j + c];
		}
	}

	private readonly onDragging = (event: { value: unknown }): void => {
		const dragging = event.value === true;
		this.stage.controls.enabled = !dragging; // the orbit camera must not turn while a target moves
		if (dragging && this.selectedIndex >= 0) {
			this.dragging = this.selectedIndex;
			this.events.dragStart(this.selectedIndex);
		} else if (!dragging && this.dragging >= 0) {
			this.dragging = -1;
			this.events.dragEnd();
		}
	};

	private readonly onMove = (): void => {
		if (this.dragging < 0) return;
		const p = this.markers[this.dragging].position;
		this.events.drag(this.dragging, [p.x, p.y, p.z]);
	};

	private readonly onChange = (): void => {
		this.stage.needsRender = true;
	};

	/** A click on a marker selects it (unless the pointer is on the gizmo's handles). */
	private readonly onPointerDown = (event: PointerEvent): void => {
		if (this.gizmo.dragging || this.gizmo.axis !== null) return;
		const canvas = this.stage.renderer.domElement,
			rect = canvas.getBoundingClientRect();
		this.pointer.set(
			((event.clientX - rect.left) / rect.width) * 2 - 1,
			-((event.clientY - rect.top) / rect.height) * 2 + 1,
		);
		this.raycaster.setFromCamera(this.pointer, this.stage.camera);
		const hit = this.raycaster.intersectObjects(this.markers, false)[0];
		if (hit) this.events.select(hit.object.userData.effector as number);
	};
}
