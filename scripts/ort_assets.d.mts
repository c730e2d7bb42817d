import type { Plugin } from 'vite';

export declare const ORT_FILES: readonly string[];
export declare function ort_dist(): string;
export declare function ort_wasm_entry(): string;
export declare function ort_webgpu_entry(): string;
export declare function ort_wasm_bytes(): number;
export declare function ort_assets(headers: Record<string, string>): Plugin;
