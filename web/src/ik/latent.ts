/**
 * Latent-space IK: the code whose decoded motion meets the pins, so the whole motion stays a
 * decode of the model while a hand is dragged (training/ik/latent.py is the reference, with
 * the same names; its docstring derives the step). The objective, for pins c = (frame t_c,
 * effector e_c, target g_c cm, weight w_c) and the model's code prior N(μ, Σ):
 *
 *   E(z) = Σ_c w_c ‖FK(D(z))[t_c, e_c] − g_c‖² + λ_p · ½ (z − μ)ᵀ Σ⁻¹ (z − μ) + λ_s ‖z − z₀‖²
 *
 * minimised by Levenberg–Marquardt steps of eq. 5.15's form with z for θ (thesis §5.3.3):
 *
 *   (2JᵀWJ + 2λ₁I + λ_p Σ⁻¹ + 2λ_s I) Δz = −2JᵀWr − λ_p Σ⁻¹ (z − μ) − 2λ_s (z − z₀),
 *
 * λ₁ updated by Nielsen's rule from the gain ratio. J = ∂r/∂z by central differences: one
 * batched decode of 2Z + 1 codes (z, z + h·eᵢ, z − h·eᵢ) linearises at the start; each try
 * after that decodes its one code and updates J by Broyden's secant, and a refused try with a
 * secant J linearises afresh by forward differences (Z + 1 codes, half the decode).
 * Forward kinematics runs only at the pinned frames, the decoder only as far as the last of
 * them (its LSTM reads frames in order).
 *
 *   const solver = new LatentIKSolver(dataset, decode, code_prior(model.prior, atlas.codeGaussian.mean, atlas.codeGaussian.cholesky));
 *   await solver.begin({ code: z0, cond: styleCode, inPlace: false,
 *                        pins: [{ frame: 40, effector: 2, target: [12, 140, 30] }] });
 *   for (let i = 0; i < 10; i++) await solver.step();   // one batched decode each
 *   solver.code;        // Float64Array [Z], the best code so far
 *
 * `decode(latent [B*T*Z], cond [B*T*K] | null, batch, frames)` → poses [B*T*D] is the
 * model's decoder (onnxruntime-web on the page, in the tests its Node build).
 */
import { cholesky_factor, cholesky_solve } from './linalg';
import type { Contact } from './sequence';
import { forward_kinematics } from '../skeleton/fk';
import { decode } from '../skeleton/pose';
import type { DatasetSkeleton } from '../skeleton/skeleton_file';

/** training/ik/latent.py LatentIKParams, field for field. */
export interface LatentIKParams {
	priorWeight: number; // λ_p
	stayWeight: number; // λ_s, per unit² of code moved
	contactWeight: number; // w_c of a foot-contact pin (a dragged pin's is 1)
	damping: number; // λ₁ at the first step
	minDamping: number;
	maxDamping: number;
	finiteStep: number; // difference step h in code units: float32 decodes are too noisy below 1e-2
	differences: 'central' | 'forward'; // 2Z + 1 codes per linearisation, or Z + 1 at O(h) error (latent.py)
	refreshDifferences: 'central' | 'forward'; // those of the linearisations after the first (after a refused secant step)
	broyden: boolean; // after a linearisation, tries decode one code and update J by the secant (latent.py)
}

/** Chosen on validation drags (training/ik/latent.py LatentIKParams says how). */
export const LATENT_IK_DEFAULTS: Readonly<LatentIKParams> = {
	priorWeight: 0.3,
	stayWeight: 0.03,
	contactWeight: 0.05,
	damping: 10.0,
	minDamping: 1e-4,
	maxDamping: 1e6,
	finiteStep: 1e-2,
	differences: 'central',
	refreshDifferences: 'forward',
	broyden: true,
};

/** A constraint: effector `effector` (index into the dataset's effectors) at `frame` on `target` (cm, world). */
export interface LatentPin {
	frame: number;
	effector: number;
	target: ArrayLike<number>; // [3]
	contact?: boolean; // a foot contact of the starting motion kept in place, weighted contactWeight
}

