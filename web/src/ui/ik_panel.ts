/**
 * The IK mode: a toolbar toggle and a panel to pose the dataset skeleton by dragging
 * head, hand and foot targets (render/ik_view.ts draws them; ik/session.ts solves).
 *
 * Entering the mode pauses playback and starts from the current frame of the shown clip
 * (a loaded BVH of the dataset skeleton, or the mean pose when nothing is loaded). The
 * panel pins/unpins effectors, picks the solver (JDLS, MGIK-10, MGIK-100, GP, CCD; those
 * needing the prior tables are disabled with the reason while they are missing), toggles
 * the prior's mean-pose overlay, shows the last solve's stats, undoes/redoes every edit
 * (Ctrl+Z, Ctrl+Shift+Z) and exports the pose as BVH.
 *
 * On a clip (thesis fig. 5.6) the mode follows the playhead — scrub to a frame, pin and drag
 * there — and the clip section applies the posed offsets to the whole clip, blended in and
 * out over the chosen frames, or locks the feet during detected ground contacts
 * (ik/sequence.ts). The solve is spread over animation frames with a progress bar; the
 * edited clip replaces the shown one (store action `replaceClip`), undo/redo restore the
 * previous clip, and "Export clip BVH" writes the whole clip.
 */
import { load_manifest } from '../model/manifest';
import { IKView } from '../render/ik_view';
import type { Stage } from '../render/stage';
import { EFFECTOR_COUNT } from '../ik/chain';
import { GPPrior, load_ik_prior } from '../ik/prior';
import { type ClipMotion, CONTACT_DEFAULTS, DEFAULT_WINDOW_FRAMES, FOOT_L, type SequenceSolve } from '../ik/sequence';
import { type ClipEdit, EFFECTOR_LABELS, type FootLock, IKSession, type SolverName } from '../ik/session';
import { type Bvh, write_bvh } from '../skeleton/bvh';
import { type Clip, clip_from_poses } from '../skeleton/clip';
import { el } from './dom';
import { current_frame, shown_clip } from './state';
import type { Store } from './store';
import './ik_panel.css';

export interface IKHook {
	readonly active: boolean;
	readonly selected: number;
	readonly mask: number;
	readonly solver: string;
	readonly solves: number;
	readonly stats: { iterations: number; targetErrorCm: number; ms: number } | null;
	readonly logDensity: number | null;
	readonly error: string | null;
	readonly priorsLoaded: boolean;
	readonly choices: { name: string; available: boolean; reason: string }[];
	readonly frame: number; // the frame posed (0 without a clip)
	readonly frames: number; // of the clip being edited (1 without one)
	readonly busy: boolean; // a clip edit is solving
	readonly lastEdit: Omit<ClipEdit, 'contacts'> & { contacts?: number } | null;
	readonly clipStatus: string;
	targets(): number[];
	effectors(): number[];
	screenOf(i: number): { x: number; y: number } | null;
	/** World positions [J * 3] of every joint of the app's shown clip at `frame` (what replaced it, after an edit). */
	shownJoints(frame: number): number[];
}

declare global {
	interface Window {
		__motionLabIK?: IKHook;
	}
}

export class IKPanel {
	readonly button: HTMLButtonElement;
	readonly element: HTMLElement;
	private session: IKSession | null = null;
	private view: IKView | null = null;
	private priors: Promise<void> | null = null;
	private priorsLoaded = false;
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
	private readonly lockButton: HTMLButtonElement;
	private readonly clipExportButton: HTMLButtonElement;
	private readonly progress: HTMLProgressElement;
	private readonly clipStatus: HTMLElement;
	/** The clip edit solving across animation frames, if any. */
	private job: { solve: SequenceSolve; lock: FootLock | null; frame: number; selected: number } | null = null;
	private source: Clip | null = null; // the clip the mode started on
	private sourceMotion: ClipMotion | null = null; // the session's motion of it
	private published: Clip | null = null; // the clip last handed to the store
	private publishedVersion = -1;
	private syncing = false; // the panel itself is dispatching: ignore the echo
	private readonly abort = new AbortController();
	private readonly unsubscribe: () => void;
	private unsubscribeSession: (() => void) | null = null;

