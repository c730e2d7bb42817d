/**
 * One interactive IK edit: the pose being posed, its fixed root, the effector targets and
 * pins, the chosen solver, the last solve's stats and the undo history. The browser's IK
 * mode (ui/ik/controller.ts) owns one and drives it; it computes, render/ik_view.ts draws it.
 *
 *   const session = new IKSession(dataset);
 *   session.setPriors(priors);                    // when the tables have loaded (or not)
 *   session.start(poseVector, rootRotation, rootPosition);
 *   session.beginDrag(1);                         // Hand_L: pins it, one undo step
 *   session.drag(1, [x, y, z]);                   // every pointer move: solve from the current pose
 *   session.endDrag();
 *   session.undo();
 *
 * On a clip (thesis fig. 5.6; ik/sequence.ts does the work):
 *
 *   session.startClip(poses, root0, frame, frameTime);   // pose frame `frame` of a clip [F * 67]
 *   session.setFrame(30);                                 // follow the playhead (pins stay, targets follow the clip)
 *   const job = session.editClip(15, 15);                 // blend the posed offsets in/out over 15 frames each side
 *   while (!job.step(8)) …;                               // chunked, or job.run()
 *   session.commitClip(job);                              // the edited clip, one undo step
 *   const lock = session.footLock(); lock.job.run(); session.commitClip(lock.job, lock);
 *   session.clipBvh();                                    // the whole clip as BVH
 */
import { decode, local_to_bvh, type PoseSpec, ROOT_FEATURES } from '../skeleton/pose';
import type { Bvh } from '../skeleton/bvh';
import type { DatasetSkeleton } from '../skeleton/skeleton_file';
import { CCDSolver } from './ccd';
import {
	chain_fk,
	chain_state,
	type ChainState,
	EFFECTOR_COUNT,
	effector_positions,
	ik_chain,
	type IKChain,
	TARGET_DIM,
	theta_to_local,
	to_hips_frame,
} from './chain';
import { GPSolver } from './gp';
import { JDLSSolver } from './jdls';
import { MGIKSolver } from './mgik';
import type { GPPrior } from './prior';
import {
	type ClipMotion,
	clip_motion,
	type Contact,
	detect_contacts,
	foot_lock_plan,
	foot_slide,
	model_foot_lock,
	sequence_plan,
	SequenceSolve,
} from './sequence';
import { check_input, type IKSolver, type IKStats } from './solver';

export const SOLVER_NAMES = ['JDLS', 'MGIK-10', 'MGIK-100', 'GP', 'CCD'] as const;
export type SolverName = (typeof SOLVER_NAMES)[number];
const HISTORY_LIMIT = 200;

interface Snapshot {
	theta: Float64Array;
	targets: Float64Array;
	mask: number;
	frame: number;
	motion: ClipMotion | null; // the clip as it was (never mutated: an edit makes a new one)
}

/** What the last clip edit did, for the panel. */
export interface ClipEdit {
	kind: 'sequence' | 'foot-lock' | 'latent'; // latent: the model's decode of the code that meets the pins (latent.ts)
	solver: string; // the solver that re-solved it
	frames: number; // frames re-solved
	first: number; // first and last frame changed (−1 when none)
	last: number;
	worstErrorCm: number; // largest effector-to-target distance over the re-solved frames
	ms: number;
	contacts?: Contact[]; // foot lock: the contacts locked
	slideBeforeCm?: number; // foot lock: horizontal foot travel during the contacts, before and after
	slideAfterCm?: number;
	contactsOfSource?: boolean; // foot lock: the contacts were another motion's (footLock's contactsOf: the decode the solves through the model began from)
	codeText?: string; // latent: the solved code as the explorer's code text (model/code_text.ts): pasted there, it decodes this motion
	steps?: number; // latent: the solver's tries
}

/** A foot lock ready to solve: the job, and what it found. */
export interface FootLock {
	job: SequenceSolve;
	contacts: Contact[];
	slideBeforeCm: number;
	contactsOfSource: boolean; // footLock's contactsOf was given
}

