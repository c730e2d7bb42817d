/**
 * The joint-mapping dialog's actions (its state: mapping_state.ts): the draft edited joint by
 * joint, reset, read from a file, and applied by re-retargeting the loaded clip.
 */
import { auto_mapping, type Mapping, mapping_problem } from '../../retarget/names';
import { load_own_motion } from '../../retarget/own_motion';
import { ik_closed } from '../ik/ik_state';
import type { AppState } from '../state';
import type { MappingState } from './mapping_state';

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
		return with_mapping(state, {
			open: true,
			draft: { ...draft },
			problem: mapping_problem(draft, source.bvh.names, source.bvh.parents),
		});
	},

	closeMapping(state: S): S {
		return state.mapping.open ? with_mapping(state, { open: false }) : state;
	},

	/** One dataset joint to a source joint, or to none (held at the training mean). */
	setMappingJoint(state: S, { joint, source }: { joint: string; source: string | null }): S {
		const { names, parents } = state.mapping.source?.bvh ?? { names: [], parents: [] };
		const draft = Object.fromEntries(
			Object.entries(state.mapping.draft).filter(([j, s]) => j !== joint && s !== source),
		);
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
		if (
			typeof mapping !== 'object' ||
			mapping === null ||
			!Object.values(mapping).every((v) => typeof v === 'string')
		) {
			return with_mapping(state, { problem: `${file}: expected {"mapping": {dataset joint: source joint, …}}` });
		}
		const draft = mapping as Mapping,
			problem = mapping_problem(draft, names, parents);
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
			...state,
			clip,
			retarget,
			time: 0,
			ik: ik_closed(state.ik),
			mapping: {
				...state.mapping,
				open: false,
				problem: null,
				saved: { ...state.mapping.saved, [source.signature]: { ...draft } },
			},
		};
	},
};
