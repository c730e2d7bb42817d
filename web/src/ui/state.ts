/**
 * The app's state: one plain object, replaced (never mutated) by actions.ts. Panels read it;
 * main.ts hands the shown clip and frame to the renderer.
 */
import type { Attribution } from '../model/manifest';
import type { Clip } from '../skeleton/clip';
import type { DatasetSkeleton } from '../skeleton/skeleton_file';
import { type ExplorerState, explorer_main_clip, initial_explorer } from './explorer/explorer_state';
import { type IKState, initial_ik } from './ik/ik_state';
import { type AnalyseState, initial_analyse } from './analyse/analyse_state';
import type { OwnSkeleton } from '../retarget/own_motion';
import { initial_mapping, type MappingState } from './mapping/mapping_state';

export const SPEEDS = [0.25, 0.5, 1, 1.5, 2] as const;

export interface AppState {
	clip: Clip | null; // the loaded clip; kept when a later file fails to load
	retarget: OwnSkeleton | null; // how the loaded clip was retargeted, when its skeleton is not the dataset's
	mapping: MappingState; // the joint-mapping dialog and the mappings saved per skeleton (ui/mapping/)
	reference: Clip | null; // the dataset skeleton in its mean pose, shown while no clip is loaded
	dataset: DatasetSkeleton | null; // null until skeleton.json has loaded (or when it failed)
	attribution: Attribution | null;
	time: number; // seconds into the clip
	playing: boolean;
	speed: number;
	loop: boolean;
	follow: boolean; // the camera keeps the character in view as it travels
	error: string | null; // shown in the banner until dismissed or a file loads
	aboutOpen: boolean;
	explorer: ExplorerState; // the latent explorer (ui/explorer/)
	ik: IKState; // the IK mode (ui/ik/)
	analyse: AnalyseState; // the Analyse panel (ui/analyse/)
}

export function initial_state(): AppState {
	return {
		clip: null,
		retarget: null,
		mapping: initial_mapping(),
		reference: null,
		dataset: null,
		attribution: null,
		time: 0,
		playing: false,
		speed: 1,
		loop: true,
		follow: true,
		error: null,
		aboutOpen: false,
		explorer: initial_explorer(),
		ik: initial_ik(),
		analyse: initial_analyse(),
	};
}

/** What the viewport shows: the explorer's decoded motion while it is open, else the loaded clip, else the reference pose. */
export function shown_clip(state: AppState): Clip | null {
	return explorer_main_clip(state.explorer) ?? state.clip ?? state.reference;
}

export function current_frame(state: AppState): number {
	const clip = shown_clip(state);
	if (clip === null) return 0;
	// The epsilon keeps a seek to frame f from reading back f - 1 after f * frameTime / frameTime.
	return Math.min(clip.frames - 1, Math.floor(state.time / clip.frameTime + 1e-6));
}
