/**
 * three.js's CCDIKSolver (examples/jsm/animation/CCDIKSolver.js) behind the IKSolver
 * interface: the web ecosystem's stock IK, measured as a peer in the benchmark.
 *
 * The skeleton is mirrored as three.js Bones (local offset + local rotation per joint);
 * five extra bones under the dummy root carry the world targets. One CCDIKSolver.update()
 * is one iteration: a cyclic-coordinate-descent sweep over every pinned effector's links,
 * each link rotated to swing its effector towards the target. Links are every joint
 * strictly between the Hips and the effector — the same degrees of freedom JDLS and MGIK
 * move — unless `links: 'limbs'` keeps the spine out (head: neck only). The solve stops
 * at the same tolerance and iteration cap as the others, and the bones' local
 * quaternions are converted back to θ = log(ref⁻¹ ⊗ q).
 *
 * Quaternion order: the project stores w,x,y,z and three.js x,y,z,w; this adapter is the
 * only place in ik/ that hands quaternions to three.js, and converts both ways here.
 */
import { Bone, Skeleton as ThreeSkeleton, type SkinnedMesh } from 'three';
import { CCDIKSolver, type IK } from 'three/examples/jsm/animation/CCDIKSolver.js';
import { quat_exp, quat_inv, quat_log, quat_mul } from '../math/quat';
import {
	chain_fk,
	chain_state,
	type ChainState,
	EFFECTOR_COUNT,
	effector_positions,
	type IKChain,
	TARGET_DIM,
} from './chain';
import {
	check_input,
	DEFAULT_MAX_ITERATIONS,
	DEFAULT_TOLERANCE_CM,
	type IKInput,
	type IKOptions,
	type IKSolver,
	type IKStats,
	make_stats,
	residuals,
} from './solver';

export interface CCDParams {
	links: 'all' | 'limbs';
	maxAngle?: number; // per-link rotation limit per sweep (rad); three.js's ik.maxAngle
}

export const CCD_DEFAULTS: CCDParams = { links: 'all' };
const SPINE = ['Spine', 'Chest'];

export class CCDSolver implements IKSolver {
	readonly name = 'CCD';
	readonly chain: IKChain;
	readonly params: CCDParams;
	private readonly bones: Bone[];
	private readonly targetBones: Bone[];
	private readonly skeleton: ThreeSkeleton;
	private readonly solvers: (CCDIKSolver | null)[] = new Array(1 << EFFECTOR_COUNT).fill(null);
	private readonly state: ChainState;
	private readonly q = new Float64Array(4);
	private readonly qi = new Float64Array(4);
	private readonly positions = new Float64Array(TARGET_DIM);
	private readonly residual = new Float64Array(TARGET_DIM);
	private readonly err = new Float64Array(2);

	constructor(chain: IKChain, params: Partial<CCDParams> = {}) {
		this.chain = chain;
		this.params = { ...CCD_DEFAULTS, ...params };
		this.state = chain_state(chain);
		const names = chain.spec.skeleton.names;
		this.bones = names.map((name, j) => {
			const bone = new Bone();
			bone.name = name;
			bone.position.set(chain.offsets[3 * j], chain.offsets[3 * j + 1], chain.offsets[3 * j + 2]);
			return bone;
		});
		for (let j = 1; j < names.length; j++) this.bones[chain.parents[j]].add(this.bones[j]);
		this.bones[0].position.set(0, 0, 0);
		this.targetBones = Array.from({ length: EFFECTOR_COUNT }, (_, i) => {
			const bone = new Bone();
			bone.name = `target_${names[chain.effectors[i]]}`;
			this.bones[0].add(bone); // joint_Root is identity at the origin: local = world
			return bone;
		});
		this.skeleton = new ThreeSkeleton([...this.bones, ...this.targetBones]);
	}

