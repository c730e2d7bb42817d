/**
 * What each kind of model takes and offers, one plain record per kind, so that code asks the
 * record instead of comparing kind names:
 *
 *   const kind = KINDS[model.kind];
 *   kind.style              // 'code': DASAE's decoder takes the style code its own encoder outputs
 *   kind.decoder.inputs     // ['content', 'style_code']
 *   kind.transfersStyle     // true
 *
 * The ONNX names are training/export/graphs.py io_names; the manifest's are checked against
 * them when it is read (onnx_models.ts), so a renamed input fails there and not mid-decode.
 *
 *   SAE, ASAE:  decoder latent [B,T,Z]                          → pose [B,T,D]   encoder pose [B,T,D]          → latent [B,Z]
 *   CASAE:      decoder latent [B,T,Z], style [B,T,S] one-hot   → pose           encoder pose, style [B,T,S]   → latent
 *   ASFSAE:     decoder latent [B,T,Z], style [B,T,S] one-hot   → pose           encoder pose                  → latent
 *   DASAE:      decoder content [B,T,Zc], style_code [B,T,k]    → pose           encoder pose                  → content [B,Zc], style_code [B,k]
 */

export const MODEL_KINDS = ['sae', 'asae', 'casae', 'asfsae', 'dasae'] as const;
export type ModelKind = (typeof MODEL_KINDS)[number];

export interface OnnxNames {
	inputs: readonly string[];
	outputs: readonly string[];
}

/**
 * How the decoder is told which style to produce, beside the content code:
 * 'none': it is not, the style is whatever the code carries (SAE, ASAE);
 * 'one-hot': a label over the manifest's styles, the user's choice (CASAE, ASFSAE);
 * 'code': the style code its own encoder outputs after the content code, k wide (the manifest's
 * style_code_dim), so a code is content + style code (DASAE).
 */
export type StyleInput = 'none' | 'one-hot' | 'code';

export interface ModelKindInfo {
	label: string; // the thesis's name; model_label adds the style code's width and Δ
	style: StyleInput;
	decoder: OnnxNames;
	encoder: OnnxNames; // its outputs are the code's parts, in the order the atlas stores them
	decodesEachStyle: boolean; // one code decoded in every style (the explorer's styles mode): needs a style input
	transfersStyle: boolean; // one clip's content with another's style: needs the style kept apart from the content
}

export const KINDS: Readonly<Record<ModelKind, ModelKindInfo>> = {
	sae: {
		// reconstruction alone: nothing shapes its codes, so samples come from a Gaussian fitted to them (thesis §8.1.2)
		decoder: { inputs: ['latent'], outputs: ['pose'] },
		encoder: { inputs: ['pose'], outputs: ['latent'] },
		label: 'SAE',
		style: 'none',
		decodesEachStyle: false,
		transfersStyle: false,
	},
	asae: {
		// SAE with a discriminator pulling its codes toward N(0, I), which samples then come from (eq. 6.1)
		decoder: { inputs: ['latent'], outputs: ['pose'] },
		encoder: { inputs: ['pose'], outputs: ['latent'] },
		label: 'ASAE',
		style: 'none',
		decodesEachStyle: false,
		transfersStyle: false,
	},
	casae: {
		// the style label fed to encoder and decoder at every step (algorithms 6–7)
		decoder: { inputs: ['latent', 'style'], outputs: ['pose'] },
		encoder: { inputs: ['pose', 'style'], outputs: ['latent'] },
		label: 'CASAE',
		style: 'one-hot',
		decodesEachStyle: true,
		transfersStyle: false,
	},
	asfsae: {
		// a style discriminator, reversed into the encoder, keeps the style out of the code; the decoder gets the label (§7.1.3)
		decoder: { inputs: ['latent', 'style'], outputs: ['pose'] },
		encoder: { inputs: ['pose'], outputs: ['latent'] },
		label: 'ASFSAE',
		style: 'one-hot',
		decodesEachStyle: true,
		transfersStyle: false,
	},
	dasae: {
		// content and style in two codes, kept apart by discriminators (§7.2); its styles mode uses each style's mean style code
		decoder: { inputs: ['content', 'style_code'], outputs: ['pose'] },
		encoder: { inputs: ['pose'], outputs: ['content', 'style_code'] },
		label: 'DASAE',
		style: 'code',
		decodesEachStyle: true,
		transfersStyle: true,
	},
};
