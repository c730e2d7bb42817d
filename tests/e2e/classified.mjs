/**
 * The explorer's classifiers answer after its decode (ui/explorer/controller.ts classifyNow): a
 * test that reads them waits for the reading of the scene it caused, not the one before.
 */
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
