/**
 * The root's path drawn on the ground: the whole clip's track of its path joint (the Hips
 * for the dataset) as a line, and a ring under the character at the current frame.
 *
 *   const path = new RootPath();
 *   stage.scene.add(path.object);
 *   path.setClip(clip, 170);
 *   path.showFrame(12);
 *   path.dispose();
 */
import {
	BufferAttribute,
	BufferGeometry,
	Group,
	Line,
	LineBasicMaterial,
	Mesh,
	MeshBasicMaterial,
	RingGeometry,
} from 'three';
import type { Clip } from '../skeleton/clip';

export const PATH_COLOR = 0x3cc8b4;
const LIFT = 0.002; // of the character's size, above the grid so the line is not z-fighting it

export class RootPath {
	readonly object = new Group();
	private readonly material = new LineBasicMaterial({ color: PATH_COLOR });
	private readonly line = new Line(new BufferGeometry(), this.material);
	private readonly marker = new Mesh(
		new RingGeometry(0.85, 1, 48).rotateX(-Math.PI / 2),
		new MeshBasicMaterial({ color: PATH_COLOR, transparent: true, opacity: 0.8 }),
	);
	private clip: Clip | null = null;
	private lift = 0;

	constructor() {
		this.object.add(this.line, this.marker);
	}

	setClip(clip: Clip, size: number): void {
		this.clip = clip;
		this.lift = LIFT * size;
		const joints = clip.skeleton.names.length,
			j = clip.pathJoint;
		const track = new Float32Array(clip.frames * 3);
		for (let f = 0; f < clip.frames; f++) {
			track[3 * f] = clip.positions[3 * (f * joints + j)];
			track[3 * f + 1] = this.lift;
			track[3 * f + 2] = clip.positions[3 * (f * joints + j) + 2];
		}
		this.line.geometry.dispose();
		this.line.geometry = new BufferGeometry().setAttribute('position', new BufferAttribute(track, 3));
		this.marker.scale.setScalar(0.12 * size);
	}

	showFrame(frame: number): void {
		const clip = this.clip;
		if (clip === null) return;
		const at = 3 * (frame * clip.skeleton.names.length + clip.pathJoint);
		this.marker.position.set(clip.positions[at], this.lift, clip.positions[at + 2]);
	}

	dispose(): void {
		this.line.geometry.dispose();
		this.material.dispose();
		this.marker.geometry.dispose();
		this.marker.material.dispose();
	}
}