/** A clip's own foot lock: its ground contacts, held at their contact-start positions. */
function own_foot_lock(motion: ClipMotion, frameTime: number) {
	const contacts = detect_contacts(motion.effectors, motion.frames, frameTime);
	return { contacts, plan: foot_lock_plan(motion, contacts) };
}

export interface SolverChoice {
	name: SolverName;
	available: boolean;
	reason: string; // why not, when unavailable
}

export class IKSession {
	readonly chain: IKChain;
	readonly dataset: DatasetSkeleton;
	readonly theta: Float64Array; // [60] the pose being edited
	readonly rootRotation = new Float64Array([1, 0, 0, 0]);
	readonly rootPosition = new Float64Array(3);
	readonly rootFeatures = new Float64Array(ROOT_FEATURES); // pose[0:7] of the start pose, kept for export
	readonly targets = new Float64Array(TARGET_DIM); // world, cm
	readonly effectors = new Float64Array(TARGET_DIM); // where the effectors are now
	mask = 0;
	solver: SolverName = 'JDLS';
	stats: IKStats | null = null;
	logDensity: number | null = null; // log N(θ | μ*, Σ*) under the overlay prior
	solves = 0;
	error: string | null = null;
	/** The clip being edited (null for a single pose), its frame time and the frame posed. */
	motion: ClipMotion | null = null;
	frameTime = 1 / 30;
	frame = 0;
	clipVersion = 0; // counts changes of `motion` (edits, and their undo/redo)
	lastEdit: ClipEdit | null = null;
	/** μ* for the current targets and pins (the overlay), from the largest prior loaded. */
	readonly priorMean: Float64Array;
	private readonly solvers = new Map<SolverName, IKSolver>();
	private priors = new Map<number, GPPrior>();
	private priorReason = 'the IK prior tables are still loading';
	private readonly state: ChainState;
	private readonly hipsTargets = new Float64Array(TARGET_DIM);
	private readonly q = new Float64Array(4);
	private readonly weights = new Float64Array(1000);
	private readonly covariance: Float64Array;
	private readonly undoStack: Snapshot[] = [];
	private readonly redoStack: Snapshot[] = [];
	private readonly listeners = new Set<() => void>();

	/** `body`: the pose spec of the clip's own bone lengths (Clip.encoded.spec), when they differ from the dataset's. */
	constructor(dataset: DatasetSkeleton, body: PoseSpec = dataset.spec) {
		this.dataset = dataset;
		this.chain = ik_chain(body, dataset.effectors, dataset.spec.skeleton.offsets);
		this.theta = new Float64Array(this.chain.dim);
		this.priorMean = new Float64Array(this.chain.dim);
		this.covariance = new Float64Array(this.chain.dim * this.chain.dim);
		this.state = chain_state(this.chain);
		this.solvers.set('JDLS', new JDLSSolver(this.chain));
		this.solvers.set('CCD', new CCDSolver(this.chain));
	}

	/** Priors by cluster count (empty, with a reason, when the tables are missing or broken). */
	setPriors(priors: Map<number, GPPrior>, reason = ''): void {
		this.priors = priors;
		this.priorReason = priors.size === 0 ? reason || 'no IK prior tables in the manifest' : '';
		for (const [m, prior] of priors) {
			this.solvers.set(`MGIK-${m}` as SolverName, new MGIKSolver(this.chain, prior));
		}
		const largest = this.overlayPrior();
		if (largest) this.solvers.set('GP', new GPSolver(this.chain, largest));
		if (!this.choices().find((c) => c.name === this.solver)?.available) this.solver = 'JDLS';
		this.refreshPrior();
		this.notify();
	}

	choices(): SolverChoice[] {
		return SOLVER_NAMES.map((name) => {
			const available = this.solvers.has(name);
			let reason = '';
			if (!available) {
				const m = /(\d+)$/.exec(name)?.[1];
				reason = this.priorReason || `no prior with ${m} clusters in the manifest`;
			}
			return { name, available, reason };
		});
	}

	/** Begins an edit at a pose vector [67] with the Hips' world rotation (w,x,y,z) and position. */
	start(pose: ArrayLike<number>, rootRotation: ArrayLike<number>, rootPosition: ArrayLike<number>): void {
		this.motion = null;
		this.frame = 0;
		this.lastEdit = null;
		this.begin(pose, rootRotation, rootPosition);
	}