export interface LatentProblem {
	code: ArrayLike<number>; // [Z] z₀, the start
	cond: Float32Array | null; // [K or S] the decoder's style input, held over the frames (null: none)
	pins: LatentPin[];
	inPlace: boolean; // the motion shown without its travel (pose.ts without_travel)
	// frames each single-code try decodes (default: up to the last pin). A live drag asks for the
	// whole motion, so the kept try's decode is the motion it shows (LatentIKSolver.decoded)
	decodeFrames?: number;
}

/**
 * The starting motion's foot contacts (sequence.ts detect_contacts) as pins: every frame of a
 * contact holds its foot where the contact began, weighted contactWeight, so a drag does not
 * make the planted feet slide.
 */
export function contact_pins(contacts: readonly Contact[]): LatentPin[] {
	const pins: LatentPin[] = [];
	for (const c of contacts)
		for (let frame = c.start; frame <= c.end; frame++)
			pins.push({ frame, effector: c.effector, target: c.position, contact: true });
	return pins;
}

/** The model's code prior as the objective reads it: N(mean, precision⁻¹). */
export interface CodePrior {
	mean: Float64Array; // [Z]
	precision: Float64Array; // [Z * Z] row-major
}

export interface LatentStep {
	objective: number; // E after the step (the kept code's)
	maxResidualCm: number; // the largest dragged pin's distance from its target, at the kept code
	damping: number; // λ₁ for the next step
	accepted: boolean;
	decodeMs: number; // the batched decode this try waited for
}

/** A linearisation made before a drag (LatentIKSolver.prepare): every effector at some frames, at one code. */
export interface Prepared {
	code: Float64Array; // [Z]
	cond: Float32Array | null; // the decoder's style input it was decoded with
	frames: number[]; // [F]
	positions: Float64Array; // [F * E * 3] world cm, frame by frame in the dataset's effector order
	jac: Float64Array; // [F * E * 3 * Z] row-major, ∂positions/∂z
}

export type BatchDecode = (
	latent: Float32Array,
	cond: Float32Array | null,
	batch: number,
	frames: number,
) => Promise<Float32Array>;

/** N(0, I) for the adversarially trained models; for SAE the Gaussian fitted to its codes (Σ = L Lᵀ, the atlas's Cholesky factor). */
export function code_prior(
	kind: 'standard_normal' | 'code_gaussian',
	mean: Float64Array,
	cholesky: Float64Array,
): CodePrior {
	const n = mean.length,
		precision = new Float64Array(n * n);
	if (kind === 'standard_normal') {
		for (let i = 0; i < n; i++) precision[i * n + i] = 1.0;
		return { mean: new Float64Array(n), precision };
	}
	// Σ⁻¹ = L⁻ᵀ L⁻¹: column i of Σ⁻¹ solves L Lᵀ x = eᵢ
	const factor = Float64Array.from(cholesky),
		unit = new Float64Array(n),
		column = new Float64Array(n);
	for (let i = 0; i < n; i++) {
		unit.fill(0.0);
		unit[i] = 1.0;
		cholesky_solve(factor, n, unit, column);
		for (let j = 0; j < n; j++) precision[j * n + i] = column[j];
	}
	return { mean: Float64Array.from(mean), precision };
}

const ROOT0 = Float64Array.of(0.0, 0.0, 0.0); // generated motion starts at the origin facing +Z
const MAX_DAMPING_TRIES = 20; // λ₁ × 10 each: past 10²⁰ × λ₁ no finite matrix stays indefinite

/**
 * World positions out [C*3] of each pin's effector at its frame, for one decoded row `poses`
 * [T*D] (float64, travel already removed when shown in place): pose.ts decode into the
 * scratch local transforms, then forward kinematics of the pinned frames alone.
 */
export class PinnedPositions {
	private rotations = new Float64Array(0);
	private translations = new Float64Array(0);
	private readonly worldRot: Float64Array;
	private readonly worldPos: Float64Array;

	constructor(private readonly dataset: DatasetSkeleton) {
		const joints = dataset.spec.skeleton.names.length;
		this.worldRot = new Float64Array(joints * 4);
		this.worldPos = new Float64Array(joints * 3);
	}

