/**
 * A Vite plugin that writes a brotli (`.br`) and a gzip (`.gz`) copy beside every file of the
 * build that compression makes at least 5 % smaller, so a static host (or
 * scripts/static_server.mjs) can send them with `Content-Encoding` instead of compressing on
 * the fly, or not at all. The WASM runtime is 14.8 MB raw and 2.8 MB as brotli.
 *
 * Brotli quality 11 for files up to 256 kB; 9 above (quality 11 takes ~90 s on the WASM
 * runtime for 12 % fewer bytes). Results are cached by content under
 * node_modules/.cache/motion-lab-precompress, so a rebuild compresses only what changed.
 * Node's own zlib: no dependency.
 */
import { createHash } from 'node:crypto';
import { existsSync, mkdirSync, readdirSync, readFileSync, statSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { brotliCompressSync, constants, gzipSync } from 'node:zlib';

const SKIP = /\.(br|gz|png|jpe?g|webp|avif|woff2?)$/i; // already compressed
const MIN_BYTES = 1024;
const KEEP_BELOW = 0.95; // of the original size
const SMALL = 256 * 1024;

function files(dir) {
	return readdirSync(dir, { withFileTypes: true }).flatMap((entry) => {
		const path = join(dir, entry.name);
		return entry.isDirectory() ? files(path) : [path];
	});
}

/** @param {Buffer} data @returns {{ br: Buffer, gz: Buffer }} */
function compress(data, cacheDir) {
	const key = createHash('sha256').update(data).digest('hex');
	const cached = { br: join(cacheDir, `${key}.br`), gz: join(cacheDir, `${key}.gz`) };
	if (existsSync(cached.br) && existsSync(cached.gz))
		return { br: readFileSync(cached.br), gz: readFileSync(cached.gz) };
	const quality = data.length <= SMALL ? 11 : 9;
	const br = brotliCompressSync(data, {
		params: { [constants.BROTLI_PARAM_QUALITY]: quality, [constants.BROTLI_PARAM_SIZE_HINT]: data.length },
	});
	const gz = gzipSync(data, { level: 9 });
	mkdirSync(cacheDir, { recursive: true });
	writeFileSync(cached.br, br);
	writeFileSync(cached.gz, gz);
	return { br, gz };
}

/** Precompresses every file of `dir` in place; returns [file, raw, br, gz] byte counts of those kept. */
export function precompress_folder(dir, cacheDir) {
	const written = [];
	for (const file of files(dir)) {
		if (SKIP.test(file) || statSync(file).size < MIN_BYTES) continue;
		const data = readFileSync(file);
		const { br, gz } = compress(data, cacheDir);
		if (br.length > KEEP_BELOW * data.length) continue;
		writeFileSync(`${file}.br`, br);
		if (gz.length <= KEEP_BELOW * data.length) writeFileSync(`${file}.gz`, gz);
		written.push([file, data.length, br.length, gz.length]);
	}
	return written;
}

/** @param {string} cacheDir */
export function precompress(cacheDir) {
	let outDir = '';
	return {
		name: 'motion-lab-precompress',
		apply: 'build',
		configResolved(config) {
			outDir = config.build.outDir;
		},
		closeBundle() {
			precompress_folder(outDir, cacheDir);
		},
	};
}
