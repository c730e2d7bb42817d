/**
 * The IK mode's part of the app state (`AppState.ik`), replaced, never mutated, by
 * ik_actions.ts.
 *
 * Two kinds of field. What the user sets here and nothing else changes (the effector the
 * drag handle is on, the ghost, the clip-edit window) is plain state. What the pose is —
 * pins, targets, the solver, the clip, the undo history — lives in one IKSession
 * (ik/session.ts) that ik/controller.ts owns: the user's wishes reach it as `request`, the
 * last thing asked (each new request runs once), and the controller reports the session
 * back as `session`, a snapshot for the panel. Nothing the controller reports is read back
 * as a request, so nothing echoes.
 */
import { DEFAULT_WINDOW_FRAMES } from '../../ik/sequence';
import type { ClipEdit, SolverChoice, SolverName } from '../../ik/session';
import type { IKStats } from '../../ik/solver';

export const MAX_WINDOW_FRAMES = 600;
export const FIRST_SELECTED = 1; // the left hand: the most common first drag

/** What the user asks of the session; ik/controller.ts runs each once, in order. */
export type IKRequest =
	| { kind: 'pin'; effector: number; pinned: boolean }
	| { kind: 'solver'; solver: SolverName }
	| { kind: 'dragStart'; effector: number }
	| { kind: 'drag'; effector: number; target: [number, number, number] }
	| { kind: 'dragEnd' }
	| { kind: 'undo' }
	| { kind: 'redo' }
	| { kind: 'applyToClip' }
	| { kind: 'applyLatent' } // the whole motion re-decoded from the code that meets the pins (ik/latent.ts)
	| { kind: 'removeConstraint'; frame: number; effector: number } // a pin the model's motion keeps at another frame, dropped: solved again without it
	| { kind: 'footLock' }
	| { kind: 'exportPose' }
	| { kind: 'exportClip'; own: boolean }; // own: on the user's skeleton (a retargeted clip)

/** The session as the panel shows it, reported by the controller after every change. */
export interface IKSessionView {
	source: string | null; // the clip being posed, null for the dataset's mean pose
	ownSkeleton: boolean; // it came from a BVH of another skeleton: it can be exported on that rig
	mask: number; // pinned effectors, bit i ⇔ EFFECTOR_NAMES[i]
	solver: SolverName;
	choices: SolverChoice[];
	stats: IKStats | null; // of the last solve
	logDensity: number | null; // log N(θ | μ*, Σ*) under the overlay prior
	error: string | null;
	solves: number;
	frame: number; // the frame posed (0 without a clip)
	frames: number; // of the clip being edited (1 without one)
	canUndo: boolean;
	canRedo: boolean;
	lastEdit: ClipEdit | null;
	latent: string; // why "Solve through the model" is unavailable for this clip, '' when it is available
	kept: { frame: number; effector: number }[]; // pins at other frames the model's motion was solved to meet (latent-space IK keeps them)
}

/** A clip edit solving in slices (ui/ik/controller.ts). */
export interface IKJob {
	// latent: `solved` counts tries, `total` the fewest it makes; live: a drag solving through the model (no progress to count)
	kind: 'sequence' | 'foot-lock' | 'latent' | 'live';
	solved: number;
	total: number;
	progress: number; // 0 … 1
}

export interface IKState {
	active: boolean; // the mode is on: the viewport shows the pose being edited
	session: IKSessionView | null; // null until the controller has started the session
	priors: { loaded: boolean; reason: string }; // loaded: tried (reason: why MGIK and GP are unavailable, '' when they are not)
	selected: number; // the effector the drag handle sits on, −1: none
	ghost: boolean; // the prior's mean pose drawn as a ghost
	live: boolean; // drags on a model's decode solve through the model as they move (latent-space IK), not frame by frame
	compare: boolean; // a motion solved through the model is drawn with the per-frame edit of the same pins beside it
	before: number; // clip edit: frames over which the edit fades in before the key frame
	after: number; // and out after it
	request: IKRequest | null; // the last thing asked of the session
	job: IKJob | null;
	notice: string | null; // the clip section's message about the last clip request that did not edit (an error, no contacts)
}

export function initial_ik(): IKState {
	return {
		active: false,
		session: null,
		priors: { loaded: false, reason: '' },
		selected: FIRST_SELECTED,
		ghost: true,
		live: false,
		compare: false,
		before: DEFAULT_WINDOW_FRAMES,
		after: DEFAULT_WINDOW_FRAMES,
		request: null,
		job: null,
		notice: null,
	};
}

/** The IK state once the mode has ended (what the user set stays for next time). */
export function ik_closed(ik: IKState): IKState {
	return ik.active ? { ...ik, active: false, session: null, request: null, job: null, notice: null } : ik;
}