	compute(poses: Float64Array, pins: readonly LatentPin[], out: Float64Array, at = 0): void {
		const { spec, effectors } = this.dataset,
			joints = spec.skeleton.names.length,
			frames = poses.length / spec.dim;
		if (this.rotations.length !== frames * joints * 4) {
			this.rotations = new Float64Array(frames * joints * 4);
			this.translations = new Float64Array(frames * joints * 3);
		}
		decode(spec, poses, ROOT0, this.rotations, this.translations);
		for (let c = 0; c < pins.length; c++) {
			const f = pins[c].frame,
				joint = effectors[pins[c].effector];
			forward_kinematics(
				this.worldRot,
				this.worldPos,
				spec.skeleton.parents,
				this.rotations.subarray(4 * f * joints, 4 * (f + 1) * joints),
				this.translations.subarray(3 * f * joints, 3 * (f + 1) * joints),
			);
			for (let k = 0; k < 3; k++) out[at + 3 * c + k] = this.worldPos[3 * joint + k];
		}
	}
}

export class LatentIKError extends Error {
	constructor(message: string) {
		super(message);
		this.name = 'LatentIKError';
	}
}

/** NaN and infinite targets are refused by name (pins count from 1, as the panel lists them). */
function check_target(c: number, target: ArrayLike<number>): void {
	if (![0, 1, 2].every((k) => Number.isFinite(target[k])))
		throw new LatentIKError(`pin ${c + 1}: its target is not a finite position`);
}

export class LatentIKSolver {
	private problem: LatentProblem | null = null;
	private z = new Float64Array(0); // [Z] the kept code
	private r = new Float64Array(0); // [3C] its residuals
	private jac = new Float64Array(0); // [3C * Z] row-major
	private weights = new Float64Array(0); // [3C]
	private frames = 0;
	private damping = 0;
	private growth = 2;
	private energy = Infinity;
	private latent = new Float32Array(0);
	private one = new Float32Array(0); // [T * Z] one code held, for a try's residuals alone
	private oneCond: Float32Array | null = null;
	private oneFrames = 0; // frames of `one`: up to the last pin, or problem.decodeFrames
	private trialPoses: Float32Array | null = null; // the last single-code try's decode [oneFrames * D]
	private keptPoses: Float32Array | null = null; // the kept code's, when a try decoded it
	private fresh = false; // J is the differences' at the kept code, not a secant update of them
	private cond: Float32Array | null = null;
	private row = new Float64Array(0);
	private positions = new Float64Array(0); // [(Z + 1) * 3C]
	private trialZ = new Float64Array(0); // the try's code, residuals and Jacobian, swapped in when kept
	private trialR = new Float64Array(0);
	private trialJac = new Float64Array(0);
	private hessian = new Float64Array(0); // [Z * Z] H without the damping
	private factor = new Float64Array(0); // [Z * Z] the Cholesky factor of H + 2λ₁I
	private gradient = new Float64Array(0);
	private step32 = new Float64Array(0); // [Z] the difference steps as float32 codes take them
	private dz = new Float64Array(0);
	private readonly pinned: PinnedPositions;
	/** The first Δz tried after begin(): what the parity test holds against PyTorch's. */
	firstStep: Float64Array | null = null;

	constructor(
		private readonly dataset: DatasetSkeleton,
		private readonly decodeBatch: BatchDecode,
		private readonly prior: CodePrior,
		readonly params: Readonly<LatentIKParams> = LATENT_IK_DEFAULTS,
	) {
		this.pinned = new PinnedPositions(dataset);
	}

	/** The kept code [Z]. */
	get code(): Float64Array {
		return this.z;
	}

	get objective(): number {
		return this.energy;
	}

	/** The kept code's decode [decodeFrames * D] (problem.decodeFrames), when a kept try decoded it; null until one has. */
	get decoded(): Float32Array | null {
		return this.keptPoses;
	}

	/** Each pin's distance from its target (cm) at the kept code. */
	distances(): Float64Array {
		const pins = this.problem?.pins ?? [];
		return Float64Array.from(pins, (_, c) => Math.hypot(this.r[3 * c], this.r[3 * c + 1], this.r[3 * c + 2]));
	}

