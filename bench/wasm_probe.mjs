/**
 * WASM matrix-multiply throughput in the page's own decoder worker: an ONNX graph of MatMuls
 * written here (no file, no exporter) and run through the explorer's test hook
 * (`window.__motionLabExplorer.benchOnnx`), so the number is onnxruntime-web's on this machine
 * and browser, beside the benchmark's own timings.
 *
 *   await wasm_gemm_probe(page)                       // { ms, gflops, ops }: a [512,512]×[512,512] MatMul pair
 *   await wasm_gemm_probe_at(browser, app.url)        // the same in a page of its own, opened and closed here
 *   await wasm_probe(page, 100, 400, 240, 25, 12)     // 240 dependent [25,100]×[100,400] MatMuls
 */

const quantile = (values, q) => {
	const sorted = [...values].sort((a, b) => a - b);
	return sorted[Math.min(sorted.length - 1, Math.max(0, Math.ceil(q * sorted.length) - 1))];
};
const round = (v, digits = 3) => Number(v.toFixed(digits));

/** Protobuf wire format, just what an ONNX ModelProto needs. */
const varint = (n) => {
	const out = [];
	let v = BigInt(n);
	do {
		let byte = Number(v & 0x7fn);
		v >>= 7n;
		if (v > 0n) byte |= 0x80;
		out.push(byte);
	} while (v > 0n);
	return out;
};
const field = (number, wire, payload) => [...varint((number << 3) | wire), ...payload];
const int = (number, value) => field(number, 0, varint(value));
const bytes = (number, data) => field(number, 2, [...varint(data.length), ...data]);
const text = (number, s) => bytes(number, [...new TextEncoder().encode(s)]);
const message = (number, parts) => bytes(number, parts.flat());

function value_info(name, dims) {
	const shape = dims.map((d) => message(1, [typeof d === 'string' ? text(2, d) : int(1, d)]));
	return [text(1, name), message(2, [message(1, [int(1, 1), message(2, shape)])])];
}

/** x [B, K] → (MatMul W [K, N] → Tanh → MatMul V [N, K] → Tanh) × (steps / 2) → y [B, K]. */
export function matmul_chain(k, n, steps, seed = 1) {
	let state = seed;
	const weights = (rows, cols, name) => {
		const data = new Float32Array(rows * cols);
		for (let i = 0; i < data.length; i++) {
			state = (state * 1103515245 + 12345) >>> 0;
			data[i] = (state / 2 ** 32 - 0.5) * 0.2;
		}
		return [int(1, rows), int(1, cols), int(2, 1), text(8, name), bytes(9, [...new Uint8Array(data.buffer)])];
	};
	const nodes = [];
	let x = 'x';
	for (let s = 0; s < steps; s++) {
		const w = s % 2 === 0 ? 'W' : 'V',
			m = `m${s}`,
			y = s === steps - 1 ? 'y' : `t${s}`;
		nodes.push(message(1, [text(1, x), text(1, w), text(2, m), text(4, 'MatMul')]));
		nodes.push(message(1, [text(1, m), text(2, y), text(4, 'Tanh')]));
		x = y;
	}
	const graph = [
		...nodes,
		text(2, 'probe'),
		message(5, weights(k, n, 'W')),
		message(5, weights(n, k, 'V')),
		message(11, value_info('x', ['B', k])),
		message(12, value_info('y', ['B', k])),
	];
	return Uint8Array.from([...int(1, 8), ...message(8, [text(1, ''), int(2, 17)]), ...message(7, graph)]);
}

/**
 * The median ms (the first 2 of `reps` runs left out as warm-up) and GFLOP/s of
 * matmul_chain(k, n, steps) on a [batch, k] input, in the page's worker. The page must have
 * the explorer's runtime started (its hook ready).
 */
export async function wasm_probe(page, k, n, steps, batch, reps) {
	const model = Array.from(matmul_chain(k, n, steps));
	const feeds = { x: { data: Array.from({ length: batch * k }, (_, i) => Math.sin(i)), dims: [batch, k] } };
	const times = await page.evaluate(
		([m, f, r]) => window.__motionLabExplorer.benchOnnx(m, ['x'], ['y'], f, r),
		[model, feeds, reps],
	);
	const ms = quantile(times.slice(2), 0.5),
		flop = 2 * batch * k * n * steps;
	return { ms: round(ms), gflops: round(flop / (ms * 1e6), 2), ops: 2 * steps };
}

/** The GEMM peak every benchmark records (bench/conditions.mjs): two [512,512]×[512,512] MatMuls. */
export const wasm_gemm_probe = (page) => wasm_probe(page, 512, 512, 2, 512, 8);

/** wasm_gemm_probe in a new page of `browser` (or a browser context) at `url`, the explorer opened for its runtime. */
export async function wasm_gemm_probe_at(browser, url) {
	const page = await browser.newPage();
	try {
		await page.goto(`${url.split('?')[0]}?explore`, { timeout: 120_000 });
		await page.waitForFunction(() => window.__motionLabExplorer?.ready && window.__motionLabExplorer.idle, null, {
			timeout: 120_000,
		});
		return await wasm_gemm_probe(page);
	} finally {
		await page.close();
	}
}
