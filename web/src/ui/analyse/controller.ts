/**
 * Loads the exported CHMMs named in the manifest (sha256-checked; a missing or corrupt file
 * makes Analyse unavailable with the reason) and, while the panel is open, scores whatever
 * the viewport shows — a loaded BVH, the explorer's decoded or restyled motion, an IK-edited
 * clip — once per clip, reporting the result as an action. Whenever the explorer shows a
 * motion it also classifies its main view, for the explorer panel's CHMM verdict.
 */
import { fetch_verified, read_file_ref } from '../../io/fetch_verified';
import { analyse_clip, classify_clip, type PreparedChmm, prepare_chmm, read_chmm } from '../../model/chmm';
import type { Manifest } from '../../model/manifest';
import type { Clip } from '../../skeleton/clip';
import { resample_poses } from '../../skeleton/resample';
import { type AppState, shown_clip } from '../state';
import type { Store } from '../store';
import { explorer_main_clip } from '../explorer/explorer_state';
import { Settle } from '../settle';
import { Lifecycle } from '../lifecycle';
import type { AnalyseResult, ExplorerVerdict } from './analyse_state';

/** The CHMM the panel uses: the 2-D style vectors, as in thesis fig. 4.6. */
export const ANALYSE_MODEL = 'chmm-d2';
const LOAD_AFTER_MS = 3000;

async function load_model(manifest: Manifest): Promise<PreparedChmm> {
	if (manifest.chmm === null) throw new Error('the manifest has no CHMMs (python -m training chmm-export)');
	const entry = manifest.chmm.objects('models').find((m) => m.string('id') === ANALYSE_MODEL);
	if (!entry) throw new Error(`the manifest has no ${ANALYSE_MODEL}`);
	const ref = read_file_ref(entry, manifest.url);
	const bytes = await fetch_verified(ref);
	let data: unknown;
	try {
		data = JSON.parse(new TextDecoder().decode(bytes));
	} catch (error) {
		throw new Error(`${ref.url.pathname}: not JSON (${(error as Error).message})`);
	}
	return prepare_chmm(read_chmm(data, ref.url.pathname));
}

/** The panel's view of one clip's analysis, from its pose vectors [frames·poseDim] at the CHMMs' frame rate. */
export function analysis_of(prepared: PreparedChmm, clip: Clip, poses: Float64Array, poseDim: number): AnalyseResult {
	const started = performance.now();
	const a = analyse_clip(prepared, poses, poses.length / poseDim, poseDim);
	const { model } = prepared;
	const s = model.styles.length;
	const k = model.thetaDim;
	const styleThetas = model.styles.map((style, i) => ({
		style,
		theta: Array.from(model.theta.subarray(i * k, (i + 1) * k)),
	}));
	const distance = (t: number[]) => Math.hypot(...t.map((v, i) => v - a.theta[i]));
	const nearest = styleThetas.reduce((best, x) => (distance(x.theta) < distance(best.theta) ? x : best));
	return {
		clip: clip.name,
		modelId: model.id,
		contents: a.ranking.map((c) => ({
			name: model.contents[c],
			posterior: a.posterior[c],
			bestStyle: model.styles[a.bestStyle[c]],
			logLikelihood: a.scores[c * s + a.bestStyle[c]],
		})),
		bestPerFrame: a.bestPerFrame,
		threshold: model.outOfSetThreshold,
		outOfSet: a.outOfSet,
		theta: Array.from(a.theta),
		styleThetas,
		nearestStyle: nearest.style,
		ms: performance.now() - started,
	};
}

