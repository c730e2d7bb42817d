/**
 * The npm package closed-chain-ik (0.0.3, a devDependency: the benchmark's peer, not part
 * of the app) behind the IKSolver interface: damped least squares over a numerically
 * differentiated Jacobian, with a pull of every joint towards a rest pose weighted by
 * `restPoseFactor` — the JavaScript IK closest to a pose prior.
 *
 * The skeleton is mirrored as the package's Link/Joint tree: a fixed joint carries the
 * root (Hips world rotation and position, set per solve); below it every joint is a frame
 * at its offset with the reference rotation, and the joints that move a pinned effector
 * (the same degrees of freedom JDLS moves) get three Euler-angle DoF (EX, EY, EZ; the
 * package composes them as q = q_z q_y q_x). Their rest pose is the training mean (the
 * start pose of the benchmark). Every other joint is fixed at the input pose. Each pinned
 * effector gets a position-only goal (X, Y, Z) closed on its link. One solve() runs the
 * package's own loop: up to `maxIterations`, stopping when every goal axis is within
 * tolerance / √3 (so each effector within the tolerance). Units are the project's (cm).
 *
 * The package stores frames and DoF values in Float32Array, so poses are float32-rounded
 * (~1e-7 rad) on the way in and out.
 */
import { type DOF, Goal, Joint, Link, Solver } from 'closed-chain-ik/src/core/index.js';
import {
	EFFECTOR_COUNT,
	type IKChain,
	TARGET_DIM,
	chain_fk,
	chain_state,
	type ChainState,
	effector_positions,
} from '../web/src/ik/chain';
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
} from '../web/src/ik/solver';
import { quat_exp, quat_log, quat_mul } from '../web/src/math/quat';

export interface ClosedChainParams {
	restPoseFactor: number; // the package's weight of the pull towards the rest pose
	dampingFactor: number; // the package's λ (its damping is λ² I)
	translationErrorClamp: number; // cm, per goal per iteration (the package's default 0.1 is for metres)
}

export const CLOSED_CHAIN_DEFAULTS: ClosedChainParams = {
	restPoseFactor: 0.01,
	dampingFactor: 1.0,
	translationErrorClamp: 15.0,
};

// closed-chain-ik's DOF values (its typings declare a const enum, which verbatimModuleSyntax cannot read)
const [X, Y, Z, EX, EY, EZ] = [0, 1, 2, 3, 4, 5] as DOF[];

/**
 * Euler angles (x, y, z) of a w,x,y,z quaternion, as the package composes a joint's
 * rotation from its DoF values (gl-matrix quat.fromEuler, order 'zyx': q = q_z q_y q_x).
 * Written here because the package's own getDoFQuaternion (0.0.3) passes radians where
 * fromEuler takes degrees, and it has no setter from a quaternion.
 */
function quat_to_euler(q: ArrayLike<number>, out: Float64Array): Float64Array {
	const w = q[0],
		x = q[1],
		y = q[2],
		z = q[3];
	out[0] = Math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
	out[1] = Math.asin(Math.max(-1.0, Math.min(1.0, 2.0 * (w * y - z * x))));
	out[2] = Math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
	return out;
}

/** The w,x,y,z quaternion q_z q_y q_x of Euler angles (x, y, z): the inverse of quat_to_euler. */
function euler_to_quat(ex: number, ey: number, ez: number, out: Float64Array): Float64Array {
	const sx = Math.sin(0.5 * ex),
		cx = Math.cos(0.5 * ex),
		sy = Math.sin(0.5 * ey),
		cy = Math.cos(0.5 * ey),
		sz = Math.sin(0.5 * ez),
		cz = Math.cos(0.5 * ez);
	out[0] = cx * cy * cz + sx * sy * sz;
	out[1] = sx * cy * cz - cx * sy * sz;
	out[2] = cx * sy * cz + sx * cy * sz;
	out[3] = cx * cy * sz - sx * sy * cz;
	return out;
}

interface Rig {
	solver: Solver;
	root: Joint;
	joints: Joint[];
	free: Uint8Array;
	goals: (Goal | null)[];
	settings: string;
}

export class ClosedChainSolver implements IKSolver {
	readonly name: string;
	readonly chain: IKChain;
	readonly params: ClosedChainParams;
	private readonly rest: Float64Array; // [60] θ of the rest pose
	private readonly rigs: (Rig | null)[] = new Array(1 << EFFECTOR_COUNT).fill(null);
	private readonly state: ChainState;
	private readonly q = new Float64Array(4);
	private readonly e = new Float64Array(3);
	private readonly positions = new Float64Array(TARGET_DIM);
	private readonly residual = new Float64Array(TARGET_DIM);
	private readonly err = new Float64Array(2);