	constructor(toolbar: HTMLElement, parent: HTMLElement, private readonly store: Store, private readonly stage: Stage) {
		const signal = this.abort.signal;
		this.button = el('button', { type: 'button', class: 'ik-toggle', 'aria-pressed': 'false', title: 'Pose the skeleton by dragging head, hands and feet (inverse kinematics)' }, 'IK');
		toolbar.append(this.button);
		this.sourceLine = el('p', { class: 'detail ik-source' });
		this.rows = Array.from({ length: EFFECTOR_COUNT }, (_, i) => ({
			select: el('button', { type: 'button', class: 'ik-select', title: `Put the drag handle on the ${EFFECTOR_LABELS[i].toLowerCase()}` }, EFFECTOR_LABELS[i]),
			pin: el('input', { type: 'checkbox', class: 'ik-pin', 'aria-label': `pin ${EFFECTOR_LABELS[i].toLowerCase()}` }),
		}));
		this.solver = el('select', { class: 'ik-solver', 'aria-label': 'IK solver' });
		this.reason = el('p', { class: 'notice ik-reason', hidden: '' });
		this.ghost = el('input', { type: 'checkbox', class: 'ik-ghost', checked: '' });
		this.stats = el('dl', { class: 'ik-stats' });
		this.undoButton = el('button', { type: 'button', title: 'Undo (Ctrl+Z)' }, 'Undo');
		this.redoButton = el('button', { type: 'button', title: 'Redo (Ctrl+Shift+Z)' }, 'Redo');
		this.exportButton = el('button', { type: 'button', title: 'Download the pose as a one-frame BVH' }, 'Export BVH');
		const done = el('button', { type: 'button', title: 'Leave IK mode' }, 'Done');
		this.errorLine = el('p', { class: 'ik-error', role: 'alert', hidden: '' });
		const frames = String(DEFAULT_WINDOW_FRAMES);
		this.frameLine = el('p', { class: 'detail ik-frame' });
		this.before = el('input', { type: 'number', class: 'ik-before', min: '0', max: '600', step: '1', value: frames, 'aria-label': 'fade-in frames before the key frame' });
		this.after = el('input', { type: 'number', class: 'ik-after', min: '0', max: '600', step: '1', value: frames, 'aria-label': 'fade-out frames after the key frame' });
		this.applyButton = el('button', { type: 'button', class: 'ik-apply',
			title: 'Re-solve the clip: the pinned effectors\' offsets at this frame fade in over the frames before and out over the frames after (thesis fig. 5.6)' }, 'Apply to clip');
		const { heightCm, speedCm, minFrames } = CONTACT_DEFAULTS;
		this.lockButton = el('button', { type: 'button', class: 'ik-lock',
			title: `Keep the feet planted during ground contacts: ankle ≤ ${heightCm} cm above the clip's floor, moving ≤ ${speedCm} cm/frame at 30 fps, for ≥ ${minFrames} frames` }, 'Foot lock');
		this.clipExportButton = el('button', { type: 'button', class: 'ik-clip-export', title: 'Download the whole clip, edits applied, as BVH' }, 'Export clip BVH');
		this.progress = el('progress', { class: 'ik-progress', max: '1', value: '0', hidden: '' });
		this.clipStatus = el('p', { class: 'detail ik-clip-status', role: 'status' });
		this.clipSection = el('section', { class: 'ik-clip', 'aria-label': 'Clip editing', hidden: '' },
			el('h3', {}, 'Clip'),
			this.frameLine,
			el('div', { class: 'ik-window' },
				el('label', { title: 'Frames before the key frame over which the edit fades in' }, 'fade in ', this.before),
				el('label', { title: 'Frames after the key frame over which the edit fades out' }, 'out ', this.after),
				el('span', { class: 'detail' }, 'frames')),
			el('div', { class: 'ik-actions' }, this.applyButton, this.lockButton, this.clipExportButton),
			this.progress,
			this.clipStatus,
		);
		this.element = el('section', { class: 'panel ik-panel', 'aria-label': 'Inverse kinematics', hidden: '' },
			el('h2', {}, 'Inverse kinematics'),
			this.sourceLine,
			el('table', { class: 'ik-effectors' },
				el('thead', {}, el('tr', {}, el('th', {}, 'drag'), el('th', {}, 'pinned'))),
				el('tbody', {}, ...this.rows.map((r) => el('tr', {}, el('td', {}, r.select), el('td', {}, r.pin))))),
			el('label', { class: 'ik-solver-row' }, 'Solver ', this.solver),
			this.reason,
			el('label', { class: 'option' }, this.ghost, ' prior mean pose (ghost)'),
			this.stats,
			el('div', { class: 'ik-actions' }, this.undoButton, this.redoButton, this.exportButton, done),
			this.clipSection,
			this.errorLine,
		);
		parent.append(this.element);

		this.button.addEventListener('click', () => (this.session ? this.exit() : this.enter()), { signal });
		done.addEventListener('click', () => this.exit(), { signal });
		this.rows.forEach((r, i) => {
			r.select.addEventListener('click', () => this.view?.select(i), { signal });
			r.pin.addEventListener('change', () => {
				this.session?.setPinned(i, r.pin.checked);
				this.session?.solve();
			}, { signal });
		});
		this.solver.addEventListener('change', () => {
			this.session?.setSolver(this.solver.value as SolverName);
			this.session?.solve();
		}, { signal });
		this.ghost.addEventListener('change', () => {
			if (this.view) {
				this.view.ghostVisible = this.ghost.checked;
				this.view.update();
			}
		}, { signal });
		this.undoButton.addEventListener('click', () => this.job || this.session?.undo(), { signal });
		this.redoButton.addEventListener('click', () => this.job || this.session?.redo(), { signal });
		this.exportButton.addEventListener('click', () => this.session && this.download(this.session.toBvh(), 'ik-pose.bvh', 'Posed in Motion Lab (IK)'), { signal });
		this.applyButton.addEventListener('click', () => this.applyToClip(), { signal });
		this.lockButton.addEventListener('click', () => this.footLock(), { signal });
		this.clipExportButton.addEventListener('click', () => this.downloadClip(), { signal });
		window.addEventListener('keydown', (event) => {
			if (!this.session || this.job || !(event.ctrlKey || event.metaKey) || event.altKey) return;
			const key = event.key.toLowerCase();
			if (key === 'z' && !event.shiftKey) this.session.undo();
			else if ((key === 'z' && event.shiftKey) || key === 'y') this.session.redo();
			else return;
			event.preventDefault();
		}, { signal });
		this.unsubscribe = store.subscribe((state, previous) => {
			if (this.syncing) return;
			// the playhead moved: pose that frame (not while a clip edit solves: it would come back to its key frame)
			if (this.session && !this.job && this.session.frames > 1) this.session.setFrame(current_frame(state));
			if (shown_clip(state) === shown_clip(previous) && state.dataset === previous.dataset) return;
			// a newly loaded clip ends the edit of the old one (the edit's own clip does not)
			if (state.clip !== previous.clip && state.clip !== this.published) this.exit();
			this.updateButton();
		});
		this.updateButton();
		this.installHook();
	}

