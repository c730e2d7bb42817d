/**
 * The thesis's "GP" baseline (§5.4, tables 5.1–5.2): the pose is the GP's predicted mean,
 * θ = μ*(e*) (eq. 5.9), with no iteration. Natural poses, but nothing pulls the
 * effectors onto their targets, so it has the largest target error.
 */
import {
	chain_fk,
	chain_state,
	type ChainState,
	effector_positions,
	type IKChain,
	TARGET_DIM,
	to_hips_frame,
} from './chain';
import type { GPPrior } from './prior';
import {
	check_input,
	DEFAULT_TOLERANCE_CM,
	type IKInput,
	type IKOptions,
	type IKSolver,
	type IKStats,
	make_stats,
	residuals,
} from './solver';

export class GPSolver implements IKSolver {
	readonly name: string;
	readonly chain: IKChain;
	readonly prior: GPPrior;
	readonly mean: Float64Array;
	readonly weights: Float64Array;
	private readonly state: ChainState;
	private readonly hipsTargets = new Float64Array(TARGET_DIM);
	private readonly q = new Float64Array(4);
	private readonly positions = new Float64Array(TARGET_DIM);
	private readonly residual = new Float64Array(TARGET_DIM);
	private readonly err = new Float64Array(2);

	constructor(chain: IKChain, prior: GPPrior, name = `GP-${prior.clusters}`) {
		this.name = name;
		this.chain = chain;
		this.prior = prior;
		this.mean = new Float64Array(chain.dim);
		this.weights = new Float64Array(prior.clusters);
		this.state = chain_state(chain);
	}

	solve(input: IKInput, out: Float64Array, options: IKOptions = {}): IKStats {
		const mask = check_input(this.chain, input);
		const start = performance.now();
		if (mask === 0) {
			for (let k = 0; k < this.chain.dim; k++) out[k] = input.theta[k];
		} else {
			to_hips_frame(
				input.rootRotation,
				input.rootPosition,
				input.targets,
				this.hipsTargets,
				this.q,
				this.chain.priorScale,
			);
			this.prior.predict(this.hipsTargets, mask, this.mean, this.weights);
			out.set(this.mean);
		}
		chain_fk(this.chain, this.state, input.rootRotation, input.rootPosition, out);
		residuals(effector_positions(this.chain, this.state, this.positions), input.targets, mask, this.residual, this.err);
		return make_stats(this.name, 0, this.err, mask, options.toleranceCm ?? DEFAULT_TOLERANCE_CM, start);
	}
}
