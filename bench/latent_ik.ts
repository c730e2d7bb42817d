/**
 * `npm run bench:latent-ik`: latent-space IK (web/src/ik/latent.ts) on a seeded set of drags,
 * against per-frame MGIK on the same constraint.
 *
 *   npm run bench:latent-ik                   # 50 test-split codes per shipped model
 *   npm run bench:latent-ik -- --quick        # 8 per model (development; never committed)
 *   npm run bench:latent-ik -- --split val --prior-weight 0.3   # tuning runs (never on test)
 *   npm run bench:latent-ik -- --split val --codes 20            # another set size (development)
 *
 * The set: per shipped model, 50 seeded test-split clips at least a window (51 frames) long;
 * each clip's central window encoded by the model's encoder (onnxruntime-web's Node build,
 * as the page's worker runs it) gives the code and, for DASAE, the style code held; the
 * conditional models get the clip's style. The code decoded over the window is the unedited
 * motion. A random frame of it, a random hand, and a target 20–40 cm from that hand in a
 * random direction that is reachable: within 0.95 × the arm's length (upper arm + forearm)
 * of the shoulder at that frame, redrawn until it is.
 *
 * Per drag the solver runs from the encoded code until 500 ms of wall-clock solving (its first
 * decode included) have passed, with the page's settings ("shipped": central differences for
 * the first linearisation, forward ones for the later), with central or forward differences
 * throughout, and with the page's settings and the unedited motion's foot contacts pinned; the
 * hand's distance from its target after 100 ms and 500 ms is that of the last step finished by
 * then. Met: ≤ 2 cm at 500 ms. The edited motion (the shipped solve's code at 500 ms, decoded
 * over the window) is read
 * beside the unedited decode and beside per-frame MGIK-100 on the same constraint (IK
 * mode's sequence edit: the hand's offset at the frame blended in and out over 15 frames
 * each side, both feet pinned to their trajectories, web/src/ik/sequence.ts), and so is that
 * motion after IK mode's Foot lock as the page runs it there (model_foot_lock: the unedited
 * motion's contacts, held horizontally where the edited feet begin them; JDLS):
 *   jerk_cm       mean over frames and joints of |p_t − 3p_t−1 + 3p_t−2 − p_t−3| (cm/frame³)
 *   skating       the evaluation's rule (training/eval/metrics.py skating): ankles and toes,
 *                 contact within 2 cm of each point's floor on both frames of a step, skating
 *                 above 15 cm/s; the share of contact steps that skate
 *   style_agrees  the shipped style classifier reads the source clip's style on the motion
 *   familiarity   the explorer's readout (model/familiarity.ts): the motion's reconstruction
 *                 error by the model against its test split's, typical / unusual / far outside
 * Timings are wall-clock in this process (one thread), so the machine's load is recorded.
 */
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import * as ort from 'onnxruntime-web';
import { FOOT_L, FOOT_R, ik_chain, TARGET_DIM } from '../web/src/ik/chain';
import {
	code_prior,
	contact_pins,
	LATENT_IK_DEFAULTS,
	type LatentIKParams,
	LatentIKSolver,
	type LatentPin,
} from '../web/src/ik/latent';
import { MGIK_DEFAULTS, MGIKSolver } from '../web/src/ik/mgik';
import {
	clip_motion,
	DEFAULT_WINDOW_FRAMES,
	detect_contacts,
	model_foot_lock,
	SequenceSolve,
	sequence_plan,
} from '../web/src/ik/sequence';
import { JDLSSolver } from '../web/src/ik/jdls';
import { rng } from '../web/src/math/random';
import { read_atlas_binary, read_atlas_header } from '../web/src/model/atlas';
import { held_code_decoder, repeat } from '../web/src/model/latent';
import { measure_familiarity } from '../web/src/model/familiarity';
import { read_manifest } from '../web/src/model/manifest';
import { KINDS } from '../web/src/model/model_kinds';
import {
	configure_runtime,
	create_session,
	type Feeds,
	run_session,
	type Session,
	type TensorData,
	TensorLedger,
} from '../web/src/model/onnx_runtime';
import { type ModelInfo, read_classifier, read_model_entry } from '../web/src/model/onnx_models';
import { forward_kinematics } from '../web/src/skeleton/fk';
import { decode } from '../web/src/skeleton/pose';
import { skeleton_index } from '../web/src/skeleton/skeleton';
import type { DatasetSkeleton } from '../web/src/skeleton/skeleton_file';
import { results_json } from '../scripts/results_json.mjs';
import { machine_line, machine_record, quiet_start } from './conditions.mjs';
import { DEFAULT_CACHE, load_public, read_cache_split } from './ik';
import { git_commit, median } from './stats.mjs';

