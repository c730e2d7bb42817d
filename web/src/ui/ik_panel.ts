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
 */
import { load_manifest } from '../model/manifest';
import { IKView } from '../render/ik_view';
import type { Stage } from '../render/stage';
import { EFFECTOR_COUNT } from '../ik/chain';
import { GPPrior, load_ik_prior } from '../ik/prior';
import { EFFECTOR_LABELS, IKSession, type SolverName } from '../ik/session';
import { write_bvh } from '../skeleton/bvh';
import { decode } from '../skeleton/pose';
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
	targets(): number[];
	effectors(): number[];
	screenOf(i: number): { x: number; y: number } | null;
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
	private readonly source: HTMLElement;
	private readonly rows: { select: HTMLButtonElement; pin: HTMLInputElement }[];
	private readonly solver: HTMLSelectElement;
	private readonly reason: HTMLElement;
	private readonly ghost: HTMLInputElement;
	private readonly stats: HTMLElement;
	private readonly undoButton: HTMLButtonElement;
	private readonly redoButton: HTMLButtonElement;
	private readonly exportButton: HTMLButtonElement;
	private readonly errorLine: HTMLElement;
	private readonly abort = new AbortController();
	private readonly unsubscribe: () => void;
	private unsubscribeSession: (() => void) | null = null;

	constructor(toolbar: HTMLElement, parent: HTMLElement, private readonly store: Store, private readonly stage: Stage) {
		const signal = this.abort.signal;
		this.button = el('button', { type: 'button', class: 'ik-toggle', 'aria-pressed': 'false', title: 'Pose the skeleton by dragging head, hands and feet (inverse kinematics)' }, 'IK');
		toolbar.append(this.button);
		this.source = el('p', { class: 'detail ik-source' });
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
		this.element = el('section', { class: 'panel ik-panel', 'aria-label': 'Inverse kinematics', hidden: '' },
			el('h2', {}, 'Inverse kinematics'),
			this.source,
			el('table', { class: 'ik-effectors' },
				el('thead', {}, el('tr', {}, el('th', {}, 'drag'), el('th', {}, 'pinned'))),
				el('tbody', {}, ...this.rows.map((r) => el('tr', {}, el('td', {}, r.select), el('td', {}, r.pin))))),
			el('label', { class: 'ik-solver-row' }, 'Solver ', this.solver),
			this.reason,
			el('label', { class: 'option' }, this.ghost, ' prior mean pose (ghost)'),
			this.stats,
			el('div', { class: 'ik-actions' }, this.undoButton, this.redoButton, this.exportButton, done),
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
		this.undoButton.addEventListener('click', () => this.session?.undo(), { signal });
		this.redoButton.addEventListener('click', () => this.session?.redo(), { signal });
		this.exportButton.addEventListener('click', () => this.download(), { signal });
		window.addEventListener('keydown', (event) => {
			if (!this.session || !(event.ctrlKey || event.metaKey) || event.altKey) return;
			const key = event.key.toLowerCase();
			if (key === 'z' && !event.shiftKey) this.session.undo();
			else if ((key === 'z' && event.shiftKey) || key === 'y') this.session.redo();
			else return;
			event.preventDefault();
		}, { signal });
		this.unsubscribe = store.subscribe((state, previous) => {
			if (shown_clip(state) === shown_clip(previous) && state.dataset === previous.dataset) return;
			if (state.clip !== previous.clip) this.exit(); // a newly loaded clip ends the edit of the old one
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
		const frame = current_frame(state), spec = dataset.spec, dim = spec.dim, joints = spec.skeleton.names.length, h = spec.hips;
		const { poses, root0 } = clip.encoded;
		const [rotations, translations] = decode(spec, poses.subarray(0, (frame + 1) * dim), root0); // up to this frame's root
		const session = new IKSession(dataset);
		session.start(poses.subarray(frame * dim, (frame + 1) * dim),
			rotations.subarray(4 * (frame * joints + h), 4 * (frame * joints + h) + 4),
			translations.subarray(3 * (frame * joints + h), 3 * (frame * joints + h) + 3));
		this.session = session;
		this.source.textContent = state.clip ? `Posing frame ${frame + 1} of ${clip.name}.` : 'Posing the dataset\'s mean pose (no clip loaded).';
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
		this.rows.forEach((r, i) => {
			r.pin.checked = s.pinned(i);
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
		this.undoButton.disabled = !s.canUndo;
		this.redoButton.disabled = !s.canRedo;
		this.errorLine.hidden = s.error === null;
		this.errorLine.textContent = s.error ?? '';
	}

	private download(): void {
		if (!this.session) return;
		const text = write_bvh(this.session.toBvh(), 'Posed in Motion Lab (IK)');
		const link = el('a', { href: URL.createObjectURL(new Blob([text], { type: 'text/plain' })), download: 'ik-pose.bvh' });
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
			targets: () => Array.from(panel.session?.targets ?? []),
			effectors: () => Array.from(panel.session?.effectors ?? []),
			screenOf: (i: number) => panel.view?.screenOf(i) ?? null,
		};
	}
}