	get active(): boolean {
		return this.session !== null;
	}

	dispose(): void {
		this.exit();
		this.unsubscribe();
		this.abort.abort();
		this.button.remove();
		this.element.remove();
		delete window.__motionLabIK;
	}

	private updateButton(): void {
		const state = this.store.getState(), clip = shown_clip(state);
		const reason = state.dataset === null ? 'the dataset skeleton (skeleton.json) has not loaded'
			: clip?.encoded ? '' : 'the shown clip does not use the dataset skeleton';
		this.button.disabled = reason !== '' && this.session === null;
		this.button.title = reason ? `IK is unavailable: ${reason}` : 'Pose the skeleton by dragging head, hands and feet (inverse kinematics)';
	}

	/** Starts posing the shown clip's current frame (the mean pose when no clip is loaded). */
	private enter(): void {
		const state = this.store.getState(), clip = shown_clip(state), dataset = state.dataset;
		if (!dataset || !clip?.encoded || !state.reference) return;
		this.store.dispatch('pause');
		const session = new IKSession(dataset);
		// a loaded BVH or a decoded motion: the whole clip, posed at the playhead (the reference pose: one frame)
		session.startClip(clip.encoded.poses, clip.encoded.root0, current_frame(state), clip.frameTime);
		this.source = clip === state.reference ? null : clip;
		this.sourceMotion = session.motion;
		this.publishedVersion = session.clipVersion;
		this.published = state.clip;
		this.session = session;
		this.sourceLine.textContent = this.source ? `Posing ${clip.name}.` : 'Posing the dataset\'s mean pose (no clip loaded).';
		this.clipStatus.textContent = '';
		this.view = new IKView(this.stage, session, state.reference, 170);
		this.view.ghostVisible = this.ghost.checked;
		this.view.select(1); // the left hand: the most common first drag
		this.unsubscribeSession = session.subscribe(() => this.render());
		this.element.hidden = false;
		this.button.setAttribute('aria-pressed', 'true');
		this.loadPriors();
		this.render();
	}

