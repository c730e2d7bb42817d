/**
 * A clip's skeleton as lit capsules: one instanced cylinder per bone (parent → child, and
 * joint → End Site) and one instanced sphere per bone end. Nothing is allocated per frame.
 *
 *   const view = new SkeletonView();
 *   stage.scene.add(view.object);
 *   view.setClip(clip, 'clip', 170);   // look, character size in clip units
 *   view.showFrame(12);
 *   view.dispose();
 */
import {
	CylinderGeometry,
	DynamicDrawUsage,
	Group,
	InstancedMesh,
	Matrix4,
	MeshStandardMaterial,
	Quaternion,
	SphereGeometry,
	Vector3,
} from 'three';
import type { Clip } from '../skeleton/clip';

/** 'clip' for a loaded clip; 'reference' for the dataset's mean pose shown while none is. */
export type SkeletonLook = 'clip' | 'reference';

export const LOOKS: Record<SkeletonLook, { bone: number; joint: number }> = {
	clip: { bone: 0xff7a2f, joint: 0xffc49a },
	reference: { bone: 0x7d8fab, joint: 0xaebbd0 },
};
const BONE_RADIUS = 0.011; // of the character's size
const JOINT_RADIUS = 1.45; // of the bone radius, so spheres round off the cylinder ends

const UP = new Vector3(0, 1, 0);
const _from = new Vector3();
const _to = new Vector3();
const _direction = new Vector3();
const _rotation = new Quaternion();
const _scale = new Vector3();
const _matrix = new Matrix4();

export class SkeletonView {
	readonly object = new Group();
	private readonly boneGeometry = new CylinderGeometry(1, 1, 1, 14, 1).translate(0, 0.5, 0); // spans y in [0, 1]
	private readonly jointGeometry = new SphereGeometry(1, 16, 12);
	private readonly boneMaterial = new MeshStandardMaterial({ roughness: 0.55, metalness: 0.05 });
	private readonly jointMaterial = new MeshStandardMaterial({ roughness: 0.45, metalness: 0.05 });
	private bones: InstancedMesh | null = null;
	private joints: InstancedMesh | null = null;
	private clip: Clip | null = null;
	// Points are numbered joints first, then End Sites: [0, J) and [J, J + S).
	private segments = new Int32Array(0); // [B * 2] start and end point of each bone
	private ends = new Int32Array(0); // points that get a sphere
	private radius = 1;

	setClip(clip: Clip, look: SkeletonLook, size: number): void {
		this.clip = clip;
		this.radius = BONE_RADIUS * size;
		this.boneMaterial.color.setHex(LOOKS[look].bone);
		this.jointMaterial.color.setHex(LOOKS[look].joint);

		const joints = clip.skeleton.names.length,
			segments: number[] = [];
		for (let j = 1; j < joints; j++) if (clip.bones[j]) segments.push(clip.skeleton.parents[j], j);
		clip.siteJoints.forEach((j, s) => {
			segments.push(j, joints + s);
		});
		// Each decode of a slider drag brings a new clip of the same skeleton: the instanced
		// meshes (and their GPU buffers) are kept unless the bones drawn change.
		if (this.bones !== null && same_values(this.segments, segments)) return;
		this.segments = Int32Array.from(segments);
		this.ends = Int32Array.from(new Set(segments));

		this.disposeMeshes();
		this.bones = this.instanced(this.boneGeometry, this.boneMaterial, this.segments.length / 2);
		this.joints = this.instanced(this.jointGeometry, this.jointMaterial, this.ends.length);
	}

	showFrame(frame: number): void {
		const clip = this.clip;
		if (clip === null || this.bones === null || this.joints === null) return;
		for (let b = 0; b < this.segments.length / 2; b++) {
			this.point(frame, this.segments[2 * b], _from);
			this.point(frame, this.segments[2 * b + 1], _to);
			const length = _direction.subVectors(_to, _from).length();
			if (length > 0) _rotation.setFromUnitVectors(UP, _direction.divideScalar(length));
			_scale.set(this.radius, length, this.radius);
			this.bones.setMatrixAt(b, _matrix.compose(_from, _rotation, _scale));
		}
		const r = this.radius * JOINT_RADIUS;
		_rotation.identity();
		_scale.set(r, r, r);
		for (let e = 0; e < this.ends.length; e++) {
			this.joints.setMatrixAt(e, _matrix.compose(this.point(frame, this.ends[e], _from), _rotation, _scale));
		}
		this.bones.instanceMatrix.needsUpdate = true;
		this.joints.instanceMatrix.needsUpdate = true;
	}

	dispose(): void {
		this.disposeMeshes();
		this.boneGeometry.dispose();
		this.jointGeometry.dispose();
		this.boneMaterial.dispose();
		this.jointMaterial.dispose();
	}

	/** World position of a joint (index < J) or an End Site (J + s) in `frame`. */
	private point(frame: number, index: number, out: Vector3): Vector3 {
		const clip = this.clip!,
			joints = clip.skeleton.names.length;
		if (index < joints) {
			const at = 3 * (frame * joints + index);
			return out.set(clip.positions[at], clip.positions[at + 1], clip.positions[at + 2]);
		}
		const at = 3 * (frame * clip.siteJoints.length + index - joints);
		return out.set(clip.sites[at], clip.sites[at + 1], clip.sites[at + 2]);
	}

	private instanced(
		geometry: CylinderGeometry | SphereGeometry,
		material: MeshStandardMaterial,
		count: number,
	): InstancedMesh {
		const mesh = new InstancedMesh(geometry, material, count);
		mesh.instanceMatrix.setUsage(DynamicDrawUsage);
		mesh.castShadow = true;
		mesh.frustumCulled = false; // its bounding sphere would be computed once, at the first frame's pose
		this.object.add(mesh);
		return mesh;
	}

	private disposeMeshes(): void {
		for (const mesh of [this.bones, this.joints]) {
			if (mesh === null) continue;
			this.object.remove(mesh);
			mesh.dispose();
		}
		this.bones = this.joints = null;
	}
}

function same_values(a: Int32Array, b: number[]): boolean {
	if (a.length !== b.length) return false;
	for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) return false;
	return true;
}
