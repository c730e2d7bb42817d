/**
 * Files the app fetches by reference, each checked against its sha256: a stale or corrupt
 * copy fails with a message that names the file. The manifest (model/manifest.ts), the
 * models and atlases (model/) and the IK prior tables (ik/prior.ts) all name their files
 * this way, `{"file": "<path relative to the naming file>", "sha256": "<64 hex digits>"}`.
 *
 *   const ref = read_file_ref(doc.object('skeleton'), manifestUrl);
 *   const bytes = await fetch_verified(ref);
 */
import type { JsonObject } from '../fields';

const SHA256 = /^[0-9a-f]{64}$/;

export interface FileRef {
	url: URL; // resolved against the URL of the file that names it
	sha256: string;
}

/** `{"file", "sha256"}` of `doc` as a FileRef resolved against `base`; a malformed digest fails by field. */
export function read_file_ref(doc: JsonObject, base: URL): FileRef {
	const sha256 = doc.string('sha256');
	if (!SHA256.test(sha256)) throw doc.error('sha256', 'must be 64 lowercase hex digits');
	return { url: new URL(doc.string('file'), base), sha256 };
}

async function sha256_hex(bytes: ArrayBuffer): Promise<string> {
	const digest = new Uint8Array(await crypto.subtle.digest('SHA-256', bytes));
	return Array.from(digest, (b) => b.toString(16).padStart(2, '0')).join('');
}

/** The bytes of a file a FileRef names; a missing, stale or corrupt copy fails by name. */
export async function fetch_verified(ref: FileRef): Promise<ArrayBuffer> {
	const response = await fetch(ref.url);
	if (!response.ok) throw new Error(`${ref.url.pathname}: HTTP ${response.status}`);
	const bytes = await response.arrayBuffer();
	const actual = await sha256_hex(bytes);
	if (actual !== ref.sha256) {
		throw new Error(
			`${ref.url.pathname}: sha256 ${actual.slice(0, 12)}… does not match the manifest's ${ref.sha256.slice(0, 12)}…`,
		);
	}
	return bytes;
}
