/**
 * The page's side of the rig corpus check (training/retarget/corpus.py is Python's): clips of
 * other-performers.tar.xz retargeted by web/src/retarget and judged by an FK that is not the
 * retargeter's: three.js's quaternions and matrices, one rotation channel at a time as the file
 * declares them. The same bones, goals and seeded sample as Python's.
 *
 *   const clips = corpus_clips(archive);              // sorted member names
 *   const chosen = corpus_sample(clips, 10);           // Python's sample(…, 10): the same names
 *   const dir = extract_members(archive, chosen);      // ./archive.ts: a temporary folder; rmSync it after
 *   const row = check_clip(readFileSync(join(dir, chosen[0]), 'utf8'), chosen[0], spec);
 */
import { Matrix4, Quaternion, Vector3 } from 'three';
import { rng } from '../../web/src/math/random';
import { contact_drift, detect_contacts } from '../../web/src/retarget/contacts';
import { frame_rotation, UNITS } from '../../web/src/retarget/source';
import { make_plan, retarget } from '../../web/src/retarget/transfer';
import { type Bvh, num_frames, parse_bvh, write_bvh } from '../../web/src/skeleton/bvh';
import { encode, local_to_bvh, type PoseSpec } from '../../web/src/skeleton/pose';
import { archive_members } from './archive';

export const LIMB_MEDIAN_DEG = 5.0,
	LIMB_P95_DEG = 12.0; // training/retarget/corpus.py's goals
export const SAMPLE_SEED = 21;
// The measured chains, root end first: a bone runs from a mapped joint to the next mapped one that lies elsewhere at rest.
const CHAINS = [
	['Hips', 'Spine', 'Chest', 'Neck', 'Head'],
	...['L', 'R'].flatMap((s) =>
		[
			['Shoulder', 'UpperArm', 'LowerArm', 'Hand'],
			['UpperLeg', 'LowerLeg', 'Foot', 'Toes'],
		].map((c) => c.map((j) => `${j}_${s}`)),
	),
];

export interface RigRow {
	clip: string;
	family: string;
	frames: number;
	finite: boolean;
	limb_median_deg: number;
	limb_p95_deg: number;
	bones: number;
	contacts: number;
	drift_cm: number;
}

/** The archive's BVH clips, sorted (the order Python's `sorted` gives these ASCII names). */
export function corpus_clips(archive: string): string[] {
	return archive_members(archive)
		.filter((n) => n.endsWith('.bvh'))
		.sort();
}

/** `count` names drawn without replacement by mulberry32 (Python's corpus.sample draws the same ones), sorted. */
export function corpus_sample(names: readonly string[], count: number, seed = SAMPLE_SEED): string[] {
	const pool = [...names],
		next = rng(seed),
		out: string[] = [];
	for (let i = 0; i < Math.min(count, names.length); i++) out.push(...pool.splice(Math.floor(next() * pool.length), 1));
	return out.sort();
}

/**
 * World joint positions [F][J] (file units) from the channels as written, with three.js: each
 * rotation channel turns about its own axis after the ones before it; position channels
 * replace the offset. `sites`: each End Site's world positions [F] by its joint (a wrist where
 * a rig has no hands).
 */
export function three_fk(bvh: Bvh): { joints: Vector3[][]; sites: Map<number, Vector3[]> } {
	const joints = bvh.names.length,
		frames = num_frames(bvh);
	const stride = bvh.channels.reduce((n, c) => n + c.length, 0);
	const axis = { X: new Vector3(1, 0, 0), Y: new Vector3(0, 1, 0), Z: new Vector3(0, 0, 1) };
	const local = new Matrix4(),
		q = new Quaternion(),
		turn = new Quaternion(),
		p = new Vector3(),
		one = new Vector3(1, 1, 1);
	const world = Array.from({ length: joints }, () => new Matrix4());
	const out: Vector3[][] = [];
	const sites = new Map([...bvh.endSites.keys()].map((j) => [j, [] as Vector3[]]));
	for (let f = 0; f < frames; f++) {
		let column = f * stride;
		const row: Vector3[] = [];
		for (let j = 0; j < joints; j++) {
			p.set(bvh.offsets[3 * j], bvh.offsets[3 * j + 1], bvh.offsets[3 * j + 2]);
			q.identity();
			for (const c of bvh.channels[j]) {
				const v = bvh.motion[column++];
				const a = c[0] as 'X' | 'Y' | 'Z';
				if (c.endsWith('position')) p.setComponent('XYZ'.indexOf(a), v);
				else q.multiply(turn.setFromAxisAngle(axis[a], (v * Math.PI) / 180));
			}
			local.compose(p, q, one);
			const parent = bvh.parents[j];
			if (parent < 0) world[j].copy(local);
			else world[j].multiplyMatrices(world[parent], local);
			row.push(new Vector3().setFromMatrixPosition(world[j]));
		}
		for (const [j, site] of bvh.endSites)
			sites.get(j)!.push(new Vector3(site[0], site[1], site[2]).applyMatrix4(world[j]));
		out.push(row);
	}
	return { joints: out, sites };
}

