/**
 * Clip editing with IK (thesis fig. 5.6, "the trajectory is used for generating or
 * modifying sequences"): an effector offset posed at one key frame, blended in and out
 * over a window of frames, and foot locking during detected ground contacts. Both edits
 * become a plan — per frame, targets for the pinned effectors and a blend weight — that
 * `SequenceSolve` re-solves frame by frame with any solver of solver.ts:
 *
 *   const motion = clip_motion(chain, poses, root0);                       // root + effector trajectories
 *   const plan = sequence_plan(motion, { key: 20, before: 15, after: 15, mask, targets, keyTheta });
 *   const job = new SequenceSolve(chain, motion, plan, solver);
 *   while (!job.step(8)) await next_animation_frame();                   // or job.run()
 *   job.poses;                                                           // the edited clip [F * 67]
 *
 *   const contacts = detect_contacts(motion.effectors, motion.frames, frameTime);
 *   const lock = foot_lock_plan(motion, contacts);                        // feet held during contacts
 *
 * Per planned frame t, with W_t its weight and θ_t the clip's pose:
 *
 *   1. "full" solve: the selected solver, pinned effectors on the targets of the whole
 *      edit at t (t's own trajectory plus the entire offset), warm-started from the previous
 *      frame's solution as a displacement, θ_t ⊕ δ_{t−1} with δ_{t−1} = θ_{t−1}⁻¹ θ*_{t−1};
 *   2. blend: θ_t ⊕ W_t δ_t;
 *   3. touch-up: JDLS from the blend onto the blended targets (trajectory + W_t · offset).
 *
 * ⊕ and the displacement δ are per joint and in rotation space — δ_j = Log(exp(θ_j)⁻¹
 * exp(θ*_j)), θ ⊕ wδ = Log(exp(θ_j) Exp(w δ_j)) — not differences of exp-map coordinates:
 * a clip's joint can sit near the exp-map's π shell, where consecutive frames of one smooth
 * motion have coordinates 2π apart, and a coordinate difference would then blend through
 * a full turn.
 *
 * Why not solve the blended targets directly: MGIK (and GP) set every coordinate the pins
 * leave free to the prior's prediction after one iteration (with λ₁ = 0, eq. 5.15's step
 * lands on μ* plus a correction in the range of Σ*Jᵀ), so a frame that needs one iteration
 * would jump to the prior's pose while its neighbour that needs none keeps the clip's: pops
 * at the window's edges. Blending the pose displacement makes the edit fade in and out
 * continuously for every solver, and the JDLS touch-up (minimum-norm, so it moves only the
 * pinned chains, and only by the blend's second-order miss) puts the effectors exactly on
 * their blended targets. At W = 1 the blend is the full solution and, when that converged,
 * the touch-up does nothing: the key frame keeps the selected solver's pose. Frames with
 * W = 0 are not solved at all, so outside the window the clip is unchanged bit for bit.
 *
 * A literal warm start from θ*_{t−1} would throw away the clip's motion of every joint no
 * pin constrains (JDLS moves only the pinned chains), freezing the free limbs; carrying
 * the displacement keeps the clip's motion and the previous frame's choice in the null
 * space (the displacement-map idea of Bruderlin & Williams 1995, Gleicher 2001).
 */
import { quat_from_yaw, quat_rotate } from '../math/quat';
import { contact_runs, type ContactOptions } from '../skeleton/foot_contacts';
import { decode, integrate_root, pose_displace, pose_displacement, ROOT_FEATURES } from '../skeleton/pose';
import {
	chain_fk,
	chain_state,
	EFFECTOR_COUNT,
	effector_positions,
	FOOT_L,
	FOOT_R,
	FULL_MASK,
	type IKChain,
	TARGET_DIM,
} from './chain';
import { JDLSSolver } from './jdls';
import { type IKInput, type IKSolver, pinned_count } from './solver';

export const DEFAULT_WINDOW_FRAMES = 15; // 0.5 s at 30 fps each side
export const SEQUENCE_TOLERANCE_CM = 0.05; // the touch-up's stop: half the interactive 1 mm

