export declare function mix_wasm_source(): Promise<string>;
