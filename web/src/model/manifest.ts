/**
 * public/models/manifest.json: the one contract between training and the app
 * (training/export/publish.py writes it). File paths are relative to the manifest's own URL and
 * every file carries its sha256:
 *
 *   {
 *     "format": "motion-lab-manifest", "version": 1,
 *     "pose_representation": "bn2-expmap-meanref-v1", "quaternion_order": "wxyz", "fps": 30,
 *     "skeleton": {"file": "../skeleton.json", "sha256": "84c2…"},
 *     "attribution": {"dataset": "…", "license": "CC BY-NC 4.0", "citation": "…", "url": "…",
 *                     "also_trained_on": [{"dataset": "ReActIdle …", "license": "MIT", "url": "…"}]},
 *     "models": [], "ik_priors": []
 *   }
 *
 * `models` and `ik_priors` entries are kept as JsonObjects, so the code that uses an entry
 * reads its fields with errors naming e.g. `models[2].decoder`. Fetching a named file and
 * checking its sha256 is io/fetch_verified.ts.
 */
import { JsonObject } from '../fields';
import { fetch_verified, type FileRef, read_file_ref } from '../io/fetch_verified';
import { POSE_REPRESENTATION, QUATERNION_ORDER } from '../skeleton/pose';
import { type DatasetSkeleton, read_skeleton_file } from '../skeleton/skeleton_file';

export const MANIFEST_FORMAT = 'motion-lab-manifest';
export const MANIFEST_VERSION = 1;

/** A source of other people's motion that some models also trained on (unlabelled). */
export interface OtherSource {
	dataset: string;
	license: string;
	url: string;
}

export interface Attribution {
	dataset: string;
	license: string;
	citation: string;
	url: string;
	alsoTrainedOn: OtherSource[]; // the other-performers archive's train-allowed sources ([]: none)
}

export interface Manifest {
	url: URL;
	fps: number;
	skeleton: FileRef;
	attribution: Attribution;
	models: JsonObject[];
	ikPriors: JsonObject[];
	poseDim: number | null; // the manifest's pose_dim, when it states one
	styleClassifier: JsonObject | null; // present once training exported the style classifier
	contentClassifier: JsonObject | null; // present once training exported the content classifier
	chmm: JsonObject | null; // the CHMMs of the Analyse panel (python -m training chmm-export): {models: [{id, file, sha256, theta_dim}]}
}

/** Validates a parsed manifest loaded from `url`; errors name the file and the field. */
export function read_manifest(data: unknown, url: URL): Manifest {
	const doc = new JsonObject(data, url.pathname);
	doc.literal('format', MANIFEST_FORMAT);
	doc.literal('version', MANIFEST_VERSION);
	doc.literal('pose_representation', POSE_REPRESENTATION);
	doc.literal('quaternion_order', QUATERNION_ORDER);
	const attribution = doc.object('attribution');
	return {
		url,
		fps: doc.number('fps'),
		skeleton: read_file_ref(doc.object('skeleton'), url),
		attribution: {
			dataset: attribution.string('dataset'),
			license: attribution.string('license'),
			citation: attribution.string('citation'),
			url: attribution.string('url'),
			alsoTrainedOn: attribution.has('also_trained_on')
				? attribution.objects('also_trained_on').map((source) => ({
						dataset: source.string('dataset'),
						license: source.string('license'),
						url: source.string('url'),
					}))
				: [],
		},
		models: doc.objects('models'),
		ikPriors: doc.objects('ik_priors'),
		poseDim: doc.has('pose_dim') ? doc.number('pose_dim') : null,
		styleClassifier: doc.has('style_classifier') ? doc.object('style_classifier') : null,
		contentClassifier: doc.has('content_classifier') ? doc.object('content_classifier') : null,
		chmm: doc.has('chmm') ? doc.object('chmm') : null,
	};
}

export async function load_manifest(url: URL): Promise<Manifest> {
	const response = await fetch(url);
	if (!response.ok) throw new Error(`${url.pathname}: HTTP ${response.status}`);
	let data: unknown;
	try {
		data = await response.json();
	} catch (error) {
		throw new Error(`${url.pathname}: not JSON (${(error as Error).message})`);
	}
	return read_manifest(data, url);
}

/** The dataset skeleton the manifest names, checked against its sha256 and validated. */
export async function load_dataset_skeleton(manifest: Manifest): Promise<DatasetSkeleton> {
	const bytes = await fetch_verified(manifest.skeleton);
	return read_skeleton_file(JSON.parse(new TextDecoder().decode(bytes)), manifest.skeleton.url.pathname);
}
