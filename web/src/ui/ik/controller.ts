/**
 * The IK mode's engine: it owns the IKSession (ik/session.ts) and the prior tables, runs what
 * the user asks (`state.ik.request`, once each), follows the playhead on a clip, solves clip
 * edits in ~12 ms slices (each its own task), and reports only through actions: the session as
 * the panel shows it (`ikSession`), the priors (`ikPriors`), a clip edit's progress (`ikJob`)
 * and its outcome (`ikShow`: the edited clip replaces the shown one, the playhead on the key
 * frame; `ikNotice` when nothing was edited).
 *
 *   const controller = new IKController(store, manifestPromise);   // the manifest main.ts loads
 *   store.dispatch('toggleIK');                                    // a session on the shown frame
 *   controller.session;                                            // read by the gizmos (render/ik_view.ts)
 *   controller.dispose();
 *
 * Entering the mode starts from the current frame of the shown clip (a loaded BVH of the
 * dataset skeleton, a decoded motion, or the mean pose when nothing is loaded); the prior
 * tables load once per page, the first time the mode is entered, and MGIK and GP stay
 * disabled with the reason while they are missing or broken.
 */
import {
	type BatchDecode,
	type CodePrior,
	code_prior,
	LatentIKSolver,
	type LatentPin,
	type Prepared,
} from '../../ik/latent';
import { write_bvh } from '../../skeleton/bvh';
import { GPPrior, load_ik_prior } from '../../ik/prior';
import { CONTACT_DEFAULTS, type ClipMotion, type SequenceSolve } from '../../ik/sequence';
import { type FootLock, IKSession } from '../../ik/session';
import type { Manifest } from '../../model/manifest';
import { type Clip, clip_from_poses } from '../../skeleton/clip';
import { download_text } from '../dom';
import { Lifecycle } from '../lifecycle';
import { Settle } from '../settle';
import { LatestOnly } from '../../model/onnx_client';
import { explorer_main_clip, explorer_model, own_skeleton_of } from '../explorer/explorer_state';
import { file_safe } from '../explorer/export';
import { condition } from '../explorer/scene';
import { format_code } from '../../model/code_text';
import { KINDS } from '../../model/model_kinds';
import { repeat } from '../../model/latent';
import { model_label, type ModelInfo } from '../../model/onnx_models';
import { type OwnSkeleton, own_skeleton_bvh } from '../../retarget/own_motion';
import { type AppState, current_frame, shown_clip } from '../state';
import type { Store } from '../store';
import type { IKRequest, IKSessionView } from './ik_state';

// A clip edit solves in slices of this long, each its own task, so input and frames are handled
// between them. Slices are posted as tasks (next_task), not animation frames: an 8 ms slice
// per animation frame left half of every 16.7 ms frame idle and made a 1,800-frame foot lock
// take several times its solve time (bench:interactive's "other").
const SLICE_MS = 12;

/** Runs `next` as a new task after the pending ones (a MessageChannel message; setTimeout(0) is clamped to 4 ms when nested). */
const next_task = (() => {
	let channel: MessageChannel | null = null; // one for the page, made on first use
	const waiting: (() => void)[] = [];
	return (next: () => void): void => {
		if (channel === null) {
			channel = new MessageChannel();
			channel.port1.onmessage = () => waiting.shift()?.();
		}
		waiting.push(next);
		channel.port2.postMessage(null);
	};
})();
const EDIT_SUFFIX = ' (IK edit)';
// Latent-space IK solves for this long (wall clock) but at least LATENT_MIN_TRIES tries, so a
// slow or busy machine waits longer for the same motion rather than getting a worse one; it
// stops early within a tenth of a millimetre (or stuck: STUCK_TRIES refused in a row)
const LATENT_BUDGET_MS = 3000;
const LATENT_MIN_TRIES = 60;
const LATENT_TOLERANCE_CM = 0.01;
// A live drag through the model tries steps for this long between two motions shown (each try
// decodes the whole motion, so the kept one is shown as it is); after release it goes on, shown
// alike, for up to LATENT_BUDGET_MS
const LIVE_SLICE_MS = 30;
// The posed frame stays put this long before the next live drag's linearisation is prepared
const PREPARE_SETTLE_MS = 150;
// Refused in a row this often (λ₁ grown 2⁵⁵-fold by Nielsen's rule, or to maxDamping), the target is out of reach from here
const STUCK_TRIES = 10;

