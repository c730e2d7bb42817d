/**
 * The joint-mapping dialog's state and actions: which joint of the loaded clip's own
 * skeleton plays which dataset joint, edited in a draft and applied by re-retargeting the
 * clip; applied mappings are kept per skeleton signature (ui/mapping_dialog.ts stores them
 * in localStorage), so the next clip of that rig loads with them.
 *
 *   state.mapping = {
 *     source: { bvh, name: 'walk.bvh', signature: '5947b88e' } | null,   // a loaded clip not on the dataset skeleton
 *     open: false,
 *     draft: { Hips: 'mixamorig:Hips', … },      // what the dialog shows
 *     problem: null,                             // why the draft cannot be applied, in words
 *     saved: { '5947b88e': { Hips: …, … } },
 *   }
 */
import type { Bvh } from '../skeleton/bvh';
import { auto_mapping, type Mapping, mapping_problem, skeleton_signature } from '../retarget/names';
import { ik_closed } from './ik/ik_state';
import { load_own_motion } from './own_motion';
import type { AppState } from './state';

export const MAPPING_FORMAT = 'motion-lab-mapping';

export interface MappingState {
	source: { bvh: Bvh; name: string; signature: string } | null;
	open: boolean;
	draft: Mapping;
	problem: string | null;
	saved: Record<string, Mapping>;
}

export function initial_mapping(): MappingState {
	return { source: null, open: false, draft: {}, problem: null, saved: {} };
}

/** The mapping saved for `bvh`'s skeleton, if any. */
export function saved_mapping(mapping: MappingState, bvh: Bvh): Mapping | undefined {
	return mapping.saved[skeleton_signature(bvh.names, bvh.parents)];
}

/** The dialog's state for a newly loaded clip: its source when the clip is on a skeleton of its own (`own`). */
export function mapping_for(mapping: MappingState, own: boolean, bvh: Bvh, name: string): MappingState {
	return { ...mapping, open: false, problem: null, source: own ? { bvh, name, signature: skeleton_signature(bvh.names, bvh.parents) } : null };
}

/** A mapping file as the dialog downloads it (python -m training retarget --mapping reads it too). */
export function mapping_document(signature: string, mapping: Mapping): string {
	return JSON.stringify({ format: MAPPING_FORMAT, version: 1, signature, mapping }, null, 1) + '\n';
}

type S = AppState;

function with_mapping(state: S, patch: Partial<MappingState>): S {
	return { ...state, mapping: { ...state.mapping, ...patch } };
}

export const mapping_actions = {
	/** The mappings kept in the browser, read once at start. */
	setSavedMappings(state: S, { saved }: { saved: Record<string, Mapping> }): S {
		return with_mapping(state, { saved });
	},

	/** Opens the dialog on the loaded clip's mapping (the automatic one for a clip that could not be mapped). */
	openMapping(state: S): S {
		const source = state.mapping.source;
		if (source === null) return state;
		const draft = state.retarget?.plan.mapping ?? auto_mapping(source.bvh.names, source.bvh.parents);
		return with_mapping(state, { open: true, draft: { ...draft }, problem: mapping_problem(draft, source.bvh.names, source.bvh.parents) });
	},

	closeMapping(state: S): S {
		return state.mapping.open ? with_mapping(state, { open: false }) : state;
	},

	/** One dataset joint to a source joint, or to none (held at the training mean). */
	setMappingJoint(state: S, { joint, source }: { joint: string; source: string | null }): S {
		const { names, parents } = state.mapping.source?.bvh ?? { names: [], parents: [] };
		const draft = Object.fromEntries(Object.entries(state.mapping.draft).filter(([j, s]) => j !== joint && s !== source));
		if (source !== null) draft[joint] = source;
		return with_mapping(state, { draft, problem: mapping_problem(draft, names, parents) });
	},

	resetMapping(state: S): S {
		const source = state.mapping.source;
		if (source === null) return state;
		const draft = auto_mapping(source.bvh.names, source.bvh.parents);
		return with_mapping(state, { draft, problem: mapping_problem(draft, source.bvh.names, source.bvh.parents) });
	},

	/** A mapping file the user picked: its mapping becomes the draft (not yet applied). */
	loadMappingFile(state: S, { text, file }: { text: string; file: string }): S {
		const { names, parents } = state.mapping.source?.bvh ?? { names: [], parents: [] };
		let mapping: unknown;
		try {
			mapping = (JSON.parse(text) as { mapping?: unknown }).mapping;
		} catch (error) {
			return with_mapping(state, { problem: `${file}: not JSON (${(error as Error).message})` });
		}
		if (typeof mapping !== 'object' || mapping === null || !Object.values(mapping).every((v) => typeof v === 'string')) {
			return with_mapping(state, { problem: `${file}: expected {"mapping": {dataset joint: source joint, …}}` });
		}
		const draft = mapping as Mapping, problem = mapping_problem(draft, names, parents);
		return with_mapping(state, { draft: { ...draft }, problem: problem === null ? null : `${file}: ${problem}` });
	},

	/** Retargets the loaded clip with the draft and keeps the draft for its skeleton. */
	applyMapping(state: S): S {
		const { source, draft } = state.mapping;
		if (source === null || state.dataset === null) return state;
		const problem = mapping_problem(draft, source.bvh.names, source.bvh.parents);
		if (problem !== null) return with_mapping(state, { problem });
		const { clip, retarget } = load_own_motion(source.bvh, source.name, state.dataset, draft);
		return {
			...state, clip, retarget, time: 0, ik: ik_closed(state.ik),
			mapping: { ...state.mapping, open: false, problem: null, saved: { ...state.mapping.saved, [source.signature]: { ...draft } } },
		};
	},
};
