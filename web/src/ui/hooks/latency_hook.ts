/**
 * The interactive benchmark's view of the app (bench/interactive.mjs): `window.__motionLabLatency`
 * times real input events from the event's timestamp to the end of the render() call of the
 * first animation frame that draws what they asked for, split into
 *
 *   solve     the IK solve (the solver's own ms), the decoder worker's answer (session.run,
 *             FK and both postMessages), or a clip edit's solving summed over its slices
 *   state     the input handler and store updates (less the solve); for a decode also the
 *             scene assembly and its dispatch
 *   render    the render() call (three.js issuing WebGL commands)
 *   other     the rest: waiting for the decode in flight or the next animation frame, per-frame
 *             work before render(), and for a clip edit what the page did between its slices
 *
 * A decode's round trip is split further: the worker's session.run and FK, the message to the
 * worker (with the worker's other work), and the way back to the page; of that way back,
 * `frameWorkMs` is the time the main thread was busy from a frame's render() call's end to the
 * next task it ran (a MessageChannel message posted there): the browser's work for the frame
 * after the page's own code (style, layout, paint, and on a software rasteriser the WebGL
 * canvas's readback), plus any task queued before that message (input, timers). A frame whose
 * message has not run when the answer arrives counts from its render() to the answer. An IK
 * drag's sample also records `inputMs`, from the event's timestamp to its first listener:
 * Chromium dispatches pointer moves at the start of the next frame.
 *
 *   const hook = window.__motionLabLatency;
 *   hook.start('ik');        // IK drags: pointer moves that re-solve
 *   …                        // real pointer events (playwright's page.mouse)
 *   hook.stop();             // { samples, pending }
 *
 * Live drags through the model (IK mode's latent-space IK) are read as records instead: each
 * drag's pointer down, first move and up, and each decode it showed with what it cost
 * (ui/ik/controller.ts LiveTiming) and the end of the render() that first drew it.
 *
 *   hook.startLive();  …  hook.stopLive();   // { drags: LiveDragRecord[], frameWork }
 *
 * Until start() nothing is attached (no listener, no store subscription): the product's only
 * cost is two null checks (Stage.onRender, OnnxClient.onDecoded). Nothing in the product calls this.
 */
import type { Stage } from '../../render/stage';
import type { DecodeTiming, OnnxClient } from '../../model/onnx_client';
import type { Explorer } from '../explorer/explorer';
import type { IK } from '../ik/ik';
import type { LiveTiming } from '../ik/controller';
import type { AppState } from '../state';
import type { Store } from '../store';

/** ik: pointer moves that re-solve a drag; decode: slider input that asks for a decode; job: a click that starts a clip edit. */
export type LatencyKind = 'ik' | 'decode' | 'job';

export interface LatencySample {
	totalMs: number;
	solveMs: number;
	stateMs: number;
	renderMs: number;
	otherMs: number;
	workerMs?: number; // decode: session.run in the worker
	fkMs?: number; // decode: forward kinematics in the worker
	queueMs?: number; // decode: the rest of the answer: waiting behind the worker's other requests, both messages
	toWorkerMs?: number; // decode: of queueMs, from the page's postMessage until the worker starts on it
	fromWorkerMs?: number; // decode: of queueMs, from the worker's reply until the page's handler runs
	frameWorkMs?: number; // decode: of fromWorkerMs, the main thread busy with the browser's frame work (module comment)
	inputMs?: number; // ik: from the event's timestamp to its first listener (the browser holds input for the next frame)
	frames?: number; // job: the slices it was solved in (one progress report each)
}

/** One live drag through the model, on the page's clock (ms). */
export interface LiveDragRecord {
	down: number; // pointerdown's timeStamp
	firstMove: number; // the first pointermove's after it (NaN: none)
	up: number; // pointerup's (NaN: not yet)
	previews: (LiveTiming & { shown: number; drawn: number })[]; // drawn: the end of the first render() after it was shown
}

export interface LatencyHook {
	start(kind: LatencyKind): void;
	/** The finished samples, and how many events were still waiting for their frame. */
	stop(): { samples: LatencySample[]; pending: number };
	startLive(): void;
	/** The drags, and each drawn frame's render() end with the main thread's time in the browser's frame work after it (ms). */
	stopLive(): { drags: LiveDragRecord[]; frameWork: { end: number; ms: number }[] };
}

declare global {
	interface Window {
		__motionLabLatency?: LatencyHook;
	}
}