/** Contact detection thresholds (documented in README.md, "Foot lock"). */
export { CONTACT_DEFAULTS, type ContactOptions } from '../skeleton/foot_contacts';
export const LOCK_BLEND_FRAMES = 4; // frames over which a lock fades in before and out after a contact
/**
 * A foot lock after a solve through the model (ik/latent.ts): its decode slides a foot through
 * a contact by up to tens of cm, and taking that out over 4 frames jerks the leg. Each lock
 * fades over up to 2 s, so over half the gap to the same foot's next contact; and only the
 * horizontal position is held (the height stays the decode's), since holding a foot's height
 * where the solved body has moved off it stretches the leg to full extension, where IK snaps.
 * Screened on the validation split (bench/latent_ik.ts, 16 drags per model): against 4 frames
 * and the full position, the leg's jerk rose less and the skating fell further.
 */
const MODEL_LOCK: FootLockOptions = { blendFrames: 60, horizontal: true };

/** How a foot lock holds its feet (foot_lock_plan). */
export interface FootLockOptions {
	blendFrames: number; // the lock's fade before and after each contact, at most (half the gap to that foot's next)
	horizontal: boolean; // hold only the horizontal position; the height follows the motion's own
}

// --------------------------------------------------------------------- blend weights

/**
 * Raised-cosine (Hann) weight of a frame `distance` frames from the key in a fade of
 * `frames` frames: 1 at the key, ½(1 + cos(π d / (n + 1))) for d ≤ n, 0 beyond. C¹ at both
 * ends (zero slope at the key and where it reaches 0), so the edit neither kinks at the key
 * nor starts with a jerk; frames ≥ n + 1 away are outside the window.
 */
export function blend_weight(distance: number, frames: number): number {
	const d = Math.abs(distance);
	if (d > frames) return 0.0;
	return 0.5 * (1.0 + Math.cos((Math.PI * d) / (frames + 1)));
}

/** Weights [F] of a window of `before` frames before and `after` after the key frame. */
export function window_weights(
	count: number,
	key: number,
	before: number,
	after: number,
	out = new Float64Array(count),
): Float64Array {
	for (let t = 0; t < count; t++) out[t] = t <= key ? blend_weight(key - t, before) : blend_weight(t - key, after);
	return out;
}

// -------------------------------------------------------------------- clip motion

/** A clip's root and effector trajectories, what every plan is built from. */
export interface ClipMotion {
	frames: number;
	poses: Float64Array; // [F * 67], not modified
	root0: Float64Array; // [3] (x, z, heading) of frame 0
	rootRotations: Float64Array; // [F * 4] Hips world rotation, w x y z
	rootPositions: Float64Array; // [F * 3] Hips world position, cm
	headings: Float64Array; // [F] heading (yaw) of the pelvis, rad
	effectors: Float64Array; // [F * 15] world effector positions, cm
}

/** Decodes the root of every frame (as pose.ts decode, so positions match the clip's) and runs the chain's FK. */
export function clip_motion(chain: IKChain, poses: Float64Array, root0: ArrayLike<number>): ClipMotion {
	const spec = chain.spec,
		dim = spec.dim,
		joints = chain.joints,
		h = chain.hips;
	const frames = poses.length / dim;
	const [rotations, translations] = decode(spec, poses, root0);
	const [, headings] = integrate_root(poses, root0, dim);
	const rootRotations = new Float64Array(4 * frames),
		rootPositions = new Float64Array(3 * frames);
	const effectors = new Float64Array(TARGET_DIM * frames);
	const state = chain_state(chain),
		out = new Float64Array(TARGET_DIM);
	const rot = new Float64Array(4),
		pos = new Float64Array(3),
		theta = new Float64Array(chain.dim);
	for (let f = 0; f < frames; f++) {
		for (let c = 0; c < 4; c++) rootRotations[4 * f + c] = rot[c] = rotations[4 * (f * joints + h) + c];
		for (let c = 0; c < 3; c++) rootPositions[3 * f + c] = pos[c] = translations[3 * (f * joints + h) + c];
		for (let k = 0; k < chain.dim; k++) theta[k] = poses[f * dim + ROOT_FEATURES + k];
		chain_fk(chain, state, rot, pos, theta);
		effector_positions(chain, state, out);
		for (let c = 0; c < TARGET_DIM; c++) effectors[TARGET_DIM * f + c] = out[c];
	}
	return { frames, poses, root0: Float64Array.from(root0), rootRotations, rootPositions, headings, effectors };
}