	/** Begins an edit of a clip's pose vectors [F * 67] (first frame's root at root0 = x, z, heading) at `frame`. */
	startClip(poses: Float64Array, root0: ArrayLike<number>, frame: number, frameTime: number): void {
		this.motion = clip_motion(this.chain, Float64Array.from(poses), root0);
		this.frameTime = frameTime;
		this.frame = Math.max(0, Math.min(this.motion.frames - 1, Math.round(frame)));
		this.lastEdit = null;
		this.clipVersion++;
		const m = this.motion,
			f = this.frame,
			dim = this.chain.spec.dim;
		this.begin(
			m.poses.subarray(f * dim, (f + 1) * dim),
			m.rootRotations.subarray(4 * f, 4 * f + 4),
			m.rootPositions.subarray(3 * f, 3 * f + 3),
		);
	}

	get frames(): number {
		return this.motion?.frames ?? 1;
	}

	/**
	 * The playhead moved: pose frame `frame` of the clip. Pins stay, their targets move to
	 * where the clip has those effectors. A pose changed and not applied to the clip is one
	 * undo step away (undo goes back to it, and to its frame).
	 */
	setFrame(frame: number): void {
		const m = this.motion;
		if (!m) return;
		const f = Math.max(0, Math.min(m.frames - 1, Math.round(frame)));
		if (f === this.frame) return;
		if (this.posedOffClip()) this.remember();
		this.frame = f;
		this.showFrame();
	}

	/**
	 * Sequence edit (thesis fig. 5.6): the pinned effectors' offsets at this frame (targets −
	 * where the clip has them) blended in over `before` frames and out over `after`, every
	 * frame of the window re-solved with the selected solver (ik/sequence.ts). Run the job,
	 * then commitClip it. Given `on`, another motion (the per-frame edit latent-space IK shows
	 * beside its own, ui/ik/controller.ts), the key frame starts from that motion's own pose
	 * rather than the one posed, and the job's poses are only read, never committed.
	 */
	editClip(before: number, after: number, on?: ClipMotion): SequenceSolve {
		const motion = on ?? this.motion;
		if (!motion) throw new Error('IK: there is no clip to edit (load a BVH or decode a motion)');
		if (this.mask === 0) throw new Error('IK: pin or drag an effector first: the edit moves the pinned effectors');
		const plan = sequence_plan(motion, {
			key: this.frame,
			before,
			after,
			mask: this.mask,
			targets: this.targets,
			keyTheta: on === undefined ? this.theta : undefined,
		});
		return new SequenceSolve(this.chain, motion, plan, this.solvers.get(this.solver)!);
	}

	/**
	 * Foot lock: ground contacts of the clip's feet, held at their contact-start positions
	 * (ik/sequence.ts). With `contactsOf`, the motion a solve through the model began from:
	 * its contacts instead, held on the clip (model_foot_lock).
	 */
	footLock(contactsOf?: ClipMotion): FootLock {
		if (!this.motion) throw new Error('IK: there is no clip to lock the feet of');
		const m = this.motion;
		const { contacts, plan } = contactsOf
			? model_foot_lock(m, contactsOf, this.frameTime)
			: own_foot_lock(m, this.frameTime);
		const job = new SequenceSolve(this.chain, m, plan, this.solvers.get(this.solver)!);
		return {
			job,
			contacts,
			slideBeforeCm: foot_slide(m.effectors, contacts),
			contactsOfSource: contactsOf !== undefined,
		};
	}