/** A latent solve can stop: its dragged pins met, or stuck. */
const settled = (worstCm: number, refused: number): boolean => worstCm <= LATENT_TOLERANCE_CM || refused >= STUCK_TRIES;
/** It has had its time: LATENT_BUDGET_MS and LATENT_MIN_TRIES, both. */
const spent = (ms: number, tries: number): boolean => ms >= LATENT_BUDGET_MS && tries >= LATENT_MIN_TRIES;

/** The explorer's decoder of a model as latent-space IK decodes it (ui/explorer/controller.ts batch_decode). */
export type LatentDecoders = (model: ModelInfo) => BatchDecode;

interface Priors {
	priors: Map<number, GPPrior>; // by cluster count
	reason: string; // why there are none ('' when there are)
}

/** The manifest's ik_priors, each checked against its sha256; never rejects (a failure is the reason). */
async function load_priors(manifest: Promise<Manifest>): Promise<Priors> {
	try {
		const read = await manifest;
		if (read.ikPriors.length === 0) {
			return {
				priors: new Map(),
				reason: 'no IK prior tables in the manifest (run `python -m training ikprior --data <cache>`)',
			};
		}
		const priors = new Map<number, GPPrior>();
		for (const entry of read.ikPriors) {
			const tables = await load_ik_prior(entry, read.url);
			priors.set(tables.clusters, new GPPrior(tables));
		}
		return { priors, reason: '' };
	} catch (error) {
		return { priors: new Map(), reason: `the IK prior tables failed to load: ${(error as Error).message}` };
	}
}

/**
 * Why the shown clip cannot be solved through a model, '' when it can: it must be the
 * explorer's plain decode of its current code (Explore mode, no dropped clip's residual edit),
 * with the model, its atlas and the code loaded.
 */
export function latent_unavailable(state: AppState, source: Clip | null, decoders: LatentDecoders | null): string {
	const e = state.explorer;
	if (decoders === null) return 'the explorer is not running';
	if (source === null || source !== explorer_main_clip(e) || e.mode !== 'explore')
		return 'only a motion the explorer decodes in Explore mode can be solved through its model';
	if (e.anchor !== null && e.residual)
		return 'the explorer shows your clip plus the change: turn the residual edit off to solve the plain decode';
	if (explorer_model(e) === null || e.atlas === null || e.code === null) return 'the model is still loading';
	return '';
}

/** One latent-space IK solve: the token that says whether it is still the one running. */
interface LatentRun {
	started: number;
}

/** The linearisation the next live drag begins from: of the code of the motion `poses` at `frame`. */
interface Preparation {
	poses: Float64Array;
	frame: number;
	ready: Promise<Prepared | null>; // null: it failed (the drag then linearises itself)
}

/** What one decode shown mid-drag cost: the slice's tries before it, and the decode and the showing of it (ms). */
export interface LiveTiming {
	tries: number;
	solveMs: number; // the tries, each awaiting its decode of the whole motion
	decodeMs: number; // the whole motion from the best code, through the worker, when no kept try had decoded it
	showMs: number; // the session, the store and the panel taking it
}

/** A drag solving through the model as it moves: what the pointer did since the solver last looked. */
interface LiveDrag {
	moved: boolean; // the target moved since the last retarget
	released: boolean;
	wake: (() => void) | null; // resolves the solver's wait for the next move or the release
}

/** What latent-space IK holds fixed for the source clip: its model, the code prior and the style input. */
interface LatentBase {
	model: ModelInfo;
	decode: BatchDecode;
	prior: CodePrior;
	cond: Float32Array | null; // [k] DASAE's style code, [S] a conditional model's one-hot, null: none
	styleName: string | null; // a conditional model's style, as the code text names it
}

/** The session as the panel shows it. */
function session_view(
	s: IKSession,
	source: Clip | null,
	own: OwnSkeleton | null,
	latent: string,
	kept: readonly LatentPin[],
): IKSessionView {
	return {
		source: source?.name ?? null,
		ownSkeleton: own !== null,
		mask: s.mask,
		solver: s.solver,
		choices: s.choices(),
		stats: s.stats,
		logDensity: s.logDensity,
		error: s.error,
		solves: s.solves,
		frame: s.frame,
		frames: s.frames,
		canUndo: s.canUndo,
		canRedo: s.canRedo,
		lastEdit: s.lastEdit,
		latent,
		kept: kept.filter((p) => p.frame !== s.frame).map(({ frame, effector }) => ({ frame, effector })),
	};
}