// --------------------------------------------------------------------------- plans

/** What SequenceSolve solves: per frame, targets and a weight; frames in `order` only. */
export interface SequencePlan {
	mask: number; // pinned effectors (every planned frame)
	weights: Float64Array; // [F] W_t, the pose-displacement blend; 0 ⇔ frame untouched
	full: Float64Array; // [F * 15] targets of the whole edit at t
	blended: Float64Array; // [F * 15] targets the edited clip meets
	order: Int32Array; // frames to solve, in solve order
	from: Int32Array; // per entry of order: the frame whose solution warm-starts it, or −1
	keyTheta: Float64Array | null; // the start of order[0] (the pose posed at the key frame), or null
}

export interface SequenceEdit {
	key: number; // the frame the effectors were posed at
	before: number; // fade-in frames before the key
	after: number; // fade-out frames after it
	mask: number; // pinned effectors
	targets: ArrayLike<number>; // [15] their world targets at the key frame
	keyTheta?: ArrayLike<number> | null; // the pose solved at the key frame, the first warm start
}

const _yaw = new Float64Array(4);
const _offset = new Float64Array(3);

/**
 * The sequence edit: each pinned effector's offset at the key frame, target − its position
 * in the clip, is held in the character's heading frame (yaw only, so "up" stays up and
 * "forward" turns with the character) and added to its trajectory with the window's
 * weight. Pinned effectors the user did not move have a zero offset: they keep their own
 * trajectories (pinned feet stay planted). Unpinned effectors are free. Solved from the
 * key frame outwards, each frame warm-started from its neighbour nearer the key.
 */
export function sequence_plan(motion: ClipMotion, edit: SequenceEdit): SequencePlan {
	const { frames, effectors, headings } = motion;
	const key = Math.max(0, Math.min(frames - 1, Math.round(edit.key)));
	const before = Math.max(0, Math.round(edit.before)),
		after = Math.max(0, Math.round(edit.after));
	const weights = window_weights(frames, key, before, after);
	const full = Float64Array.from(effectors),
		blended = Float64Array.from(effectors);
	const offsets = new Float64Array(TARGET_DIM);
	for (let i = 0; i < EFFECTOR_COUNT; i++) {
		if (!((edit.mask >> i) & 1)) continue;
		for (let c = 0; c < 3; c++) offsets[3 * i + c] = edit.targets[3 * i + c] - effectors[TARGET_DIM * key + 3 * i + c];
	}
	for (let t = 0; t < frames; t++) {
		const w = weights[t];
		if (w === 0.0) continue;
		quat_from_yaw(_yaw, headings[t] - headings[key]);
		for (let i = 0; i < EFFECTOR_COUNT; i++) {
			if (!((edit.mask >> i) & 1)) continue;
			quat_rotate(_offset, _yaw, offsets, 0, 0, 3 * i);
			for (let c = 0; c < 3; c++) {
				const at = TARGET_DIM * t + 3 * i + c;
				// At the key the yaw is exactly 0, so its full target is the user's to rounding.
				full[at] = t === key ? edit.targets[3 * i + c] : effectors[at] + _offset[c];
				blended[at] = t === key ? full[at] : effectors[at] + w * _offset[c];
			}
		}
	}
	const order: number[] = [key],
		from: number[] = [-1];
	for (let t = key + 1; t < frames && weights[t] > 0.0; t++) {
		order.push(t);
		from.push(t - 1);
	}
	for (let t = key - 1; t >= 0 && weights[t] > 0.0; t--) {
		order.push(t);
		from.push(t + 1);
	}
	return {
		mask: edit.mask,
		weights,
		full,
		blended,
		order: Int32Array.from(order),
		from: Int32Array.from(from),
		keyTheta: edit.keyTheta ? Float64Array.from(edit.keyTheta) : null,
	};
}

