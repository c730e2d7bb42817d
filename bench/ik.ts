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
 *   ms_per_frame    median over clips of (solve time of the clip / its frames)
 *   target_mse_m2   mean over all frames and the 5 effectors of |effector − target|², m²
 *   joint_mse_rad2  mean over all frames and the 60 non-root coordinates of (θ − θ_gt)², rad²
 * All methods run clip by clip in turn, after one untimed warm-up clip each, so load
 * changes hit them alike. Timings are wall-clock in this process (one core).
 *
 * The cache is `python -m training prepare --out <dir>`'s output (clips.json with the
 * split, poses.npy, meta.json); the default location is `.cache/bn2` in the repository,
 * else pass --data. Skeleton and priors come from public/ (skeleton.json and the
 * manifest's ik_priors, each checked against its sha256).
 */
import { execSync } from 'node:child_process';
import { createHash } from 'node:crypto';
import { closeSync, existsSync, mkdirSync, openSync, readdirSync, readFileSync, readSync, statSync, writeFileSync } from 'node:fs';
import { cpus, loadavg } from 'node:os';
import { basename, dirname, join, resolve } from 'node:path';
import { CCDSolver } from '../web/src/ik/ccd';
import { FULL_MASK, ik_chain, type IKChain } from '../web/src/ik/chain';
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

const REPO = resolve(dirname(new URL(import.meta.url).pathname), '..');
export const DEFAULT_CACHE = join(REPO, '.cache/bn2');
const QUICK_STRIDE = 12;
const MAX_ITERATIONS = 20;
const TOLERANCE_CM = 0.1;
const METHODS = ['JDLS', 'GP-10', 'GP-100', 'MGIK-10', 'MGIK-100', 'CCD'];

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
	jdlsDamping: number | null;
	ccdLinks: 'all' | 'limbs';
	limit: number | null;
}