const EVENT: Record<LatencyKind, string> = { ik: 'pointermove', decode: 'input', job: 'click' };

/** One input event on its way to the screen. */
interface Pending {
	at: number; // event.timeStamp
	start: number; // the first listener (window, capture)
	handlerMs: number; // first to last listener
	solveMs: number;
	stateMs: number;
	workerMs?: number;
	fkMs?: number;
	queueMs?: number;
	toWorkerMs?: number;
	fromWorkerMs?: number;
	frameWorkMs?: number;
	frames?: number;
	answered: number; // decode: when its decode answered (NaN: not yet)
	ready: number; // when what it asked for was in the scene (Infinity: not yet)
}

export function install_latency_hook(store: Store, stage: Stage, explorer: Explorer, ik: IK): () => void {
	const client: OnnxClient = explorer.controller.client;
	let kind: LatencyKind | null = null;
	let pending: Pending[] = [];
	let samples: LatencySample[] = [];
	let current: { event: Event; start: number; state: AppState; solves: number } | null = null;
	const solves = () => ik.controller.session?.solves ?? 0;
	// Each drawn frame's end of render() and how long the main thread stayed busy after it (frameWorkMs).
	let frameWork: { end: number; ms: number }[] = [];
	let renderEnds: number[] = [];
	let channel: MessageChannel | null = null; // while measuring
	const onFrameDone = (): void => {
		const now = performance.now();
		for (const end of renderEnds) frameWork.push({ end, ms: now - end });
		renderEnds = [];
		if (frameWork.length > 600) frameWork.splice(0, frameWork.length - 600);
	};

	const onCapture = (event: Event): void => {
		current = { event, start: performance.now(), state: store.getState(), solves: solves() };
	};
	const onBubble = (event: Event): void => {
		if (current === null || current.event !== event) return;
		const end = performance.now(),
			{ start, state } = current;
		current = null;
		const entry: Pending = {
			at: event.timeStamp,
			start,
			handlerMs: end - start,
			solveMs: 0,
			stateMs: 0,
			answered: NaN,
			ready: Infinity,
		};
		if (kind === 'ik') {
			const stats = ik.controller.session?.stats;
			if (!stats) return;
			entry.solveMs = stats.ms;
			entry.stateMs = entry.handlerMs - entry.solveMs;
			entry.ready = end;
		} else if (kind === 'decode') {
			if (store.getState().explorer === state.explorer) return; // nothing to decode
		} else if (kind === 'job') {
			if (store.getState().ik.job === null) return; // not a clip edit
		}
		pending.push(entry);
	};
	// IK: only the moves that re-solved (solve count changed) are samples.
	const onIkCapture = (event: Event): void => onCapture(event);
	const onIkBubble = (event: Event): void => {
		if (current !== null && solves() === current.solves) {
			current = null;
			return;
		}
		onBubble(event);
	};

	const onDecoded = (t: DecodeTiming): void => {
		// The decode covers every event handled before it was sent and not yet covered.
		for (const p of pending) {
			if (!Number.isNaN(p.answered) || p.start > t.sent) continue;
			p.answered = t.answered;
			p.solveMs = t.answered - t.sent;
			p.workerMs = t.ms;
			p.fkMs = t.fkMs;
			p.queueMs = t.answered - t.sent - t.ms - t.fkMs;
			p.toWorkerMs = t.toWorkerMs;
			p.fromWorkerMs = t.fromWorkerMs;
			const back = t.answered - t.fromWorkerMs; // the worker's reply, on the page's clock
			const overlap = (from: number, to: number) => Math.max(0, Math.min(to, t.answered) - Math.max(from, back));
			p.frameWorkMs =
				frameWork.reduce((sum, f) => sum + overlap(f.end, f.end + f.ms), 0) +
				renderEnds.reduce((sum, end) => sum + overlap(end, t.answered), 0);
		}
	};
	let jobFrames = 0;
	const onState = (state: AppState, previous: AppState): void => {
		const now = performance.now();
		if (kind === 'decode' && state.explorer.scene !== previous.explorer.scene) {
			for (const p of pending) {
				if (Number.isNaN(p.answered) || p.ready !== Infinity) continue;
				p.stateMs = p.handlerMs + (now - p.answered);
				p.ready = now;
			}
		}
		if (kind === 'job' && state.ik.job !== previous.ik.job) {
			if (state.ik.job !== null) jobFrames++;
			else {
				const edit = ik.controller.session?.lastEdit;
				for (const p of pending) {
					if (p.ready !== Infinity) continue;
					p.solveMs = edit?.ms ?? 0;
					p.stateMs = p.handlerMs;
					p.frames = jobFrames;
					p.ready = now;
				}
				jobFrames = 0;
			}
		}
	};
	let unsubscribe: (() => void) | null = null;
	const onRender = (start: number, end: number): void => {
		renderEnds.push(end);
		channel?.port2.postMessage(null);
		const left: Pending[] = [];
		for (const p of pending) {
			if (p.ready > start) {
				left.push(p);
				continue;
			}
			const renderMs = end - start,
				totalMs = end - p.at;
			samples.push({
				totalMs,
				solveMs: p.solveMs,
				stateMs: p.stateMs,
				renderMs,
				otherMs: totalMs - p.solveMs - p.stateMs - renderMs,
				...(p.workerMs !== undefined
					? {
							workerMs: p.workerMs,
							fkMs: p.fkMs,
							queueMs: p.queueMs,
							toWorkerMs: p.toWorkerMs,
							fromWorkerMs: p.fromWorkerMs,
							frameWorkMs: p.frameWorkMs,
						}
					: {}),
				...(kind === 'ik' ? { inputMs: p.start - p.at } : {}),
				...(p.frames !== undefined ? { frames: p.frames } : {}),
			});
		}
		pending = left;
	};

	const detach = (): void => {
		if (kind === null) return;
		const type = EVENT[kind];
		window.removeEventListener(type, kind === 'ik' ? onIkCapture : onCapture, true);
		window.removeEventListener(type, kind === 'ik' ? onIkBubble : onBubble);
		stage.onRender = null;
		client.onDecoded = null;
		channel?.port1.close();
		channel = null;
		unsubscribe?.();
		unsubscribe = null;
		kind = null;
	};
	let drags: LiveDragRecord[] = [];
	const onPointer = (event: Event): void => {
		const at = event.timeStamp,
			last = drags[drags.length - 1];
		if (event.type === 'pointerdown') drags.push({ down: at, firstMove: Number.NaN, up: Number.NaN, previews: [] });
		else if (last === undefined || !Number.isNaN(last.up)) return;
		else if (event.type === 'pointerup') last.up = at;
		else if (Number.isNaN(last.firstMove)) last.firstMove = at;
	};
	const onLiveRender = (start: number, end: number): void => {
		for (const d of drags) for (const p of d.previews) if (Number.isNaN(p.drawn) && p.shown <= start) p.drawn = end;
		renderEnds.push(end);
		channel?.port2.postMessage(null);
	};
	const detachLive = (): void => {
		for (const type of ['pointerdown', 'pointermove', 'pointerup']) window.removeEventListener(type, onPointer, true);
		if (stage.onRender === onLiveRender) {
			stage.onRender = null;
			channel?.port1.close();
			channel = null;
		}
		ik.controller.onLivePreview = null;
	};
	const hook: LatencyHook = {
		startLive() {
			detach();
			detachLive();
			drags = [];
			frameWork = [];
			renderEnds = [];
			channel = new MessageChannel();
			channel.port1.onmessage = onFrameDone;
			for (const type of ['pointerdown', 'pointermove', 'pointerup']) window.addEventListener(type, onPointer, true);
			stage.onRender = onLiveRender;
			ik.controller.onLivePreview = (timing) =>
				drags[drags.length - 1]?.previews.push({ ...timing, shown: performance.now(), drawn: Number.NaN });
		},
		stopLive() {
			detachLive();
			const out = { drags, frameWork };
			drags = [];
			frameWork = [];
			return out;
		},
		start(next) {
			detach();
			kind = next;
			pending = [];
			samples = [];
			jobFrames = 0;
			frameWork = [];
			renderEnds = [];
			channel = new MessageChannel();
			channel.port1.onmessage = onFrameDone;
			const type = EVENT[next];
			window.addEventListener(type, next === 'ik' ? onIkCapture : onCapture, true);
			window.addEventListener(type, next === 'ik' ? onIkBubble : onBubble);
			stage.onRender = onRender;
			unsubscribe = store.subscribe(onState);
			if (next === 'decode') client.onDecoded = onDecoded;
		},
		stop() {
			detach();
			const out = { samples, pending: pending.length };
			pending = [];
			samples = [];
			return out;
		},
	};
	window.__motionLabLatency = hook;
	return () => {
		detach();
		detachLive();
		delete window.__motionLabLatency;
	};
}
