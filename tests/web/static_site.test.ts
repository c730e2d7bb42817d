/**
 * The built site as a static host serves it: scripts/precompress.mjs writes brotli and gzip
 * copies that decompress to the original, scripts/static_server.mjs sends them with
 * Content-Encoding (and the isolation headers only when asked), and the decoder worker's
 * runtime download (model/onnx_service.ts runtime_fetch) reports its progress and passes the
 * decompressed bytes on as a stream WebAssembly compiles as it arrives.
 */
import { mkdtempSync, mkdirSync, readdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { get } from 'node:http';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { brotliDecompressSync, gunzipSync } from 'node:zlib';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { precompress_folder } from '../../scripts/precompress.mjs';
import { serve_static } from '../../scripts/static_server.mjs';
import { MIX_WASM_BASE64 } from '../../web/src/ik/mix_wasm';
import { runtime_fetch, type RuntimeProgress } from '../../web/src/model/onnx_service';

const site = mkdtempSync(join(tmpdir(), 'motion-lab-site-'));
const cache = mkdtempSync(join(tmpdir(), 'motion-lab-precompress-'));
const text = 'const pose = [0, 1, 2];\n'.repeat(4000); // compresses well
const noise = (() => {
	// does not compress: xorshift32 bytes
	let x = 2018;
	return Uint8Array.from({ length: 4096 }, () => {
		x ^= x << 13;
		x ^= x >>> 17;
		x ^= x << 5;
		return x >>> 24;
	});
})();
const runtime = Uint8Array.from({ length: 600_000 }, (_, i) => (i % 251) ^ (i >> 12));

function raw(
	url: string,
	headers: Record<string, string> = {},
): Promise<{ status: number; headers: Record<string, unknown>; body: Buffer }> {
	return new Promise((resolve, reject) => {
		get(url, { headers }, (response) => {
			const chunks: Buffer[] = [];
			response.on('data', (c: Buffer) => chunks.push(c));
			response.on('end', () =>
				resolve({ status: response.statusCode ?? 0, headers: response.headers, body: Buffer.concat(chunks) }),
			);
		}).on('error', reject);
	});
}

describe('precompressed static site', () => {
	let isolated: { url: string; close(): Promise<void> };
	let plain: { url: string; close(): Promise<void> };
	beforeAll(async () => {
		mkdirSync(join(site, 'ort'));
		writeFileSync(join(site, 'index.html'), `<!doctype html>${text}`);
		writeFileSync(join(site, 'noise.bin'), noise);
		writeFileSync(join(site, 'tiny.js'), 'x');
		writeFileSync(join(site, 'ort', 'ort-wasm-simd-threaded.wasm'), runtime);
		writeFileSync(join(site, 'ort', 'module.bin'), Buffer.from(MIX_WASM_BASE64, 'base64')); // a real module, served as octet-stream
		precompress_folder(site, cache);
		isolated = await serve_static(site);
		plain = await serve_static(site, { isolation: false });
	});
	afterAll(async () => {
		await isolated.close();
		await plain.close();
		rmSync(site, { recursive: true, force: true });
		rmSync(cache, { recursive: true, force: true });
	});

	it('writes .br and .gz copies only where they save at least 5 %, and they decompress to the original', () => {
		const files = readdirSync(site).sort();
		expect(files).toEqual(['index.html', 'index.html.br', 'index.html.gz', 'noise.bin', 'ort', 'tiny.js']);
		const html = Buffer.from(`<!doctype html>${text}`);
		expect(brotliDecompressSync(readFileSync(join(site, 'index.html.br'))).equals(html)).toBe(true);
		expect(gunzipSync(readFileSync(join(site, 'index.html.gz'))).equals(html)).toBe(true);
		expect(readdirSync(join(site, 'ort'))).toContain('ort-wasm-simd-threaded.wasm.br');
	});

	it('sends brotli, then gzip, then the file itself, as the browser accepts, with the isolation headers only when asked', async () => {
		const br = await raw(`${isolated.url}index.html`, { 'Accept-Encoding': 'gzip, deflate, br' });
		expect(br.headers['content-encoding']).toBe('br');
		expect(br.headers.vary).toBe('Accept-Encoding');
		expect(br.headers['cross-origin-embedder-policy']).toBe('require-corp');
		expect(br.headers['cross-origin-opener-policy']).toBe('same-origin');
		expect(brotliDecompressSync(br.body).toString()).toBe(`<!doctype html>${text}`);
		const gz = await raw(`${plain.url}`, { 'Accept-Encoding': 'gzip' });
		expect(gz.headers['content-encoding']).toBe('gzip');
		expect(gz.headers['content-type']).toBe('text/html; charset=utf-8');
		expect(gz.headers['cross-origin-embedder-policy']).toBeUndefined();
		const none = await raw(`${plain.url}noise.bin`, { 'Accept-Encoding': 'br' });
		expect(none.headers['content-encoding']).toBeUndefined();
		expect(none.body.equals(Buffer.from(noise))).toBe(true);
		const wasm = await raw(`${plain.url}ort/ort-wasm-simd-threaded.wasm`, { 'Accept-Encoding': 'br' });
		expect(wasm.headers['content-type']).toBe('application/wasm');
	});

	it('answers 404 for missing files and for paths outside the site', async () => {
		expect((await raw(`${plain.url}missing.js`)).status).toBe(404);
		expect((await raw(`${plain.url}..%2F..%2Fetc%2Fpasswd`)).status).toBe(404);
	});

	it('runtime_fetch passes the runtime through as application/wasm, reporting its progress up to the whole', async () => {
		const url = `${plain.url}ort/ort-wasm-simd-threaded.wasm`;
		const seen: RuntimeProgress[] = [];
		const counted = runtime_fetch(fetch, url, runtime.length, (p) => seen.push(p)).fetch;
		const missing = runtime_fetch(fetch, `${plain.url}ort/none.wasm`, 1, () => undefined);
		expect(missing.failure()).toBeNull();
		await expect(missing.fetch(`${plain.url}ort/none.wasm`)).rejects.toThrow(/HTTP 404; the WASM runtime is missing/);
		expect(missing.failure()?.message).toMatch(/none\.wasm: HTTP 404/);
		const other = await counted(`${plain.url}noise.bin`);
		expect(Buffer.from(await other.arrayBuffer()).equals(Buffer.from(noise))).toBe(true);
		expect(seen).toEqual([]); // other files are not counted
		const response = await counted(url);
		expect(response.headers.get('Content-Type')).toBe('application/wasm');
		expect(response.headers.get('Content-Encoding')).toBeNull(); // the body is the decoded bytes
		expect(Buffer.from(await response.arrayBuffer()).equals(Buffer.from(runtime))).toBe(true);
		expect(seen.length).toBeGreaterThan(1);
		for (let i = 1; i < seen.length; i++) expect(seen[i].loaded).toBeGreaterThanOrEqual(seen[i - 1].loaded);
		expect(seen.at(-1)).toEqual({ loaded: runtime.length, total: runtime.length });
		expect(seen.every((p) => p.total === runtime.length)).toBe(true);
	});

	it("runtime_fetch's response compiles as it streams (WebAssembly.compileStreaming), whatever type the host sent", async () => {
		const url = `${plain.url}ort/module.bin`;
		await expect(WebAssembly.compileStreaming(fetch(url))).rejects.toThrow(); // not labelled application/wasm
		const module = await WebAssembly.compileStreaming(runtime_fetch(fetch, url, 1, () => undefined).fetch(url));
		expect(WebAssembly.Module.exports(module).map((e) => e.name)).toEqual(['memory', 'mix']);
	});
});