	/** Refuses pins the solver cannot read (NaN targets, frames off the motion), then decodes the start. */
	async begin(problem: LatentProblem, maxFrames = Infinity): Promise<void> {
		this.setup(problem, maxFrames);
		await this.linearise(this.z, this.r, this.jac);
		this.fresh = true;
		this.energy = this.objective_at(this.z, this.r);
	}

	/**
	 * What begin() decodes for a drag at any of `frames`, done before the drag: every
	 * effector's position at each of them and its Jacobian, at `code` (one batched decode). A
	 * drag of any effectors at those frames from that code then begins without decoding (beginFrom).
	 */
	async prepare(
		code: ArrayLike<number>,
		cond: Float32Array | null,
		frames: readonly number[],
		maxFrames = Infinity,
	): Promise<Prepared> {
		const origin = [0, 0, 0];
		const pins = frames.flatMap((frame) =>
			Array.from(this.dataset.effectors, (_, effector) => ({ frame, effector, target: origin })),
		);
		await this.begin({ code, cond, pins, inPlace: false }, maxFrames);
		return {
			code: Float64Array.from(code),
			cond: cond === null ? null : Float32Array.from(cond),
			frames: [...frames],
			positions: Float64Array.from(this.r),
			jac: Float64Array.from(this.jac),
		};
	}

	/** begin() from a linearisation prepare() made at the same code, for pins at its frames (no contacts). */
	beginFrom(problem: LatentProblem, prepared: Prepared, maxFrames = Infinity): void {
		const n = prepared.code.length,
			effectors = this.dataset.effectors.length;
		if (problem.code.length !== n || !Array.from(problem.code).every((v, i) => v === prepared.code[i]))
			throw new LatentIKError('the prepared linearisation is of another code');
		const cond = problem.cond ?? [],
			same =
				prepared.cond?.length === problem.cond?.length && Array.from(cond).every((v, i) => v === prepared.cond?.[i]);
		if (!same || problem.inPlace)
			throw new LatentIKError('the prepared linearisation is of another style input, or of the motion with its travel');
		const rows = problem.pins.map((p) => (p.contact ? -1 : prepared.frames.indexOf(p.frame)));
		if (rows.some((r) => r < 0))
			throw new LatentIKError(
				`the prepared linearisation is of frames ${prepared.frames.join(', ')} alone, without contacts`,
			);
		this.setup(problem, maxFrames);
		for (const [c, pin] of problem.pins.entries()) {
			for (let k = 0; k < 3; k++) {
				const from = 3 * (rows[c] * effectors + pin.effector) + k;
				this.r[3 * c + k] = prepared.positions[from] - pin.target[k];
				this.jac.set(prepared.jac.subarray(from * n, (from + 1) * n), (3 * c + k) * n);
			}
		}
		this.fresh = true;
		this.energy = this.objective_at(this.z, this.r);
	}