function parse_args(argv: string[]): Args {
	const args: Args = {
		data: DEFAULT_CACHE, dataGiven: false, clips: [], quick: false, split: 'test', public: join(REPO, 'public'), out: null,
		methods: METHODS, mgikLambda2: null, mgikLambda1: null, jdlsDamping: null, ccdLinks: 'all', limit: null,
	};
	for (let i = 0; i < argv.length; i++) {
		const a = argv[i], value = (): string => {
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
		else if (a === '--jdls-damping') args.jdlsDamping = Number(value());
		else if (a === '--ccd-links') args.ccdLinks = value() as 'all' | 'limbs';
		else if (a === '--limit') args.limit = Number(value());
		else if (a === '--help' || a === '-h') {
			console.log(readFileSync(new URL(import.meta.url), 'utf8').split('*/')[0]);
			process.exit(0);
		} else throw new Error(`unknown argument ${a} (see --help)`);
	}
	for (const m of args.methods) if (!METHODS.includes(m)) throw new Error(`unknown method ${m}; choose from ${METHODS.join(', ')}`);
	if (args.clips.length > 0 && args.dataGiven) throw new Error('--clips and --data exclude each other');
	return args;
}

// ---------------------------------------------------------------------------- inputs

const sha256 = (bytes: Uint8Array): string => createHash('sha256').update(bytes).digest('hex');

function read_verified(path: string, expected: string): Buffer {
	const bytes = readFileSync(path);
	const actual = sha256(bytes);
	if (actual !== expected) throw new Error(`${path}: sha256 ${actual.slice(0, 12)}… does not match the manifest's ${expected.slice(0, 12)}…`);
	return bytes;
}

export function load_public(publicDir: string): { dataset: DatasetSkeleton; priors: Map<number, GPPrior>; missing: string } {
	const manifestPath = join(publicDir, 'models/manifest.json');
	if (!existsSync(manifestPath)) throw new Error(`${manifestPath} is missing; run \`python -m training publish-skeleton\``);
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
		const tables = read_ik_prior(header, bin.buffer.slice(bin.byteOffset, bin.byteOffset + bin.byteLength) as ArrayBuffer, entry.header);
		priors.set(tables.clusters, new GPPrior(tables));
	}
	const missing = priors.size === 0 ? 'no ik_priors in the manifest (run `python -m training ikprior --data <cache>`)' : '';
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

function bench_clip(dataset: DatasetSkeleton, name: string, poses: Float64Array, rotations: Float64Array, translations: Float64Array): BenchClip {
	const { spec, effectors } = dataset;
	const joints = spec.skeleton.names.length, dim = spec.dim, frames = poses.length / dim, h = spec.hips;
	const worldRot = new Float64Array(rotations.length), worldPos = new Float64Array(translations.length);
	forward_kinematics(worldRot, worldPos, spec.skeleton.parents, rotations, translations);
	const clip: BenchClip = {
		name, frames, rootRot: new Float64Array(frames * 4), rootPos: new Float64Array(frames * 3),
		targets: new Float64Array(frames * 15), theta: new Float64Array(frames * 60),
	};
	for (let f = 0; f < frames; f++) {
		// joint_Root is identity at the origin, so the Hips' local transform is its world one
		clip.rootRot.set(rotations.subarray(4 * (f * joints + h), 4 * (f * joints + h) + 4), 4 * f);
		clip.rootPos.set(translations.subarray(3 * (f * joints + h), 3 * (f * joints + h) + 3), 3 * f);
		for (let i = 0; i < 5; i++) clip.targets.set(worldPos.subarray(3 * (f * joints + effectors[i]), 3 * (f * joints + effectors[i]) + 3), 15 * f + 3 * i);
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
	if (descr !== '<f4' || fortran !== 'False' || !shape) throw new Error(`${path}: expected a C-order little-endian float32 2-D array, found ${dict.trim()}`);
	return { offset: start + length, rows: Number(shape[1]), cols: Number(shape[2]) };
}

interface CacheClip { name: string; split: string; start: number; frames: number; root0: number[] }

export function load_cache_clips(dir: string, split: string, dataset: DatasetSkeleton, quick: boolean, limit: number | null): BenchClip[] {
	const metaPath = join(dir, 'meta.json');
	if (!existsSync(metaPath)) {
		throw new Error(`${dir} is not a prepared cache (no meta.json). Prepare one with ` +
			`\`python -m training prepare --data <dataset> --out ${dir === DEFAULT_CACHE ? '.cache/bn2' : dir}\`, or pass --data <cache dir>.`);
	}
	const meta = JSON.parse(readFileSync(metaPath, 'utf8'));
	const ref = meta.reference_rotations.flat() as number[];
	const worst = ref.reduce((w: number, v: number, i: number) => Math.max(w, Math.abs(v - dataset.spec.reference[i])), 0);
	if (ref.length !== dataset.spec.reference.length || worst > 1e-9) {
		throw new Error(`${dir}: its reference rotations differ from public/skeleton.json's (by ${worst}); the priors were fitted on another cache`);
	}
	let clips = (JSON.parse(readFileSync(join(dir, 'clips.json'), 'utf8')) as CacheClip[]).filter((c) => c.split === split);
	if (clips.length === 0) throw new Error(`${dir}: no clips in split "${split}"`);
	if (quick) clips = clips.filter((_, i) => i % QUICK_STRIDE === 0);
	if (limit !== null) clips = clips.slice(0, limit);
	const path = join(dir, 'poses.npy'), fd = openSync(path, 'r');
	try {
		const { offset, cols } = npy_header(fd, path);
		if (cols !== dataset.spec.dim) throw new Error(`${path}: ${cols} columns, the pose vector has ${dataset.spec.dim}`);
		return clips.map((c) => {
			const bytes = Buffer.alloc(c.frames * cols * 4);
			readSync(fd, bytes, 0, bytes.length, offset + c.start * cols * 4);
			const poses = Float64Array.from(new Float32Array(bytes.buffer, bytes.byteOffset, c.frames * cols));
			const [rotations, translations] = decode(dataset.spec, poses, c.root0);
			return bench_clip(dataset, c.name, poses, rotations, translations);
		});
	} finally {
		closeSync(fd);
	}
}

function load_bvh_clips(paths: string[], dataset: DatasetSkeleton): BenchClip[] {
	const files: string[] = [];
	for (const p of paths) {
		if (!existsSync(p)) throw new Error(`${p}: no such file or folder`);
		if (statSync(p).isDirectory()) files.push(...readdirSync(p).filter((f) => f.toLowerCase().endsWith('.bvh')).sort().map((f) => join(p, f)));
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

interface ClipResult { ms: number; frames: number; targetSq: number; jointSq: number; iterations: number; unconverged: number }

export function run_clip(solver: IKSolver, clip: BenchClip, start: Float64Array): ClipResult {
	const theta = Float64Array.from(start);
	const input = { theta, rootRotation: clip.rootRot.subarray(0, 4), rootPosition: clip.rootPos.subarray(0, 3), targets: clip.targets.subarray(0, 15), mask: FULL_MASK };
	const options = { maxIterations: MAX_ITERATIONS, toleranceCm: TOLERANCE_CM };
	const r: ClipResult = { ms: 0, frames: clip.frames, targetSq: 0, jointSq: 0, iterations: 0, unconverged: 0 };
	for (let f = 0; f < clip.frames; f++) {
		input.rootRotation = clip.rootRot.subarray(4 * f, 4 * f + 4);
		input.rootPosition = clip.rootPos.subarray(3 * f, 3 * f + 3);
		input.targets = clip.targets.subarray(15 * f, 15 * f + 15);
		const t0 = performance.now();
		const stats = solver.solve(input, theta, options); // warm start: θ carries over
		r.ms += performance.now() - t0;
		r.targetSq += 5 * stats.rmsErrorCm * stats.rmsErrorCm; // Σ over the 5 effectors, cm²
		r.iterations += stats.iterations;
		if (!stats.converged) r.unconverged++;
		for (let k = 0; k < 60; k++) {
			const d = theta[k] - clip.theta[60 * f + k];
			r.jointSq += d * d;
		}
	}
	return r;
}

function median(values: number[]): number {
	const s = [...values].sort((a, b) => a - b), n = s.length;
	return n === 0 ? NaN : n % 2 ? s[(n - 1) / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
}

function make_solvers(chain: IKChain, priors: Map<number, GPPrior>, args: Args): { solvers: IKSolver[]; skipped: string[] } {
	const solvers: IKSolver[] = [], skipped: string[] = [];
	const mgik = { ...MGIK_DEFAULTS, ...(args.mgikLambda2 !== null ? { lambda2Scale: args.mgikLambda2 } : {}), ...(args.mgikLambda1 !== null ? { lambda1: args.mgikLambda1 } : {}) };
	for (const name of args.methods) {
		const m = /^(GP|MGIK)-(\d+)$/.exec(name);
		if (name === 'JDLS') solvers.push(new JDLSSolver(chain, args.jdlsDamping !== null ? { damping: args.jdlsDamping } : {}));
		else if (name === 'CCD') solvers.push(new CCDSolver(chain, { links: args.ccdLinks }));
		else if (m) {
			const prior = priors.get(Number(m[2]));
			if (!prior) skipped.push(`${name}: no prior with ${m[2]} clusters in the manifest`);
			else solvers.push(m[1] === 'GP' ? new GPSolver(chain, prior) : new MGIKSolver(chain, prior, mgik));
		}
	}
	return { solvers, skipped };
}

function git_commit(): { commit: string; dirty: boolean } {
	try {
		const commit = execSync('git rev-parse HEAD', { cwd: REPO, stdio: ['ignore', 'pipe', 'ignore'] }).toString().trim();
		const dirty = execSync('git status --porcelain --untracked-files=no', { cwd: REPO, stdio: ['ignore', 'pipe', 'ignore'] }).toString().trim() !== '';
		return { commit, dirty };
	} catch {
		return { commit: 'unknown', dirty: false };
	}
}

export async function main(argv: string[]): Promise<number> {
	const args = parse_args(argv);
	const { dataset, priors, missing } = load_public(args.public);
	if (missing) console.log(`note: ${missing}; GP and MGIK are skipped`);
	const chain = ik_chain(dataset.spec, dataset.effectors);
	const clips = args.clips.length > 0 ? load_bvh_clips(args.clips, dataset) : load_cache_clips(resolve(args.data), args.split, dataset, args.quick, args.limit);
	const { solvers, skipped } = make_solvers(chain, priors, args);
	for (const s of skipped) console.log(`skipped ${s}`);
	const start = dataset.meanPose.slice(7, 67);
	const frames = clips.reduce((n, c) => n + c.frames, 0);
	const source = args.clips.length > 0 ? `BVH: ${args.clips.join(' ')}` : `${resolve(args.data)} split ${args.split}${args.quick ? ` (quick: every ${QUICK_STRIDE}th clip)` : ''}`;
	console.log(`IK benchmark: ${clips.length} clips, ${frames} frames from ${source}`);
	console.log(`protocol: 5 effectors, root from ground truth, frame 0 from the training-mean pose, warm start, stop < ${10 * TOLERANCE_CM} mm or ${MAX_ITERATIONS} iterations`);

	const loadBefore = loadavg()[0];
	if (loadBefore > 0.5 * cpus().length) console.log(`note: load average ${loadBefore.toFixed(2)} on ${cpus().length} cores; timings will be inflated`);
	const warm = clips.reduce((a, c) => (c.frames > a.frames ? c : a), clips[0]); // JIT warm-up, untimed
	for (const s of solvers) run_clip(s, warm, start);
	const results = new Map<string, ClipResult[]>(solvers.map((s) => [s.name, []]));
	const began = performance.now();
	clips.forEach((clip, i) => {
		for (const s of solvers) results.get(s.name)!.push(run_clip(s, clip, start));
		if ((i + 1) % 50 === 0) console.log(`  ${i + 1}/${clips.length} clips, ${((performance.now() - began) / 1000).toFixed(0)} s`);
	});

	const methods: Record<string, Record<string, number>> = {};
	for (const s of solvers) {
		const rs = results.get(s.name)!;
		const n = rs.reduce((a, r) => a + r.frames, 0);
		methods[s.name] = {
			ms_per_frame: median(rs.map((r) => r.ms / r.frames)),
			target_mse_m2: rs.reduce((a, r) => a + r.targetSq, 0) / (5 * n) / 1e4,
			joint_mse_rad2: rs.reduce((a, r) => a + r.jointSq, 0) / (60 * n),
			mean_iterations: rs.reduce((a, r) => a + r.iterations, 0) / n,
			unconverged_fraction: rs.reduce((a, r) => a + r.unconverged, 0) / n,
		};
	}
	print_table(methods);
	console.log(`clips (${clips.length}):`);
	const names = clips.map((c) => c.name.replace(/\.bvh$/, ''));
	for (let i = 0; i < names.length; i += 4) console.log(`  ${names.slice(i, i + 4).join('  ')}`);

	const { commit, dirty } = git_commit();
	const standard = args.clips.length === 0 && !args.quick && args.split === 'test' && args.limit === null && args.methods === METHODS;
	const out = args.out ?? join(REPO, 'bench/results', standard ? 'ik.json' : args.clips.length > 0 ? 'ik-clips.json' : args.quick ? 'ik-quick.json' : `ik-${args.split}.json`);
	const report = {
		commit, dirty, date: new Date().toISOString(),
		machine: { cpu: cpus()[0]?.model ?? 'unknown', cores: cpus().length, node: process.version,
			load_average_1min: { before: Number(loadBefore.toFixed(2)), after: Number(loadavg()[0].toFixed(2)) } },
		source, frames,
		protocol: { effectors: dataset.effectors.length, start: 'training-mean pose (skeleton.json mean_pose)', warm_start: true, tolerance_mm: 10 * TOLERANCE_CM, max_iterations: MAX_ITERATIONS },
		params: {
			JDLS: { ...JDLS_DEFAULTS, ...(args.jdlsDamping !== null ? { damping: args.jdlsDamping } : {}) },
			MGIK: { ...MGIK_DEFAULTS, ...(args.mgikLambda2 !== null ? { lambda2Scale: args.mgikLambda2 } : {}), ...(args.mgikLambda1 !== null ? { lambda1: args.mgikLambda1 } : {}) },
			CCD: { links: args.ccdLinks },
		},
		clips: clips.map((c) => c.name),
		methods,
	};
	mkdirSync(dirname(out), { recursive: true });
	writeFileSync(out, `${JSON.stringify(report, null, 1)}\n`);
	console.log(`wrote ${out}`);
	return 0;
}

function print_table(methods: Record<string, Record<string, number>>): void {
	const jdls = methods.JDLS;
	const rows = [['method', 'ms/frame', '× JDLS', 'target MSE m²', 'target RMS mm', 'joint MSE rad²', '× JDLS', 'iters', 'unconv.']];
	for (const [name, m] of Object.entries(methods)) {
		rows.push([
			name, m.ms_per_frame.toFixed(4), jdls ? (m.ms_per_frame / jdls.ms_per_frame).toFixed(2) : '-',
			m.target_mse_m2.toExponential(3), (1000 * Math.sqrt(m.target_mse_m2)).toFixed(2),
			m.joint_mse_rad2.toFixed(5), jdls ? (m.joint_mse_rad2 / jdls.joint_mse_rad2).toFixed(3) : '-',
			m.mean_iterations.toFixed(2), `${(100 * m.unconverged_fraction).toFixed(1)}%`,
		]);
	}
	const widths = rows[0].map((_, c) => Math.max(...rows.map((r) => r[c].length)));
	for (const r of rows) console.log(r.map((v, c) => (c === 0 ? v.padEnd(widths[c]) : v.padStart(widths[c]))).join('  '));
}