const REPO = resolve(dirname(new URL(import.meta.url).pathname), '..');
const CODES_PER_MODEL = 50;
const QUICK_CODES = 8;
const BUDGETS_MS = [100, 500];
const MET_CM = 2.0;
const DRAG_CM: [number, number] = [20, 40];
const REACH = 0.95;
const SEED = 2027;
const SKATING_POINTS = ['Foot_L', 'Toes_L', 'Foot_R', 'Toes_R'];
const SKATE_CONTACT_CM = 2.0;
const SKATE_SPEED_CM_S = 15.0;
const MGIK_CLUSTERS = 100;

interface Args {
	quick: boolean;
	codes: number | null; // per model, instead of the set's 50 (or --quick's 8): development runs only
	split: string;
	data: string;
	out: string | null;
	params: LatentIKParams;
}

const PARAM_FLAGS: Record<string, keyof LatentIKParams> = {
	'--prior-weight': 'priorWeight',
	'--stay-weight': 'stayWeight',
	'--contact-weight': 'contactWeight',
};

function parse_args(argv: string[]): Args {
	const args: Args = {
		quick: false,
		codes: null,
		split: 'test',
		data: DEFAULT_CACHE,
		out: null,
		params: { ...LATENT_IK_DEFAULTS },
	};
	for (let i = 0; i < argv.length; i++) {
		const a = argv[i];
		if (a in PARAM_FLAGS) (args.params[PARAM_FLAGS[a]] as number) = Number(argv[++i]);
		else if (a === '--quick') args.quick = true;
		else if (a === '--codes') {
			args.codes = Number(argv[++i]);
			if (!(Number.isInteger(args.codes) && args.codes > 0))
				throw new Error(`bench:latent-ik: --codes takes a positive whole number, not ${argv[i]}`);
		} else if (a === '--split') args.split = argv[++i];
		else if (a === '--data') args.data = argv[++i];
		else if (a === '--out') args.out = argv[++i];
		else if (a !== '--loaded') throw new Error(`bench:latent-ik: unknown argument ${a}`);
	}
	return args;
}

class Onnx {
	private readonly ledger = new TensorLedger();
	constructor(private readonly session: Session) {}
	static async open(path: string, inputs: string[], outputs: string[]): Promise<Onnx> {
		return new Onnx(await create_session(ort, new Uint8Array(readFileSync(path)), path, inputs, outputs));
	}
	async run(feeds: Feeds): Promise<Record<string, Float32Array>> {
		const outputs = await this.tensors(feeds);
		return Object.fromEntries(Object.entries(outputs).map(([k, v]) => [k, v.data]));
	}
	async tensors(feeds: Feeds): Promise<Record<string, TensorData>> {
		return (await run_session(ort, this.session, feeds, this.ledger)).outputs;
	}
}

/** World joint positions [T * J * 3] of pose vectors [T * D] from the origin facing +Z. */
function world_positions(dataset: DatasetSkeleton, poses: Float64Array): Float64Array {
	const [rotations, translations] = decode(dataset.spec, poses, [0, 0, 0]);
	const worldRot = new Float64Array(rotations.length),
		worldPos = new Float64Array(translations.length);
	forward_kinematics(worldRot, worldPos, dataset.spec.skeleton.parents, rotations, translations);
	return worldPos;
}