	private solver_for(mask: number): CCDIKSolver {
		const cached = this.solvers[mask];
		if (cached) return cached;
		const { chain } = this;
		const iks: IK[] = [];
		for (let i = 0; i < EFFECTOR_COUNT; i++) {
			if (!((mask >> i) & 1)) continue;
			const e = chain.effectors[i];
			const names = chain.spec.skeleton.names;
			const links = Array.from(chain.links[i], (k) => ({ index: k + chain.hips + 1 })).filter(
				(l) => this.params.links === 'all' || !SPINE.includes(names[l.index]),
			);
			const ik: IK = { target: chain.joints + i, effector: e, links, iteration: 1 };
			if (this.params.maxAngle !== undefined) ik.maxAngle = this.params.maxAngle;
			iks.push(ik);
		}
		// CCDIKSolver only reads mesh.skeleton.bones; no geometry or renderer is involved.
		const solver = new CCDIKSolver({ skeleton: this.skeleton } as unknown as SkinnedMesh, iks);
		this.solvers[mask] = solver;
		return solver;
	}

	/** Writes θ and the root into the bones (w,x,y,z → three.js x,y,z,w). */
	private load(input: IKInput): void {
		const { chain, bones, q } = this;
		const h = chain.hips,
			r = input.rootRotation;
		bones[h].quaternion.set(r[1], r[2], r[3], r[0]);
		bones[h].position.set(input.rootPosition[0], input.rootPosition[1], input.rootPosition[2]);
		for (let j = h + 1; j < chain.joints; j++) {
			quat_exp(q, input.theta, 0, 3 * (j - h - 1));
			quat_mul(q, chain.reference, q, 0, 4 * j);
			bones[j].quaternion.set(q[1], q[2], q[3], q[0]);
		}
		for (let i = 0; i < EFFECTOR_COUNT; i++) {
			const t = input.targets;
			const ok = Number.isFinite(t[3 * i]) && Number.isFinite(t[3 * i + 1]) && Number.isFinite(t[3 * i + 2]);
			this.targetBones[i].position.set(ok ? t[3 * i] : 0, ok ? t[3 * i + 1] : 0, ok ? t[3 * i + 2] : 0);
		}
		bones[0].updateMatrixWorld(true);
	}

	/** θ from the bones' local rotations (three.js x,y,z,w → w,x,y,z), θ_k = log(ref⁻¹ ⊗ q). */
	private store(out: Float64Array): void {
		const { chain, bones, q, qi } = this;
		const h = chain.hips;
		for (let j = h + 1; j < chain.joints; j++) {
			const b = bones[j].quaternion;
			q[0] = b.w;
			q[1] = b.x;
			q[2] = b.y;
			q[3] = b.z;
			const n = Math.hypot(q[0], q[1], q[2], q[3]);
			for (let c = 0; c < 4; c++) q[c] /= n;
			quat_inv(qi, chain.reference, 0, 4 * j);
			quat_mul(q, qi, q);
			quat_log(out, q, 3 * (j - h - 1));
		}
	}

	private measure(mask: number): void {
		const { chain, positions, bones } = this;
		for (let i = 0; i < EFFECTOR_COUNT; i++) {
			const e = bones[chain.effectors[i]].matrixWorld.elements;
			positions[3 * i] = e[12];
			positions[3 * i + 1] = e[13];
			positions[3 * i + 2] = e[14];
		}
		residuals(positions, this.targetsOf, mask, this.residual, this.err);
	}

	private targetsOf: ArrayLike<number> = new Float64Array(TARGET_DIM);

	solve(input: IKInput, out: Float64Array, options: IKOptions = {}): IKStats {
		const mask = check_input(this.chain, input);
		const start = performance.now();
		const maxIterations = options.maxIterations ?? DEFAULT_MAX_ITERATIONS;
		const tolerance = options.toleranceCm ?? DEFAULT_TOLERANCE_CM;
		this.targetsOf = input.targets;
		this.load(input);
		let it = 0;
		if (mask !== 0) {
			const solver = this.solver_for(mask);
			for (; ; it++) {
				this.measure(mask);
				if (this.err[0] < tolerance || it >= maxIterations) break;
				solver.update();
			}
		}
		this.store(out);
		// Final error from the project's FK of the returned θ, as for every other solver.
		chain_fk(this.chain, this.state, input.rootRotation, input.rootPosition, out);
		residuals(effector_positions(this.chain, this.state, this.positions), input.targets, mask, this.residual, this.err);
		return make_stats(this.name, it, this.err, mask, tolerance, start);
	}
}