	private exit(): void {
		if (!this.session) return;
		this.job = null; // a clip edit still solving is dropped: its animation-frame loop sees it gone
		this.progress.hidden = true;
		this.source = this.published = this.sourceMotion = null;
		this.unsubscribeSession?.();
		this.view?.dispose();
		this.view = null;
		this.session = null;
		this.element.hidden = true;
		this.button.setAttribute('aria-pressed', 'false');
		this.updateButton();
	}

	/** The manifest's ik_priors, once per page; MGIK and GP stay disabled with the reason if they fail. */
	private loadPriors(): void {
		const apply = (priors: Map<number, GPPrior>, reason: string): void => {
			this.loaded = { priors, reason };
			this.session?.setPriors(priors, reason);
		};
		if (this.loaded) {
			this.session?.setPriors(this.loaded.priors, this.loaded.reason);
			return;
		}
		this.priors ??= (async () => {
			const priors = new Map<number, GPPrior>();
			try {
				const manifest = await load_manifest(new URL('models/manifest.json', document.baseURI));
				if (manifest.ikPriors.length === 0) {
					apply(priors, 'no IK prior tables in the manifest (run `python -m training ikprior --data <cache>`)');
					return;
				}
				for (const entry of manifest.ikPriors) {
					const tables = await load_ik_prior(entry, manifest.url);
					priors.set(tables.clusters, new GPPrior(tables));
				}
				apply(priors, '');
			} catch (error) {
				apply(new Map(), `the IK prior tables failed to load: ${(error as Error).message}`);
			} finally {
				this.priorsLoaded = true;
			}
		})();
	}

	private loaded: { priors: Map<number, GPPrior>; reason: string } | null = null;

	private render(): void {
		const s = this.session;
		if (!s) return;
		this.sync(s);
		const busy = this.job !== null;
		this.rows.forEach((r, i) => {
			r.pin.checked = s.pinned(i);
			r.pin.disabled = busy;
			r.select.classList.toggle('selected', this.view?.selected === i);
			r.select.setAttribute('aria-pressed', String(this.view?.selected === i));
		});
		const choices = s.choices();
		if (this.solver.options.length !== choices.length) {
			this.solver.replaceChildren(...choices.map((c) => el('option', { value: c.name }, c.name)));
		}
		choices.forEach((c, k) => {
			const option = this.solver.options[k];
			option.disabled = !c.available;
			option.title = c.available ? '' : c.reason;
			option.textContent = c.available ? c.name : `${c.name} (unavailable)`;
		});
		this.solver.value = s.solver;
		this.solver.disabled = busy;
		const missing = choices.filter((c) => !c.available);
		this.reason.hidden = missing.length === 0;
		this.reason.textContent = missing.length ? `${missing.map((c) => c.name).join(', ')} disabled: ${missing[0].reason}.` : '';
		const st = s.stats;
		const entries: [string, string][] = [
			['target error', st ? `${st.targetErrorCm.toFixed(2)} cm${st.converged ? '' : ' (not reached)'}` : '–'],
			['solve', st ? `${st.ms.toFixed(2)} ms · ${st.iterations} iteration${st.iterations === 1 ? '' : 's'} · ${st.solver}` : '–'],
			['prior log-density', s.logDensity === null ? '–' : s.logDensity.toFixed(1)],
		];
		this.stats.replaceChildren(...entries.flatMap(([k, v]) => [el('dt', {}, k), el('dd', { class: `ik-${k.split(' ')[0]}` }, v)]));
		this.undoButton.disabled = busy || !s.canUndo;
		this.redoButton.disabled = busy || !s.canRedo;
		this.errorLine.hidden = s.error === null;
		this.errorLine.textContent = s.error ?? '';

		this.clipSection.hidden = s.frames < 2;
		if (s.frames >= 2) {
			this.frameLine.textContent = `Key frame ${s.frame + 1} of ${s.frames}: scrub to choose it, pin and drag here.`;
			this.applyButton.disabled = busy || s.mask === 0;
			this.applyButton.title = s.mask === 0 ? 'Pin or drag an effector first: the edit moves the pinned effectors'
				: 'Re-solve the clip: the pinned effectors\' offsets at this frame fade in over the frames before and out over the frames after (thesis fig. 5.6)';
			this.lockButton.disabled = busy;
			this.clipExportButton.disabled = busy;
			this.before.disabled = this.after.disabled = busy;
		}
	}

