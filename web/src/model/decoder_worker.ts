/**
 * The Web Worker that owns every onnxruntime-web session, so inference never blocks the
 * page's rendering. It passes messages to OnnxService (model/onnx_service.ts, where the
 * protocol and its ordering are). The WebGPU build of the runtime is imported only when the
 * page asks to probe it (model/backend.ts), never on the way to the first frame.
 */
import * as ort from 'onnxruntime-web/wasm';
import { OnnxService, type WebgpuAccess, type WorkerRequest } from './onnx_service';

/** The WASM runtime's size in bytes, defined by vite.config.ts (scripts/ort_assets.mjs). */
declare const __ORT_WASM_BYTES__: number;

/** The part of WebGPU's navigator.gpu read here (TypeScript's DOM library has no WebGPU types). */
interface AdapterInfo {
	vendor?: string;
	architecture?: string;
	description?: string;
	isFallbackAdapter?: boolean;
}
type Gpu = { requestAdapter(): Promise<{ info?: AdapterInfo; isFallbackAdapter?: boolean } | null> };

const scope = self as unknown as {
	postMessage(message: unknown, transfer?: Transferable[]): void;
	crossOriginIsolated: boolean;
	navigator: { gpu?: Gpu };
};

const webgpu: WebgpuAccess = {
	async adapter() {
		const adapter = await scope.navigator.gpu?.requestAdapter();
		if (!adapter) return null;
		const info = adapter.info ?? {};
		const name = [info.vendor, info.architecture, info.description].filter((part) => part).join(' ') || 'unnamed';
		return info.isFallbackAdapter || adapter.isFallbackAdapter ? `${name}, a software adapter` : name;
	},
	load: () => import('onnxruntime-web/webgpu'),
};

const service = new OnnxService(
	ort,
	scope.crossOriginIsolated,
	{ bytes: __ORT_WASM_BYTES__, progress: (progress) => scope.postMessage({ progress }) },
	webgpu,
);

self.addEventListener('message', (event: MessageEvent<WorkerRequest>) => {
	void service.reply(event.data).then(([reply, transfer]) => scope.postMessage(reply, transfer));
});
