/**
 * The IK mode's panel: a toolbar toggle and the controls to pose the dataset skeleton by
 * dragging head, hand and foot targets. It dispatches actions (ik/ik_actions.ts) and shows
 * `state.ik`; the session lives in ik/controller.ts, the gizmos in render/ik_view.ts.
 *
 * Pose tools: pin/unpin each effector and put the drag handle on it, pick the solver (JDLS,
 * MGIK-10, MGIK-100, GP, CCD; those needing the prior tables are disabled with the reason
 * while they are missing), the prior's mean-pose overlay (ghost), the last solve's stats,
 * undo/redo of every edit (Ctrl+Z, Ctrl+Shift+Z) and the pose as BVH.
 *
 * On a clip (thesis fig. 5.6) the mode follows the playhead — scrub to a frame, pin and drag
 * there — and the clip section applies the posed offsets to the whole clip, blended in and
 * out over the chosen frames, or locks the feet during detected ground contacts
 * (ik/sequence.ts), with a progress bar while it solves; "Export clip BVH" writes the whole clip.
 * On a model's decode, "Solve through the model" finds the code that meets the pins, and the
 * *live* option makes drags do so as they move (ui/ik/controller.ts runLive); the pins such a
 * solve met at other frames stay in its later solves, listed with a button to remove each.
 */
import { EFFECTOR_COUNT, FOOT_L } from '../../ik/chain';
import { CONTACT_DEFAULTS } from '../../ik/sequence';
import type { ClipEdit, SolverName } from '../../ik/session';
import { el } from '../dom';
import { Lifecycle } from '../lifecycle';
import type { AppState } from '../state';
import type { Store } from '../store';
import { ik_unavailable } from './ik_actions';
import type { IKState } from './ik_state';
import './ik.css';

/** The effectors as the panel names them, in EFFECTOR_NAMES order (Head, Hand_L, Hand_R, Foot_L, Foot_R). */
const EFFECTOR_LABELS = ['Head', 'Left hand', 'Right hand', 'Left foot', 'Right foot'] as const satisfies {
	length: typeof EFFECTOR_COUNT;
};
const TOGGLE_TITLE = 'Pose the skeleton by dragging head, hands and feet (inverse kinematics)';
const LATENT_TITLE =
	'Solve through the model: find the code whose decoded motion meets the pinned targets at this frame, so the whole motion changes with it and stays a motion of the model (latent-space IK)';
const LIVE_TITLE =
	'While you drag, solve through the model: the code moves so the decoded motion follows the target, refined when you let go (one undo step)';
const COMPARE_TITLE =
	'After a solve through the model, draw beside it what Apply to clip (the selected per-frame solver, the fade-in and out frames above) makes of the same pins at this frame, from the same start';
const APPLY_TITLE =
	"Re-solve the clip: the pinned effectors' offsets at this frame fade in over the frames before and out over the frames after (thesis fig. 5.6)";

/** One line about the last clip edit. */
function describe_edit(edit: ClipEdit | null): string {
	if (!edit) return '';
	const span = edit.first < 0 ? 'no frames' : `frames ${edit.first + 1}–${edit.last + 1}`;
	const took = `${edit.ms.toFixed(0)} ms, worst target error ${edit.worstErrorCm.toFixed(2)} cm`;
	if (edit.kind === 'sequence') return `Applied to ${span} (${edit.frames} re-solved with ${edit.solver}; ${took}).`;
	if (edit.kind === 'latent')
		return `Solved through ${edit.solver}: all ${edit.frames} frames re-decoded from the code that meets the pins (${took}).`;
	const contacts = edit.contacts ?? [];
	const left = contacts.filter((c) => c.effector === FOOT_L).length,
		right = contacts.length - left;
	return (
		`Foot lock: ${contacts.length} contact${contacts.length === 1 ? '' : 's'}${edit.contactsOfSource ? ' of the decode before solving through the model' : ''} locked (left ${left}, right ${right}); ` +
		`foot slide during contacts ${edit.slideBeforeCm!.toFixed(1)} → ${edit.slideAfterCm!.toFixed(1)} cm; ${edit.frames} frames re-solved with ${edit.solver} (${took}).`
	);
}