function jerk_cm(positions: Float64Array, frames: number, joints: number): number {
	let sum = 0,
		count = 0;
	for (let t = 3; t < frames; t++)
		for (let j = 0; j < joints; j++) {
			let s = 0;
			for (let k = 0; k < 3; k++) {
				const at = (f: number) => positions[3 * (f * joints + j) + k];
				s += (at(t) - 3 * at(t - 1) + 3 * at(t - 2) - at(t - 3)) ** 2;
			}
			sum += Math.sqrt(s);
			count++;
		}
	return sum / count;
}

/** training/eval/metrics.py skating: contact and skating steps over the points [T, P]. */
function skating(positions: Float64Array, frames: number, joints: number, points: number[], fps: number) {
	let contact = 0,
		skates = 0;
	for (const j of points) {
		let floor = Infinity;
		for (let t = 0; t < frames; t++) floor = Math.min(floor, positions[3 * (t * joints + j) + 1]);
		for (let t = 1; t < frames; t++) {
			const a = 3 * ((t - 1) * joints + j),
				b = 3 * (t * joints + j);
			if (positions[a + 1] - floor >= SKATE_CONTACT_CM || positions[b + 1] - floor >= SKATE_CONTACT_CM) continue;
			contact++;
			if (Math.hypot(positions[b] - positions[a], positions[b + 2] - positions[a + 2]) * fps > SKATE_SPEED_CM_S)
				skates++;
		}
	}
	return { contact, skates };
}

interface Quality {
	jerk_cm: number;
	contact_steps: number;
	skating_steps: number;
	style_agrees: boolean;
	familiarity: string; // the explorer's readout of the motion (model/familiarity.ts): typical, unusual, far-outside
}

interface Drag {
	clip: string;
	frame: number;
	effector: number;
	start_cm: number;
	differences: Record<string, { at_ms: Record<string, number>; steps: number; tries_ms: number | null }>;
	latent: Quality;
	contacts: Quality & { pins: number };
	locked: Quality & { residual_cm: number }; // the shipped solve's motion, then the page's foot lock
	unedited: Quality;
	mgik: Quality & { residual_cm: number };
}

const rng_uniform = (random: () => number, lo: number, hi: number) => lo + (hi - lo) * random();

function random_direction(random: () => number): number[] {
	for (;;) {
		const v = [0, 1, 2].map(() => 2 * random() - 1),
			n = Math.hypot(...v);
		if (n > 0.05 && n <= 1) return v.map((x) => x / n);
	}
}

