export declare const ISOLATION_HEADERS: Record<string, string>;
export declare function serve_static(
	root: string,
	options?: { isolation?: boolean; port?: number; host?: string },
): Promise<{ url: string; close(): Promise<void> }>;