	/** A finished clip job's poses become the clip (one undo step); `lock` when it was a foot lock. */
	commitClip(job: SequenceSolve, lock?: FootLock): void {
		if (!this.motion || job.motion !== this.motion)
			throw new Error('IK: the clip changed while the edit was solving; apply it again');
		if (!job.done) job.run();
		this.replaceClip(job.poses, job.motion.root0);
		const { order } = job.plan;
		let first = -1,
			last = -1;
		for (let n = 0; n < order.length; n++) {
			if (first < 0 || order[n] < first) first = order[n];
			if (order[n] > last) last = order[n];
		}
		const r = job.result;
		this.lastEdit = {
			kind: lock ? 'foot-lock' : 'sequence',
			solver: this.solver,
			frames: r.frames,
			first,
			last,
			worstErrorCm: r.worstErrorCm,
			ms: r.ms,
		};
		if (lock) {
			this.lastEdit.contacts = lock.contacts;
			this.lastEdit.slideBeforeCm = lock.slideBeforeCm;
			this.lastEdit.slideAfterCm = foot_slide(this.motion.effectors, lock.contacts);
			this.lastEdit.contactsOfSource = lock.contactsOfSource;
		}
		this.showFrame();
	}

	/**
	 * Pose vectors [F * 67] solved elsewhere become the clip, one undo step: latent-space IK's
	 * decode of the code that meets the pins (ui/ik/controller.ts). `motion` is the clip they
	 * were solved on, refused when the clip has changed since.
	 */
	commitPoses(poses: Float64Array, motion: ClipMotion, edit: ClipEdit): void {
		if (!this.motion || motion !== this.motion)
			throw new Error('IK: the clip changed while the edit was solving; apply it again');
		if (poses.length !== motion.poses.length)
			throw new Error(
				`IK: the solved motion has ${poses.length / this.chain.spec.dim} frames, the clip ${motion.frames}`,
			);
		this.replaceClip(poses, motion.root0);
		this.lastEdit = edit;
		this.showFrame();
	}

	/**
	 * A live drag's target moved: the target alone, nothing solved here (latent-space IK
	 * solves through the model instead, ui/ik/controller.ts, and shows it by previewPoses).
	 */
	moveTarget(effector: number, position: ArrayLike<number>): void {
		for (let c = 0; c < 3; c++) this.targets[3 * effector + c] = position[c];
		this.mask |= 1 << effector;
		this.notify();
	}

	/**
	 * Pose vectors [F * 67] decoded mid-drag become the clip shown, with no undo step of their
	 * own (the drag's beginDrag made one) and the targets left where the drag holds them.
	 */
	previewPoses(poses: Float64Array): void {
		const m = this.motion;
		if (!m) throw new Error('IK: there is no clip to show the decode on');
		if (poses.length !== m.poses.length)
			throw new Error(`IK: the decoded motion has ${poses.length / this.chain.spec.dim} frames, the clip ${m.frames}`);
		this.motion = clip_motion(this.chain, poses, m.root0);
		this.clipVersion++;
		this.loadPose();
		this.stats = null;
		this.refreshPrior();
		this.notify();
	}

	/** The live drag's last preview is the edit (its undo step is the drag's): `edit` for the panel, the targets onto what it reaches. */
	finishPreview(edit: ClipEdit): void {
		this.lastEdit = edit;
		this.showFrame();
	}

	/** Edited poses become the clip, the one before it kept for undo. */
	private replaceClip(poses: Float64Array, root0: ArrayLike<number>): void {
		this.remember();
		this.motion = clip_motion(this.chain, poses, root0);
		this.clipVersion++;
	}

	/** The posed frame loaded afresh from the clip, no solve on it yet, and everyone told. */
	private showFrame(): void {
		this.loadFrame();
		this.stats = null;
		this.error = null;
		this.refreshPrior();
		this.notify();
	}

	/** The clip's pose vectors [F * 67] (edits applied; not a pose posed and not applied), or null. */
	clipPoses(): Float64Array | null {
		return this.motion?.poses ?? null;
	}

	/** The whole clip (edits applied) as BVH of the dataset skeleton; a one-frame BVH of the pose without a clip. */
	clipBvh(): Bvh {
		if (!this.motion) return this.toBvh();
		const [rotations, translations] = decode(this.chain.spec, this.motion.poses, this.motion.root0);
		return local_to_bvh(this.chain.spec.skeleton, rotations, translations, this.frameTime);
	}