export class IKController {
	private current: IKSession | null = null;
	private unsubscribeSession: (() => void) | null = null;
	private priors: Promise<void> | null = null;
	private loaded: Priors | null = null;
	private source: Clip | null = null; // the clip the mode started on (null: the mean pose)
	private sourceMotion: ClipMotion | null = null; // the session's motion of it, before any edit
	private own: OwnSkeleton | null = null; // the user's rig the source came from (a retargeted BVH), for Export on own skeleton
	private readonly editedRigs = new WeakMap<Clip, OwnSkeleton>(); // the rig of each edited clip this mode showed
	private shownVersion = -1; // the session's clipVersion last put in the store
	private job: SequenceSolve | LatentRun | null = null; // the clip edit solving, if any
	private live: LiveDrag | null = null; // the drag solving through the model, if any
	private preparation: Preparation | null = null;
	private readonly prepareSettle = new Settle(PREPARE_SETTLE_MS);
	private readonly prepareLane = new LatestOnly<void>();
	/** Told each time a live drag's decode is shown (the latency benchmark's hook sets it; null otherwise). */
	onLivePreview: ((timing: LiveTiming) => void) | null = null;
	/** Live drags' decodes shown so far (the browser tests read it). */
	livePreviews = 0;
	private latent: LatentBase | null = null; // the source's model, when it is the explorer's decode
	private latentReason = ''; // why the source cannot be solved through the explorer's model ('' when it can)
	private readonly codes = new WeakMap<Float64Array, Float32Array>(); // the code each motion's poses (ClipMotion.poses) decode
	private readonly constraints = new WeakMap<Float64Array, LatentPin[]>(); // the pins each of those motions was solved to meet
	private readonly comparisons = new WeakMap<Float64Array, () => Clip>(); // and the per-frame edit of the same pins, solved when first shown
	private readonly life = new Lifecycle();

	constructor(
		private readonly store: Store,
		private readonly manifest: Promise<Manifest>,
		private readonly schedule: (next: () => void) => void = next_task,
		private readonly decoders: LatentDecoders | null = null,
	) {
		this.life.subscribe(store, (state, previous) => this.onChange(state, previous));
		this.life.defer(() => this.stop());
		this.life.own(this.prepareSettle);
	}

	/** The per-frame edit of the same pins beside the session's motion, when it was solved through the model. */
	get comparison(): Clip | null {
		const poses = this.current?.motion?.poses,
			solve = poses && this.comparisons.get(poses);
		return solve ? solve() : null;
	}

	/** A drag is solving through the model (live), its refinement after release included. */
	get liveSolving(): boolean {
		return this.live !== null;
	}

	/** The session being edited, null outside the mode. */
	get session(): IKSession | null {
		return this.current;
	}

	dispose(): void {
		this.life.dispose();
	}

	private onChange(state: AppState, previous: AppState): void {
		if (state.ik.active && !previous.ik.active) this.start(state);
		else if (!state.ik.active && previous.ik.active) this.stop();
		const s = this.current;
		if (s === null) return;
		if (state.ik.live && !previous.ik.live) this.prepareLive(s);
		const request = state.ik.request;
		if (request !== null && request !== previous.ik.request) this.run(s, request, state);
		// The playhead moved: pose that frame (not while a clip edit solves: it comes back to its key frame).
		if (
			this.job === null &&
			s.frames > 1 &&
			(state.time !== previous.time || shown_clip(state) !== shown_clip(previous))
		) {
			s.setFrame(current_frame(state));
		}
	}

	private start(state: AppState): void {
		const clip = shown_clip(state),
			dataset = state.dataset;
		if (dataset === null || !clip?.encoded) return; // toggleIK checks this; a session needs both
		const s = new IKSession(dataset, clip.encoded.spec); // solved with the clip's own bone lengths
		// a loaded BVH or a decoded motion: the whole clip, posed at the playhead (the reference pose: one frame)
		s.startClip(clip.encoded.poses, clip.encoded.root0, current_frame(state), clip.frameTime);
		this.current = s;
		this.source = clip === state.reference ? null : clip;
		this.own = this.rigOf(clip, state);
		this.sourceMotion = s.motion;
		this.startLatent(state, s);
		this.shownVersion = s.clipVersion;
		this.unsubscribeSession = s.subscribe(() => this.onSession(s));
		if (this.loaded !== null) s.setPriors(this.loaded.priors, this.loaded.reason);
		else this.loadPriors();
		this.onSession(s);
	}

