/** Paths and loaders for the fixtures training writes (python -m training fixtures). */
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { type DatasetSkeleton, read_skeleton_file } from '../../web/src/skeleton/skeleton_file';

export const repo = (path: string): string => fileURLToPath(new URL(`../../${path}`, import.meta.url));

export const readText = (path: string): string => readFileSync(repo(path), 'utf8');

export const readJson = (path: string): unknown => JSON.parse(readText(path));

export const datasetSkeleton = (): DatasetSkeleton => read_skeleton_file(readJson('public/skeleton.json'), 'public/skeleton.json');
