/** The shipped models as the manifest lists them, with their atlases read from public/models (no fetch). */
import { readFileSync } from 'node:fs';
import { type Atlas, read_atlas_binary, read_atlas_header } from '../../web/src/model/atlas';
import { read_manifest } from '../../web/src/model/manifest';
import { type ModelInfo, read_model_entry } from '../../web/src/model/onnx_models';
import { readJson, repo } from './fixtures';

export const MANIFEST_URL = new URL('http://motion-lab.test/models/manifest.json');

export const manifest = () => read_manifest(readJson('public/models/manifest.json'), MANIFEST_URL);

/** Every model entry of the committed manifest, validated. */
export function shipped_models(): ModelInfo[] {
	const m = manifest();
	return m.models.map((entry) => read_model_entry(entry, MANIFEST_URL, m.poseDim));
}

/** public/models/<name> for a URL the manifest resolved. */
export const local_path = (url: URL): string => repo(`public${url.pathname}`);

export function read_bytes(url: URL): Uint8Array {
	return new Uint8Array(readFileSync(local_path(url)));
}

export function load_atlas_from_disk(model: ModelInfo): Atlas {
	const header = read_atlas_header(
		JSON.parse(readFileSync(local_path(model.atlas.url), 'utf8')),
		model.atlas.url,
		model,
	);
	const bytes = readFileSync(local_path(header.binary.url));
	return read_atlas_binary(header, bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength));
}
