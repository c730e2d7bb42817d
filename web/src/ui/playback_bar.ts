/**
 * Play/pause, frame steps, a scrub slider with the frame number and time, speed, loop and
 * camera follow. It dispatches actions and shows the state; it computes nothing itself.
 *
 *   const bar = new PlaybackBar(document.body, store);
 *   bar.dispose();
 */
import { el, icon, ICONS } from './dom';
import { Lifecycle } from './lifecycle';
import type { Store } from './store';
import { type AppState, current_frame, shown_clip, SPEEDS } from './state';

export class PlaybackBar {
	readonly element: HTMLElement;
	private readonly playButton: HTMLButtonElement;
	private readonly stepBack: HTMLButtonElement;
	private readonly stepForward: HTMLButtonElement;
	private readonly scrub: HTMLInputElement;
	private readonly readout: HTMLOutputElement;
	private readonly speed: HTMLSelectElement;
	private readonly loop: HTMLInputElement;
	private readonly follow: HTMLInputElement;
	private readonly life = new Lifecycle();

	constructor(parent: HTMLElement, store: Store) {
		this.playButton = el('button', { class: 'icon play', type: 'button' });
		this.stepBack = el(
			'button',
			{ class: 'icon', type: 'button', title: 'Previous frame (←)', 'aria-label': 'Previous frame' },
			icon(ICONS.stepBack),
		);
		this.stepForward = el(
			'button',
			{ class: 'icon', type: 'button', title: 'Next frame (→)', 'aria-label': 'Next frame' },
			icon(ICONS.stepForward),
		);
		this.scrub = el('input', {
			class: 'scrub',
			type: 'range',
			min: '0',
			max: '0',
			step: '1',
			value: '0',
			title: 'Drag to any frame',
			'aria-label': 'Frame',
		});
		this.readout = el('output', {
			class: 'readout',
			'aria-live': 'off',
			title: 'Frame (counted from 1, as MOTION rows) and time',
		});
		this.speed = el(
			'select',
			{ title: 'Playback speed', 'aria-label': 'Playback speed' },
			...SPEEDS.map((s) => el('option', { value: String(s) }, `${s}×`)),
		);
		this.loop = el('input', { type: 'checkbox' });
		this.follow = el('input', { type: 'checkbox' });
		this.element = el(
			'div',
			{ class: 'playbar', role: 'toolbar', 'aria-label': 'Playback' },
			this.playButton,
			this.stepBack,
			this.stepForward,
			this.scrub,
			this.readout,
			el('label', { class: 'option', title: 'Playback speed' }, 'Speed ', this.speed),
			el('label', { class: 'option', title: 'Start over at the end of the clip (L)' }, this.loop, ' Loop'),
			el('label', { class: 'option', title: 'Camera follows the character as it travels (F)' }, this.follow, ' Follow'),
		);
		this.life.append(parent, this.element);

		this.life.listen(this.playButton, 'click', () => store.dispatch('togglePlay'));
		this.life.listen(this.stepBack, 'click', () => store.dispatch('step', { frames: -1 }));
		this.life.listen(this.stepForward, 'click', () => store.dispatch('step', { frames: 1 }));
		this.life.listen(this.scrub, 'input', () => store.dispatch('seek', { frame: Number(this.scrub.value) }));
		this.life.listen(this.speed, 'change', () => store.dispatch('setSpeed', { speed: Number(this.speed.value) }));
		this.life.listen(this.loop, 'change', () => store.dispatch('setLoop', { loop: this.loop.checked }));
		this.life.listen(this.follow, 'change', () => store.dispatch('toggleFollow'));

		this.life.follow(store, (state, previous) => this.update(state, previous));
	}

	dispose(): void {
		this.life.dispose();
	}

	private update(state: AppState, previous: AppState | null): void {
		const clip = shown_clip(state),
			frame = current_frame(state);
		const clipChanged = previous === null || clip !== shown_clip(previous);
		if (clipChanged) {
			const playable = clip !== null && clip.frames > 1;
			for (const control of [this.playButton, this.stepBack, this.stepForward, this.scrub])
				control.disabled = !playable;
			this.scrub.max = String(clip === null ? 0 : clip.frames - 1);
		}
		if (previous === null || state.playing !== previous.playing) {
			this.playButton.replaceChildren(icon(state.playing ? ICONS.pause : ICONS.play));
			this.playButton.title = state.playing ? 'Pause (Space)' : 'Play (Space)';
			this.playButton.setAttribute('aria-label', state.playing ? 'Pause' : 'Play');
		}
		if (clipChanged || frame !== current_frame(previous!)) {
			this.scrub.value = String(frame);
			this.readout.value = clip === null ? 'no clip' : readout(frame, clip.frames, clip.frameTime);
		}
		this.speed.value = String(state.speed);
		this.loop.checked = state.loop;
		this.follow.checked = state.follow;
	}
}

/** 'frame 13 / 40 · 0.40 s / 1.33 s': frames count from 1, as the rows of MOTION do. */
function readout(frame: number, frames: number, frameTime: number): string {
	return `frame ${frame + 1} / ${frames} · ${(frame * frameTime).toFixed(2)} s / ${(frames * frameTime).toFixed(2)} s`;
}
