/**
 * The explorer's classifiers answer after its decode (ui/explorer/controller.ts classifyNow): a
 * test that reads them waits for the reading of the scene it caused, not the one before. Also
 * the Transfer strength slider, whose moves the readings follow.
 */

/** Sets the Transfer panel's strength slider to `value` (0 … 1.5) and fires its input event. */
export function set_strength(page, value) {
	return page.getByLabel('Transfer strength').evaluate((input, v) => {
		input.value = v;
		input.dispatchEvent(new Event('input', { bubbles: true }));
	}, String(value));
}
/** Waits (the harness's `until`) for a scene newer than `request`, decoded, idle, and read by the explorer's classifiers. */
export function until_classified(until, page, request, what) {
	return until(
		page,
		(n) => {
			const h = window.__motionLabExplorer;
			return h.sceneRequest > n && h.idle && h.recognisedRequest === h.sceneRequest;
		},
		request,
		`no classified decode after ${what}`,
	);
}
