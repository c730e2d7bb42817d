/**
 * `npm run bench:ik`: the thesis's IK protocol (§5.4, tables 5.1 and 5.2) on held-out clips.
 *
 *   npm run bench:ik                                  # test split of the prepared cache
 *   npm run bench:ik -- --quick                       # a ~30 s subset (every 12th test clip)
 *   npm run bench:ik -- --data /tmp/cache             # another prepared cache
 *   npm run bench:ik -- --clips my_motions/ a.bvh     # any BVH clips of the dataset skeleton
 *   npm run bench:ik -- --split val --mgik-lambda2 0.03  # tuning runs (never on test)
 *
 * Protocol: each clip is reconstructed from the world trajectories of its 5 effectors
 * (Head, Hand_L, Hand_R, Foot_L, Foot_R origins); the root (Hips world rotation and
 * position) is the ground truth's; frame 0 starts from the training-mean pose
 * (skeleton.json mean_pose[7:67]) and every later frame warm-starts from the method's
 * previous solution; a solve stops when every effector is < 1 mm from its target or
 * after 20 iterations. Reported per method:
 *   ms_per_frame           median over clips of (solve time of the clip / its frames)
 *   target_mse_m2          mean over all frames and the 5 effectors of |effector − target|², m²
 *   joint_mse_rad2         mean over all frames and the 60 non-root coordinates of (θ − θ_gt)², rad²
 *   linked_joint_mse_rad2  the same over the 39 coordinates that move a pinned effector only (the
 *                          other 21 — head, hands, feet, toes — move none: JDLS and CCD leave them
 *                          at the start pose, which flatters a prior in the 60-coordinate figure)
 *   pose_change_rad        temporal smoothness of the reconstructed clips: mean over frames and
 *   jerk_rad               coordinates of |θ_t − θ_t−1| and of |θ_t − 3θ_t−1 + 3θ_t−2 − θ_t−3|
 *                          (per frame, at the clips' 30 fps), beside the ground truth's
 * Methods: JDLS at its speed-tuned damping (the fewest iterations per frame on validation;
 * the default λ = 1 cm²) and at its accuracy-tuned one (JDLS-accurate: the lowest joint
 * error on validation among those reaching ≤ 1 mm RMS), GP-M and MGIK-M for every shipped
 * prior, three.js CCDIKSolver (CCD), and the npm package closed-chain-ik (its
 * restPoseFactor tuned on validation the same way, rest pose = the training mean). The
 * selection runs first, on every 12th validation clip (closed-chain-ik, ~40× slower, on
 * every 48th), and is written into the results with the grid it chose from. The strongest
 * peer is the non-prior method with the lowest joint error among those reaching ≤ 1 mm RMS.
 * All methods run clip by clip in turn, after one untimed warm-up clip each, so load
 * changes hit them alike. Timings are wall-clock in this process (one core).
 *
 * The cache is `python -m training prepare --out <dir>`'s output (clips.json with the
 * split, poses.npy, meta.json); the default location is `.cache/bn2` in the repository,
 * else pass --data. Skeleton and priors come from public/ (skeleton.json and the
 * manifest's ik_priors, each checked against its sha256).
 */
import { createHash } from 'node:crypto';
import {
	closeSync,
	existsSync,
	mkdirSync,
	openSync,
	readdirSync,
	readFileSync,
	readSync,
	statSync,
	writeFileSync,
} from 'node:fs';
import { basename, dirname, join, resolve } from 'node:path';
import { CCDSolver } from '../web/src/ik/ccd';
import { EFFECTOR_COUNT, FULL_MASK, ik_chain, type IKChain } from '../web/src/ik/chain';
import { GPSolver } from '../web/src/ik/gp';
import { JDLS_DEFAULTS, JDLSSolver } from '../web/src/ik/jdls';
import { MGIK_DEFAULTS, MGIKSolver } from '../web/src/ik/mgik';
import { GPPrior, read_ik_prior } from '../web/src/ik/prior';
import type { IKSolver } from '../web/src/ik/solver';
import { parse_bvh } from '../web/src/skeleton/bvh';
import { bvh_to_local, forward_kinematics } from '../web/src/skeleton/fk';
import { decode, encode } from '../web/src/skeleton/pose';
import { skeleton_mismatch } from '../web/src/skeleton/skeleton';
import { type DatasetSkeleton, read_skeleton_file } from '../web/src/skeleton/skeleton_file';
import { CLOSED_CHAIN_DEFAULTS, ClosedChainSolver } from './ik_closed_chain';
import { results_json } from '../scripts/results_json.mjs';
import { js_gemm_probe, machine_line, machine_record, quiet_start } from './conditions.mjs';
import { git_commit, median } from './stats.mjs';