/** The clip section's status line: a running edit's progress, a request's notice, or the last edit. */
export function clip_status(ik: IKState): string {
	if (ik.job?.kind === 'latent') return `Solving through the model: ${ik.job.solved} tries…`;
	if (ik.job?.kind === 'live') return 'Solving through the model as you drag; it refines when you let go…';
	if (ik.job !== null)
		return `${ik.job.kind === 'foot-lock' ? 'Locking feet' : 'Re-solving'}: frame ${ik.job.solved} of ${ik.job.total}…`;
	return ik.notice ?? describe_edit(ik.session?.lastEdit ?? null);
}

export class IKPanel {
	readonly button: HTMLButtonElement;
	readonly element: HTMLElement;
	private readonly sourceLine: HTMLElement;
	private readonly rows: { select: HTMLButtonElement; pin: HTMLInputElement }[];
	private readonly solver: HTMLSelectElement;
	private readonly reason: HTMLElement;
	private readonly ghost: HTMLInputElement;
	private readonly stats: HTMLElement;
	private readonly undoButton: HTMLButtonElement;
	private readonly redoButton: HTMLButtonElement;
	private readonly exportButton: HTMLButtonElement;
	private readonly errorLine: HTMLElement;
	private readonly clipSection: HTMLElement;
	private readonly frameLine: HTMLElement;
	private readonly before: HTMLInputElement;
	private readonly after: HTMLInputElement;
	private readonly applyButton: HTMLButtonElement;
	private readonly latentButton: HTMLButtonElement;
	private readonly live: HTMLInputElement;
	private readonly keptList: HTMLElement; // the pins the model's motion keeps at other frames, each removable
	private readonly compare: HTMLInputElement;
	private keptShown = ''; // what the kept list shows (frames, effectors and busy), so a drag's updates do not rebuild it
	private readonly liveLabel: HTMLElement;
	private readonly codeRow: HTMLElement; // the last solve through the model: its code as text, to copy into Explore
	private readonly codeText: HTMLInputElement;
	private readonly copyButton: HTMLButtonElement;
	private readonly lockButton: HTMLButtonElement;
	private readonly clipExportButton: HTMLButtonElement;
	private readonly ownExportButton: HTMLButtonElement;
	private readonly progress: HTMLProgressElement;
	private readonly clipStatus: HTMLElement;
	private readonly life = new Lifecycle();