	/**
	 * Keeps the app in step with the session: an undo/redo may have moved the key frame (seek
	 * the playhead there) or changed the clip (it replaces the shown one).
	 */
	private sync(s: IKSession): void {
		if (!this.source) return;
		this.syncing = true;
		try {
			if (s.clipVersion !== this.publishedVersion) {
				this.publishedVersion = s.clipVersion;
				// undone back to the start: the very clip that was shown
				this.published = s.motion === this.sourceMotion ? this.source : this.editedClip(s);
				this.store.dispatch('replaceClip', { clip: this.published });
			}
			if (current_frame(this.store.getState()) !== s.frame) this.store.dispatch('seek', { frame: s.frame });
		} finally {
			this.syncing = false;
		}
	}

	/** The session's clip as a Clip for the store: the source's name, frame time and start. */
	private editedClip(s: IKSession): Clip {
		const dataset = this.store.getState().dataset!, motion = s.motion!, source = this.source!;
		const clip = clip_from_poses(dataset, motion.poses, motion.root0, `${source.name.replace(/ \(IK edit\)$/, '')} (IK edit)`);
		return { ...clip, frameTime: source.frameTime };
	}

	/** Sequence edit (thesis fig. 5.6) over the window the inputs set. */
	private applyToClip(): void {
		const s = this.session;
		if (!s || this.job) return;
		let solve: SequenceSolve;
		try {
			solve = s.editClip(frame_count(this.before), frame_count(this.after));
		} catch (error) {
			this.clipStatus.textContent = (error as Error).message;
			return;
		}
		this.runJob(solve, null);
	}

	private footLock(): void {
		const s = this.session;
		if (!s || this.job) return;
		const lock = s.footLock();
		if (lock.contacts.length === 0) {
			const { heightCm, speedCm, minFrames } = CONTACT_DEFAULTS;
			this.clipStatus.textContent = `Foot lock: 0 contacts found (ankle ≤ ${heightCm} cm above the clip's floor, ≤ ${speedCm} cm/frame at 30 fps, ≥ ${minFrames} frames); the clip is unchanged.`;
			return;
		}
		this.runJob(lock.job, lock);
	}

	/** Solves a clip edit in slices of ~8 ms per animation frame, so the page stays responsive; then commits it. */
	private runJob(solve: SequenceSolve, lock: FootLock | null): void {
		const s = this.session!;
		const job = { solve, lock, frame: s.frame, selected: this.view?.selected ?? -1 };
		this.job = job;
		this.view?.select(-1); // no drags while the clip is re-solved
		this.progress.hidden = false;
		this.progress.value = 0;
		this.render();
		const slice = (): void => {
			if (this.job !== job) return; // left IK mode meanwhile
			const done = solve.step(8);
			this.progress.value = solve.progress;
			this.clipStatus.textContent = `${lock ? 'Locking feet' : 'Re-solving'}: frame ${solve.solved} of ${solve.total}…`;
			if (!done) {
				requestAnimationFrame(slice);
				return;
			}
			this.job = null;
			this.progress.hidden = true;
			this.view?.select(job.selected);
			try {
				s.commitClip(solve, lock ?? undefined);
				this.clipStatus.textContent = describe_edit(s.lastEdit, s.solver);
			} catch (error) {
				this.clipStatus.textContent = (error as Error).message;
			}
			this.render();
		};
		requestAnimationFrame(slice);
	}