const REPO = resolve(dirname(new URL(import.meta.url).pathname), '..');
export const DEFAULT_CACHE = join(REPO, '.cache/bn2');
const QUICK_STRIDE = 12;
const MAX_ITERATIONS = 20;
const TOLERANCE_CM = 0.1;
const METHODS = ['JDLS', 'JDLS-accurate', 'GP-10', 'GP-100', 'MGIK-10', 'MGIK-100', 'CCD', 'closed-chain-ik'];
/** The methods without a learned prior; the strongest of them is what MGIK is measured against. */
export const PEERS = ['JDLS', 'JDLS-accurate', 'CCD', 'closed-chain-ik'];
/** Validation grids (the selection is written into the results). */
const JDLS_DAMPINGS = [0.1, 0.3, 1, 3, 10, 30, 100, 300, 1000]; // cm²
const REST_POSE_FACTORS = [0, 0.001, 0.003, 0.01, 0.03, 0.1, 0.3, 1];
const VAL_STRIDE = QUICK_STRIDE,
	CLOSED_CHAIN_VAL_STRIDE = 4 * QUICK_STRIDE;

interface Args {
	data: string;
	dataGiven: boolean;
	clips: string[];
	quick: boolean;
	split: string;
	public: string;
	out: string | null;
	methods: string[];
	mgikLambda2: number | null;
	mgikLambda1: number | null;
	ccdLinks: 'all' | 'limbs';
	limit: number | null;
}

function parse_args(argv: string[]): Args {
	const args: Args = {
		data: DEFAULT_CACHE,
		dataGiven: false,
		clips: [],
		quick: false,
		split: 'test',
		public: join(REPO, 'public'),
		out: null,
		methods: METHODS,
		mgikLambda2: null,
		mgikLambda1: null,
		ccdLinks: 'all',
		limit: null,
	};
	for (let i = 0; i < argv.length; i++) {
		const a = argv[i],
			value = (): string => {
				if (i + 1 >= argv.length) throw new Error(`${a} needs a value`);
				return argv[++i];
			};
		if (a === '--quick') args.quick = true;
		else if (a === '--data') [args.data, args.dataGiven] = [value(), true];
		else if (a === '--clips') while (i + 1 < argv.length && !argv[i + 1].startsWith('--')) args.clips.push(argv[++i]);
		else if (a === '--split') args.split = value();
		else if (a === '--public') args.public = value();
		else if (a === '--out') args.out = value();
		else if (a === '--methods') args.methods = value().split(',');
		else if (a === '--mgik-lambda2') args.mgikLambda2 = Number(value());
		else if (a === '--mgik-lambda1') args.mgikLambda1 = Number(value());
		else if (a === '--ccd-links') args.ccdLinks = value() as 'all' | 'limbs';
		else if (a === '--limit') args.limit = Number(value());
		else if (a === '--help' || a === '-h') {
			console.log(readFileSync(new URL(import.meta.url), 'utf8').split('*/')[0]);
			process.exit(0);
		} else throw new Error(`unknown argument ${a} (see --help)`);
	}
	for (const m of args.methods)
		if (!METHODS.includes(m)) throw new Error(`unknown method ${m}; choose from ${METHODS.join(', ')}`);
	if (args.clips.length > 0 && args.dataGiven) throw new Error('--clips and --data exclude each other');
	return args;
}

// ---------------------------------------------------------------------------- inputs

const sha256 = (bytes: Uint8Array): string => createHash('sha256').update(bytes).digest('hex');

function read_verified(path: string, expected: string): Buffer {
	const bytes = readFileSync(path);
	const actual = sha256(bytes);
	if (actual !== expected)
		throw new Error(`${path}: sha256 ${actual.slice(0, 12)}… does not match the manifest's ${expected.slice(0, 12)}…`);
	return bytes;
}