	private stop(): void {
		this.job = null; // a clip edit still solving is dropped: its next slice sees it gone
		this.nudge({ released: true }); // a live drag waiting for the pointer: woken, it sees itself abandoned
		this.live = null;
		this.unsubscribeSession?.();
		this.unsubscribeSession = null;
		this.current = this.source = this.sourceMotion = this.own = this.latent = this.preparation = null;
	}

	/**
	 * The user's rig `clip` came from: the explorer's motion from its source BVH's, a clip this
	 * mode edited from its source's, the loaded BVH from the way it was retargeted.
	 */
	private rigOf(clip: Clip, state: AppState): OwnSkeleton | null {
		if (clip === explorer_main_clip(state.explorer)) return own_skeleton_of(state.explorer);
		const edited = this.editedRigs.get(clip);
		if (edited !== undefined) return edited;
		return clip === state.clip && state.retarget?.source === clip.name ? state.retarget : null;
	}

	/** Once per page: the tables go to whichever session is open when they arrive (and to every later one). */
	private loadPriors(): void {
		this.priors ??= load_priors(this.manifest).then((loaded) => {
			this.loaded = loaded;
			this.current?.setPriors(loaded.priors, loaded.reason);
			this.store.dispatch('ikPriors', { reason: loaded.reason });
		});
	}

	/** The session changed: the app shows its clip and key frame, the panel its state. */
	private onSession(s: IKSession): void {
		if (s !== this.current) return;
		if (this.source !== null) {
			let clip: Clip | null = null;
			if (s.clipVersion !== this.shownVersion) {
				this.shownVersion = s.clipVersion;
				// undone back to the start: the very clip that was shown
				clip = s.motion === this.sourceMotion ? this.source : this.editedClip(s, this.source);
			}
			this.store.dispatch('ikShow', { clip, frame: s.frame });
		}
		const view = session_view(s, this.source, this.own, this.latentUnavailable(s), this.keptOf(s));
		this.store.dispatch('ikSession', { session: view });
		this.prepareLive(s);
	}

	/**
	 * With live drags on, the linearisation a drag at the posed frame begins from (every
	 * effector there and at the frames of the pins the motion keeps), made while nothing is
	 * dragged (one batched decode of 2Z + 1 codes in the worker), so a drag's first move costs
	 * one try instead (ik/latent.ts prepare).
	 */
	private prepareLive(s: IKSession): void {
		if (!this.store.getState().ik.live || this.current !== s || this.live !== null) return; // a drag solving: it prepares the next when done
		if (this.preparation?.poses === s.motion?.poses && this.preparation?.frame === s.frame) return; // made already
		// once the frame has stayed put (scrubbing would queue a batched decode per frame), one at a time
		this.prepareSettle.schedule(() => {
			void this.prepareLane.submit(() => this.prepareNow(s));
		});
	}

	private async prepareNow(s: IKSession): Promise<void> {
		const base = this.latent,
			poses = s.motion?.poses;
		if (this.current !== s || !this.store.getState().ik.live || this.live !== null || this.job !== null) return;
		if (base === null || poses === undefined || this.latentUnavailable(s) !== '') return;
		if (this.preparation?.poses === poses && this.preparation.frame === s.frame) return;
		const solver = new LatentIKSolver(s.dataset, base.decode, base.prior);
		const frames = [...new Set([s.frame, ...this.keptOf(s).map((p) => p.frame)])]; // the drag's and the kept pins'
		const ready = solver.prepare(this.codes.get(poses)!, base.cond, frames, s.frames).catch(() => null);
		this.preparation = { poses, frame: s.frame, ready };
		await ready;
	}

	/** The session's clip as a Clip for the store: the source's name, frame time and start. */
	private editedClip(s: IKSession, source: Clip): Clip {
		const dataset = this.store.getState().dataset!,
			motion = s.motion!;
		const name = `${source.name.replace(EDIT_SUFFIX, '')}${EDIT_SUFFIX}`;
		const clip = {
			...clip_from_poses(dataset, motion.poses, motion.root0, name, source.encoded!.spec),
			frameTime: source.frameTime,
		};
		if (this.own !== null) this.editedRigs.set(clip, this.own);
		return clip;
	}