/** A ground contact of one foot: frames start..end (inclusive) and where the lock holds it. */
export interface Contact {
	effector: number; // FOOT_L or FOOT_R
	start: number;
	end: number;
	position: [number, number, number]; // the foot at `start`, world cm
}

/**
 * Ground contacts of each foot by skeleton/foot_contacts.ts's rule: the foot joint (the
 * ankle, the IK effector) at most `heightCm` above that foot's floor (a low percentile of
 * its heights, wherever the clip puts the ground) and moving at most `speedCm` per frame
 * horizontally, for at least `minFrames` consecutive frames, all stated at 30 fps.
 */
export function detect_contacts(
	effectors: Float64Array,
	frames: number,
	frameTime: number,
	options: Partial<ContactOptions> = {},
): Contact[] {
	const contacts: Contact[] = [];
	for (const foot of [FOOT_L, FOOT_R]) {
		for (const [start, end] of contact_runs(effectors, frames, TARGET_DIM, 3 * foot, frameTime, options)) {
			contacts.push({ effector: foot, start, end, position: effector_at(effectors, start, foot) });
		}
	}
	return contacts.sort((a, b) => a.start - b.start || a.effector - b.effector);
}

/**
 * Foot lock: during each contact the foot's target is its contact-start position (with
 * `horizontal`, its horizontal part: the height stays the motion's own); the lock fades in
 * over `blendFrames` before the contact and out over as many after it (raised cosine;
 * shortened to half the gap when the same foot's contacts are closer, so two locks never
 * overlap). Head, hands, and a foot outside its contacts are pinned to their own
 * trajectories, all five pinned on every planned frame: with JDLS the lock then changes the
 * legs only (their chains share no joint with the head's and hands'); MGIK also re-poses the
 * free directions of the rest towards the prior's, as in its benchmark reconstruction. Frames
 * no lock reaches are not solved. Solved forward in time, each frame warm-started from the
 * previous one when that was solved too.
 */
export function foot_lock_plan(
	motion: ClipMotion,
	contacts: readonly Contact[],
	{ blendFrames = LOCK_BLEND_FRAMES, horizontal = false }: Partial<FootLockOptions> = {},
): SequencePlan {
	const { frames, effectors } = motion;
	const footWeights = new Float64Array(2 * frames);
	const locks = new Float64Array(2 * 3 * frames);
	for (const foot of [FOOT_L, FOOT_R]) {
		const own = contacts.filter((c) => c.effector === foot).sort((a, b) => a.start - b.start);
		const k = foot - FOOT_L;
		own.forEach((c, n) => {
			const gapBefore = n > 0 ? c.start - own[n - 1].end - 1 : Infinity;
			const gapAfter = n + 1 < own.length ? own[n + 1].start - c.end - 1 : Infinity;
			const rampIn = Math.min(blendFrames, Math.floor(gapBefore / 2)),
				rampOut = Math.min(blendFrames, Math.floor(gapAfter / 2));
			for (let t = Math.max(0, c.start - rampIn); t <= Math.min(frames - 1, c.end + rampOut); t++) {
				const w = t < c.start ? blend_weight(c.start - t, rampIn) : t > c.end ? blend_weight(t - c.end, rampOut) : 1.0;
				if (w <= footWeights[k * frames + t]) continue;
				footWeights[k * frames + t] = w;
				locks.set(c.position, 3 * (k * frames + t));
			}
		});
	}
	const weights = new Float64Array(frames);
	const full = Float64Array.from(effectors),
		blended = Float64Array.from(effectors);
	const order: number[] = [],
		from: number[] = [];
	for (let t = 0; t < frames; t++) {
		const wl = footWeights[t],
			wr = footWeights[frames + t],
			w = Math.max(wl, wr);
		weights[t] = w;
		if (w === 0.0) continue;
		for (const foot of [FOOT_L, FOOT_R]) {
			const k = foot - FOOT_L,
				wf = footWeights[k * frames + t];
			if (wf === 0.0) continue;
			for (let c = 0; c < 3; c++) {
				if (horizontal && c === 1) continue; // y is up: the height stays the motion's
				const at = TARGET_DIM * t + 3 * foot + c,
					offset = locks[3 * (k * frames + t) + c] - effectors[at];
				// The full edit scaled so that blending it by W gives this foot its own weight.
				full[at] = effectors[at] + (wf / w) * offset;
				blended[at] = effectors[at] + wf * offset;
			}
		}
		order.push(t);
		from.push(t > 0 && weights[t - 1] > 0.0 ? t - 1 : -1);
	}
	return {
		mask: FULL_MASK,
		weights,
		full,
		blended,
		order: Int32Array.from(order),
		from: Int32Array.from(from),
		keyTheta: null,
	};
}