export function load_public(publicDir: string): {
	dataset: DatasetSkeleton;
	priors: Map<number, GPPrior>;
	missing: string;
} {
	const manifestPath = join(publicDir, 'models/manifest.json');
	if (!existsSync(manifestPath))
		throw new Error(`${manifestPath} is missing; run \`python -m training publish-skeleton\``);
	const manifest = JSON.parse(readFileSync(manifestPath, 'utf8'));
	const base = join(publicDir, 'models');
	const skeletonBytes = read_verified(join(base, manifest.skeleton.file), manifest.skeleton.sha256);
	const dataset = read_skeleton_file(JSON.parse(skeletonBytes.toString('utf8')), 'skeleton.json');
	const priors = new Map<number, GPPrior>();
	for (const entry of manifest.ik_priors ?? []) {
		const files = new Map<string, Buffer>();
		for (const f of entry.files) files.set(basename(f.file), read_verified(join(base, f.file), f.sha256));
		const headerBytes = files.get(basename(entry.header));
		if (!headerBytes) throw new Error(`manifest ik_priors ${entry.id}: header ${entry.header} is not among its files`);
		const header = JSON.parse(headerBytes.toString('utf8'));
		const bin = files.get(header.file);
		if (!bin) throw new Error(`manifest ik_priors ${entry.id}: table file ${header.file} is not among its files`);
		const tables = read_ik_prior(
			header,
			bin.buffer.slice(bin.byteOffset, bin.byteOffset + bin.byteLength) as ArrayBuffer,
			entry.header,
		);
		priors.set(tables.clusters, new GPPrior(tables));
	}
	const missing =
		priors.size === 0 ? 'no ik_priors in the manifest (run `python -m training ikprior --data <cache>`)' : '';
	return { dataset, priors, missing };
}

/** A clip as the protocol needs it: per-frame root, targets and ground-truth θ. */
export interface BenchClip {
	name: string;
	frames: number;
	rootRot: Float64Array; // [F * 4]
	rootPos: Float64Array; // [F * 3]
	targets: Float64Array; // [F * 15]
	theta: Float64Array; // [F * 60]
}

function bench_clip(
	dataset: DatasetSkeleton,
	name: string,
	poses: Float64Array,
	rotations: Float64Array,
	translations: Float64Array,
): BenchClip {
	const { spec, effectors } = dataset;
	const joints = spec.skeleton.names.length,
		dim = spec.dim,
		frames = poses.length / dim,
		h = spec.hips;
	const worldRot = new Float64Array(rotations.length),
		worldPos = new Float64Array(translations.length);
	forward_kinematics(worldRot, worldPos, spec.skeleton.parents, rotations, translations);
	const clip: BenchClip = {
		name,
		frames,
		rootRot: new Float64Array(frames * 4),
		rootPos: new Float64Array(frames * 3),
		targets: new Float64Array(frames * 15),
		theta: new Float64Array(frames * 60),
	};
	for (let f = 0; f < frames; f++) {
		// joint_Root is identity at the origin, so the Hips' local transform is its world one
		clip.rootRot.set(rotations.subarray(4 * (f * joints + h), 4 * (f * joints + h) + 4), 4 * f);
		clip.rootPos.set(translations.subarray(3 * (f * joints + h), 3 * (f * joints + h) + 3), 3 * f);
		for (let i = 0; i < 5; i++)
			clip.targets.set(
				worldPos.subarray(3 * (f * joints + effectors[i]), 3 * (f * joints + effectors[i]) + 3),
				15 * f + 3 * i,
			);
		clip.theta.set(poses.subarray(f * dim + 7, f * dim + 67), 60 * f);
	}
	return clip;
}

/** The header of a .npy file: little-endian float32, C order, 2-D. */
function npy_header(fd: number, path: string): { offset: number; rows: number; cols: number } {
	const head = Buffer.alloc(12);
	readSync(fd, head, 0, 12, 0);
	if (head.toString('latin1', 0, 6) !== '\x93NUMPY') throw new Error(`${path}: not a .npy file`);
	const major = head[6];
	const length = major === 1 ? head.readUInt16LE(8) : head.readUInt32LE(8);
	const start = major === 1 ? 10 : 12;
	const text = Buffer.alloc(length);
	readSync(fd, text, 0, length, start);
	const dict = text.toString('latin1');
	const descr = /'descr':\s*'([^']+)'/.exec(dict)?.[1];
	const fortran = /'fortran_order':\s*(True|False)/.exec(dict)?.[1];
	const shape = /'shape':\s*\((\d+),\s*(\d+)\)/.exec(dict);
	if (descr !== '<f4' || fortran !== 'False' || !shape)
		throw new Error(`${path}: expected a C-order little-endian float32 2-D array, found ${dict.trim()}`);
	return { offset: start + length, rows: Number(shape[1]), cols: Number(shape[2]) };
}

export interface CacheClip {
	name: string;
	content: string;
	style: string;
	split: string;
	start: number;
	frames: number;
	root0: number[];
}

/**
 * The clips of one split of a prepared cache, with their pose vectors [F * D], after checking
 * that the cache's reference rotations are public/skeleton.json's; `select` picks among the
 * split's clips before their poses are read.
 */
