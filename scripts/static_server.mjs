/**
 * A static file server for the built app, as a plain static host would serve it: the
 * precompressed copies (scripts/precompress.mjs) with `Content-Encoding: br` or `gzip` when
 * the browser accepts them (`Vary: Accept-Encoding`), the file itself otherwise, and the
 * cross-origin-isolation headers only when asked (`isolation: false` is a host that cannot
 * send them: the app then runs onnxruntime-web on one thread). `vite preview` sends no
 * precompressed files, so it cannot show what a deployed site costs.
 *
 *   const server = await serve_static(dist, { isolation: false });
 *   await page.goto(server.url);
 *   await server.close();
 *
 * Also a command: `node scripts/static_server.mjs [dist] [--no-isolation] [--port 8080]`.
 */
import { createReadStream, existsSync, statSync } from 'node:fs';
import { createServer } from 'node:http';
import { extname, join, normalize, resolve, sep } from 'node:path';
import { fileURLToPath } from 'node:url';

export const ISOLATION_HEADERS = {
	'Cross-Origin-Opener-Policy': 'same-origin',
	'Cross-Origin-Embedder-Policy': 'require-corp',
};

const TYPES = {
	'.html': 'text/html; charset=utf-8',
	'.js': 'text/javascript',
	'.mjs': 'text/javascript',
	'.css': 'text/css',
	'.json': 'application/json',
	'.wasm': 'application/wasm',
	'.onnx': 'application/octet-stream',
	'.bin': 'application/octet-stream',
	'.svg': 'image/svg+xml',
	'.png': 'image/png',
	'.md': 'text/markdown; charset=utf-8',
	'.bvh': 'text/plain; charset=utf-8',
};

/** The file a request path names under `root`, or null (outside root, missing, a folder without index.html). */
function file_of(root, pathname) {
	let path = normalize(join(root, decodeURIComponent(pathname)));
	if (path !== root && !path.startsWith(root + sep)) return null;
	if (existsSync(path) && statSync(path).isDirectory()) path = join(path, 'index.html');
	return existsSync(path) && statSync(path).isFile() ? path : null;
}

/**
 * @param {string} root the built site
 * @param {{ isolation?: boolean, port?: number, host?: string }} [options]
 * @returns {Promise<{ url: string, close: () => Promise<void> }>}
 */
export function serve_static(root, { isolation = true, port = 0, host = '127.0.0.1' } = {}) {
	const base = resolve(root);
	const server = createServer((request, response) => {
		const url = new URL(request.url ?? '/', 'http://localhost');
		const file = request.method === 'GET' || request.method === 'HEAD' ? file_of(base, url.pathname) : null;
		if (file === null) {
			response.writeHead(request.method === 'GET' || request.method === 'HEAD' ? 404 : 405, {
				'Content-Type': 'text/plain',
			});
			response.end('not found\n');
			return;
		}
		const accepts = String(request.headers['accept-encoding'] ?? '');
		const encoding = [
			['br', '.br'],
			['gzip', '.gz'],
		].find(([name, ext]) => new RegExp(`\\b${name}\\b`).test(accepts) && existsSync(file + ext));
		const sent = encoding ? file + encoding[1] : file;
		const headers = {
			'Content-Type': TYPES[extname(file).toLowerCase()] ?? 'application/octet-stream',
			'Content-Length': statSync(sent).size,
			Vary: 'Accept-Encoding',
			'Cache-Control': 'no-cache',
			...(encoding ? { 'Content-Encoding': encoding[0] } : {}),
			...(isolation ? ISOLATION_HEADERS : {}),
		};
		response.writeHead(200, headers);
		if (request.method === 'HEAD') response.end();
		else createReadStream(sent).pipe(response);
	});
	return new Promise((resolve_, reject) => {
		server.once('error', reject);
		server.listen(port, host, () => {
			const address = server.address();
			resolve_({
				url: `http://${host}:${address.port}/`,
				close: () =>
					new Promise((done) => {
						server.closeAllConnections();
						server.close(() => done());
					}),
			});
		});
	});
}

if (process.argv[1] && fileURLToPath(import.meta.url) === process.argv[1]) {
	const args = process.argv.slice(2);
	const port = args.includes('--port') ? Number(args[args.indexOf('--port') + 1]) : 8080;
	const root =
		args.find((a, i) => !a.startsWith('--') && args[i - 1] !== '--port') ??
		fileURLToPath(new URL('../dist', import.meta.url));
	const isolation = !args.includes('--no-isolation');
	serve_static(root, { isolation, port }).then(({ url }) =>
		console.log(
			`serving ${root} at ${url}${isolation ? ' (cross-origin isolated)' : ' (no isolation headers: one WASM thread)'}`,
		),
	);
}
