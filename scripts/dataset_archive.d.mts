export declare const ARCHIVE: string;
export declare function archive_missing(): string | null;
export declare function unpack_clips(names: string[]): { files: string[]; remove: () => void };
