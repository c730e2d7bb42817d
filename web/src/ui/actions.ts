/**
 * Every change to the app's state, by name. A panel dispatches `store.dispatch('seek',
 * { frame: 12 })`; the function here computes the next state from the current one and
 * the payload. Nothing else writes state.
 */
import type { Attribution } from '../model/manifest';
import { clip_from_poses } from '../skeleton/clip';
import { BvhError, parse_bvh } from '../skeleton/bvh';
import { NonFiniteError } from '../skeleton/finite';
import type { DatasetSkeleton } from '../skeleton/skeleton_file';
import { explorer_actions } from './explorer/explorer_actions';
import { ik_actions } from './ik/ik_actions';
import { analyse_actions } from './analyse/analyse_actions';
import { ik_closed } from './ik/ik_state';
import { mapping_actions } from './mapping/mapping_actions';
import { mapping_for, saved_mapping } from './mapping/mapping_state';
import { load_own_motion } from '../retarget/own_motion';
import { type AppState, current_frame, shown_clip } from './state';

const MAX_TICK_S = 0.25; // a tab returning from the background should not skip the clip

function time_of_frame(state: AppState, frame: number): number {
	const clip = shown_clip(state);
	if (clip === null) return 0;
	return Math.max(0, Math.min(clip.frames - 1, Math.round(frame))) * clip.frameTime;
}

export const actions = {
	/** skeleton.json and the manifest have loaded: show the reference pose, enable pose vectors. */
	setDataset(
		state: AppState,
		{ dataset, attribution }: { dataset: DatasetSkeleton; attribution: Attribution },
	): AppState {
		const reference = clip_from_poses(dataset, dataset.meanPose, [0, 0, 0], 'reference pose (dataset mean)');
		return { ...state, dataset, attribution, reference };
	},

	/**
	 * Parses and plays a BVH, retargeted onto the dataset skeleton when its own is another
	 * humanoid (ending an IK edit of the old clip); on failure the error shows and the previous clip stays.
	 */
	loadBvh(state: AppState, { text, source }: { text: string; source: string }): AppState {
		try {
			const bvh = parse_bvh(text, source);
			const { clip, retarget } = load_own_motion(bvh, source, state.dataset, saved_mapping(state.mapping, bvh));
			return {
				...state,
				clip,
				retarget,
				mapping: mapping_for(state.mapping, retarget !== null || clip.mismatch !== null, bvh, source),
				time: 0,
				playing: clip.frames > 1,
				error: null,
				ik: ik_closed(state.ik),
			};
		} catch (error) {
			if (!(error instanceof BvhError || error instanceof NonFiniteError)) throw error; // a dataset-skeleton clip whose pose vectors are not finite
			return { ...state, error: error.message };
		}
	},

	play(state: AppState): AppState {
		const clip = shown_clip(state);
		if (clip === null || clip.frames < 2) return state;
		// Play at the last frame without loop starts over, as media players do.
		const atEnd = current_frame(state) >= clip.frames - 1;
		return { ...state, playing: true, time: atEnd ? 0 : state.time };
	},

	pause(state: AppState): AppState {
		return state.playing ? { ...state, playing: false } : state;
	},

	togglePlay(state: AppState): AppState {
		return state.playing ? actions.pause(state) : actions.play(state);
	},

	seek(state: AppState, { frame }: { frame: number }): AppState {
		return { ...state, time: time_of_frame(state, frame) };
	},

	/** One frame forward or back; pauses, since stepping means looking at single frames. */
	step(state: AppState, { frames }: { frames: number }): AppState {
		return { ...state, playing: false, time: time_of_frame(state, current_frame(state) + frames) };
	},

	setSpeed(state: AppState, { speed }: { speed: number }): AppState {
		return speed > 0 ? { ...state, speed } : state;
	},

	setLoop(state: AppState, { loop }: { loop: boolean }): AppState {
		return { ...state, loop };
	},

	toggleFollow(state: AppState): AppState {
		return { ...state, follow: !state.follow };
	},

	/** Advances playback by dt seconds of wall time. */
	tick(state: AppState, { dt }: { dt: number }): AppState {
		const clip = shown_clip(state);
		if (!state.playing || clip === null) return state;
		const time = state.time + Math.min(dt, MAX_TICK_S) * state.speed;
		const end = clip.frames * clip.frameTime,
			last = end - clip.frameTime;
		if (state.loop) return { ...state, time: time % end };
		if (time < last) return { ...state, time };
		return { ...state, time: last, playing: false };
	},

	showError(state: AppState, { message }: { message: string }): AppState {
		return { ...state, error: message };
	},

	dismissError(state: AppState): AppState {
		return state.error === null ? state : { ...state, error: null };
	},

	toggleAbout(state: AppState): AppState {
		return { ...state, aboutOpen: !state.aboutOpen };
	},

	...explorer_actions, // the latent explorer's (ui/explorer/explorer_actions.ts)
	...ik_actions, // the IK mode's (ui/ik/ik_actions.ts)
	...analyse_actions, // the Analyse panel's (ui/analyse/analyse_actions.ts)
	...mapping_actions, // the joint-mapping dialog's (ui/mapping/mapping_actions.ts)
};

export type Actions = typeof actions;
export type ActionName = keyof Actions;
/** The payload argument of an action, or none for actions that take none. */
export type PayloadArgs<K extends ActionName> = Parameters<Actions[K]> extends [AppState, infer P] ? [payload: P] : [];
