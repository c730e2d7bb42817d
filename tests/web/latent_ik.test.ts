/**
 * Latent-space IK (web/src/ik/latent.ts) against PyTorch's (training/ik/latent.py): the golden
 * fixture's solves on shipped decoders (tests/fixtures/latent_ik_golden.json, written by
 * `python -m training latent-ik-fixture` with autograd's Jacobian in float64), run here with
 * forward differences of the same decoders in onnxruntime-web's Node build (float32).
 */
import * as ort from 'onnxruntime-web';
import { describe, expect, it } from 'vitest';
import {
	type BatchDecode,
	code_prior,
	LATENT_IK_DEFAULTS,
	LatentIKError,
	type LatentIKParams,
	LatentIKSolver,
	type LatentPin,
} from '../../web/src/ik/latent';
import { configure_runtime, create_session, run_session, TensorLedger } from '../../web/src/model/onnx_runtime';
import { held_code_decoder, repeat } from '../../web/src/model/latent';
import type { ModelInfo } from '../../web/src/model/onnx_models';
import { datasetSkeleton, readJson, relative_error } from './fixtures';
import { load_atlas_from_disk, read_bytes, shipped_models } from './explorer_setup';

configure_runtime(ort, { wasmBase: null, threads: 1 });

interface GoldenCase {
	model: string;
	code: number[];
	cond: number[] | null;
	pins: { frame: number; effector: number; target: number[]; contact: boolean }[];
	start_effectors: number[][];
	first_step: number[];
	objective: number[];
	max_residual_cm: number[];
}

interface Golden {
	format: string;
	params: Record<string, number | string>;
	steps: number;
	cases: GoldenCase[];
}

const golden = readJson('tests/fixtures/latent_ik_golden.json') as Golden;
const dataset = datasetSkeleton();
const models = new Map(shipped_models().map((m) => [m.id, m]));

/** The Python dataclass's fields, snake_case, as the page's params. */
function params_of(python: Record<string, number | string>): LatentIKParams {
	const camel = (key: string) => key.replace(/_([a-z])/g, (_, c: string) => c.toUpperCase());
	return Object.fromEntries(Object.entries(python).map(([k, v]) => [camel(k), v])) as unknown as LatentIKParams;
}

/** The model's decoder as the solver calls it, on onnxruntime-web's Node build. */
async function decoder_for(model: ModelInfo): Promise<BatchDecode> {
	const bytes = read_bytes(model.decoder.ref.url);
	const session = await create_session(ort, bytes, model.id, model.decoder.inputs, model.decoder.outputs);
	const ledger = new TensorLedger();
	return held_code_decoder(model, async (feeds) => (await run_session(ort, session, feeds, ledger)).outputs);
}

async function solver_for(model: ModelInfo, params = LATENT_IK_DEFAULTS): Promise<LatentIKSolver> {
	const decode = await decoder_for(model);
	const atlas = load_atlas_from_disk(model);
	return new LatentIKSolver(
		dataset,
		decode,
		code_prior(model.prior, atlas.codeGaussian.mean, atlas.codeGaussian.cholesky),
		params,
	);
}

const pins_of = (c: GoldenCase): LatentPin[] =>
	c.pins.map((p) => ({ frame: p.frame, effector: p.effector, target: p.target, contact: p.contact }));

const relative = relative_error;

