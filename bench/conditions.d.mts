/** bench/conditions.mjs: the load before a run, refused above QUIET_LOAD for a committed results file unless argv holds --loaded. */
export interface RunStart {
	load_before: number;
	load_measuring: number;
	loaded: boolean;
	committed: boolean;
}
export const QUIET_LOAD: number;
export class LoadedMachineError extends Error {}
export function quiet_start(
	name: string,
	options?: { committed?: boolean; argv?: readonly string[]; load?: number },
): RunStart;
export function measuring(start: RunStart): RunStart;
export function machine_record(
	start: RunStart,
	extra?: Record<string, unknown>,
): Record<string, unknown> & { loaded: boolean };
export function machine_line(machine: Record<string, unknown>): string;
export function js_gemm_probe(n?: number, reps?: number): { n: number; ms: number; gflops: number };
export function report_failure(name: string, error: unknown): never;