	/** The checks and the scratch arrays of a solve of `problem`, z at its start. */
	private setup(problem: LatentProblem, maxFrames: number): void {
		const n = this.prior.mean.length;
		if (problem.code.length !== n)
			throw new LatentIKError(`the code has ${problem.code.length} numbers, the prior ${n}`);
		if (problem.pins.length === 0) throw new LatentIKError('no pins: drag an effector to pin it');
		for (const [c, pin] of problem.pins.entries()) {
			check_target(c, pin.target);
			if (!Number.isInteger(pin.frame) || pin.frame < 0 || pin.frame >= maxFrames)
				throw new LatentIKError(`pin ${c + 1}: frame ${pin.frame} is not a frame of the motion`);
			if (!Number.isInteger(pin.effector) || pin.effector < 0 || pin.effector >= this.dataset.effectors.length)
				throw new LatentIKError(`pin ${c + 1}: no effector ${pin.effector}`);
		}
		const rows = 3 * problem.pins.length;
		this.problem = problem;
		this.frames = Math.max(...problem.pins.map((p) => p.frame)) + 1;
		this.z = Float64Array.from(problem.code);
		this.weights = Float64Array.from({ length: rows }, (_, i) =>
			problem.pins[Math.floor(i / 3)].contact ? this.params.contactWeight : 1.0,
		);
		this.r = new Float64Array(rows);
		this.jac = new Float64Array(rows * n);
		this.trialZ = new Float64Array(n);
		this.trialR = new Float64Array(rows);
		this.trialJac = new Float64Array(rows * n);
		this.hessian = new Float64Array(n * n);
		this.factor = new Float64Array(n * n);
		this.gradient = new Float64Array(n);
		this.step32 = new Float64Array(n);
		this.dz = new Float64Array(n);
		this.damping = this.params.damping;
		this.growth = 2;
		this.firstStep = null;
		const batch = this.rows_per_try(n),
			k = problem.cond?.length ?? 0;
		this.latent = new Float32Array(batch * this.frames * n);
		this.cond = problem.cond === null ? null : new Float32Array(batch * this.frames * k);
		if (this.cond !== null && problem.cond !== null)
			for (let i = 0; i < batch * this.frames; i++) this.cond.set(problem.cond, i * k);
		this.row = new Float64Array(this.frames * this.dataset.spec.dim);
		this.positions = new Float64Array(batch * rows);
		const decodeFrames = problem.decodeFrames ?? this.frames;
		if (!Number.isInteger(decodeFrames) || decodeFrames < 1 || decodeFrames > maxFrames)
			throw new LatentIKError(`${decodeFrames} frames to decode is not a length of the motion`);
		this.oneFrames = Math.max(this.frames, decodeFrames);
		this.one = new Float32Array(this.oneFrames * n);
		this.oneCond = problem.cond === null ? null : new Float32Array(this.oneFrames * k);
		if (this.oneCond !== null && problem.cond !== null)
			for (let t = 0; t < this.oneFrames; t++) this.oneCond.set(problem.cond, t * k);
		this.trialPoses = this.keptPoses = null;
	}

	/**
	 * New targets for the same pins, in their order, without a decode: J = ∂FK/∂z does not
	 * depend on the targets and each residual moves by its target's change, so a live drag
	 * pays only for its next tries (ui/ik/controller.ts). z₀ stays the code the solve began at.
	 */
	retarget(targets: readonly ArrayLike<number>[]): void {
		const problem = this.problem;
		if (problem === null) throw new LatentIKError('begin() first');
		if (targets.length !== problem.pins.length)
			throw new LatentIKError(`${targets.length} targets for ${problem.pins.length} pins`);
		const pins = problem.pins.map((pin, c) => {
			const target = targets[c];
			check_target(c, target);
			for (let k = 0; k < 3; k++) this.r[3 * c + k] += pin.target[k] - target[k];
			return { ...pin, target: Float64Array.from({ length: 3 }, (_, k) => target[k]) };
		});
		this.problem = { ...problem, pins };
		this.energy = this.objective_at(this.z, this.r);
		// a new target is a new problem for the damping too: λ₁ grown against an unreachable one would crawl
		this.damping = Math.min(this.damping, this.params.damping);
		this.growth = 2;
	}

	/** One LM try (one batched decode): the step kept when it lowers E. */
	async step(): Promise<LatentStep> {
		if (this.problem === null) throw new LatentIKError('begin() first');
		const n = this.z.length;
		const predicted = this.solve_step();
		if (this.firstStep === null) this.firstStep = Float64Array.from(this.dz);
		const { trialZ: trial, trialR, trialJac } = this,
			broyden = this.params.broyden;
		for (let i = 0; i < n; i++) trial[i] = this.z[i] + this.dz[i];
		let started = performance.now();
		if (broyden) await this.evaluate(trial, trialR);
		else await this.linearise(trial, trialR, trialJac);
		let decodeMs = performance.now() - started;
		const energy = this.objective_at(trial, trialR);
		const gain = predicted > 0 ? (this.energy - energy) / predicted : -1;
		const accepted = gain > 0;
		if (broyden) this.secant_update(trialR);
		if (accepted) {
			this.damping = Math.max(this.damping * Math.max(1 / 3, 1 - (2 * gain - 1) ** 3), this.params.minDamping);
			this.growth = 2;
			[this.z, this.trialZ] = [trial, this.z];
			[this.r, this.trialR] = [trialR, this.r];
			this.keptPoses = broyden ? this.trialPoses : null;
			if (!broyden) [this.jac, this.trialJac] = [trialJac, this.jac];
			this.energy = energy;
			this.fresh = !broyden;
		} else {
			this.damping = Math.min(this.damping * this.growth, this.params.maxDamping);
			this.growth *= 2;
			if (broyden && this.fresh) this.fresh = false;
			else if (broyden) {
				// a secant Jacobian that led astray: linearise afresh at the kept code
				started = performance.now();
				await this.linearise(this.z, this.r, this.jac, this.params.refreshDifferences === 'central');
				decodeMs += performance.now() - started;
				this.energy = this.objective_at(this.z, this.r); // the batched decode's residuals, to the last float32 bit
				this.fresh = true;
			}
		}
		return {
			objective: this.energy,
			maxResidualCm: this.max_residual(),
			damping: this.damping,
			accepted,
			decodeMs,
		};
	}