describe('latent-space IK against PyTorch', () => {
	it('the fixture is of this format and names shipped models', () => {
		expect(golden.format).toBe('motion-lab-latent-ik-golden');
		expect(golden.cases.length).toBeGreaterThanOrEqual(3);
		for (const c of golden.cases) expect(models.has(c.model), c.model).toBe(true);
	});

	it('the page keeps the Python defaults', () => {
		expect(params_of(golden.params)).toEqual(LATENT_IK_DEFAULTS);
	});

	it.each(golden.cases.map((c) => [c.model, c] as const))(
		'%s: the same start, the first step within 1e-2 relative, the objective after the steps within 5 %',
		async (id, c) => {
			const model = models.get(id) as ModelInfo;
			const solver = await solver_for(model, params_of(golden.params));
			await solver.begin({
				code: c.code,
				cond: c.cond === null ? null : Float32Array.from(c.cond),
				pins: pins_of(c),
				inPlace: false,
			});
			// the start: the dragged hand ~27 cm off, the kept foot on its target (float32 decode: < 1e-3 cm)
			const start = solver.distances();
			const [dragged, kept] = c.pins;
			expect(start[1]).toBeLessThan(1e-3);
			const from = c.start_effectors[dragged.effector];
			expect(Math.abs(start[0] - Math.hypot(...dragged.target.map((t, k) => t - from[k])))).toBeLessThan(1e-3);
			expect(kept.contact).toBe(true);
			const steps = [];
			for (let i = 0; i < golden.steps; i++) steps.push(await solver.step());
			expect(relative(solver.firstStep as Float64Array, c.first_step)).toBeLessThan(1e-2);
			const final = c.objective[c.objective.length - 1];
			expect(Math.abs(solver.objective - final) / final).toBeLessThan(0.05);
			// a kept step never raises E
			for (let i = 1; i < steps.length; i++) expect(steps[i].objective).toBeLessThanOrEqual(steps[i - 1].objective);
			expect(steps[steps.length - 1].maxResidualCm).toBeLessThan(start[0]);
		},
		60_000,
	);

	it('refuses NaN targets, frames off the motion and codes of another size, naming the pin', async () => {
		const c = golden.cases[golden.cases.length - 1];
		const solver = await solver_for(models.get(c.model) as ModelInfo);
		const problem = { code: c.code, cond: c.cond === null ? null : Float32Array.from(c.cond), inPlace: false };
		await expect(
			solver.begin({ ...problem, pins: [{ frame: 3, effector: 2, target: [0, Number.NaN, 0] }] }),
		).rejects.toThrow(/pin 1: its target is not a finite position/);
		await expect(
			solver.begin({ ...problem, pins: [{ frame: 130, effector: 2, target: [0, 0, 0] }] }, 120),
		).rejects.toThrow(/pin 1: frame 130/);
		await expect(solver.begin({ ...problem, code: c.code.slice(1), pins: pins_of(c) })).rejects.toThrow(LatentIKError);
		await expect(solver.begin({ ...problem, pins: [] })).rejects.toThrow(/no pins/);
	});

	it('an unreachable target ends with its residual reported, the objective never rising', async () => {
		const c = golden.cases[golden.cases.length - 1];
		const solver = await solver_for(models.get(c.model) as ModelInfo);
		const [dragged] = c.pins;
		const far = dragged.target.map((t, k) => (k === 1 ? t + 500 : t)); // 5 m above the hand
		await solver.begin({
			code: c.code,
			cond: Float32Array.from(c.cond ?? []),
			pins: [{ ...dragged, target: far }],
			inPlace: false,
		});
		let last = solver.objective;
		for (let i = 0; i < 5; i++) {
			const step = await solver.step();
			expect(step.objective).toBeLessThanOrEqual(last);
			last = step.objective;
		}
		expect(solver.distances()[0]).toBeGreaterThan(300);
		expect(Number.isFinite(solver.distances()[0])).toBe(true);
	}, 60_000);

	it('a live drag: prepared before the drag, begun from it and retargeted, it is where begin() and a fresh solve would be', async () => {
		const c = golden.cases[golden.cases.length - 1];
		const model = models.get(c.model) as ModelInfo;
		const cond = c.cond === null ? null : Float32Array.from(c.cond);
		const [dragged] = c.pins;
		const at = (target: ArrayLike<number>) => ({ code: c.code, cond, pins: [{ ...dragged, target }], inPlace: false });
		const halfway = dragged.target.map((t, k) => (t + c.start_effectors[dragged.effector][k]) / 2);
		// begin() on the final target, against beginFrom() of the prepared linearisation retargeted there from halfway
		const fresh = await solver_for(model);
		await fresh.begin(at(dragged.target));
		const prepared = await (await solver_for(model)).prepare(c.code, cond, [dragged.frame + 20, dragged.frame]);
		expect(prepared.positions.length).toBe(2 * 3 * dataset.effectors.length);
		const live = await solver_for(model);
		live.beginFrom(at(halfway), prepared);
		live.retarget([dragged.target]);
		expect(relative(live.distances(), fresh.distances())).toBeLessThan(1e-6);
		expect(Math.abs(live.objective - fresh.objective) / fresh.objective).toBeLessThan(1e-9);
		const a = await fresh.step(),
			b = await live.step();
		expect(relative(live.firstStep as Float64Array, fresh.firstStep as Float64Array)).toBeLessThan(1e-9);
		expect(Math.abs(b.objective - a.objective) / a.objective).toBeLessThan(1e-9);
		// a live drag's tries decode the whole motion: the kept one is the motion its code decodes
		const whole = await solver_for(model);
		whole.beginFrom({ ...at(dragged.target), decodeFrames: 120 }, prepared, 120);
		expect(whole.decoded).toBeNull();
		let kept = false;
		for (let i = 0; i < 6 && !kept; i++) kept = (await whole.step()).accepted;
		expect(kept).toBe(true);
		const decoded = whole.decoded as Float32Array,
			code = Float32Array.from(whole.code);
		const decode = await decoder_for(model);
		const direct = await decode(repeat(code, 120), cond === null ? null : repeat(cond, 120), 1, 120);
		expect(decoded.length).toBe(120 * dataset.spec.dim);
		expect(Math.max(...decoded.map((v, i) => Math.abs(v - direct[i])))).toBeLessThan(1e-5);
		expect(relative(code, c.code)).toBeGreaterThan(1e-4); // and the code it is of has moved
		// refused: another code, another frame, a contact pin, a NaN target
		expect(() => live.beginFrom({ ...at(halfway), code: c.code.map((v) => v + 1) }, prepared)).toThrow(/another code/);
		expect(() =>
			live.beginFrom({ ...at(halfway), pins: [{ ...dragged, frame: dragged.frame + 1 }] }, prepared),
		).toThrow(/of frame/);
		expect(() => live.beginFrom({ ...at(halfway), pins: [{ ...dragged, contact: true }] }, prepared)).toThrow(
			/contacts/,
		);
		expect(() => live.retarget([[0, Number.NaN, 0]])).toThrow(/pin 1: its target is not a finite position/);
		expect(() => live.retarget([])).toThrow(/0 targets for 1 pins/);
	}, 60_000);
});
