/** Shared setup of the IK tests: the dataset chain, the exported priors, random poses. */
import { readFileSync } from 'node:fs';
import { quat_normalize } from '../../web/src/math/quat';
import { normal as gauss } from '../../web/src/math/random';
import { type IKChain, ik_chain } from '../../web/src/ik/chain';
import { cholesky_factor } from '../../web/src/ik/linalg';
import { GPPrior, read_ik_prior } from '../../web/src/ik/prior';
import { datasetSkeleton, readJson, repo } from './fixtures';

export const dataset = datasetSkeleton();
export const chain: IKChain = ik_chain(dataset.spec, dataset.effectors);

export function load_prior(id: string): GPPrior {
	const header = readJson(`public/ik/${id}.json`) as { file: string };
	const bytes = readFileSync(repo(`public/ik/${header.file}`));
	const bin = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
	return new GPPrior(read_ik_prior(header, bin, `public/ik/${id}.json`));
}

export { gauss };

export function random_rotation(random: () => number, out = new Float64Array(4)): Float64Array {
	for (let c = 0; c < 4; c++) out[c] = gauss(random);
	return quat_normalize(out, out);
}

/** Cluster Cholesky factors of a prior, for sampling training-like poses. */
export function cluster_factors(prior: GPPrior): Float64Array[] {
	const n = prior.dim,
		size = (n * (n + 1)) / 2,
		packed = prior.tables.covariancesPacked;
	return Array.from({ length: prior.clusters }, (_, j) => {
		const a = new Float64Array(n * n);
		let p = j * size;
		for (let r = 0; r < n; r++) for (let c = r; c < n; c++) a[r * n + c] = a[c * n + r] = packed[p++];
		if (!cholesky_factor(a, n)) throw new Error('cluster covariance not SPD');
		return a;
	});
}

/** θ ~ N(μʲ, Σʲ) of a random cluster j (chosen by its share of the training frames). */
export function sample_pose(
	prior: GPPrior,
	factors: Float64Array[],
	random: () => number,
	scale = 1.0,
	out = new Float64Array(60),
): Float64Array {
	const { counts, means } = prior.tables,
		n = prior.dim;
	let total = 0;
	for (let j = 0; j < prior.clusters; j++) total += counts[j];
	let u = random() * total,
		j = 0;
	while (j < prior.clusters - 1) {
		u -= counts[j];
		if (!(u > 0)) break;
		j++;
	}
	const z = Float64Array.from({ length: n }, () => gauss(random));
	const l = factors[j];
	for (let r = 0; r < n; r++) {
		let s = 0;
		for (let c = 0; c <= r; c++) s += l[r * n + c] * z[c];
		out[r] = means[j * n + r] + scale * s;
	}
	return out;
}

/** The training-mean pose's θ (skeleton.json mean_pose[7:67]), the benchmark's start. */
export const mean_theta = (): Float64Array => dataset.meanPose.slice(7, 67);