	private run(s: IKSession, request: IKRequest, state: AppState): void {
		// a live drag is solving: only its own moves reach the session (ik_actions.ts asks nothing else meanwhile)
		if (this.live !== null && request.kind !== 'drag' && request.kind !== 'dragEnd') return;
		switch (request.kind) {
			case 'pin':
				s.setPinned(request.effector, request.pinned);
				s.solve();
				break;
			case 'solver':
				s.setSolver(request.solver);
				s.solve();
				break;
			case 'dragStart':
				s.beginDrag(request.effector);
				if (state.ik.live && this.latentUnavailable(s) === '') void this.runLive(s);
				break;
			case 'drag':
				if (this.live === null) s.drag(request.effector, request.target);
				else {
					s.moveTarget(request.effector, request.target);
					this.nudge({ moved: true });
				}
				break;
			case 'dragEnd':
				if (this.live === null) s.endDrag();
				else this.nudge({ released: true });
				break;
			case 'undo':
				s.undo();
				break;
			case 'redo':
				s.redo();
				break;
			case 'applyToClip': {
				let solve: SequenceSolve;
				try {
					solve = s.editClip(state.ik.before, state.ik.after);
				} catch (error) {
					this.store.dispatch('ikNotice', { message: (error as Error).message });
					return;
				}
				this.runJob(s, solve, null);
				break;
			}
			case 'applyLatent':
				void this.runLatent(s);
				break;
			case 'removeConstraint':
				void this.runLatent(s, request);
				break;
			case 'footLock': {
				// on a motion solved through the model to meet pins, the contacts of the decode IK mode started on (session.footLock)
				const solved = this.keptOf(s).length > 0;
				let lock: FootLock;
				try {
					lock = s.footLock(solved ? this.sourceMotion! : undefined);
				} catch (error) {
					this.store.dispatch('ikNotice', { message: (error as Error).message });
					return;
				}
				if (lock.contacts.length === 0) {
					const { heightCm, speedCm, minFrames } = CONTACT_DEFAULTS;
					this.store.dispatch('ikNotice', {
						message:
							`Foot lock: 0 contacts found${solved ? ' on the decode before the solve through the model' : ''} ` +
							`(ankle ≤ ${heightCm} cm above its foot's floor, ` +
							`≤ ${speedCm} cm/frame horizontally at 30 fps, ≥ ${minFrames} frames); the clip is unchanged.`,
					});
					return;
				}
				this.runJob(s, lock.job, lock);
				break;
			}
			// No comment lines before HIERARCHY: Blender's importer and three.js's BVHLoader reject them.
			case 'exportPose':
				download_text(write_bvh(s.toBvh()), 'ik-pose.bvh');
				break;
			case 'exportClip': {
				const stem = file_safe((this.source?.name ?? 'ik').replace(EDIT_SUFFIX, '').replace(/\.bvh$/i, '')) || 'ik';
				const own = request.own ? this.own : null,
					motion = s.motion;
				if (own !== null && motion !== null && this.source !== null) {
					const bvh = own_skeleton_bvh(own, state.dataset!, motion.poses, motion.root0, this.source.frameTime);
					download_text(write_bvh(bvh), `${stem}-ik_own-skeleton.bvh`);
				} else {
					download_text(write_bvh(s.clipBvh()), `${stem}-ik.bvh`);
				}
				break;
			}
		}
	}

	/** The source's model and its code when the source is the explorer's decode of it (latent_unavailable). */
	private startLatent(state: AppState, s: IKSession): void {
		const e = state.explorer,
			model = explorer_model(e);
		this.latent = null;
		this.latentReason = latent_unavailable(state, this.source, this.decoders);
		if (this.latentReason !== '' || model === null || e.atlas === null || e.code === null || s.motion === null) return;
		const { mean, cholesky } = e.atlas.codeGaussian;
		this.latent = {
			model,
			decode: (this.decoders as LatentDecoders)(model),
			prior: code_prior(model.prior, mean, cholesky),
			cond: condition(model, 1, e.style, e.styleCode), // one frame's: the solver holds it over the frames
			styleName: KINDS[model.kind].style === 'one-hot' ? model.styles[e.style] : null,
		};
		this.codes.set(s.motion.poses, e.code);
	}