	constructor(toolbar: HTMLElement, parent: HTMLElement, store: Store) {
		const dispatch = store.dispatch.bind(store) as Store['dispatch'];
		this.button = el(
			'button',
			{ type: 'button', class: 'ik-toggle', 'aria-pressed': 'false', title: TOGGLE_TITLE },
			'IK',
		);
		this.life.append(toolbar, this.button);
		this.sourceLine = el('p', { class: 'detail ik-source' });
		this.rows = Array.from({ length: EFFECTOR_COUNT }, (_, i) => ({
			select: el(
				'button',
				{ type: 'button', class: 'ik-select', title: `Put the drag handle on the ${EFFECTOR_LABELS[i].toLowerCase()}` },
				EFFECTOR_LABELS[i],
			),
			pin: el('input', { type: 'checkbox', class: 'ik-pin', 'aria-label': `pin ${EFFECTOR_LABELS[i].toLowerCase()}` }),
		}));
		this.solver = el('select', { class: 'ik-solver', 'aria-label': 'IK solver' });
		this.reason = el('p', { class: 'notice ik-reason', hidden: '' });
		this.ghost = el('input', { type: 'checkbox', class: 'ik-ghost' });
		this.stats = el('dl', { class: 'ik-stats' });
		this.undoButton = el('button', { type: 'button', title: 'Undo (Ctrl+Z)' }, 'Undo');
		this.redoButton = el('button', { type: 'button', title: 'Redo (Ctrl+Shift+Z)' }, 'Redo');
		this.exportButton = el('button', { type: 'button', title: 'Download the pose as a one-frame BVH' }, 'Export BVH');
		const done = el('button', { type: 'button', title: 'Leave IK mode' }, 'Done');
		this.errorLine = el('p', { class: 'ik-error', role: 'alert', hidden: '' });
		this.frameLine = el('p', { class: 'detail ik-frame' });
		this.before = el('input', {
			type: 'number',
			class: 'ik-before',
			min: '0',
			max: '600',
			step: '1',
			'aria-label': 'fade-in frames before the key frame',
		});
		this.after = el('input', {
			type: 'number',
			class: 'ik-after',
			min: '0',
			max: '600',
			step: '1',
			'aria-label': 'fade-out frames after the key frame',
		});
		this.applyButton = el('button', { type: 'button', class: 'ik-apply', title: APPLY_TITLE }, 'Apply to clip');
		this.latentButton = el(
			'button',
			{ type: 'button', class: 'ik-latent', title: LATENT_TITLE },
			'Solve through the model',
		);
		this.live = el('input', { type: 'checkbox', class: 'ik-live' });
		this.liveLabel = el(
			'label',
			{ class: 'option ik-live-row', title: LIVE_TITLE },
			this.live,
			' live: drags solve through the model',
		);
		const { heightCm, speedCm, minFrames } = CONTACT_DEFAULTS;
		this.lockButton = el(
			'button',
			{
				type: 'button',
				class: 'ik-lock',
				title:
					`Keep the feet planted during ground contacts: ankle ≤ ${heightCm} cm above its foot's floor, moving ≤ ${speedCm} cm/frame horizontally at 30 fps, for ≥ ${minFrames} frames. ` +
					'After a solve through the model: the contacts of the decode it began from, where the solved feet slide',
			},
			'Foot lock',
		);
		this.clipExportButton = el(
			'button',
			{ type: 'button', class: 'ik-clip-export', title: 'Download the whole clip, edits applied, as BVH' },
			'Export clip BVH',
		);
		this.ownExportButton = el(
			'button',
			{
				type: 'button',
				class: 'ik-own-export',
				hidden: '',
				title:
					'Download the whole clip, edits applied, on the skeleton it came with (its frame rate, units and up axis)',
			},
			'Export on own skeleton',
		);
		this.codeText = el('input', {
			type: 'text',
			class: 'ik-code',
			readonly: '',
			'aria-label': 'code of the motion solved through the model',
		});
		this.copyButton = el(
			'button',
			{
				type: 'button',
				class: 'ik-copy-code',
				title: "Copy the solved code: paste it into Explore's code box to decode this motion there",
			},
			'Copy code',
		);
		this.codeRow = el('div', { class: 'ik-code-row', hidden: '' }, this.codeText, this.copyButton);
		this.compare = el('input', { type: 'checkbox', class: 'ik-compare' });
		const compareLabel = el(
			'label',
			{ class: 'option', title: COMPARE_TITLE },
			this.compare,
			' beside: the per-frame edit (grey)',
		);
		this.keptList = el('ul', { class: 'ik-kept', 'aria-label': 'Pins kept at other frames', hidden: '' });
		this.progress = el('progress', { class: 'ik-progress', max: '1', value: '0', hidden: '' });
		this.clipStatus = el('p', { class: 'detail ik-clip-status', role: 'status' });
		this.clipSection = el(
			'section',
			{ class: 'ik-clip', 'aria-label': 'Clip editing', hidden: '' },
			el('h3', {}, 'Clip'),
			this.frameLine,
			el(
				'div',
				{ class: 'ik-window' },
				el('label', { title: 'Frames before the key frame over which the edit fades in' }, 'fade in ', this.before),
				el('label', { title: 'Frames after the key frame over which the edit fades out' }, 'out ', this.after),
				el('span', { class: 'detail' }, 'frames'),
			),
			el(
				'div',
				{ class: 'ik-actions' },
				this.applyButton,
				this.latentButton,
				this.lockButton,
				this.clipExportButton,
				this.ownExportButton,
			),
			this.liveLabel,
			compareLabel,
			this.keptList,
			this.progress,
			this.clipStatus,
			this.codeRow,
		);
		this.element = el(
			'section',
			{ class: 'panel side-panel ik-panel', 'aria-label': 'Inverse kinematics', hidden: '' },
			el('h2', {}, 'Inverse kinematics'),
			this.sourceLine,
			el(
				'table',
				{ class: 'ik-effectors' },
				el('thead', {}, el('tr', {}, el('th', {}, 'drag'), el('th', {}, 'pinned'))),
				el('tbody', {}, ...this.rows.map((r) => el('tr', {}, el('td', {}, r.select), el('td', {}, r.pin)))),
			),
			el('label', { class: 'ik-solver-row' }, 'Solver ', this.solver),
			this.reason,
			el('label', { class: 'option' }, this.ghost, ' prior mean pose (ghost)'),
			this.stats,
			el('div', { class: 'ik-actions' }, this.undoButton, this.redoButton, this.exportButton, done),
			this.clipSection,
			this.errorLine,
		);
		this.life.append(parent, this.element);

		this.life.listen(this.button, 'click', () => dispatch('toggleIK'));
		this.life.listen(done, 'click', () => dispatch('closeIK'));
		this.rows.forEach((r, i) => {
			this.life.listen(r.select, 'click', () => dispatch('ikSelect', { effector: i }));
			this.life.listen(r.pin, 'change', () => dispatch('ikPin', { effector: i, pinned: r.pin.checked }));
		});
		this.life.listen(this.solver, 'change', () => dispatch('ikSetSolver', { solver: this.solver.value as SolverName }));
		this.life.listen(this.ghost, 'change', () => dispatch('ikSetGhost', { ghost: this.ghost.checked }));
		this.life.listen(this.undoButton, 'click', () => dispatch('ikUndo'));
		this.life.listen(this.redoButton, 'click', () => dispatch('ikRedo'));
		this.life.listen(this.exportButton, 'click', () => dispatch('ikExportPose'));
		// every keystroke, so a value typed and not yet committed (no blur) is the one applied
		this.life.listen(this.before, 'input', () => dispatch('ikSetWindow', { before: Number(this.before.value) }));
		this.life.listen(this.after, 'input', () => dispatch('ikSetWindow', { after: Number(this.after.value) }));
		this.life.listen(this.applyButton, 'click', () => dispatch('ikApplyToClip'));
		this.life.listen(this.latentButton, 'click', () => dispatch('ikApplyLatent'));
		this.life.listen(this.live, 'change', () => dispatch('ikSetLive', { live: this.live.checked }));
		this.life.listen(this.compare, 'change', () => dispatch('ikSetCompare', { compare: this.compare.checked }));
		this.life.listen(this.keptList, 'click', (event) => {
			const button = (event.target as HTMLElement).closest('button');
			if (button === null) return;
			dispatch('ikRemoveConstraint', {
				frame: Number(button.dataset.frame),
				effector: Number(button.dataset.effector),
			});
		});
		this.life.listen(this.copyButton, 'click', () => void this.copyCode());
		this.life.listen(this.lockButton, 'click', () => dispatch('ikFootLock'));
		this.life.listen(this.clipExportButton, 'click', () => dispatch('ikExportClip'));
		this.life.listen(this.ownExportButton, 'click', () => dispatch('ikExportClipOwn'));
		this.life.listen(window, 'keydown', (event) => {
			if (!store.getState().ik.active || !(event.ctrlKey || event.metaKey) || event.altKey) return;
			const key = event.key.toLowerCase();
			if (key === 'z' && !event.shiftKey) dispatch('ikUndo');
			else if ((key === 'z' && event.shiftKey) || key === 'y') dispatch('ikRedo');
			else return;
			event.preventDefault();
		});
		this.life.follow(store, (state, previous) => this.update(state, previous));
	}