export async function main(argv: string[]): Promise<number> {
	const args = parse_args(argv);
	const standard = JSON.stringify(args.params) === JSON.stringify(LATENT_IK_DEFAULTS);
	const committed = !args.quick && args.codes === null && args.split === 'test' && args.out === null && standard;
	const conditions = quiet_start('bench:latent-ik', { committed, argv });
	configure_runtime(ort, { wasmBase: null, threads: 1 });
	const publicDir = join(REPO, 'public');
	const { dataset, priors } = load_public(publicDir);
	const found = priors.get(MGIK_CLUSTERS);
	if (!found) throw new Error(`public/ik has no prior of ${MGIK_CLUSTERS} clusters (python -m training ikprior)`);
	const prior = found;
	const chain = ik_chain(dataset.spec, dataset.effectors);
	const manifestUrl = new URL('http://motion-lab.bench/models/manifest.json');
	const manifest = read_manifest(
		JSON.parse(readFileSync(join(publicDir, 'models/manifest.json'), 'utf8')),
		manifestUrl,
	);
	const local = (url: URL) => join(publicDir, url.pathname);
	if (!manifest.styleClassifier) throw new Error('the manifest has no style classifier');
	const classifierInfo = read_classifier(manifest.styleClassifier, manifestUrl, 'style');
	const classifier = await Onnx.open(local(classifierInfo.file.ref.url), ['pose'], ['style_probabilities']);
	const models = manifest.models.map((m) => read_model_entry(m, manifestUrl, manifest.poseDim));
	const skeleton = dataset.spec.skeleton,
		joints = skeleton.names.length,
		dim = dataset.spec.dim,
		fps = dataset.fps;
	const points = SKATING_POINTS.map((n) => skeleton_index(skeleton, n));
	const shoulder = (side: string) => skeleton_index(skeleton, `UpperArm_${side}`);
	const arm = (side: string) =>
		['LowerArm', 'Hand'].reduce((s, bone) => {
			const j = skeleton_index(skeleton, `${bone}_${side}`);
			return s + Math.hypot(skeleton.offsets[3 * j], skeleton.offsets[3 * j + 1], skeleton.offsets[3 * j + 2]);
		}, 0);
	const count = args.codes ?? (args.quick ? QUICK_CODES : CODES_PER_MODEL);
	const results: Record<string, unknown> = {};
	for (const model of models) {
		const random = rng(SEED ^ model.id.length);
		const window = model.window;
		const picked = read_cache_split(resolve(args.data), args.split, dataset, (clips) => {
			const long = clips.filter((c) => c.frames >= window);
			const order = long.map((_, i) => [random(), i] as const).sort((a, b) => a[0] - b[0]);
			return order.slice(0, count).map(([, i]) => long[i]);
		});
		const drags = await bench_model(model, picked, window);
		results[model.id] = summarise(drags);
		const s = results[model.id] as Record<string, Record<string, number>>;
		console.log(
			`${model.id}: met ${(100 * s.shipped.met_rate).toFixed(0)} % (central ${(100 * s.central.met_rate).toFixed(0)} %, forward ${(100 * s.forward.met_rate).toFixed(0)} %), ` +
				`median ${s.shipped.median_cm_500.toFixed(2)} cm at 500 ms; jerk ×${s.quality.latent_jerk_ratio.toFixed(2)} ` +
				`(MGIK ×${s.quality.mgik_jerk_ratio.toFixed(2)}); with contacts met ${(100 * s.shipped_contacts.met_rate).toFixed(0)} %, ` +
				`skating ${s.quality.unedited_skating.toFixed(2)} → ${s.quality.latent_skating.toFixed(2)} ` +
				`(contacts ${s.quality.contacts_skating.toFixed(2)}, MGIK ${s.quality.mgik_skating.toFixed(2)})`,
		);
		results[model.id] = { ...s, drags };
	}

	async function bench_model(
		model: ModelInfo,
		picked: { clip: { name: string; style: string; frames: number }; poses: Float64Array }[],
		window: number,
	): Promise<Drag[]> {
		const decoder = await Onnx.open(local(model.decoder.ref.url), model.decoder.inputs, model.decoder.outputs);
		const encoder = await Onnx.open(local(model.encoder.ref.url), model.encoder.inputs, model.encoder.outputs);
		const header = read_atlas_header(JSON.parse(readFileSync(local(model.atlas.url), 'utf8')), model.atlas.url, model);
		const bin = readFileSync(local(header.binary.url));
		const atlas = read_atlas_binary(header, bin.buffer.slice(bin.byteOffset, bin.byteOffset + bin.byteLength));
		const kind = KINDS[model.kind];
		const decodeBatch = held_code_decoder(model, (feeds) => decoder.tensors(feeds));
		const decode_code = async (code: ArrayLike<number>, cond: Float32Array | null): Promise<Float64Array> => {
			const held = cond === null ? null : repeat(cond, window);
			return Float64Array.from(await decodeBatch(repeat(Float32Array.from(code), window), held, 1, window));
		};
		const codePrior = code_prior(model.prior, atlas.codeGaussian.mean, atlas.codeGaussian.cholesky);
		const quality = async (poses: Float64Array, style: number): Promise<Quality> => {
			const positions = world_positions(dataset, poses);
			const { contact, skates } = skating(positions, window, joints, points, fps);
			const probabilities = (await classifier.run({ pose: { data: Float32Array.from(poses), dims: [1, window, dim] } }))
				.style_probabilities;
			const top = probabilities.indexOf(Math.max(...probabilities));
			const reading = await measure_familiarity(
				model,
				model.familiarity,
				dataset.spec,
				poses,
				Math.max(style, 0),
				(part, feeds) => (part === 'encoder' ? encoder : decoder).tensors(feeds),
			);
			return {
				familiarity: reading.verdict,
				jerk_cm: jerk_cm(positions, window, joints),
				contact_steps: contact,
				skating_steps: skates,
				style_agrees: classifierInfo.labels[top] === model.styles[style],
			};
		};
		const drags: Drag[] = [];
		const random = rng(SEED + model.latentDim + model.id.length);
		for (const { clip, poses } of picked) {
			const startFrame = Math.floor((clip.frames - window) / 2);
			const windowPoses = Float32Array.from(poses.subarray(startFrame * dim, (startFrame + window) * dim));
			const style = model.styles.indexOf(clip.style);
			const feeds: Feeds = { pose: { data: windowPoses, dims: [1, window, dim] } };
			if (kind.encoder.inputs.includes('style')) {
				const oneHot = new Float32Array(window * model.styles.length);
				for (let t = 0; t < window; t++) oneHot[t * model.styles.length + style] = 1;
				feeds.style = { data: oneHot, dims: [1, window, model.styles.length] };
			}
			const encoded = await encoder.run(feeds);
			const code = Float64Array.from(encoded[kind.encoder.outputs[0]]);
			const cond =
				kind.style === 'code'
					? Float32Array.from(encoded.style_code)
					: kind.style === 'one-hot'
						? Float32Array.from({ length: model.styles.length }, (_, s) => (s === style ? 1 : 0))
						: null;
			const unedited = await decode_code(code, cond);
			const positions = world_positions(dataset, unedited);
			// the drag: a frame, a hand, a reachable target 20–40 cm away
			let frame = 0,
				effector = 0,
				target: number[] = [];
			for (let tries = 0; target.length === 0; tries++) {
				if (tries > 1000) throw new Error(`${model.id} ${clip.name}: no reachable target found`);
				frame = Math.floor(random() * window);
				effector = random() < 0.5 ? 1 : 2; // Hand_L, Hand_R
				const side = effector === 1 ? 'L' : 'R',
					hand = dataset.effectors[effector];
				const from = [0, 1, 2].map((k) => positions[3 * (frame * joints + hand) + k]);
				const sh = [0, 1, 2].map((k) => positions[3 * (frame * joints + shoulder(side)) + k]);
				for (let d = 0; d < 100; d++) {
					const dir = random_direction(random),
						dist = rng_uniform(random, DRAG_CM[0], DRAG_CM[1]);
					const t = from.map((p, k) => p + dir[k] * dist);
					if (Math.hypot(...t.map((v, k) => v - sh[k])) <= REACH * arm(side)) {
						target = t;
						break;
					}
				}
			}
			const hand = dataset.effectors[effector];
			const startCm = Math.hypot(...target.map((v, k) => v - positions[3 * (frame * joints + hand) + k]));
			const drag: Drag = {
				clip: clip.name,
				frame,
				effector,
				start_cm: startCm,
				differences: {},
				latent: null as unknown as Quality,
				contacts: null as unknown as Quality & { pins: number },
				locked: null as unknown as Quality & { residual_cm: number },
				unedited: await quality(unedited, style),
				mgik: null as unknown as Quality & { residual_cm: number },
			};
			const motion = clip_motion(chain, unedited, [0, 0, 0]);
			const kept = contact_pins(detect_contacts(motion.effectors, window, 1 / fps));
			const shipped = [args.params.differences, args.params.refreshDifferences] as const;
			const runs = [
				['shipped', ...shipped, []],
				['central', 'central', 'central', []],
				['forward', 'forward', 'forward', []],
				['shipped+contacts', ...shipped, kept],
			] as const;
			for (const [name, differences, refreshDifferences, extra] of runs) {
				const params: LatentIKParams = { ...args.params, differences, refreshDifferences };
				const solver = new LatentIKSolver(dataset, decodeBatch, codePrior, params);
				const started = performance.now();
				const pins: LatentPin[] = [{ frame, effector, target }, ...extra];
				await solver.begin({ code, cond, pins, inPlace: false }, window);
				const budget = BUDGETS_MS[BUDGETS_MS.length - 1];
				const trace: [number, number][] = [[performance.now() - started, solver.distances()[0]]];
				let steps = 0,
					kept = Float64Array.from(solver.code); // the code at the last step finished within the budget
				while (performance.now() - started < budget) {
					await solver.step();
					steps++;
					const at = performance.now() - started;
					trace.push([at, solver.distances()[0]]);
					if (at <= budget) kept = Float64Array.from(solver.code);
				}
				const at_ms: Record<string, number> = {};
				for (const budget of BUDGETS_MS) {
					const done = trace.filter(([t]) => t <= budget);
					at_ms[String(budget)] = done.length === 0 ? startCm : done[done.length - 1][1];
				}
				const triesMs = steps > 0 ? (trace[trace.length - 1][0] - trace[0][0]) / steps : null; // none finished: a very busy machine
				drag.differences[name] = { at_ms, steps, tries_ms: triesMs };
				const editedPoses = await decode_code(kept, cond);
				const edited = await quality(editedPoses, style);
				if (name === 'shipped') {
					drag.latent = edited;
					// then IK mode's Foot lock, as the page runs it on a motion solved through the model (session.footLock)
					const m = clip_motion(chain, editedPoses, [0, 0, 0]);
					const job = new SequenceSolve(chain, m, model_foot_lock(m, motion, 1 / fps).plan, new JDLSSolver(chain));
					job.run();
					const locked = clip_motion(chain, job.poses, [0, 0, 0]).effectors.subarray(TARGET_DIM * frame + 3 * effector);
					drag.locked = {
						...(await quality(job.poses, style)),
						residual_cm: Math.hypot(...target.map((v, k) => v - locked[k])),
					};
				}
				if (name === 'shipped+contacts') drag.contacts = { ...edited, pins: extra.length };
			}
			// per-frame MGIK on the same constraint, the feet pinned to their trajectories
			const targets = Float64Array.from(motion.effectors.subarray(TARGET_DIM * frame, TARGET_DIM * (frame + 1)));
			targets.set(target, 3 * effector);
			const plan = sequence_plan(motion, {
				key: frame,
				before: DEFAULT_WINDOW_FRAMES,
				after: DEFAULT_WINDOW_FRAMES,
				mask: (1 << effector) | (1 << FOOT_L) | (1 << FOOT_R),
				targets,
			});
			const job = new SequenceSolve(chain, motion, plan, new MGIKSolver(chain, prior, MGIK_DEFAULTS));
			const solved = job.run();
			drag.mgik = { ...(await quality(job.poses, style)), residual_cm: solved.worstErrorCm };
			drags.push(drag);
		}
		return drags;
	}

	const { commit, dirty } = git_commit(REPO);
	const out =
		args.out ??
		join(
			REPO,
			'bench/results',
			committed ? 'latent-ik.json' : args.quick ? 'latent-ik-quick.json' : `latent-ik-${args.split}.json`,
		);
	const machine = machine_record(conditions, { node: process.version });
	console.log(machine_line(machine));
	const report = {
		commit,
		dirty,
		date: new Date().toISOString(),
		machine,
		split: args.split,
		protocol: {
			codes_per_model: count,
			frames: 'the model window (51)',
			drag_cm: DRAG_CM,
			reach: `within ${REACH} × the arm's length of the shoulder`,
			budgets_ms: BUDGETS_MS,
			met_cm: MET_CM,
			mgik: `MGIK-${MGIK_CLUSTERS}, sequence edit ±${DEFAULT_WINDOW_FRAMES} frames, feet pinned`,
			skating: { points: SKATING_POINTS, contact_cm: SKATE_CONTACT_CM, speed_cm_s: SKATE_SPEED_CM_S },
			seed: SEED,
		},
		params: args.params,
		models: results,
	};
	mkdirSync(dirname(out), { recursive: true });
	writeFileSync(out, results_json(report, out));
	console.log(`wrote ${out}`);
	return 0;
}

