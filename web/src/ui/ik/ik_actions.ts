/**
 * The IK mode's actions, merged into ui/actions.ts: each computes the next AppState from the
 * current one and a payload. Solving is not done here: a request the user makes (pin, drag,
 * solver, undo, a clip edit, an export) becomes `ik.request`, which ik/controller.ts runs on
 * its IKSession; the controller reports back with `ikSession`, `ikPriors`, `ikJob`,
 * `ikNotice` and `ikShow`.
 */
import { EFFECTOR_COUNT } from '../../ik/chain';
import type { Clip } from '../../skeleton/clip';
import { type AppState, current_frame, shown_clip } from '../state';
import {
	FIRST_SELECTED,
	type IKJob,
	type IKRequest,
	type IKSessionView,
	type IKState,
	ik_closed,
	MAX_WINDOW_FRAMES,
} from './ik_state';

type S = AppState;

function with_ik(state: S, changes: Partial<IKState>): S {
	return { ...state, ik: { ...state.ik, ...changes } };
}

/** Why IK cannot start on what is shown, or '' when it can. */
export function ik_unavailable(state: S): string {
	if (state.dataset === null) return 'the dataset skeleton (skeleton.json) has not loaded';
	return shown_clip(state)?.encoded ? '' : 'the shown clip does not use the dataset skeleton';
}

/** A request for the session: none while the mode is off or a clip edit is solving (a live drag takes its own moves). */
function ask(state: S, request: IKRequest): S {
	const ik = state.ik;
	const own = ik.job?.kind === 'live' && (request.kind === 'drag' || request.kind === 'dragEnd');
	if (!ik.active || ik.session === null || (ik.job !== null && !own)) return state;
	const clipRequest =
		request.kind === 'applyToClip' ||
		request.kind === 'footLock' ||
		request.kind === 'applyLatent' ||
		request.kind === 'removeConstraint';
	return with_ik(state, clipRequest ? { request, notice: null } : { request });
}

const effector_ok = (effector: number): boolean =>
	Number.isInteger(effector) && effector >= 0 && effector < EFFECTOR_COUNT;

/** A window length typed by the user as a whole number of frames (invalid: 0). */
function frame_count(value: number): number {
	const n = Math.round(value);
	return Number.isFinite(n) ? Math.max(0, Math.min(MAX_WINDOW_FRAMES, n)) : 0;
}