	private begin(pose: ArrayLike<number>, rootRotation: ArrayLike<number>, rootPosition: ArrayLike<number>): void {
		for (let k = 0; k < ROOT_FEATURES; k++) this.rootFeatures[k] = pose[k];
		for (let k = 0; k < this.chain.dim; k++) this.theta[k] = pose[ROOT_FEATURES + k];
		this.rootRotation.set(Array.from(rootRotation).slice(0, 4));
		this.rootPosition.set(Array.from(rootPosition).slice(0, 3));
		this.measure();
		this.targets.set(this.effectors);
		this.mask = 0;
		this.stats = null;
		this.error = null;
		this.undoStack.length = this.redoStack.length = 0;
		this.refreshPrior();
		this.notify();
	}

	setSolver(name: SolverName): void {
		if (!this.solvers.has(name) || name === this.solver) return;
		this.solver = name;
		this.notify();
	}

	/** Pins or unpins an effector (one undo step); a pinned effector is held at its target. */
	setPinned(effector: number, pinned: boolean): void {
		if (((this.mask >> effector) & 1) === Number(pinned)) return;
		this.remember();
		if (pinned) {
			this.targets.set(this.effectors.subarray(3 * effector, 3 * effector + 3), 3 * effector);
			this.mask |= 1 << effector;
		} else {
			this.mask &= ~(1 << effector);
		}
		this.refreshPrior();
		this.notify();
	}

	pinned(effector: number): boolean {
		return ((this.mask >> effector) & 1) === 1;
	}

	/** A drag of `effector`'s target starts: one undo step for the whole drag, and the effector is pinned. */
	beginDrag(effector: number): void {
		this.remember();
		if (!this.pinned(effector)) {
			this.targets.set(this.effectors.subarray(3 * effector, 3 * effector + 3), 3 * effector);
			this.mask |= 1 << effector;
		}
	}

	/** The target moved: solve from the current pose (warm start), as every pointer move does. */
	drag(effector: number, position: ArrayLike<number>): IKStats | null {
		for (let c = 0; c < 3; c++) this.targets[3 * effector + c] = position[c];
		this.mask |= 1 << effector;
		return this.solve();
	}

	endDrag(): void {
		this.notify();
	}

	/** Re-solves the current pins and targets with the chosen solver. */
	solve(): IKStats | null {
		const solver = this.solvers.get(this.solver)!;
		const input = {
			theta: this.theta,
			rootRotation: this.rootRotation,
			rootPosition: this.rootPosition,
			targets: this.targets,
			mask: this.mask,
		};
		try {
			check_input(this.chain, input);
			this.stats = solver.solve(input, this.theta);
			this.error = null;
		} catch (error) {
			this.error = (error as Error).message;
			this.notify();
			return null;
		}
		this.solves++;
		this.measure();
		this.refreshPrior();
		this.notify();
		return this.stats;
	}

	undo(): boolean {
		const snapshot = this.undoStack.pop();
		if (!snapshot) return false;
		this.redoStack.push(this.snapshot());
		this.restore(snapshot);
		return true;
	}

	redo(): boolean {
		const snapshot = this.redoStack.pop();
		if (!snapshot) return false;
		this.undoStack.push(this.snapshot());
		this.restore(snapshot);
		return true;
	}

	get canUndo(): boolean {
		return this.undoStack.length > 0;
	}

	get canRedo(): boolean {
		return this.redoStack.length > 0;
	}

	/** Local rotations [J * 4] and translations [J * 3] of the edited pose, or of μ*. */
	local(which: 'pose' | 'prior', rotations: Float64Array, translations: Float64Array): void {
		theta_to_local(
			this.chain,
			which === 'pose' ? this.theta : this.priorMean,
			this.rootRotation,
			this.rootPosition,
			rotations,
			translations,
		);
	}

	/** The edited pose as a one-frame BVH of the dataset skeleton. */
	toBvh(): Bvh {
		const joints = this.chain.joints;
		const rotations = new Float64Array(4 * joints),
			translations = new Float64Array(3 * joints);
		this.local('pose', rotations, translations);
		return local_to_bvh(this.chain.spec.skeleton, rotations, translations, 1 / this.dataset.fps);
	}

	/** The edited pose vector [67] (root features of the start pose, θ edited). */
	poseVector(): Float64Array {
		const out = new Float64Array(ROOT_FEATURES + this.chain.dim);
		out.set(this.rootFeatures);
		out.set(this.theta, ROOT_FEATURES);
		return out;
	}