	constructor(
		chain: IKChain,
		rest: ArrayLike<number>,
		params: Partial<ClosedChainParams> = {},
		name = 'closed-chain-ik',
	) {
		this.name = name;
		this.chain = chain;
		this.params = { ...CLOSED_CHAIN_DEFAULTS, ...params };
		this.rest = Float64Array.from(rest);
		this.state = chain_state(chain);
	}

	private rig(mask: number, tolerance: number, maxIterations: number): Rig {
		let rig = this.rigs[mask];
		if (!rig) {
			const { chain } = this,
				h = chain.hips,
				free = new Uint8Array(chain.joints);
			for (let i = 0; i < EFFECTOR_COUNT; i++) if ((mask >> i) & 1) for (const k of chain.links[i]) free[k + h + 1] = 1;
			const base = new Link(),
				root = new Joint(),
				joints: Joint[] = [],
				links: Link[] = [];
			base.addChild(root);
			links[h] = new Link();
			root.addChild(links[h]);
			for (let j = h + 1; j < chain.joints; j++) {
				const joint = new Joint(),
					link = new Link();
				joint.setPosition(chain.offsets[3 * j], chain.offsets[3 * j + 1], chain.offsets[3 * j + 2]);
				if (free[j]) {
					const r = chain.reference;
					joint.setQuaternion(r[4 * j + 1], r[4 * j + 2], r[4 * j + 3], r[4 * j]);
					joint.setDoF(EX, EY, EZ);
					quat_to_euler(quat_exp(this.q, this.rest, 0, 3 * (j - h - 1)), this.e);
					joint.setRestPoseValues(this.e[0], this.e[1], this.e[2]);
					joint.restPoseSet = true;
				}
				links[chain.parents[j]].addChild(joint);
				joint.addChild(link);
				joints[j] = joint;
				links[j] = link;
			}
			const goals = Array.from({ length: EFFECTOR_COUNT }, (_, i) => {
				if (!((mask >> i) & 1)) return null;
				const goal = new Goal();
				goal.setGoalDoF(X, Y, Z);
				goal.makeClosure(links[chain.effectors[i]]);
				return goal;
			});
			rig = { solver: new Solver(base), root, joints, free, goals, settings: '' };
			this.rigs[mask] = rig;
		}
		const settings = `${tolerance} ${maxIterations}`;
		if (rig.settings !== settings) {
			// the package copies its settings into its chain solvers in updateStructure()
			const { solver } = rig,
				p = this.params;
			solver.restPoseFactor = p.restPoseFactor;
			solver.dampingFactor = p.dampingFactor;
			solver.translationErrorClamp = p.translationErrorClamp;
			solver.translationConvergeThreshold = tolerance / Math.sqrt(3.0);
			solver.maxIterations = maxIterations;
			solver.updateStructure();
			rig.settings = settings;
		}
		return rig;
	}

	solve(input: IKInput, out: Float64Array, options: IKOptions = {}): IKStats {
		const mask = check_input(this.chain, input);
		const start = performance.now();
		const tolerance = options.toleranceCm ?? DEFAULT_TOLERANCE_CM;
		const { chain, q, e } = this,
			h = chain.hips;
		for (let k = 0; k < chain.dim; k++) out[k] = input.theta[k];
		if (mask !== 0) {
			const rig = this.rig(mask, tolerance, options.maxIterations ?? DEFAULT_MAX_ITERATIONS);
			const r = input.rootRotation,
				p = input.rootPosition;
			rig.root.setPosition(p[0], p[1], p[2]);
			rig.root.setQuaternion(r[1], r[2], r[3], r[0]);
			for (let j = h + 1; j < chain.joints; j++) {
				const joint = rig.joints[j],
					k = 3 * (j - h - 1);
				quat_exp(q, out, 0, k);
				if (rig.free[j]) {
					quat_to_euler(q, e);
					joint.setDoFValues(e[0], e[1], e[2]);
				} else {
					quat_mul(q, chain.reference, q, 0, 4 * j);
					joint.setQuaternion(q[1], q[2], q[3], q[0]);
				}
			}
			rig.goals.forEach((goal, i) => {
				goal?.setPosition(input.targets[3 * i], input.targets[3 * i + 1], input.targets[3 * i + 2]);
			});
			rig.solver.solve();
			for (let j = h + 1; j < chain.joints; j++) {
				if (!rig.free[j]) continue;
				const joint = rig.joints[j];
				quat_log(
					out,
					euler_to_quat(Number(joint.getDoFValue(EX)), Number(joint.getDoFValue(EY)), Number(joint.getDoFValue(EZ)), q),
					3 * (j - h - 1),
				);
			}
		}
		// The final error from the project's FK of the returned θ, as for every other solver
		chain_fk(chain, this.state, input.rootRotation, input.rootPosition, out);
		residuals(effector_positions(chain, this.state, this.positions), input.targets, mask, this.residual, this.err);
		return make_stats(this.name, Number.NaN, this.err, mask, tolerance, start);
	}
}
