/**
 * The joint-mapping dialog's actions (ui/mapping/mapping_actions.ts) on a real store: a skeleton the
 * names cannot map is mapped by hand, applied, kept for its signature, and read back from a file.
 */
import { describe, expect, it } from 'vitest';
import { read_manifest } from '../../web/src/model/manifest';
import { skeleton_signature } from '../../web/src/retarget/names';
import { mapping_document } from '../../web/src/ui/mapping/mapping_state';
import { initial_state } from '../../web/src/ui/state';
import { Store } from '../../web/src/ui/store';
import { datasetSkeleton, readJson, readText } from './fixtures';

const attribution = read_manifest(
	readJson('public/models/manifest.json'),
	new URL('http://test/models/manifest.json'),
).attribution;
const mixamo = readText('tests/fixtures/retarget/mixamo-tpose.bvh');
const front = mixamo.replace(/mixamorig:Left/g, 'mixamorig:Front'); // a left side the names do not tell

function store(): Store {
	const s = new Store(initial_state());
	s.dispatch('setDataset', { dataset: datasetSkeleton(), attribution });
	return s;
}

describe('the joint-mapping dialog', () => {
	it('maps a skeleton by hand, applies it and keeps it for the next clip of that skeleton', () => {
		const s = store();
		s.dispatch('loadBvh', { text: front, source: 'front.bvh' });
		expect(s.getState().clip!.encoded).toBeNull();
		s.dispatch('openMapping');
		let m = s.getState().mapping;
		expect(m.open).toBe(true);
		expect(m.problem).toContain('could not find the left arm (UpperArm_L, LowerArm_L, Hand_L)');
		s.dispatch('applyMapping'); // refused: the problem stays, nothing is retargeted
		expect(s.getState().retarget).toBeNull();
		for (const [joint, part] of [
			['Shoulder_L', 'Shoulder'],
			['UpperArm_L', 'Arm'],
			['LowerArm_L', 'ForeArm'],
			['Hand_L', 'Hand'],
			['UpperLeg_L', 'UpLeg'],
			['LowerLeg_L', 'Leg'],
			['Foot_L', 'Foot'],
		]) {
			s.dispatch('setMappingJoint', { joint, source: `mixamorig:Front${part}` });
		}
		m = s.getState().mapping;
		expect(m.problem).toBeNull();
		expect(m.draft.Toes_L).toBeUndefined(); // left out: held at the training mean
		s.dispatch('applyMapping');
		const applied = s.getState();
		expect(applied.mapping.open).toBe(false);
		expect(applied.clip!.encoded).not.toBeNull();
		expect(applied.retarget!.summary).toContain('held at the training mean: Toes_L');
		expect(applied.mapping.saved[applied.mapping.source!.signature]).toEqual(m.draft);

		s.dispatch('loadBvh', { text: front, source: 'front-again.bvh' }); // the same rig: the kept mapping applies
		expect(s.getState().retarget!.plan.mapping).toEqual(m.draft);
	});

	it('setting a source joint for one dataset joint frees it from another', () => {
		const s = store();
		s.dispatch('loadBvh', { text: mixamo, source: 'mixamo.bvh' });
		s.dispatch('openMapping');
		s.dispatch('setMappingJoint', { joint: 'Chest', source: 'mixamorig:Spine1' });
		s.dispatch('setMappingJoint', { joint: 'Spine', source: 'mixamorig:Spine1' });
		const { draft } = s.getState().mapping;
		expect(draft.Spine).toBe('mixamorig:Spine1');
		expect(draft.Chest).toBeUndefined();
		s.dispatch('resetMapping');
		expect(s.getState().mapping.draft.Chest).toBe('mixamorig:Spine2');
	});

	it('reads a mapping file, and names the file and the problem when it cannot', () => {
		const s = store();
		s.dispatch('loadBvh', { text: mixamo, source: 'mixamo.bvh' });
		s.dispatch('openMapping');
		const { source, draft } = s.getState().mapping;
		s.dispatch('loadMappingFile', {
			text: mapping_document(source!.signature, { ...draft, Head: 'mixamorig:HeadTop_End' }),
			file: 'mine.json',
		});
		expect(s.getState().mapping.draft.Head).toBe('mixamorig:HeadTop_End');
		expect(s.getState().mapping.problem).toBeNull();
		s.dispatch('loadMappingFile', { text: '{"mapping": {"Tail": "mixamorig:Hips"}}', file: 'odd.json' });
		expect(s.getState().mapping.problem).toBe("odd.json: 'Tail' is not a dataset joint");
		s.dispatch('loadMappingFile', { text: 'no json', file: 'bad.json' });
		expect(s.getState().mapping.problem).toMatch(/^bad\.json: not JSON/);
	});

	it('is offered only for clips on a skeleton of their own', () => {
		const s = store();
		s.dispatch('loadBvh', { text: readText('tests/fixtures/synthetic.bvh'), source: 'synthetic.bvh' });
		expect(s.getState().mapping.source).toBeNull();
		s.dispatch('openMapping');
		expect(s.getState().mapping.open).toBe(false);
	});
});

describe('skeleton_signature', () => {
	it('is the key training/retarget/names.py writes into mapping files', () => {
		expect(skeleton_signature(['Hips', 'Spine'], [-1, 0])).toBe('5947b88e'); // tests/python/test_retarget.py pins the same
	});
});
