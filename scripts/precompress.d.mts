import type { Plugin } from 'vite';

export function precompress(cacheDir: string): Plugin;
export function precompress_folder(dir: string, cacheDir: string): [string, number, number, number][];