	hasPrior(): boolean {
		return this.overlayPrior() !== null;
	}

	subscribe(listener: () => void): () => void {
		this.listeners.add(listener);
		return () => this.listeners.delete(listener);
	}

	private overlayPrior(): GPPrior | null {
		let best: GPPrior | null = null;
		for (const prior of this.priors.values()) if (!best || prior.clusters > best.clusters) best = prior;
		return best;
	}

	/** μ* and the prior log-density of the pose for the current targets and pins. */
	private refreshPrior(): void {
		const prior = this.overlayPrior();
		if (!prior) {
			this.logDensity = null;
			return;
		}
		to_hips_frame(this.rootRotation, this.rootPosition, this.targets, this.hipsTargets, this.q, this.chain.priorScale);
		const weights = this.weights.subarray(0, prior.clusters);
		prior.predict(this.hipsTargets, this.mask, this.priorMean, weights);
		prior.covariance(weights, this.covariance);
		this.logDensity = prior.log_density(this.theta, this.priorMean, this.covariance);
	}

	private measure(): void {
		chain_fk(this.chain, this.state, this.rootRotation, this.rootPosition, this.theta);
		effector_positions(this.chain, this.state, this.effectors);
	}

	private snapshot(): Snapshot {
		return {
			theta: Float64Array.from(this.theta),
			targets: Float64Array.from(this.targets),
			mask: this.mask,
			frame: this.frame,
			motion: this.motion,
		};
	}

	/** θ and the root of the clip's current frame. */
	private loadPose(): void {
		const m = this.motion!,
			f = this.frame,
			dim = this.chain.spec.dim;
		for (let k = 0; k < ROOT_FEATURES; k++) this.rootFeatures[k] = m.poses[f * dim + k];
		for (let k = 0; k < this.chain.dim; k++) this.theta[k] = m.poses[f * dim + ROOT_FEATURES + k];
		for (let c = 0; c < 4; c++) this.rootRotation[c] = m.rootRotations[4 * f + c];
		for (let c = 0; c < 3; c++) this.rootPosition[c] = m.rootPositions[3 * f + c];
		this.measure();
	}

	/** θ, the root and the pinned targets of the clip's current frame. */
	private loadFrame(): void {
		this.loadPose();
		for (let i = 0; i < EFFECTOR_COUNT; i++) {
			if (this.pinned(i)) this.targets.set(this.effectors.subarray(3 * i, 3 * i + 3), 3 * i);
		}
	}

	/** The pose differs from the clip's at this frame (posed, not applied). */
	private posedOffClip(): boolean {
		const m = this.motion;
		if (!m) return false;
		const base = this.frame * this.chain.spec.dim + ROOT_FEATURES;
		for (let k = 0; k < this.chain.dim; k++) if (this.theta[k] !== m.poses[base + k]) return true;
		return false;
	}

	private remember(): void {
		this.undoStack.push(this.snapshot());
		if (this.undoStack.length > HISTORY_LIMIT) this.undoStack.shift();
		this.redoStack.length = 0;
	}

	private restore(snapshot: Snapshot): void {
		if (snapshot.motion !== this.motion) {
			this.motion = snapshot.motion;
			this.clipVersion++;
			this.lastEdit = null;
		}
		if (this.motion && snapshot.frame !== this.frame) {
			this.frame = snapshot.frame;
			const dim = this.chain.spec.dim,
				f = this.frame;
			for (let k = 0; k < ROOT_FEATURES; k++) this.rootFeatures[k] = this.motion.poses[f * dim + k];
			for (let c = 0; c < 4; c++) this.rootRotation[c] = this.motion.rootRotations[4 * f + c];
			for (let c = 0; c < 3; c++) this.rootPosition[c] = this.motion.rootPositions[3 * f + c];
		}
		this.theta.set(snapshot.theta);
		this.targets.set(snapshot.targets);
		this.mask = snapshot.mask;
		this.measure();
		this.refreshPrior();
		this.notify();
	}

	private notify(): void {
		for (const listener of this.listeners) listener();
	}
}
