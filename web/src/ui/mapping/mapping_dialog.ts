/**
 * The joint-mapping dialog: for a clip on its own skeleton, which of its joints plays each
 * dataset joint (a select per dataset joint), which of its joints are left out (folded into
 * their mapped ancestors), and why the mapping cannot be used when it cannot. It dispatches
 * the actions of mapping_actions.ts; the only other thing it does is keep the applied
 * mappings in localStorage and hand a mapping file to the browser.
 *
 *   const dialog = new MappingDialog(layout, store);
 *   dialog.dispose();
 */
import { dataset_joints } from '../../retarget/names';
import { download_text, el } from '../dom';
import type { Layout } from '../layout';
import { Lifecycle } from '../lifecycle';
import { mapping_document } from './mapping_state';
import './mapping.css';
import type { AppState } from '../state';
import type { Store } from '../store';

export const STORAGE_KEY = 'motion-lab.joint-mappings';
const NONE = ''; // the select's value for "held at the training mean"

export class MappingDialog {
	readonly button: HTMLButtonElement;
	readonly element: HTMLElement;
	private readonly title: HTMLElement;
	private readonly problem: HTMLElement;
	private readonly unmapped: HTMLElement;
	private readonly rows: HTMLElement;
	private readonly selects = new Map<string, HTMLSelectElement>();
	private readonly fileInput: HTMLInputElement;
	private readonly applyButton: HTMLButtonElement;
	private readonly life = new Lifecycle();
	private shownSource: unknown = null;

	constructor(
		layout: Layout,
		private readonly store: Store,
	) {
		this.button = el(
			'button',
			{
				type: 'button',
				class: 'mapping-open',
				hidden: '',
				title: "Which joint of this clip's skeleton plays which joint of the dataset's",
			},
			'Joint mapping…',
		);
		this.title = el('h2', {}, 'Joint mapping');
		this.problem = el('p', { class: 'notice mapping-problem', role: 'status' });
		this.unmapped = el('p', { class: 'detail mapping-unmapped' });
		this.rows = el('tbody');
		this.fileInput = el('input', { type: 'file', accept: '.json', class: 'hidden', 'aria-label': 'mapping file' });
		this.applyButton = el(
			'button',
			{
				type: 'button',
				class: 'mapping-apply',
				title: 'Retarget the clip with this mapping and keep it for this skeleton',
			},
			'Apply',
		);
		const automatic = el('button', { type: 'button', title: 'The mapping read from the joint names' }, 'Automatic');
		const save = el(
			'button',
			{
				type: 'button',
				class: 'mapping-download',
				title: 'Download this mapping as JSON (python -m training retarget --mapping reads it)',
			},
			'Download JSON',
		);
		const load = el('button', { type: 'button', title: 'Read a mapping JSON file' }, 'Load JSON…');
		const close = el('button', { type: 'button', class: 'close', title: 'Close (Esc)', 'aria-label': 'Close' }, '×');
		this.element = el(
			'aside',
			{ class: 'dialog mapping-dialog', role: 'dialog', 'aria-label': 'Joint mapping', hidden: '' },
			close,
			this.title,
			el(
				'p',
				{ class: 'detail' },
				'Each dataset joint takes the motion of the joint chosen here; joints left out are folded into ' +
					'their mapped ancestors, dataset joints set to none hold the training mean.',
			),
			this.problem,
			el(
				'div',
				{ class: 'mapping-table' },
				el(
					'table',
					{},
					el('thead', {}, el('tr', {}, el('th', {}, 'dataset joint'), el('th', {}, "this clip's joint"))),
					this.rows,
				),
			),
			this.unmapped,
			el('div', { class: 'mapping-actions' }, this.applyButton, automatic, save, load, this.fileInput),
		);
		this.life.append(layout.side, this.button);
		this.life.append(layout.overlay, this.element);

		this.life.listen(this.button, 'click', () => store.dispatch('openMapping'));
		this.life.listen(close, 'click', () => store.dispatch('closeMapping'));
		this.life.listen(this.applyButton, 'click', () => store.dispatch('applyMapping'));
		this.life.listen(automatic, 'click', () => store.dispatch('resetMapping'));
		this.life.listen(save, 'click', () => {
			const { source, draft } = store.getState().mapping;
			if (source !== null)
				download_text(mapping_document(source.signature, draft), `${source.name.replace(/\.bvh$/i, '')}.mapping.json`);
		});
		this.life.listen(load, 'click', () => this.fileInput.click());
		this.life.listen(this.fileInput, 'change', () => {
			const file = this.fileInput.files?.[0];
			this.fileInput.value = '';
			if (file !== undefined)
				void file.text().then((text) => store.dispatch('loadMappingFile', { text, file: file.name }));
		});
		this.life.listen(window, 'keydown', (event) => {
			if (event.key === 'Escape' && store.getState().mapping.open) store.dispatch('closeMapping');
		});

		this.life.subscribe(store, (state, previous) => {
			if (state.mapping !== previous.mapping) this.update(state);
			if (state.mapping.saved !== previous.mapping.saved) save_mappings(state.mapping.saved);
		});
		store.dispatch('setSavedMappings', { saved: read_mappings() });
		this.update(store.getState());
	}

	dispose(): void {
		this.life.dispose();
	}

	private update(state: AppState): void {
		const { source, open, draft, problem } = state.mapping;
		this.button.hidden = source === null;
		this.element.hidden = !open || source === null;
		if (source === null || !open) return;
		if (source !== this.shownSource) this.build(source.bvh.names, source.name);
		for (const [joint, select] of this.selects) select.value = draft[joint] ?? NONE;
		const used = new Set(Object.values(draft));
		const left = source.bvh.names.filter((n) => !used.has(n));
		this.unmapped.textContent = `Not mapped (${left.length}): ${left.join(', ') || 'none'}`;
		this.problem.hidden = problem === null;
		this.problem.textContent = problem ?? '';
		this.applyButton.disabled = problem !== null;
	}

	/** One row per dataset joint, its select listing this clip's joints. */
	private build(names: readonly string[], file: string): void {
		this.shownSource = this.store.getState().mapping.source;
		this.title.textContent = `Joint mapping: ${file}`;
		this.selects.clear();
		this.rows.replaceChildren(
			...dataset_joints().map((joint) => {
				const select = el(
					'select',
					{ 'aria-label': `joint for ${joint}`, 'data-joint': joint },
					el('option', { value: NONE }, '— none (training mean) —'),
					...names.map((n) => el('option', { value: n }, n)),
				);
				this.life.listen(select, 'change', () =>
					this.store.dispatch('setMappingJoint', { joint, source: select.value || null }),
				);
				this.selects.set(joint, select);
				return el('tr', {}, el('td', {}, joint), el('td', {}, select));
			}),
		);
	}
}

function read_mappings(): Record<string, Record<string, string>> {
	try {
		const saved = JSON.parse(localStorage.getItem(STORAGE_KEY) ?? '{}') as unknown;
		return typeof saved === 'object' && saved !== null ? (saved as Record<string, Record<string, string>>) : {};
	} catch {
		return {}; // an unreadable entry is a missing one: the names map again
	}
}

function save_mappings(saved: Record<string, Record<string, string>>): void {
	localStorage.setItem(STORAGE_KEY, JSON.stringify(saved));
}