	/**
	 * Broyden's rank-one update of J through the try just decoded (kept or not: either way a
	 * secant of the residuals), J += (r(z + Δz) − r(z) − JΔz) Δzᵀ / ΔzᵀΔz.
	 */
	private secant_update(trialR: Float64Array): void {
		const n = this.z.length,
			dz = this.dz,
			jac = this.jac;
		let norm = 0;
		for (let i = 0; i < n; i++) norm += dz[i] * dz[i];
		if (norm === 0) return;
		for (let u = 0; u < this.r.length; u++) {
			let predicted = 0;
			for (let i = 0; i < n; i++) predicted += jac[u * n + i] * dz[i];
			const miss = (trialR[u] - this.r[u] - predicted) / norm;
			for (let i = 0; i < n; i++) jac[u * n + i] += miss * dz[i];
		}
	}

	private max_residual(): number {
		const pins = this.problem?.pins ?? [],
			distances = this.distances();
		let worst = 0;
		for (let c = 0; c < pins.length; c++) if (!pins[c].contact) worst = Math.max(worst, distances[c]);
		return worst;
	}

	private objective_at(z: Float64Array, r: Float64Array): number {
		const { mean, precision } = this.prior,
			start = this.problem?.code ?? z,
			n = z.length;
		let fit = 0,
			prior = 0,
			stay = 0;
		for (let i = 0; i < r.length; i++) fit += this.weights[i] * r[i] * r[i];
		for (let i = 0; i < n; i++) {
			let row = 0;
			for (let j = 0; j < n; j++) row += precision[i * n + j] * (z[j] - mean[j]);
			prior += (z[i] - mean[i]) * row;
			stay += (z[i] - start[i]) ** 2;
		}
		return fit + this.params.priorWeight * 0.5 * prior + this.params.stayWeight * stay;
	}

	/**
	 * Δz into this.dz from the normal equations at the kept code (Cholesky, Z × Z: microseconds
	 * beside the decode); returns the fall in E the quadratic model predicts, −(gᵀΔ + ½ΔᵀHΔ).
	 */
	private solve_step(): number {
		const { mean, precision } = this.prior,
			{ priorWeight, stayWeight } = this.params,
			start = this.problem?.code ?? this.z,
			n = this.z.length,
			rows = this.r.length,
			h = this.hessian,
			g = this.gradient,
			jac = this.jac,
			a = this.factor;
		for (let i = 0; i < n; i++) {
			let gi = 0;
			for (let j = 0; j < n; j++) gi += precision[i * n + j] * (this.z[j] - mean[j]);
			gi = priorWeight * gi + 2 * stayWeight * (this.z[i] - start[i]);
			for (let u = 0; u < rows; u++) gi += 2 * jac[u * n + i] * this.weights[u] * this.r[u];
			g[i] = -gi; // the right-hand side
			for (let j = 0; j <= i; j++) {
				let hij = priorWeight * precision[i * n + j] + (i === j ? 2 * stayWeight : 0);
				for (let u = 0; u < rows; u++) hij += 2 * jac[u * n + i] * this.weights[u] * jac[u * n + j];
				h[i * n + j] = hij;
				h[j * n + i] = hij;
			}
		}
		// H is SPD whenever λ_p or λ_s is positive; more damping only if rounding says otherwise,
		// and a matrix no damping makes positive (NaN from the decoder) is refused
		for (let damping = Math.max(this.damping, 1e-12), tries = 0; ; damping *= 10, tries++) {
			if (tries === MAX_DAMPING_TRIES)
				throw new LatentIKError('the normal equations are not finite: the decoder returned NaN or Infinity');
			a.set(h);
			for (let i = 0; i < n; i++) a[i * n + i] += 2 * damping;
			if (cholesky_factor(a, n)) break;
		}
		cholesky_solve(a, n, g, this.dz);
		let linear = 0,
			quadratic = 0;
		for (let i = 0; i < n; i++) {
			linear += g[i] * this.dz[i];
			let row = 0;
			for (let j = 0; j < n; j++) row += h[i * n + j] * this.dz[j];
			quadratic += this.dz[i] * row;
		}
		return linear - 0.5 * quadratic;
	}