export function read_cache_split(
	dir: string,
	split: string,
	dataset: DatasetSkeleton,
	select: (clips: CacheClip[]) => CacheClip[] = (clips) => clips,
): { clip: CacheClip; poses: Float64Array }[] {
	const metaPath = join(dir, 'meta.json');
	if (!existsSync(metaPath)) {
		throw new Error(
			`${dir} is not a prepared cache (no meta.json). Prepare one with ` +
				`\`python -m training prepare --data <dataset> --out ${dir === DEFAULT_CACHE ? '.cache/bn2' : dir}\`, or pass --data <cache dir>.`,
		);
	}
	const meta = JSON.parse(readFileSync(metaPath, 'utf8'));
	const ref = meta.reference_rotations.flat() as number[];
	const worst = ref.reduce(
		(w: number, v: number, i: number) => Math.max(w, Math.abs(v - dataset.spec.reference[i])),
		0,
	);
	if (ref.length !== dataset.spec.reference.length || worst > 1e-9) {
		throw new Error(
			`${dir}: its reference rotations differ from public/skeleton.json's (by ${worst}); the priors were fitted on another cache`,
		);
	}
	const clips = select(
		(JSON.parse(readFileSync(join(dir, 'clips.json'), 'utf8')) as CacheClip[]).filter((c) => c.split === split),
	);
	if (clips.length === 0) throw new Error(`${dir}: no clips in split "${split}"`);
	const path = join(dir, 'poses.npy'),
		fd = openSync(path, 'r');
	try {
		const { offset, cols } = npy_header(fd, path);
		if (cols !== dataset.spec.dim) throw new Error(`${path}: ${cols} columns, the pose vector has ${dataset.spec.dim}`);
		return clips.map((clip) => {
			const bytes = Buffer.alloc(clip.frames * cols * 4);
			readSync(fd, bytes, 0, bytes.length, offset + clip.start * cols * 4);
			return { clip, poses: Float64Array.from(new Float32Array(bytes.buffer, bytes.byteOffset, clip.frames * cols)) };
		});
	} finally {
		closeSync(fd);
	}
}

export function load_cache_clips(
	dir: string,
	split: string,
	dataset: DatasetSkeleton,
	quick: boolean,
	limit: number | null,
): BenchClip[] {
	const select = (clips: CacheClip[]): CacheClip[] => {
		const some = quick ? clips.filter((_, i) => i % QUICK_STRIDE === 0) : clips;
		return limit !== null ? some.slice(0, limit) : some;
	};
	return read_cache_split(dir, split, dataset, select).map(({ clip, poses }) => {
		const [rotations, translations] = decode(dataset.spec, poses, clip.root0);
		return bench_clip(dataset, clip.name, poses, rotations, translations);
	});
}

function load_bvh_clips(paths: string[], dataset: DatasetSkeleton): BenchClip[] {
	const files: string[] = [];
	for (const p of paths) {
		if (!existsSync(p)) throw new Error(`${p}: no such file or folder`);
		if (statSync(p).isDirectory())
			files.push(
				...readdirSync(p)
					.filter((f) => f.toLowerCase().endsWith('.bvh'))
					.sort()
					.map((f) => join(p, f)),
			);
		else files.push(p);
	}
	const clips: BenchClip[] = [];
	for (const file of files) {
		try {
			const bvh = parse_bvh(readFileSync(file, 'utf8'), file);
			const reason = skeleton_mismatch(dataset.spec.skeleton, bvh);
			if (reason) throw new Error(reason);
			const [rotations, translations] = bvh_to_local(bvh);
			const [poses] = encode(dataset.spec, rotations, translations);
			clips.push(bench_clip(dataset, basename(file), poses, rotations, translations));
		} catch (error) {
			console.log(`skipped ${file}: ${(error as Error).message}`);
		}
	}
	if (clips.length === 0) throw new Error(`no usable BVH clips in ${paths.join(' ')}`);
	return clips;
}

// ---------------------------------------------------------------------------- protocol

interface ClipResult {
	ms: number;
	frames: number;
	targetSq: number;
	jointSq: number;
	linkedSq: number;
	iterations: number;
	unconverged: number;
	change: number;
	jerk: number; // Σ |Δθ| and Σ |Δ³θ| over frames and coordinates
}

/** The coordinates that move a pinned effector (1) or none (0). */
function linked_coordinates(chain: IKChain, mask: number): Uint8Array {
	const linked = new Uint8Array(chain.dim);
	for (let i = 0; i < EFFECTOR_COUNT; i++)
		if ((mask >> i) & 1) for (const k of chain.links[i]) linked.fill(1, 3 * k, 3 * k + 3);
	return linked;
}