function summarise(drags: Drag[]) {
	const by = (differences: string) => {
		const at = (budget: number) => drags.map((d) => d.differences[differences].at_ms[String(budget)]);
		const final = at(500);
		return {
			met_rate: final.filter((r) => r <= MET_CM).length / drags.length,
			met_100_rate: at(100).filter((r) => r <= MET_CM).length / drags.length,
			median_cm_100: median(at(100)),
			median_cm_500: median(final),
			misses_cm: final.filter((r) => r > MET_CM).sort((a, b) => a - b),
			median_tries_ms: median(
				drags.map((d) => d.differences[differences].tries_ms).filter((ms): ms is number => ms !== null),
			),
		};
	};
	const mean = (values: number[]) => values.reduce((a, b) => a + b, 0) / values.length;
	const jerk = (pick: (d: Drag) => Quality) => mean(drags.map((d) => pick(d).jerk_cm));
	const skate = (pick: (d: Drag) => Quality) => {
		const contact = drags.reduce((s, d) => s + pick(d).contact_steps, 0);
		return contact === 0 ? 0 : drags.reduce((s, d) => s + pick(d).skating_steps, 0) / contact;
	};
	const agree = (pick: (d: Drag) => Quality) => drags.filter((d) => pick(d).style_agrees).length / drags.length;
	const typical = (pick: (d: Drag) => Quality) =>
		drags.filter((d) => pick(d).familiarity === 'typical').length / drags.length;
	const unedited = (d: Drag) => d.unedited,
		latent = (d: Drag) => d.latent,
		contacts = (d: Drag) => d.contacts,
		locked = (d: Drag) => d.locked,
		mgik = (d: Drag) => d.mgik;
	return {
		drags: drags.length,
		median_start_cm: median(drags.map((d) => d.start_cm)),
		shipped: by('shipped'),
		central: by('central'),
		forward: by('forward'),
		shipped_contacts: by('shipped+contacts'),
		quality: {
			unedited_jerk_cm: jerk(unedited),
			latent_jerk_ratio: jerk(latent) / jerk(unedited),
			contacts_jerk_ratio: jerk(contacts) / jerk(unedited),
			mgik_jerk_ratio: jerk(mgik) / jerk(unedited),
			unedited_skating: skate(unedited),
			latent_skating: skate(latent),
			contacts_skating: skate(contacts),
			mgik_skating: skate(mgik),
			unedited_style_agreement: agree(unedited),
			latent_style_agreement: agree(latent),
			contacts_style_agreement: agree(contacts),
			mgik_style_agreement: agree(mgik),
			unedited_typical: typical(unedited),
			latent_typical: typical(latent),
			contacts_typical: typical(contacts),
			mgik_typical: typical(mgik),
			mgik_median_residual_cm: median(drags.map((d) => d.mgik.residual_cm)),
			locked_jerk_ratio: jerk(locked) / jerk(unedited),
			locked_skating: skate(locked),
			locked_style_agreement: agree(locked),
			locked_typical: typical(locked),
			locked_met_rate: drags.filter((d) => d.locked.residual_cm <= MET_CM).length / drags.length,
		},
	};
}