	/** Residuals r [3C] at z alone: one code decoded. */
	private async evaluate(z: Float64Array, r: Float64Array): Promise<void> {
		const problem = this.problem as LatentProblem,
			n = z.length,
			dim = this.dataset.spec.dim;
		for (let t = 0; t < this.oneFrames; t++) for (let i = 0; i < n; i++) this.one[t * n + i] = z[i];
		const poses = await this.decodeBatch(this.one, this.oneCond, 1, this.oneFrames);
		this.trialPoses = poses;
		for (let i = 0; i < this.frames * dim; i++) this.row[i] = poses[i];
		if (problem.inPlace) for (let t = 0; t < this.frames; t++) this.row.fill(0.0, t * dim + 1, t * dim + 4);
		this.pinned.compute(this.row, problem.pins, this.positions, 0);
		for (let c = 0; c < problem.pins.length; c++)
			for (let k = 0; k < 3; k++) r[3 * c + k] = this.positions[3 * c + k] - problem.pins[c].target[k];
	}

	/** Codes decoded per linearisation: z, z + h·eᵢ and (central) z − h·eᵢ. */
	private rows_per_try(n: number): number {
		const central = this.params.differences === 'central' || this.params.refreshDifferences === 'central';
		return central ? 2 * n + 1 : n + 1;
	}

	/** Residuals r [3C] and the difference Jacobian jac [3C * Z] at z: one batched decode. */
	private async linearise(
		z: Float64Array,
		r: Float64Array,
		jac: Float64Array,
		central = this.params.differences === 'central',
	): Promise<void> {
		const problem = this.problem as LatentProblem,
			n = z.length,
			batch = central ? 2 * n + 1 : n + 1,
			frames = this.frames,
			h = this.params.finiteStep,
			dim = this.dataset.spec.dim,
			rows = r.length;
		// the steps the codes actually take once rounded to float32, not ±h
		for (let i = 0; i < n; i++) this.step32[i] = Math.fround(z[i] + h) - Math.fround(central ? z[i] - h : z[i]);
		for (let b = 0; b < batch; b++) {
			const moved = b === 0 ? -1 : (b - 1) % n,
				sign = b > n ? -1 : 1;
			for (let t = 0; t < frames; t++) {
				const at = (b * frames + t) * n;
				for (let i = 0; i < n; i++) this.latent[at + i] = z[i];
				if (moved >= 0) this.latent[at + moved] = z[moved] + sign * h;
			}
		}
		const k = problem.cond?.length ?? 0;
		const poses = await this.decodeBatch(
			this.latent.subarray(0, batch * frames * n),
			this.cond?.subarray(0, batch * frames * k) ?? null,
			batch,
			frames,
		);
		for (let b = 0; b < batch; b++) {
			for (let i = 0; i < frames * dim; i++) this.row[i] = poses[b * frames * dim + i];
			if (problem.inPlace) for (let t = 0; t < frames; t++) this.row.fill(0.0, t * dim + 1, t * dim + 4);
			this.pinned.compute(this.row, problem.pins, this.positions, b * rows);
		}
		for (let c = 0; c < problem.pins.length; c++)
			for (let k = 0; k < 3; k++) r[3 * c + k] = this.positions[3 * c + k] - problem.pins[c].target[k];
		for (let u = 0; u < rows; u++) {
			for (let i = 0; i < n; i++) {
				const behind = central ? this.positions[(n + i + 1) * rows + u] : this.positions[u];
				jac[u * n + i] = (this.positions[(i + 1) * rows + u] - behind) / this.step32[i];
			}
		}
	}
}