	/** Why the session's clip cannot be solved through the model now, '' when it can. */
	private latentUnavailable(s: IKSession): string {
		if (this.latent === null) return this.latentReason;
		if (s.motion === null || !this.codes.has(s.motion.poses))
			return 'the clip was edited frame by frame since the model decoded it: undo that edit to solve through the model';
		return '';
	}

	/**
	 * Latent-space IK on the model's motion: the code whose decode meets the pinned targets at
	 * the posed frame (ik/latent.ts), solved from the motion's own code for up to
	 * LATENT_BUDGET_MS (and at least LATENT_MIN_TRIES tries) with its progress reported; then the whole motion decoded from it becomes
	 * the clip (one undo step). Each step awaits the decoder worker, so the page stays responsive.
	 */
	private async runLatent(s: IKSession, removed: { frame: number; effector: number } | null = null): Promise<void> {
		const base = this.latent,
			motion = s.motion,
			reason = this.latentUnavailable(s);
		// a constraint removed: solved again from the motion the mode started on, without it
		const from = removed === null ? motion : this.sourceMotion;
		const start = from === null ? undefined : this.codes.get(from.poses);
		if (reason !== '' || base === null || motion === null || start === undefined) {
			this.store.dispatch('ikNotice', { message: `Solve through the model: ${reason || 'there is no clip'}.` });
			return;
		}
		const kept = this.keptOf(s).filter((p) => p.frame !== removed?.frame || p.effector !== removed.effector);
		const pins = this.latentPins(s, kept);
		if (pins.length === 0) {
			// nothing left to meet: the motion the mode started on, as an edit (one undo step)
			const poses = Float64Array.from(from!.poses);
			this.codes.set(poses, start);
			this.constraints.set(poses, []);
			s.commitPoses(poses, motion, this.latentEdit(base, start, s.frames, 0, 0, 0));
			return;
		}
		const solver = new LatentIKSolver(s.dataset, base.decode, base.prior);
		const { run, abandoned } = this.claim(s),
			started = run.started;
		const report = (ms: number, tries: number) =>
			this.store.dispatch('ikJob', {
				job: {
					kind: 'latent',
					solved: tries,
					total: LATENT_MIN_TRIES,
					progress: Math.min(1, ms / LATENT_BUDGET_MS, tries / LATENT_MIN_TRIES),
				},
			});
		report(0, 0);
		try {
			await solver.begin({ code: start, cond: base.cond, pins, inPlace: false }, s.frames);
			let worst = Infinity,
				steps = 0,
				refused = 0;
			while (!spent(performance.now() - started, steps) && !settled(worst, refused)) {
				if (abandoned()) return;
				const step = await solver.step();
				worst = step.maxResidualCm;
				refused = step.accepted ? 0 : refused + 1;
				steps++;
				if (abandoned()) return;
				report(performance.now() - started, steps);
			}
			const frames = s.frames,
				code = Float32Array.from(solver.code);
			const solved = await this.decodeMotion(base, code, frames);
			if (abandoned()) return;
			this.codes.set(solved, code); // before the commit tells the panel: the new motion is the model's
			this.constraints.set(solved, pins);
			this.compare(s, motion, solved);
			const worstCm = Math.max(...solver.distances());
			s.commitPoses(solved, motion, this.latentEdit(base, code, frames, worstCm, performance.now() - started, steps));
		} catch (error) {
			if (!abandoned()) this.store.dispatch('ikNotice', { message: (error as Error).message });
		} finally {
			this.release(run);
		}
	}

	/** A solve through the model takes the job slot; it is abandoned once the mode is left or another edit takes the slot. */
	private claim(s: IKSession): { run: LatentRun; abandoned: () => boolean } {
		const run: LatentRun = { started: performance.now() };
		this.job = run;
		return { run, abandoned: () => this.job !== run || this.current !== s };
	}

	/** The slot given back, and the panel told, if `run` still holds it. */
	private release(run: LatentRun): void {
		if (this.job !== run) return;
		this.job = null;
		this.store.dispatch('ikJob', { job: null });
	}