export const ik_actions = {
	/** Enters the mode on the shown clip's current frame (pausing playback), or leaves it. */
	toggleIK(state: S): S {
		if (state.ik.active) return { ...state, ik: ik_closed(state.ik) };
		if (ik_unavailable(state) !== '') return state;
		return {
			...with_ik(state, {
				active: true,
				selected: FIRST_SELECTED,
				session: null,
				request: null,
				job: null,
				notice: null,
			}),
			playing: false,
		};
	},

	closeIK(state: S): S {
		return state.ik.active ? { ...state, ik: ik_closed(state.ik) } : state;
	},

	/** Puts the drag handle on effector `effector` (−1: none). */
	ikSelect(state: S, { effector }: { effector: number }): S {
		if (!(effector === -1 || effector_ok(effector)) || effector === state.ik.selected) return state;
		return with_ik(state, { selected: effector });
	},

	ikSetGhost(state: S, { ghost }: { ghost: boolean }): S {
		return ghost === state.ik.ghost ? state : with_ik(state, { ghost });
	},

	/** The clip edit's window: frames of fade-in before the key frame and of fade-out after it. */
	ikSetWindow(state: S, { before, after }: { before?: number; after?: number }): S {
		return with_ik(state, {
			before: before === undefined ? state.ik.before : frame_count(before),
			after: after === undefined ? state.ik.after : frame_count(after),
		});
	},

	ikPin(state: S, { effector, pinned }: { effector: number; pinned: boolean }): S {
		return effector_ok(effector) ? ask(state, { kind: 'pin', effector, pinned }) : state;
	},

	ikSetSolver(state: S, { solver }: { solver: IKSessionView['solver'] }): S {
		const choice = state.ik.session?.choices.find((c) => c.name === solver);
		return choice?.available ? ask(state, { kind: 'solver', solver }) : state;
	},

	/** The gizmo's drag of an effector's target starts (render/ik_view.ts reports it): one undo step, the effector pinned. */
	ikDragStart(state: S, { effector }: { effector: number }): S {
		return effector_ok(effector) ? ask(state, { kind: 'dragStart', effector }) : state;
	},

	/** The target moved to `target` (world cm): the session re-solves from the current pose. */
	ikDrag(state: S, { effector, target }: { effector: number; target: [number, number, number] }): S {
		return effector_ok(effector) && target.every(Number.isFinite)
			? ask(state, { kind: 'drag', effector, target })
			: state;
	},

	ikDragEnd(state: S): S {
		return ask(state, { kind: 'dragEnd' });
	},

	ikUndo(state: S): S {
		return state.ik.session?.canUndo ? ask(state, { kind: 'undo' }) : state;
	},

	ikRedo(state: S): S {
		return state.ik.session?.canRedo ? ask(state, { kind: 'redo' }) : state;
	},

	/** Sequence edit (thesis fig. 5.6): the pinned offsets at this frame, blended over the window. */
	ikApplyToClip(state: S): S {
		return ask(state, { kind: 'applyToClip' });
	},

	/** Latent-space IK: the code whose decoded motion meets the pinned targets at this frame; the whole motion follows. */
	ikApplyLatent(state: S): S {
		return state.ik.session?.latent === '' ? ask(state, { kind: 'applyLatent' }) : state;
	},

	/** A pin the model's motion keeps at another frame, removed: the motion is solved again (from the one the mode started on) without it. */
	ikRemoveConstraint(state: S, { frame, effector }: { frame: number; effector: number }): S {
		const kept = state.ik.session?.kept ?? [];
		if (state.ik.session?.latent !== '' || !kept.some((p) => p.frame === frame && p.effector === effector))
			return state;
		return ask(state, { kind: 'removeConstraint', frame, effector });
	},

	/** The per-frame edit of the same pins drawn beside a motion solved through the model, or not. */
	ikSetCompare(state: S, { compare }: { compare: boolean }): S {
		return state.ik.compare === compare ? state : with_ik(state, { compare });
	},

	/** Drags solve through the model while they move (when the clip is a model's decode), or pose the frame alone. */
	ikSetLive(state: S, { live }: { live: boolean }): S {
		return state.ik.live === live ? state : with_ik(state, { live });
	},

	ikFootLock(state: S): S {
		return ask(state, { kind: 'footLock' });
	},

	ikExportPose(state: S): S {
		return ask(state, { kind: 'exportPose' });
	},

	ikExportClip(state: S): S {
		return ask(state, { kind: 'exportClip', own: false });
	},

	/** The edited clip on the user's own skeleton, frame rate, units and up axis (a retargeted clip only). */
	ikExportClipOwn(state: S): S {
		return state.ik.session?.ownSkeleton ? ask(state, { kind: 'exportClip', own: true }) : state;
	},

	// ------------------------------------------------------------- the controller reports

	/** The session changed (ik/controller.ts): what the panel shows. */
	ikSession(state: S, { session }: { session: IKSessionView }): S {
		return state.ik.active ? with_ik(state, { session }) : state;
	},

	/** The manifest's prior tables were tried: MGIK and GP are available, or not and why. */
	ikPriors(state: S, { reason }: { reason: string }): S {
		return with_ik(state, { priors: { loaded: true, reason } });
	},

	/** A clip edit's progress; null once it has finished (or was dropped). */
	ikJob(state: S, { job }: { job: IKJob | null }): S {
		return state.ik.active || job === null ? with_ik(state, { job }) : state;
	},

	/** A clip request that edited nothing says why (an error, no contacts to lock). */
	ikNotice(state: S, { message }: { message: string | null }): S {
		return state.ik.active ? with_ik(state, { notice: message }) : state;
	},

	/**
	 * The session's clip and key frame, put in the app: `clip` (an edit, or the clip the mode
	 * started on after its edits are undone) replaces the shown one as the loaded clip, and
	 * the playhead goes to `frame` unless it is already there. An explorer motion that was
	 * showing gives way to the edit (the explorer closes), since that is what was edited.
	 */
	ikShow(state: S, { clip, frame }: { clip: Clip | null; frame: number }): S {
		if (!state.ik.active) return state;
		let next = state;
		if (clip !== null && (clip !== state.clip || state.explorer.active)) {
			next = {
				...next,
				clip,
				error: null,
				explorer: next.explorer.active ? { ...next.explorer, active: false } : next.explorer,
			};
		}
		const shown = shown_clip(next);
		if (shown !== null && current_frame(next) !== frame) {
			next = { ...next, time: Math.max(0, Math.min(shown.frames - 1, Math.round(frame))) * shown.frameTime };
		}
		return next;
	},
};