/** [dataset joint, the dataset joint its bone runs to, or null for a handless forearm's End Site]. */
function bone_pairs(mapping: Record<string, string>, source: Bvh, shortest: number): [string, string | null][] {
	const rest: Vector3[] = []; // every rotation zero: each joint at its parent's plus its offset
	source.names.forEach((_, j) => {
		const offset = new Vector3(source.offsets[3 * j], source.offsets[3 * j + 1], source.offsets[3 * j + 2]);
		rest.push(source.parents[j] < 0 ? offset : offset.add(rest[source.parents[j]]));
	});
	const at = (joint: string): Vector3 => rest[source.names.indexOf(mapping[joint])];
	const pairs: [string, string | null][] = [];
	for (const chain of CHAINS) {
		const mapped = chain.filter((j) => j in mapping);
		mapped.forEach((joint, i) => {
			const along = mapped.slice(i + 1).find((next) => at(next).distanceTo(at(joint)) >= shortest) ?? null;
			if (along !== null) pairs.push([joint, along]);
			else if (
				joint.startsWith('LowerArm') &&
				!(`Hand_${joint.at(-1)}` in mapping) &&
				source.endSites.has(source.names.indexOf(mapping[joint]))
			) {
				pairs.push([joint, null]);
			}
		});
	}
	return pairs;
}

const degrees = (a: Vector3, b: Vector3): number => (a.angleTo(b) * 180) / Math.PI;

function quantile(sorted: Float64Array, q: number): number {
	const x = (q / 100) * (sorted.length - 1),
		lo = Math.floor(x),
		hi = Math.ceil(x);
	return sorted[lo] + (sorted[hi] - sorted[lo]) * (x - lo); // numpy's default (linear) percentile
}

/** A measured angle (degrees) or drift (cm) as the results file keeps it (corpus.py's _kept). */
const kept = (value: number): number => Math.round(value * 1e4) / 1e4;

/** One clip retargeted by the page's code and judged by three.js's FK. */
export function check_clip(text: string, name: string, spec: PoseSpec): RigRow {
	const source = parse_bvh(text, name);
	const plan = make_plan(source, spec, name);
	const [rotations, translations] = retarget(plan, spec, source);
	const [poses, root0] = encode(spec, rotations, translations);
	const result = parse_bvh(
		write_bvh(local_to_bvh(spec.skeleton, rotations, translations, source.frameTime)),
		`${name} retargeted`,
	);
	const { joints: src, sites } = three_fk(source),
		out = three_fk(result).joints;
	const w = frame_rotation(plan.frame); // file axes → y up, [w, x, y, z]
	const c = new Quaternion(w[1], w[2], w[3], w[0]);
	const target = spec.skeleton.names;
	const angles: number[] = [];
	for (const [joint, child] of bone_pairs(plan.mapping, source, plan.shortest / UNITS[plan.frame.units])) {
		const s = source.names.indexOf(plan.mapping[joint]);
		const far = child === null ? sites.get(s)! : src.map((row) => row[source.names.indexOf(plan.mapping[child])]);
		const j = target.indexOf(joint),
			k = target.indexOf(child ?? `Hand_${joint.at(-1)}`);
		out.forEach((row, f) => {
			angles.push(degrees(row[k].clone().sub(row[j]), far[f].clone().sub(src[f][s]).applyQuaternion(c)));
		});
	}
	const sorted = Float64Array.from(angles).sort();
	// Contacts found in the source (y up, cm) and the result's ankles' drift during them.
	const scale = UNITS[plan.frame.units];
	const srcFeet = new Float64Array(6 * src.length),
		outFeet = new Float64Array(6 * out.length);
	['L', 'R'].forEach((side, k) => {
		const s = source.names.indexOf(plan.mapping[`Foot_${side}`]),
			t = target.indexOf(`Foot_${side}`);
		src.forEach((row, f) => {
			srcFeet.set(row[s].clone().applyQuaternion(c).multiplyScalar(scale).toArray(), 6 * f + 3 * k);
		});
		out.forEach((row, f) => {
			outFeet.set(row[t].toArray(), 6 * f + 3 * k);
		});
	});
	const contacts = detect_contacts(srcFeet, source.frameTime);
	const drift = contacts.length ? Math.max(...contact_drift(outFeet, contacts)) : 0;
	return {
		clip: name,
		family: name.split('/').at(-2)!,
		frames: num_frames(source),
		finite: poses.every(Number.isFinite) && root0.every(Number.isFinite),
		limb_median_deg: kept(quantile(sorted, 50)),
		limb_p95_deg: kept(quantile(sorted, 95)),
		bones: angles.length / out.length,
		contacts: contacts.length,
		drift_cm: kept(drift),
	};
}

/** What a row fails of the goals, in words (empty when it passes). */
export function row_problems(row: RigRow): string[] {
	const problems: string[] = [];
	if (!row.finite) problems.push('non-finite pose vectors');
	if (row.limb_median_deg > LIMB_MEDIAN_DEG || row.limb_p95_deg > LIMB_P95_DEG) {
		problems.push(
			`limb directions ${row.limb_median_deg.toFixed(2)}° median, ${row.limb_p95_deg.toFixed(2)}° p95 (goals ≤ ${LIMB_MEDIAN_DEG}°, ≤ ${LIMB_P95_DEG}°)`,
		);
	}
	return problems;
}