	private downloadClip(): void {
		if (!this.session || this.job) return;
		const stem = (this.source?.name ?? 'ik').replace(/ \(IK edit\)$/, '').replace(/\.bvh$/i, '');
		this.download(this.session.clipBvh(), `${stem}-ik.bvh`, 'Edited in Motion Lab (IK)');
	}

	private download(bvh: Bvh, name: string, comment: string): void {
		const text = write_bvh(bvh, comment);
		const link = el('a', { href: URL.createObjectURL(new Blob([text], { type: 'text/plain' })), download: name });
		document.body.append(link);
		link.click();
		link.remove();
		setTimeout(() => URL.revokeObjectURL(link.href), 1000);
	}

	private installHook(): void {
		const panel = this;
		window.__motionLabIK = {
			get active() { return panel.session !== null; },
			get selected() { return panel.view?.selected ?? -1; },
			get mask() { return panel.session?.mask ?? 0; },
			get solver() { return panel.session?.solver ?? ''; },
			get solves() { return panel.session?.solves ?? 0; },
			get stats() { return panel.session?.stats ?? null; },
			get logDensity() { return panel.session?.logDensity ?? null; },
			get error() { return panel.session?.error ?? null; },
			get priorsLoaded() { return panel.priorsLoaded; },
			get choices() { return panel.session?.choices() ?? []; },
			get frame() { return panel.session?.frame ?? 0; },
			get frames() { return panel.session?.frames ?? 1; },
			get busy() { return panel.job !== null; },
			get lastEdit() {
				const e = panel.session?.lastEdit;
				return e ? { ...e, contacts: e.contacts?.length } : null;
			},
			get clipStatus() { return panel.clipStatus.textContent ?? ''; },
			targets: () => Array.from(panel.session?.targets ?? []),
			effectors: () => Array.from(panel.session?.effectors ?? []),
			screenOf: (i: number) => panel.view?.screenOf(i) ?? null,
			shownJoints: (frame: number) => {
				const clip = shown_clip(panel.store.getState());
				if (!clip || frame < 0 || frame >= clip.frames) return [];
				const n = 3 * clip.skeleton.names.length;
				return Array.from(clip.positions.subarray(frame * n, (frame + 1) * n));
			},
		};
	}
}

/** A window input's value as a whole number of frames (empty or invalid: 0). */
function frame_count(input: HTMLInputElement): number {
	const value = Math.round(Number(input.value));
	return Number.isFinite(value) ? Math.max(0, Math.min(600, value)) : 0;
}

/** One line about the last clip edit. */
function describe_edit(edit: ClipEdit | null, solver: string): string {
	if (!edit) return '';
	const span = edit.first < 0 ? 'no frames' : `frames ${edit.first + 1}–${edit.last + 1}`;
	const took = `${edit.ms.toFixed(0)} ms, worst target error ${edit.worstErrorCm.toFixed(2)} cm`;
	if (edit.kind === 'sequence') return `Applied to ${span} (${edit.frames} re-solved with ${solver}; ${took}).`;
	const contacts = edit.contacts ?? [];
	const left = contacts.filter((c) => c.effector === FOOT_L).length, right = contacts.length - left;
	return `Foot lock: ${contacts.length} contact${contacts.length === 1 ? '' : 's'} locked (left ${left}, right ${right}); ` +
		`foot slide during contacts ${edit.slideBeforeCm!.toFixed(1)} → ${edit.slideAfterCm!.toFixed(1)} cm; ${edit.frames} frames re-solved with ${solver} (${took}).`;
}