/** Σ |θ_t − θ_t−1| and Σ |θ_t − 3θ_t−1 + 3θ_t−2 − θ_t−3| of a clip's θ [F * n]. */
function roughness(theta: Float64Array, frames: number, n: number): { change: number; jerk: number } {
	let change = 0.0,
		jerk = 0.0;
	for (let f = 1; f < frames; f++) {
		for (let k = 0; k < n; k++) {
			const i = f * n + k;
			change += Math.abs(theta[i] - theta[i - n]);
			if (f >= 3) jerk += Math.abs(theta[i] - 3.0 * theta[i - n] + 3.0 * theta[i - 2 * n] - theta[i - 3 * n]);
		}
	}
	return { change, jerk };
}

export function run_clip(solver: IKSolver, clip: BenchClip, start: Float64Array, mask = FULL_MASK): ClipResult {
	const n = solver.chain.dim,
		linked = linked_coordinates(solver.chain, mask);
	const theta = Float64Array.from(start),
		solved = new Float64Array(clip.frames * n);
	const input = {
		theta,
		rootRotation: clip.rootRot.subarray(0, 4),
		rootPosition: clip.rootPos.subarray(0, 3),
		targets: clip.targets.subarray(0, 15),
		mask,
	};
	const options = { maxIterations: MAX_ITERATIONS, toleranceCm: TOLERANCE_CM };
	const r: ClipResult = {
		ms: 0,
		frames: clip.frames,
		targetSq: 0,
		jointSq: 0,
		linkedSq: 0,
		iterations: 0,
		unconverged: 0,
		change: 0,
		jerk: 0,
	};
	for (let f = 0; f < clip.frames; f++) {
		input.rootRotation = clip.rootRot.subarray(4 * f, 4 * f + 4);
		input.rootPosition = clip.rootPos.subarray(3 * f, 3 * f + 3);
		input.targets = clip.targets.subarray(15 * f, 15 * f + 15);
		const t0 = performance.now();
		const stats = solver.solve(input, theta, options); // warm start: θ carries over
		r.ms += performance.now() - t0;
		r.targetSq += 5 * stats.rmsErrorCm * stats.rmsErrorCm; // Σ over the 5 effectors, cm² (all pinned in the protocol)
		r.iterations += stats.iterations;
		if (!stats.converged) r.unconverged++;
		for (let k = 0; k < n; k++) {
			const d = theta[k] - clip.theta[n * f + k];
			r.jointSq += d * d;
			if (linked[k]) r.linkedSq += d * d;
		}
		solved.set(theta, n * f);
	}
	Object.assign(r, roughness(solved, clip.frames, n));
	return r;
}

/** Per-method figures of a run over clips (see the header). */
function summarise(rs: ClipResult[], linkedCount: number, dim: number): Record<string, number | null> {
	const n = rs.reduce((a, r) => a + r.frames, 0),
		sum = (key: keyof ClipResult): number => rs.reduce((a, r) => a + r[key], 0);
	const iterations = sum('iterations');
	return {
		ms_per_frame: median(rs.map((r) => r.ms / r.frames)),
		target_mse_m2: sum('targetSq') / (5 * n) / 1e4,
		joint_mse_rad2: sum('jointSq') / (dim * n),
		linked_joint_mse_rad2: sum('linkedSq') / (linkedCount * n),
		mean_iterations: Number.isNaN(iterations) ? null : iterations / n, // null: the solver does not report them (closed-chain-ik)
		unconverged_fraction: sum('unconverged') / n,
		pose_change_rad: sum('change') / (dim * rs.reduce((a, r) => a + r.frames - 1, 0)),
		jerk_rad: sum('jerk') / (dim * rs.reduce((a, r) => a + Math.max(r.frames - 3, 0), 0)),
	};
}

const rms_mm = (m: Record<string, number | null>): number => 1000 * Math.sqrt(m.target_mse_m2 as number);

interface Selection {
	chosen: number;
	criterion: string;
	grid: { value: number; target_rms_mm: number; joint_mse_rad2: number; mean_iterations: number | null }[];
}

/**
 * The validation selection: every value of a grid on the validation clips; `pick` chooses
 * among the rows (each a value with its target RMS, joint error and iterations).
 */
function select(
	values: number[],
	make: (v: number) => IKSolver,
	clips: BenchClip[],
	start: Float64Array,
	criterion: string,
	pick: (rows: Selection['grid']) => Selection['grid'][number],
): Selection {
	const linked = linked_coordinates(make(values[0]).chain, FULL_MASK).reduce((a, b) => a + b, 0);
	const grid = values.map((value) => {
		const solver = make(value),
			m = summarise(
				clips.map((c) => run_clip(solver, c, start)),
				linked,
				solver.chain.dim,
			);
		return {
			value,
			target_rms_mm: Number(rms_mm(m).toFixed(4)),
			joint_mse_rad2: Number((m.joint_mse_rad2 as number).toPrecision(4)),
			mean_iterations: m.mean_iterations === null ? null : Number(m.mean_iterations.toFixed(4)),
		};
	});
	return { chosen: pick(grid).value, criterion, grid };
}