	dispose(): void {
		this.life.dispose();
	}

	private update(state: AppState, previous: AppState | null): void {
		const ik = state.ik;
		const unavailable = ik_unavailable(state);
		this.button.disabled = unavailable !== '' && !ik.active;
		this.button.title = unavailable && !ik.active ? `IK is unavailable: ${unavailable}` : TOGGLE_TITLE;
		if (previous !== null && ik === previous.ik) return;
		this.button.setAttribute('aria-pressed', String(ik.active));
		this.element.hidden = !ik.active;
		this.ghost.checked = ik.ghost;
		show_number(this.before, ik.before);
		show_number(this.after, ik.after);
		const s = ik.session;
		if (!ik.active || s === null) return;

		const busy = ik.job !== null;
		this.sourceLine.textContent =
			s.source !== null ? `Posing ${s.source}.` : "Posing the dataset's mean pose (no clip loaded).";
		this.rows.forEach((r, i) => {
			r.pin.checked = ((s.mask >> i) & 1) === 1;
			r.pin.disabled = busy;
			r.select.classList.toggle('selected', ik.selected === i);
			r.select.setAttribute('aria-pressed', String(ik.selected === i));
		});
		if (this.solver.options.length !== s.choices.length) {
			this.solver.replaceChildren(...s.choices.map((c) => el('option', { value: c.name }, c.name)));
		}
		s.choices.forEach((c, k) => {
			const option = this.solver.options[k];
			option.disabled = !c.available;
			option.title = c.available ? '' : c.reason;
			option.textContent = c.available ? c.name : `${c.name} (unavailable)`;
		});
		this.solver.value = s.solver;
		this.solver.disabled = busy;
		const missing = s.choices.filter((c) => !c.available);
		this.reason.hidden = missing.length === 0;
		this.reason.textContent = missing.length
			? `${missing.map((c) => c.name).join(', ')} disabled: ${missing[0].reason}.`
			: '';
		const st = s.stats;
		const entries: [string, string][] = [
			['target error', st ? `${st.targetErrorCm.toFixed(2)} cm${st.converged ? '' : ' (not reached)'}` : '–'],
			[
				'solve',
				st
					? `${st.ms.toFixed(2)} ms · ${st.iterations} iteration${st.iterations === 1 ? '' : 's'} · ${st.solver}`
					: '–',
			],
			['prior log-density', s.logDensity === null ? '–' : s.logDensity.toFixed(1)],
		];
		this.stats.replaceChildren(
			...entries.flatMap(([k, v]) => [el('dt', {}, k), el('dd', { class: `ik-${k.split(' ')[0]}` }, v)]),
		);
		this.undoButton.disabled = busy || !s.canUndo;
		this.redoButton.disabled = busy || !s.canRedo;
		this.exportButton.disabled = busy;
		this.errorLine.hidden = s.error === null;
		this.errorLine.textContent = s.error ?? '';

		this.clipSection.hidden = s.frames < 2;
		this.frameLine.textContent = `Key frame ${s.frame + 1} of ${s.frames}: scrub to choose it, pin and drag here.`;
		this.applyButton.disabled = busy || s.mask === 0;
		this.applyButton.title =
			s.mask === 0 ? 'Pin or drag an effector first: the edit moves the pinned effectors' : APPLY_TITLE;
		this.latentButton.disabled = busy || s.mask === 0 || s.latent !== '';
		this.latentButton.title =
			s.latent !== ''
				? `Unavailable: ${s.latent}`
				: s.mask === 0
					? 'Pin or drag an effector first: the solve meets the pinned targets'
					: LATENT_TITLE;
		this.showKept(s.kept, busy);
		this.live.checked = ik.live;
		this.compare.checked = ik.compare;
		this.live.disabled = busy || (s.latent !== '' && !ik.live);
		this.liveLabel.title = s.latent !== '' ? `Drags pose this frame alone: ${s.latent}` : LIVE_TITLE;
		this.lockButton.disabled = this.clipExportButton.disabled = this.ownExportButton.disabled = busy;
		this.ownExportButton.hidden = !s.ownSkeleton;
		this.before.disabled = this.after.disabled = busy;
		this.progress.hidden = !busy || ik.job?.kind === 'live'; // a live drag has nothing to count: it lasts as long as the drag
		this.progress.value = ik.job?.progress ?? 0;
		this.clipStatus.textContent = clip_status(ik);
		const codeText = s.lastEdit?.kind === 'latent' ? (s.lastEdit.codeText ?? '') : '';
		this.codeRow.hidden = codeText === '';
		this.codeText.value = codeText;
	}

