/**
 * The viewport: a stage with a skeleton and its root path, told each frame what to show.
 * It owns no playback state; main.ts passes the clip, frame and options from the store.
 *
 *   const viewer = new Viewer(container);
 *   viewer.setAnimationLoop(() => viewer.show(clip, frame, 'clip', follow));
 *   viewer.dispose();
 */
import { Vector3 } from 'three';
import type { Clip } from '../skeleton/clip';
import { RootPath } from './root_path';
import { type SkeletonLook, SkeletonView } from './skeleton_view';
import { Stage } from './stage';

const _center = new Vector3();
const _delta = new Vector3();

/**
 * Height of the first frame's drawn pose (its widest extent if the character lies down);
 * joints off the drawn skeleton, like the dataset's dummy root on the floor, do not count.
 */
function character_size(clip: Clip): number {
	const lo = [Infinity, Infinity, Infinity],
		hi = [-Infinity, -Infinity, -Infinity];
	const grow = (values: Float64Array, at: number): void => {
		for (let k = 0; k < 3; k++) {
			lo[k] = Math.min(lo[k], values[at + k]);
			hi[k] = Math.max(hi[k], values[at + k]);
		}
	};
	clip.bones.forEach((bone, j) => {
		if (!bone) return;
		grow(clip.positions, 3 * j);
		grow(clip.positions, 3 * clip.skeleton.parents[j]);
	});
	for (let s = 0; s < clip.siteJoints.length; s++) grow(clip.sites, 3 * s);
	const height = hi[1] - lo[1],
		widest = Math.max(hi[0] - lo[0], height, hi[2] - lo[2]);
	return height > 0.5 * widest ? height : widest > 0 ? widest : 1;
}

export class Viewer {
	readonly stage: Stage; // public for overlays that share the scene (render/ik_view.ts)
	private readonly skeleton = new SkeletonView();
	private readonly path = new RootPath();
	private clip: Clip | null = null;
	private look: SkeletonLook = 'clip';
	private size = 1;
	private frame = -1;
	/** Frames drawn so far; tests wait on it. */
	renderedFrames = 0;

	constructor(container: HTMLElement) {
		this.stage = new Stage(container);
		this.stage.scene.add(this.skeleton.object, this.path.object);
	}

	/**
	 * Draws `clip` at `frame`, when that changes the picture: a paused clip costs nothing.
	 * A new clip or look resets the camera to frame it.
	 */
	show(clip: Clip | null, frame: number, look: SkeletonLook, follow: boolean): void {
		const changed = clip !== this.clip || look !== this.look;
		if (changed) this.setClip(clip, look, follow);
		if (clip !== null && (changed || frame !== this.frame)) {
			this.skeleton.showFrame(frame);
			this.path.showFrame(frame);
			this.frame = frame;
			this.stage.needsRender = true;
		}
		if (clip !== null && follow) this.follow(clip, frame);
		if (!this.stage.needsRender) return;
		this.stage.render();
		this.renderedFrames++;
	}

	setAnimationLoop(callback: ((time: number) => void) | null): void {
		this.stage.renderer.setAnimationLoop(callback);
	}

	dispose(): void {
		this.setAnimationLoop(null);
		this.skeleton.dispose();
		this.path.dispose();
		this.stage.dispose();
	}

	private setClip(clip: Clip | null, look: SkeletonLook, follow: boolean): void {
		this.clip = clip;
		this.look = look;
		this.stage.needsRender = true;
		this.skeleton.object.visible = this.path.object.visible = clip !== null;
		if (clip === null) return;
		this.size = character_size(clip);
		this.stage.setScale(this.size);
		this.skeleton.setClip(clip, look, this.size);
		this.path.setClip(clip, this.size);
		this.path.object.visible = clip.frames > 1;
		this.frameClip(clip, follow);
	}

	/** The whole root path in view, or just the character when the camera follows it. */
	private frameClip(clip: Clip, follow: boolean): void {
		const joints = clip.skeleton.names.length,
			j = clip.pathJoint;
		let minX = Infinity,
			maxX = -Infinity,
			minZ = Infinity,
			maxZ = -Infinity;
		const last = follow ? 0 : clip.frames - 1;
		for (let f = 0; f <= last; f++) {
			const x = clip.positions[3 * (f * joints + j)],
				z = clip.positions[3 * (f * joints + j) + 2];
			minX = Math.min(minX, x);
			maxX = Math.max(maxX, x);
			minZ = Math.min(minZ, z);
			maxZ = Math.max(maxZ, z);
		}
		_center.set((minX + maxX) / 2, this.size * 0.5, (minZ + maxZ) / 2);
		const radius = Math.max(this.size * 0.75, Math.hypot(maxX - minX, maxZ - minZ) / 2 + this.size * 0.4);
		this.stage.frame(_center, radius);
	}

	/** Keeps the orbit target over the character: pans by how far it moved on the ground. */
	private follow(clip: Clip, frame: number): void {
		const at = 3 * (frame * clip.skeleton.names.length + clip.pathJoint);
		const target = this.stage.controls.target;
		_delta.set(clip.positions[at] - target.x, 0, clip.positions[at + 2] - target.z);
		if (_delta.lengthSq() > 0) this.stage.pan(_delta);
	}
}
