/**
 * The joint-mapping dialog's part of the app state (`AppState.mapping`), replaced, never
 * mutated, by mapping_actions.ts: which joint of the loaded clip's own skeleton plays which
 * dataset joint, edited in a draft; applied mappings are kept per skeleton signature
 * (mapping_dialog.ts stores them in localStorage), so the next clip of that rig loads with them.
 *
 *   state.mapping = {
 *     source: { bvh, name: 'walk.bvh', signature: '5947b88e' } | null,   // a loaded clip not on the dataset skeleton
 *     open: false,
 *     draft: { Hips: 'mixamorig:Hips', … },      // what the dialog shows
 *     problem: null,                             // why the draft cannot be applied, in words
 *     saved: { '5947b88e': { Hips: …, … } },
 *   }
 */
import type { Bvh } from '../../skeleton/bvh';
import { type Mapping, skeleton_signature } from '../../retarget/names';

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
	return {
		...mapping,
		open: false,
		problem: null,
		source: own ? { bvh, name, signature: skeleton_signature(bvh.names, bvh.parents) } : null,
	};
}

/** A mapping file as the dialog downloads it (python -m training retarget --mapping reads it too). */
export function mapping_document(signature: string, mapping: Mapping): string {
	return JSON.stringify({ format: MAPPING_FORMAT, version: 1, signature, mapping }, null, 1) + '\n';
}