	/** The pins kept at other frames: "Kept at frame 31: left hand [Remove]", one row each. */
	private showKept(kept: { frame: number; effector: number }[], busy: boolean): void {
		const key = `${busy} ${kept.map((p) => `${p.frame}:${p.effector}`).join(' ')}`;
		if (key === this.keptShown) return;
		this.keptShown = key;
		this.keptList.hidden = kept.length === 0;
		this.keptList.replaceChildren(
			...kept.map(({ frame, effector }) => {
				const name = EFFECTOR_LABELS[effector].toLowerCase();
				return el(
					'li',
					{},
					`Kept at frame ${frame + 1}: ${name} `,
					el(
						'button',
						{
							type: 'button',
							'data-frame': String(frame),
							'data-effector': String(effector),
							'aria-label': `remove the ${name} pin at frame ${frame + 1}`,
							title: 'Remove this pin: the motion is solved again, from the one IK started on, without it',
							...(busy ? { disabled: '' } : {}),
						},
						'Remove',
					),
				);
			}),
		);
	}

	private async copyCode(): Promise<void> {
		this.codeText.select();
		try {
			await navigator.clipboard.writeText(this.codeText.value);
		} catch {
			// No clipboard permission: the text is selected in the box for Ctrl+C.
		}
	}
}

/** Shows `value` in a number input, unless the user is typing there. */
function show_number(input: HTMLInputElement, value: number): void {
	if (document.activeElement !== input && input.value !== String(value)) input.value = String(value);
}