const reaching = (rows: Selection['grid'], tol: number) => rows.filter((r) => r.target_rms_mm <= tol);
const most_accurate = (tol: number) => (rows: Selection['grid']) =>
	reaching(rows, tol).reduce((a, b) => (b.joint_mse_rad2 < a.joint_mse_rad2 ? b : a));
/** Fewest iterations; within 1 % of the fewest, the largest damping (the most robust near singularities). */
const fastest = (tol: number) => (rows: Selection['grid']) => {
	const ok = reaching(rows, tol),
		least = Math.min(...ok.map((r) => r.mean_iterations as number));
	return ok.filter((r) => (r.mean_iterations as number) <= 1.01 * least).at(-1)!;
};

function validation_selection(
	chain: IKChain,
	dataset: DatasetSkeleton,
	args: Args,
	start: Float64Array,
	log: (line: string) => void,
): Record<string, Selection> {
	const all = load_cache_clips(resolve(args.data), 'val', dataset, false, null);
	const clips = all.filter((_, i) => i % VAL_STRIDE === 0),
		few = all.filter((_, i) => i % CLOSED_CHAIN_VAL_STRIDE === 0);
	const tol = 10 * TOLERANCE_CM;
	log(`validation selection on ${clips.length} validation clips (closed-chain-ik: ${few.length})`);
	const jdlsSpeed = select(
		JDLS_DAMPINGS,
		(d) => new JDLSSolver(chain, { damping: d }),
		clips,
		start,
		`fewest iterations per frame with target RMS ≤ ${tol} mm`,
		fastest(tol),
	);
	const jdlsAccurate = {
		...jdlsSpeed,
		chosen: most_accurate(tol)(jdlsSpeed.grid).value,
		criterion: `lowest joint error with target RMS ≤ ${tol} mm`,
	};
	log(`  JDLS damping: ${jdlsSpeed.chosen} cm² (speed), ${jdlsAccurate.chosen} cm² (accuracy)`);
	const closedChain = select(
		REST_POSE_FACTORS,
		(f) => new ClosedChainSolver(chain, start, { restPoseFactor: f }),
		few,
		start,
		`lowest joint error with target RMS ≤ ${tol} mm`,
		most_accurate(tol),
	);
	log(`  closed-chain-ik restPoseFactor: ${closedChain.chosen}`);
	return { JDLS: jdlsSpeed, 'JDLS-accurate': jdlsAccurate, 'closed-chain-ik': closedChain };
}

function make_solvers(
	chain: IKChain,
	priors: Map<number, GPPrior>,
	args: Args,
	start: Float64Array,
	selection: Record<string, Selection> | null,
): { solvers: IKSolver[]; skipped: string[] } {
	const solvers: IKSolver[] = [],
		skipped: string[] = [];
	const mgik = {
		...MGIK_DEFAULTS,
		...(args.mgikLambda2 !== null ? { lambda2Scale: args.mgikLambda2 } : {}),
		...(args.mgikLambda1 !== null ? { lambda1: args.mgikLambda1 } : {}),
	};
	const chosen = (name: string, fallback: number): number => selection?.[name]?.chosen ?? fallback;
	for (const name of args.methods) {
		const m = /^(GP|MGIK)-(\d+)$/.exec(name);
		if (name === 'JDLS') solvers.push(new JDLSSolver(chain, { damping: chosen(name, JDLS_DEFAULTS.damping) }));
		else if (name === 'JDLS-accurate')
			solvers.push(new JDLSSolver(chain, { damping: chosen(name, JDLS_DEFAULTS.damping) }, name));
		else if (name === 'CCD') solvers.push(new CCDSolver(chain, { links: args.ccdLinks }));
		else if (name === 'closed-chain-ik')
			solvers.push(
				new ClosedChainSolver(chain, start, { restPoseFactor: chosen(name, CLOSED_CHAIN_DEFAULTS.restPoseFactor) }),
			);
		else if (m) {
			const prior = priors.get(Number(m[2]));
			if (!prior) skipped.push(`${name}: no prior with ${m[2]} clusters in the manifest`);
			else solvers.push(m[1] === 'GP' ? new GPSolver(chain, prior) : new MGIKSolver(chain, prior, mgik));
		}
	}
	return { solvers, skipped };
}

/** Installed versions of the packages the benchmark runs. */
function versions(): Record<string, string> {
	const version = (pkg: string): string =>
		JSON.parse(readFileSync(join(REPO, 'node_modules', pkg, 'package.json'), 'utf8')).version;
	return {
		node: process.version,
		three: version('three'),
		'closed-chain-ik': version('closed-chain-ik'),
		vite: version('vite'),
	};
}