	/**
	 * The per-frame edit of the pins at the posed frame, on the motion the solve through the
	 * model began from (`from`), kept for the motion it made (`solved`): what IK mode's
	 * Apply to clip would have done instead. Pins kept at other frames are not in it. Planned
	 * now, with the pins as they are; solved only once something shows it (the beside view).
	 */
	private compare(s: IKSession, from: ClipMotion, solved: Float64Array): void {
		if (s.mask === 0) return; // no pin at the posed frame (only kept ones elsewhere): nothing for it to meet
		const { before, after } = this.store.getState().ik,
			source = this.source!,
			job = s.editClip(before, after, from),
			name = `${source.name} (per-frame ${s.solver})`;
		let clip: Clip | null = null;
		this.comparisons.set(solved, () => {
			if (clip === null) {
				job.run();
				clip = {
					...clip_from_poses(s.dataset, job.poses, from.root0, name, source.encoded!.spec),
					frameTime: source.frameTime,
				};
			}
			return clip;
		});
	}

	/**
	 * The pins of a latent solve: every pinned effector at the posed frame on its target, and
	 * the pins `kept` at other frames (by default those the motion was solved to meet).
	 */
	private latentPins(s: IKSession, kept: readonly LatentPin[] = this.keptOf(s)): LatentPin[] {
		const pins: LatentPin[] = [];
		for (let i = 0; i < 5; i++)
			if ((s.mask >> i) & 1) pins.push({ frame: s.frame, effector: i, target: s.targets.slice(3 * i, 3 * i + 3) });
		return [...pins, ...kept.filter((p) => p.frame !== s.frame)];
	}

	/** The pins the session's motion was solved to meet (none for a plain decode). */
	private keptOf(s: IKSession): LatentPin[] {
		return (s.motion && this.constraints.get(s.motion.poses)) ?? [];
	}

	/** What a code decodes to over the session's frames (the whole motion shown), as the session's pose vectors. */
	private async decodeMotion(base: LatentBase, code: Float32Array, frames: number): Promise<Float64Array> {
		const held = base.cond === null ? null : repeat(base.cond, frames);
		return Float64Array.from(await base.decode(repeat(code, frames), held, 1, frames));
	}

	/** The solved code's edit record for the panel (ClipEdit 'latent'). */
	private latentEdit(base: LatentBase, code: Float32Array, frames: number, worst: number, ms: number, steps: number) {
		return {
			kind: 'latent' as const,
			solver: model_label(base.model),
			frames,
			first: 0,
			last: frames - 1,
			worstErrorCm: worst,
			ms,
			codeText: format_code({
				model: base.model.id,
				frames,
				latent: code,
				style: base.styleName,
				styleCode: KINDS[base.model.kind].style === 'code' ? base.cond : null,
				transferStrength: null,
			}),
			steps,
		};
	}

	private nudge(change: { moved?: boolean; released?: boolean }): void {
		const live = this.live;
		if (live === null) return;
		live.moved ||= change.moved === true;
		live.released ||= change.released === true;
		live.wake?.();
		live.wake = null;
	}

