/**
 * What is on screen: the hint when nothing is loaded, else the clip's name and size, and
 * whether it uses the dataset's skeleton (the features built on pose vectors need it).
 */
import { el } from './dom';
import { Lifecycle } from './lifecycle';
import type { Store } from './store';
import { explorer_main_clip } from './explorer/explorer_state';
import { pose_vectors_note } from '../retarget/own_motion';
import { type AppState, shown_clip } from './state';

export const HINT = 'Drop a .bvh file or use Open…';

export class ClipPanel {
	readonly element: HTMLElement;
	private readonly life = new Lifecycle();

	constructor(parent: HTMLElement, store: Store) {
		this.element = el('section', { class: 'clip-panel', 'aria-live': 'polite' });
		this.life.append(parent, this.element);
		this.life.subscribe(store, (state, previous) => {
			if (shown_clip(state) !== shown_clip(previous) || state.dataset !== previous.dataset) this.update(state);
		});
		this.update(store.getState());
	}

	dispose(): void {
		this.life.dispose();
	}

	private update(state: AppState): void {
		const clip = explorer_main_clip(state.explorer) ?? state.clip; // the explorer's decoded motion while it shows
		if (clip === null) {
			this.element.replaceChildren(
				el('p', { class: 'hint' }, HINT),
				el(
					'p',
					{ class: 'detail' },
					state.reference !== null
						? 'Showing the dataset skeleton in its reference (mean) pose.'
						: 'Any BVH file plays, whatever its skeleton.',
				),
			);
			return;
		}
		const seconds = (clip.frames * clip.frameTime).toFixed(2);
		const fps = (1 / clip.frameTime).toFixed(clip.frameTime * 30 === 1 ? 0 : 1);
		const parts = [
			el('p', { class: 'clip-name', title: clip.name }, clip.name),
			el(
				'p',
				{ class: 'detail' },
				`${clip.skeleton.names.length} joints · ${clip.frames} frames · ${fps} fps · ${seconds} s`,
			),
		];
		const retargeted = state.retarget !== null && clip === state.clip;
		if (clip.mismatch === null) {
			const vectors = pose_vectors_note(clip, retargeted);
			parts.push(
				el(
					'p',
					vectors.ok
						? { class: 'detail ok', title: 'Pose vectors: docs/pose-representation.md' }
						: { class: 'notice', role: 'status' },
					vectors.text,
				),
			);
			if (clip.body !== null) {
				const note = retargeted ? `${clip.body[0].toUpperCase()}${clip.body.slice(1)}.` : `Other body: ${clip.body}.`;
				parts.push(el('p', { class: 'detail body-note', role: 'status' }, note));
			}
		} else {
			parts.push(
				el(
					'p',
					{ class: 'notice', role: 'status', title: clip.mismatch },
					'Not the dataset skeleton, so dataset-skeleton features (pose vectors, IK, models) are disabled for this clip. ',
					el('span', { class: 'reason' }, `(${clip.mismatch})`),
				),
			);
		}
		this.element.replaceChildren(...parts);
	}
}