/** Whether a run of these arguments writes the committed bench/results/ik.json. */
const is_standard = (args: Args): boolean =>
	args.clips.length === 0 && !args.quick && args.split === 'test' && args.limit === null && args.methods === METHODS;

export async function main(argv: string[]): Promise<number> {
	const args = parse_args(argv);
	const conditions = quiet_start('bench:ik', { committed: is_standard(args) && args.out === null, argv });
	const { dataset, priors, missing } = load_public(args.public);
	if (missing) console.log(`note: ${missing}; GP and MGIK are skipped`);
	const chain = ik_chain(dataset.spec, dataset.effectors);
	const clips =
		args.clips.length > 0
			? load_bvh_clips(args.clips, dataset)
			: load_cache_clips(resolve(args.data), args.split, dataset, args.quick, args.limit);
	const start = dataset.meanPose.slice(7, 67);
	const frames = clips.reduce((n, c) => n + c.frames, 0);
	const source =
		args.clips.length > 0
			? `BVH: ${args.clips.join(' ')}`
			: `${resolve(args.data)} split ${args.split}${args.quick ? ` (quick: every ${QUICK_STRIDE}th clip)` : ''}`;
	console.log(`IK benchmark: ${clips.length} clips, ${frames} frames from ${source}`);
	console.log(
		`protocol: 5 effectors, root from ground truth, frame 0 from the training-mean pose, warm start, stop < ${10 * TOLERANCE_CM} mm or ${MAX_ITERATIONS} iterations`,
	);
	const needsSelection = args.methods.some((m) => m in { JDLS: 1, 'JDLS-accurate': 1, 'closed-chain-ik': 1 });
	const selection =
		needsSelection && args.clips.length === 0 ? validation_selection(chain, dataset, args, start, console.log) : null;
	if (needsSelection && !selection)
		console.log(
			'note: no prepared cache (--clips), so no validation selection: JDLS and closed-chain-ik run at their defaults',
		);
	const { solvers, skipped } = make_solvers(chain, priors, args, start, selection);
	for (const s of skipped) console.log(`skipped ${s}`);

	const probe = js_gemm_probe(); // before the timed solves, on the same core
	const warm = clips.reduce((a, c) => (c.frames > a.frames ? c : a), clips[0]); // JIT warm-up, untimed
	for (const s of solvers) run_clip(s, warm, start);
	const results = new Map<string, ClipResult[]>(solvers.map((s) => [s.name, []]));
	const began = performance.now();
	clips.forEach((clip, i) => {
		for (const s of solvers) results.get(s.name)!.push(run_clip(s, clip, start));
		if ((i + 1) % 50 === 0)
			console.log(`  ${i + 1}/${clips.length} clips, ${((performance.now() - began) / 1000).toFixed(0)} s`);
	});

	const linkedCount = linked_coordinates(chain, FULL_MASK).reduce((a, b) => a + b, 0);
	const methods: Record<string, Record<string, number | null>> = {};
	for (const s of solvers) methods[s.name] = summarise(results.get(s.name)!, linkedCount, chain.dim);
	const truth = clips.reduce(
		(a, c) => {
			const r = roughness(c.theta, c.frames, chain.dim);
			return {
				change: a.change + r.change,
				jerk: a.jerk + r.jerk,
				pairs: a.pairs + c.frames - 1,
				triples: a.triples + Math.max(c.frames - 3, 0),
			};
		},
		{ change: 0, jerk: 0, pairs: 0, triples: 0 },
	);
	const groundTruth = {
		pose_change_rad: truth.change / (chain.dim * truth.pairs),
		jerk_rad: truth.jerk / (chain.dim * truth.triples),
	};
	const strongest = strongest_peer(methods, 10 * TOLERANCE_CM);
	print_table(methods, groundTruth, strongest);
	console.log(machine_line(machine_record(conditions, { js_gemm: probe })));
	console.log(`clips (${clips.length}):`);
	const names = clips.map((c) => c.name.replace(/\.bvh$/, ''));
	for (let i = 0; i < names.length; i += 4) console.log(`  ${names.slice(i, i + 4).join('  ')}`);

	const { commit, dirty } = git_commit(REPO);
	const standard = is_standard(args);
	const out =
		args.out ??
		join(
			REPO,
			'bench/results',
			standard
				? 'ik.json'
				: args.clips.length > 0
					? 'ik-clips.json'
					: args.quick
						? 'ik-quick.json'
						: `ik-${args.split}.json`,
		);
	const report = {
		commit,
		dirty,
		date: new Date().toISOString(),
		machine: machine_record(conditions, { node: process.version, js_gemm: probe }),
		versions: versions(),
		source,
		frames,
		protocol: {
			effectors: dataset.effectors.length,
			start: 'training-mean pose (skeleton.json mean_pose)',
			warm_start: true,
			tolerance_mm: 10 * TOLERANCE_CM,
			max_iterations: MAX_ITERATIONS,
			linked_coordinates: linkedCount,
			smoothness: 'mean |Δθ| and |Δ³θ| per frame and coordinate, rad',
		},
		params: {
			JDLS: { ...JDLS_DEFAULTS, damping: selection?.JDLS.chosen ?? JDLS_DEFAULTS.damping },
			'JDLS-accurate': { ...JDLS_DEFAULTS, damping: selection?.['JDLS-accurate'].chosen ?? JDLS_DEFAULTS.damping },
			MGIK: {
				...MGIK_DEFAULTS,
				...(args.mgikLambda2 !== null ? { lambda2Scale: args.mgikLambda2 } : {}),
				...(args.mgikLambda1 !== null ? { lambda1: args.mgikLambda1 } : {}),
			},
			CCD: { links: args.ccdLinks },
			'closed-chain-ik': {
				...CLOSED_CHAIN_DEFAULTS,
				restPoseFactor: selection?.['closed-chain-ik'].chosen ?? CLOSED_CHAIN_DEFAULTS.restPoseFactor,
				rest_pose: 'training mean',
			},
		},
		selection,
		peers: PEERS.filter((p) => methods[p]),
		strongest_peer: strongest,
		ground_truth: groundTruth,
		clips: clips.map((c) => c.name),
		methods,
	};
	mkdirSync(dirname(out), { recursive: true });
	writeFileSync(out, results_json(report, out));
	console.log(`wrote ${out}`);
	return 0;
}