	/**
	 * A drag that solves through the model as it moves (latent-space IK, live). It begins from
	 * the linearisation prepareLive made before the drag (or makes it: one batched decode);
	 * then each pointer move retargets the solver (no decode) and it tries steps for up to
	 * LIVE_SLICE_MS (one, on the drag's first move), each decoding one code over the whole
	 * motion, and the kept try's motion is shown (no undo step: the drag's is beginDrag's). After
	 * release it goes on alike until the pins are met, it is stuck, or LATENT_BUDGET_MS has
	 * passed with at least LATENT_MIN_TRIES tries; the last decode shown is the edit.
	 */
	private async runLive(s: IKSession): Promise<void> {
		const base = this.latent!,
			motion = s.motion!,
			start = this.codes.get(motion.poses)!,
			frames = s.frames;
		const { run, abandoned } = this.claim(s),
			live: LiveDrag = { moved: false, released: false, wake: null };
		this.live = live;
		this.store.dispatch('ikJob', { job: { kind: 'live', solved: 0, total: 0, progress: 0 } }); // the rest of the panel waits
		const solver = new LatentIKSolver(s.dataset, base.decode, base.prior),
			kept = this.keptOf(s); // the pins at other frames, held through the drag
		let steps = 0,
			previews = 0,
			shown = Float64Array.from(start), // the code of the motion shown
			worst = 0;
		let tries = 0,
			solveMs = 0; // of the slice being shown
		const show = async (): Promise<boolean> => {
			if (shown.every((v, i) => v === solver.code[i])) return true; // the code has not moved since
			shown = Float64Array.from(solver.code);
			previews++;
			const code = Float32Array.from(solver.code),
				started = performance.now(),
				tried = solver.decoded,
				poses = tried === null ? await this.decodeMotion(base, code, frames) : Float64Array.from(tried);
			if (abandoned()) return false;
			const decoded = performance.now();
			this.codes.set(poses, code);
			this.constraints.set(poses, this.latentPins(s, kept));
			s.previewPoses(poses);
			this.livePreviews++;
			const timing = { tries, solveMs, decodeMs: decoded - started, showMs: performance.now() - decoded };
			this.onLivePreview?.(timing);
			return true;
		};
		try {
			// each try decodes the whole motion (not only up to the posed frame): the kept one is then shown as it is
			const pins = this.latentPins(s, kept),
				problem = { code: start, cond: base.cond, pins, inPlace: false, decodeFrames: frames },
				ready = this.preparation;
			const prepared = ready?.poses === motion.poses && ready.frame === s.frame ? await ready.ready : null;
			if (prepared !== null) solver.beginFrom(problem, prepared, frames);
			else await solver.begin(problem, frames);
			let releasedAt = Number.NaN,
				refused = 0, // tries refused in a row since the last kept one
				moved = false, // the pointer has moved since the drag began
				stepsAtRelease = 0;
			while (!abandoned()) {
				if (live.moved) {
					live.moved = false;
					moved = true;
					refused = 0;
					solver.retarget(this.latentPins(s, kept).map((p) => p.target));
				}
				if (live.released && Number.isNaN(releasedAt)) {
					releasedAt = performance.now();
					stepsAtRelease = steps;
				}
				if (!moved) {
					if (live.released) break; // let go without a move: nothing to solve
					await new Promise<void>((wake) => {
						live.wake = wake;
					});
					continue;
				}
				// the drag's first move is shown after one try, later ones after up to LIVE_SLICE_MS of them
				const until = performance.now() + (previews === 0 ? 0 : LIVE_SLICE_MS);
				worst = Math.max(...solver.distances());
				tries = solveMs = 0;
				while (!settled(worst, refused) && !live.moved) {
					const t = performance.now();
					const step = await solver.step();
					solveMs += performance.now() - t;
					worst = step.maxResidualCm;
					refused = step.accepted ? 0 : refused + 1;
					steps++;
					tries++;
					if (abandoned()) return;
					if (performance.now() >= until) break;
				}
				if (!(await show())) return;
				// met, or stuck (an unreachable target): nothing to do until the pointer moves or lets go
				const still = settled(worst, refused);
				if (live.released && (still || spent(performance.now() - releasedAt, steps - stepsAtRelease))) break;
				if (!live.released && still && !live.moved)
					await new Promise<void>((wake) => {
						live.wake = wake;
					});
			}
			if (abandoned()) return;
			if (previews === 0)
				s.endDrag(); // a click without a move: nothing was decoded anew
			else {
				const code = Float32Array.from(solver.code);
				this.compare(s, motion, s.motion!.poses);
				s.finishPreview(this.latentEdit(base, code, frames, worst, performance.now() - run.started, steps));
			}
		} catch (error) {
			if (!abandoned()) this.store.dispatch('ikNotice', { message: (error as Error).message });
			if (this.current === s) s.endDrag();
		} finally {
			if (this.live === live) this.live = null;
			this.release(run);
			if (this.current === s) this.prepareLive(s); // for the next drag, from the motion it left
		}
	}

	/** Solves a clip edit in slices of ~12 ms, each its own task, reporting progress; then commits it (one undo step). */
	private runJob(s: IKSession, solve: SequenceSolve, lock: FootLock | null): void {
		this.job = solve;
		const kind = lock ? 'foot-lock' : 'sequence';
		const report = () =>
			this.store.dispatch('ikJob', {
				job: { kind, solved: solve.solved, total: solve.total, progress: solve.progress },
			});
		report();
		const slice = (): void => {
			if (this.job !== solve) return; // the mode was left meanwhile
			if (!solve.step(SLICE_MS)) {
				report();
				this.schedule(slice);
				return;
			}
			this.job = null;
			try {
				s.commitClip(solve, lock ?? undefined);
			} catch (error) {
				this.store.dispatch('ikNotice', { message: (error as Error).message });
			}
			this.store.dispatch('ikJob', { job: null });
		};
		this.schedule(slice);
	}
}