/**
 * The foot lock of a motion solved through the model: the ground contacts of `source`, the
 * motion the solve began from (the solved decode slides feet that one kept planted, so few of
 * its own are found), each held where `motion`'s foot is at its start, as MODEL_LOCK holds them.
 */
export function model_foot_lock(
	motion: ClipMotion,
	source: ClipMotion,
	frameTime: number,
): { contacts: Contact[]; plan: SequencePlan } {
	if (source.frames !== motion.frames)
		throw new Error(`IK: the contacts' motion has ${source.frames} frames, the clip ${motion.frames}`);
	const contacts = detect_contacts(source.effectors, source.frames, frameTime).map((c) => ({
		...c,
		position: effector_at(motion.effectors, c.start, c.effector),
	}));
	return { contacts, plan: foot_lock_plan(motion, contacts, MODEL_LOCK) };
}

/** Effector `effector`'s position at frame `t` of trajectories [F * 15] (world cm). */
function effector_at(effectors: Float64Array, t: number, effector: number): [number, number, number] {
	const p = TARGET_DIM * t + 3 * effector;
	return [effectors[p], effectors[p + 1], effectors[p + 2]];
}

/** Horizontal distance (cm) each contact's foot travels over its frames, summed; from effector trajectories [F * 15]. */
export function foot_slide(effectors: Float64Array, contacts: readonly Contact[]): number {
	let slide = 0.0;
	for (const c of contacts) {
		for (let t = c.start + 1; t <= c.end; t++) {
			const a = TARGET_DIM * (t - 1) + 3 * c.effector,
				b = TARGET_DIM * t + 3 * c.effector;
			slide += Math.hypot(effectors[b] - effectors[a], effectors[b + 2] - effectors[a + 2]);
		}
	}
	return slide;
}

// --------------------------------------------------------------------------- solving

export interface SequenceResult {
	frames: number; // frames solved
	iterations: number; // of the selected solver, summed
	worstErrorCm: number; // largest pinned effector-to-blended-target distance of the edited frames
	rmsErrorCm: number; // over pinned effectors and edited frames
	ms: number; // solve time, summed over steps
}

/**
 * Solves a plan frame by frame (the steps in this module's header). `step(budgetMs)` solves
 * frames until the budget is spent, so a long clip can be spread over animation frames;
 * `run()` solves the rest at once. `poses` is a copy of the clip with solved frames replaced.
 */
export class SequenceSolve {
	readonly poses: Float64Array;
	readonly plan: SequencePlan;
	readonly result: SequenceResult = { frames: 0, iterations: 0, worstErrorCm: 0, rmsErrorCm: 0, ms: 0 };
	private next = 0;
	private sumSquares = 0.0;
	private pinnedSolved = 0;
	private readonly displacement: Float64Array; // [F * 60] δ_t of solved frames (rotation vectors per joint)
	private readonly theta: Float64Array;
	private readonly solution: Float64Array;
	private readonly input: IKInput;
	private readonly rootRotation = new Float64Array(4);
	private readonly rootPosition = new Float64Array(3);
	private readonly targets = new Float64Array(TARGET_DIM);
	private readonly touchUp: JDLSSolver;

