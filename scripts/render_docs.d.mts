export interface RenderBlock {
	name: string;
	body: string;
	line: number;
}
export interface BlockDifference {
	file: string;
	block: string;
	line: number;
}
export declare function blocks_of(text: string, file?: string): RenderBlock[];
export declare function doc_files(root: string): string[];
export declare function render_all(root: string): Record<string, string>;
export declare function render_markdown(root: string, text: string, file?: string): string;
export declare function differences(root: string): BlockDifference[];
export declare function parse_log(text: string): {
	config: Record<string, unknown>;
	epochs: { epoch: number; minutes: number; train: Record<string, number>; val: Record<string, number> }[];
};
export declare const BLOCKS: Record<string, (ctx: unknown) => string>;
