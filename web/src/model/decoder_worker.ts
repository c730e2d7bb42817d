/**
 * The Web Worker that owns every onnxruntime-web session, so inference never blocks the
 * page's rendering. It passes messages to OnnxService (model/onnx_service.ts, where the
 * protocol is), one request at a time, in order: the WASM backend is single-entry per
 * session anyway.
 */
import * as ort from 'onnxruntime-web/wasm';
import { OnnxService, type WorkerRequest } from './onnx_service';

/** The WASM runtime's size in bytes, defined by vite.config.ts (scripts/ort_assets.mjs). */
declare const __ORT_WASM_BYTES__: number;

const scope = self as unknown as {
	postMessage(message: unknown, transfer?: Transferable[]): void;
	crossOriginIsolated: boolean;
};
const service = new OnnxService(ort, scope.crossOriginIsolated, {
	bytes: __ORT_WASM_BYTES__,
	progress: (progress) => scope.postMessage({ progress }),
});
let queue: Promise<void> = Promise.resolve();

self.addEventListener('message', (event: MessageEvent<WorkerRequest>) => {
	const request = event.data;
	queue = queue.then(async () => {
		const [reply, transfer] = await service.reply(request);
		scope.postMessage(reply, transfer);
	});
});