/** The explorer panel's CHMM verdict on one of its clips (no θ fit: the verdict shows none). */
export function explorer_verdict(prepared: PreparedChmm, clip: Clip): ExplorerVerdict {
	const { model } = prepared;
	const none = { clip: clip.name, content: null, posterior: 0, style: null, outOfSet: false };
	if (clip.encoded === null) return { ...none, error: clip.mismatch ?? 'the clip has no pose vectors' };
	try {
		const c = classify_clip(prepared, clip.encoded.poses, clip.frames, clip.encoded.poses.length / clip.frames);
		const top = c.ranking[0];
		return {
			clip: clip.name,
			content: model.contents[top],
			posterior: c.posterior[top],
			style: model.styles[c.bestStyle[top]],
			outOfSet: c.outOfSet,
			error: null,
		};
	} catch (error) {
		return { ...none, error: (error as Error).message };
	}
}

export class AnalyseController {
	private prepared: PreparedChmm | null = null;
	private scored: Clip | null = null; // the clip the last result (or error) is about
	private judged: Clip | null = null; // the explorer clip the last verdict is (or is about to be) about
	private readonly life = new Lifecycle();
	private readonly judgeSettle = this.life.own(new Settle()); // the verdict waits for the explorer's scene to settle (ui/settle.ts)

	private loading = false;

	/**
	 * The CHMM loads once something could use it — the panel opens, a clip is loaded, the
	 * explorer shows a motion — or LOAD_AFTER_MS after start-up, whichever comes first: its
	 * parsing and preparation (~0.1 s of main-thread work) stay off the path to the page's
	 * first frame.
	 */
	constructor(
		private readonly store: Store,
		private readonly manifest: Promise<Manifest>,
	) {
		this.life.subscribe(store, (state) => this.update(state));
		const timer = setTimeout(() => this.load(), LOAD_AFTER_MS);
		this.life.defer(() => clearTimeout(timer));
	}

	private load(): void {
		if (this.loading) return;
		this.loading = true;
		this.manifest
			.then(load_model)
			.then((prepared) => {
				this.prepared = prepared;
				this.store.dispatch('analyseModel', { status: 'ready', id: prepared.model.id, reason: '' });
			})
			.catch((error: Error) =>
				this.store.dispatch('analyseModel', { status: 'unavailable', id: null, reason: error.message }),
			);
	}

	dispose(): void {
		this.life.dispose();
	}

	get model(): PreparedChmm | null {
		return this.prepared;
	}

	private update(state: AppState): void {
		if (state.analyse.open || state.clip !== null || state.explorer.scene !== null) this.load();
		this.judgeExplorer(state);
		const clip = shown_clip(state);
		if (!state.analyse.open || this.prepared === null || clip === null || clip === this.scored) return;
		this.scored = clip;
		if (clip.encoded === null) {
			const reason = clip.mismatch ?? 'the clip has no pose vectors';
			this.store.dispatch('analyseResult', { result: null, error: `cannot analyse ${clip.name}: ${reason}` });
			return;
		}
		try {
			// The CHMMs were trained at the dataset's rate: a 60 or 120 fps clip is scored resampled, and shown at its own.
			const { poses, root0, spec } = clip.encoded,
				fps = state.dataset?.fps ?? 1 / clip.frameTime;
			const atModelRate = resample_poses(spec, poses, root0, clip.frameTime, fps);
			this.store.dispatch('analyseResult', {
				result: analysis_of(this.prepared, clip, atModelRate, poses.length / clip.frames),
				error: null,
			});
		} catch (error) {
			this.store.dispatch('analyseResult', {
				result: null,
				error: `cannot analyse ${clip.name}: ${(error as Error).message}`,
			});
		}
	}

	private judgeExplorer(state: AppState): void {
		const clip = explorer_main_clip(state.explorer),
			prepared = this.prepared;
		if (prepared === null || clip === this.judged) return;
		this.judged = clip;
		if (clip !== null && state.explorer.scene?.latest === false) {
			// mid-drag: the scene that ends it is judged
			this.judgeSettle.dispose();
			return;
		}
		if (clip === null) {
			this.judgeSettle.dispose();
			this.store.dispatch('analyseExplorerVerdict', { verdict: null });
			return;
		}
		this.judgeSettle.schedule(() =>
			this.store.dispatch('analyseExplorerVerdict', { verdict: explorer_verdict(prepared, clip) }),
		);
	}
}
