/** scripts/render/format.mjs: a benchmark's machine (bench/conditions.mjs machine_record) in words, a loaded run's mark first. */
export function machine_text(machine: Record<string, unknown>): string;