	constructor(
		readonly chain: IKChain,
		readonly motion: ClipMotion,
		plan: SequencePlan,
		readonly solver: IKSolver,
		touchUp?: JDLSSolver,
	) {
		this.plan = plan;
		this.poses = Float64Array.from(motion.poses);
		this.displacement = new Float64Array(motion.frames * chain.dim);
		this.theta = new Float64Array(chain.dim);
		this.solution = new Float64Array(chain.dim);
		this.touchUp = touchUp ?? new JDLSSolver(chain);
		this.input = {
			theta: this.theta,
			rootRotation: this.rootRotation,
			rootPosition: this.rootPosition,
			targets: this.targets,
			mask: plan.mask,
		};
	}

	get done(): boolean {
		return this.next >= this.plan.order.length;
	}

	/** Fraction of the planned frames solved. */
	get progress(): number {
		return this.plan.order.length === 0 ? 1 : this.next / this.plan.order.length;
	}

	get total(): number {
		return this.plan.order.length;
	}

	get solved(): number {
		return this.next;
	}

	/** Solves frames for about `budgetMs` (at least one); returns whether the plan is done. */
	step(budgetMs = Infinity): boolean {
		const t0 = performance.now();
		while (!this.done) {
			this.solveFrame(this.next++);
			if (performance.now() - t0 >= budgetMs) break;
		}
		this.result.ms += performance.now() - t0;
		return this.done;
	}

	run(): SequenceResult {
		this.step();
		return this.result;
	}

	private solveFrame(n: number): void {
		const { chain, motion, plan, poses, displacement, theta, solution, input, rootRotation, rootPosition, targets } =
			this;
		const dim = chain.dim,
			pd = chain.spec.dim,
			t = plan.order[n],
			from = plan.from[n],
			w = plan.weights[t];
		const base = t * pd + ROOT_FEATURES;
		for (let c = 0; c < 4; c++) rootRotation[c] = motion.rootRotations[4 * t + c];
		for (let c = 0; c < 3; c++) rootPosition[c] = motion.rootPositions[3 * t + c];
		// 1. the whole edit at t, warm-started from the previous frame's displacement
		if (n === 0 && plan.keyTheta) theta.set(plan.keyTheta);
		else if (from >= 0) pose_displace(theta, 0, motion.poses, base, displacement, from * dim, 1.0, dim);
		else for (let k = 0; k < dim; k++) theta[k] = motion.poses[base + k];
		for (let c = 0; c < TARGET_DIM; c++) targets[c] = plan.full[TARGET_DIM * t + c];
		const stats = this.solver.solve(input, solution);
		this.result.iterations += stats.iterations;
		// 2. blend the displacement by W_t
		pose_displacement(displacement, t * dim, motion.poses, base, solution, 0, dim);
		pose_displace(theta, 0, motion.poses, base, displacement, t * dim, w, dim);
		// 3. JDLS touch-up onto the blended targets
		for (let c = 0; c < TARGET_DIM; c++) targets[c] = plan.blended[TARGET_DIM * t + c];
		const touch = this.touchUp.solve(input, theta, { toleranceCm: SEQUENCE_TOLERANCE_CM });
		for (let k = 0; k < dim; k++) poses[base + k] = theta[k];
		const pins = pinned_count(plan.mask);
		this.result.frames++;
		this.result.worstErrorCm = Math.max(this.result.worstErrorCm, touch.targetErrorCm);
		this.sumSquares += touch.rmsErrorCm * touch.rmsErrorCm * pins;
		this.pinnedSolved += pins;
		this.result.rmsErrorCm = this.pinnedSolved > 0 ? Math.sqrt(this.sumSquares / this.pinnedSolved) : 0.0;
	}
}