/** The peer with the lowest joint error among those reaching target RMS ≤ tol mm (null when none does). */
export function strongest_peer(methods: Record<string, Record<string, number | null>>, tol: number): string | null {
	const ok = PEERS.filter((p) => methods[p] && rms_mm(methods[p]) <= tol);
	return ok.length === 0
		? null
		: ok.reduce((a, b) => ((methods[b].joint_mse_rad2 as number) < (methods[a].joint_mse_rad2 as number) ? b : a));
}

function print_table(
	methods: Record<string, Record<string, number | null>>,
	truth: { pose_change_rad: number; jerk_rad: number },
	strongest: string | null,
): void {
	const jdls = methods.JDLS,
		peer = strongest ? methods[strongest] : null;
	const ratio = (
		m: Record<string, number | null>,
		base: Record<string, number | null> | null | undefined,
		key: string,
		digits: number,
	): string => (base ? ((m[key] as number) / (base[key] as number)).toFixed(digits) : '-');
	const rows = [
		[
			'method',
			'ms/frame',
			'× JDLS',
			'target RMS mm',
			'joint MSE',
			`× ${strongest ?? 'peer'}`,
			'linked MSE',
			`× ${strongest ?? 'peer'}`,
			'Δθ',
			'jerk',
			'iters',
			'unconv.',
		],
	];
	for (const [name, m] of Object.entries(methods)) {
		rows.push([
			name,
			(m.ms_per_frame as number).toFixed(4),
			ratio(m, jdls, 'ms_per_frame', 2),
			rms_mm(m).toFixed(2),
			(m.joint_mse_rad2 as number).toFixed(5),
			ratio(m, peer, 'joint_mse_rad2', 3),
			(m.linked_joint_mse_rad2 as number).toFixed(5),
			ratio(m, peer, 'linked_joint_mse_rad2', 3),
			(m.pose_change_rad as number).toFixed(5),
			(m.jerk_rad as number).toFixed(5),
			m.mean_iterations === null ? '-' : m.mean_iterations.toFixed(2),
			`${(100 * (m.unconverged_fraction as number)).toFixed(1)}%`,
		]);
	}
	rows.push([
		'ground truth',
		'',
		'',
		'',
		'',
		'',
		'',
		'',
		truth.pose_change_rad.toFixed(5),
		truth.jerk_rad.toFixed(5),
		'',
		'',
	]);
	const widths = rows[0].map((_, c) => Math.max(...rows.map((r) => r[c].length)));
	for (const r of rows)
		console.log(r.map((v, c) => (c === 0 ? v.padEnd(widths[c]) : v.padStart(widths[c]))).join('  '));
	console.log(`strongest peer (lowest joint error at ≤ ${10 * TOLERANCE_CM} mm RMS): ${strongest ?? 'none'}`);
}
