"""Training configuration: one dataclass, thesis defaults (tables 8.5, 8.7, 8.8-8.10), recorded
in every checkpoint so a run can be resumed or exported without guessing."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import cast

from ..errors import MotionLabError
from .augment import check_limits

AUTOENCODER_KINDS = ("sae", "svae", "asae", "casae", "asfsae", "dasae")
PREDICTOR_KINDS = ("erd", "lstm3lr")  # frame predictors, the forecasting baselines of §8.1.2
MODEL_KINDS = AUTOENCODER_KINDS + PREDICTOR_KINDS

# Table 8.7, in the order [reconstruction, D_a, D_s, D_c]; SVAE and the predictors have no adversary.
THESIS_LOSS_WEIGHTS = {
    "sae": (1.0, 0.0, 0.0, 0.0),
    "svae": (1.0, 0.0, 0.0, 0.0),
    "erd": (1.0, 0.0, 0.0, 0.0),
    "lstm3lr": (1.0, 0.0, 0.0, 0.0),
    "asae": (1.0, 1e-3, 0.0, 0.0),
    "casae": (1.0, 1e-3, 0.0, 0.0),
    "asfsae": (1.0, 1e-3, 1e-3, 0.0),
    "dasae": (1.0, 1e-3, 5e-4, 1e-2),
}


# Table 8.9's frame predictors, (encoder FC, LSTM, decoder FC) sizes, scaled to fit the shipped
# models' budget of 30 minutes on one CPU thread. Table 8.9's LSTM 3 x 1000 (LSTM3LR; ERD: FC
# 500-500, LSTM 1000-1000, FC 500-100) does not fit here: an LSTM 1000 costs ~15x an LSTM
# 256 per frame, which would leave LSTM3LR ~50 batches of 200 windows in 30 minutes. Here
# LSTM3LR is LSTM 3 x 256 → Dense (1.40 M weights, 12-22 batches a minute on one thread of
# the shared 2-core development machine, by its load); ERD is FC relu 256 → FC linear 256 →
# LSTM 2 x 256 → FC relu 256 → FC relu 256 → Dense (1.28 M weights, 13-36 batches a minute).
PREDICTOR_SIZES = {
    "lstm3lr": ((), (256, 256, 256), ()),
    "erd": ((256, 256), (256, 256), (256, 256)),
}

# Table 8.8's schedules in iterations (batches), before `schedule_scale`: Gaussian noise of
# these standard deviations (z-scored pose units) is added to the teacher-forced inputs from
# each step on, and the learning rate is multiplied by 0.1 at each decay step.
NOISE_STEPS = (250, 500, 1000, 1300, 2000, 2500, 3300)
NOISE_STDS = (5e-4, 1e-3, 5e-3, 1e-2, 1.5e-2, 2.5e-2, 3.5e-2)
DECAY_STEPS = (1500, 4500)
DECAY_RATE = 0.1


# The fields of a training recipe beyond the architecture (augmentation, normalisation, prior),
# as reports and the manifest state them.
RECIPE_FIELDS = (
    "std_floor_deg",
    "mirror",
    "offset_max_deg",
    "offset_joint_fraction",
    "time_scale",
    "bone_scale",
    "loss_weights",
    "discriminator_steps",
    "mmd_weight",
    "standardize_code",
    "warm_start",
    "unlabelled_fraction",
    "cycle_weight",
    "content_adversary_weight",
    "code_segments",
)
# Not yet among them: transfer_content_weight and transfer_style_weight (the classifiers in the
# transfer loss), which no shipped model trains with. Every checkpoint's config and the transfer
# screen's rows record them; they join RECIPE_FIELDS, and the manifest is re-exported, when a
# shipped model does.


class ConfigError(MotionLabError):
    pass


def style_input(kind: str) -> str:
    """How the decoder of `kind` is told which style to produce beside the content code (thesis
    ch. 7; the web app's StyleInput spells it alike): "one-hot", the style label (CASAE §7.1.2,
    ASFSAE §7.1.3); "code", the style code its own encoder outputs (DASAE §7.2); "none", it is
    not (SAE, SVAE, ASAE, the frame predictors)."""
    if kind in ("casae", "asfsae"):
        return "one-hot"
    return "code" if kind == "dasae" else "none"


@dataclass
class TrainConfig:
    kind: str = "asae"
    # "-Δ": add the first-difference reconstruction loss (thesis §6.5); None: on for the
    # autoencoders, off (and not allowed) for the frame predictors.
    delta: bool | None = None
    style_code_dim: int = 3  # DASAE-dk: size k of the style code
    latent_dim: int = 50  # table 8.5: Dense 'linear' (1, dim of latent codes); thesis: 50
    # Content codes per window (issue 24's less-compression variant, not the thesis's: a code
    # per window / code_segments frames, as Holden et al. 2016's convolutional autoencoder has a
    # code per few frames). The code is their concatenation, latent_dim × code_segments numbers,
    # so the prior, the adversaries and the MMD see one vector as before; the decoder holds each
    # part over its segment of the window. 1: the thesis's one code per window.
    code_segments: int = 1
    encoder_sizes: tuple[int, ...] = (100, 100, 50)  # table 8.5 layers 1-3
    decoder_sizes: tuple[int, ...] = (100, 100)  # table 8.5 layers 6-7
    discriminator_sizes: tuple[int, ...] = (100, 40)  # tables 8.5 / 8.6
    window: int = 51  # frames; 1.7 s at 30 fps as in thesis §8.1.1 (200 frames at its rate)
    stride: int = 8  # training windows start every `stride` frames (random phase per epoch)
    batch_size: int = 200  # table 8.7
    lr_autoencoder: float = 1e-3  # RMSprop, table 8.7
    lr_discriminator: float = 1e-3  # Adam, table 8.7
    loss_weights: tuple[float, float, float, float] | None = None  # None: THESIS_LOSS_WEIGHTS[kind]
    delta_weight: float = 1.0
    # BatchNorm (no affine) on the content code, see model.SequenceEncoder; None: on for the
    # models with a prior discriminator, off for SAE, SVAE (its KL term shapes the code) and
    # the frame predictors (which have no code).
    standardize_code: bool | None = None
    init: str = "keras"  # weight initialisation: "keras" (the thesis's, see model.keras_init_) or "torch"
    # SVAE (table 8.10): the loss is recon_scale * (rec + Δ + kl_weight * KL / (T * D)), KL in
    # nats per window. A Gaussian decoder of variance σ² per z-scored element has the negative
    # ELBO per element rec / (2σ²) + KL / (T * D); times 2σ², and put on the thesis's scale by
    # recon_scale (train.recon_scale_of) like every other term, that is our loss with
    # kl_weight = 2σ². σ² = 0.2 is the z-scored MSE SAE reaches in 30 minutes (checkpoints/sae/
    # train.log: val rec 0.19), the variance a maximum-likelihood decoder would settle at, so
    # this is the ELBO itself rather than a re-weighted one (a 50-D code of ~100 nats would
    # cost ~0.012 beside a reconstruction of ~0.2). Larger weights trade reconstruction for
    # prior fit: 1.0 is σ² = 0.5, the Keras VAE example's summed squared error plus KL.
    kl_weight: float = 0.4
    # Frame predictors (ERD, LSTM3LR; tables 8.8-8.9). Sizes: None takes PREDICTOR_SIZES[kind].
    frame_encoder_sizes: tuple[int, ...] | None = None
    frame_lstm_sizes: tuple[int, ...] | None = None
    frame_decoder_sizes: tuple[int, ...] | None = None
    # Table 8.8: lr 1e-3 (with its decay), clip norm 25 (grad_clip), batch 200, truncated BPTT
    # of 100 frames (our windows are 51 frames, so backpropagation runs through whole windows).
    # Adam, not the table's SGD with momentum 0.99: the table's schedule runs past its last
    # decay at 4,500 iterations, and we get ~400-1,100 (schedule_scale); per-weight adaptive
    # steps get further in few steps than one global step size tuned for many, and the
    # autoencoders the predictors are compared with train with RMSprop/Adam (table 8.7), so
    # the forecasting comparison is not one of optimisers. Not compared here by a run.
    lr_predictor: float = 1e-3
    # Multiplies NOISE_STEPS and DECAY_STEPS to fit our step counts: a 30-minute one-thread run
    # takes ~400-650 steps (LSTM3LR) or ~400-1,100 (ERD) here, by the machine's load. 0.2 keeps
    # the table's proportions and puts its last noise step (3,300) at 660, its decays (1,500,
    # 4,500) at 300 and 900: the curriculum is (nearly) complete in a typical run, and the
    # learning rate is not decayed twice before the run has had its steps.
    schedule_scale: float = 0.2
    # Floor (degrees) on the rotation channels' standard deviations in the normaliser (0: none,
    # only 1e-4). Some channels barely move in the training data (knee twist 0.05°, shoulder
    # roll 0.3°, toes 0.2-0.5°), so z-scoring turns another performer's few degrees there into
    # tens or hundreds of standard deviations, and the loss weighs those channels' error by
    # 1/std² over the joints that move. A floor near the median channel's spread (~6°) keeps
    # inputs in range and weighs a degree of error alike on every channel, as the geodesic
    # error of the evaluation does.
    std_floor_deg: float = 0.0
    # Augmentation (models/augment.py), off by default: the thesis trains on the clips as they are.
    mirror: bool = False
    offset_max_deg: float = 0.0
    offset_joint_fraction: float = 0.5
    time_scale: tuple[float, float] = (1.0, 1.0)
    bone_scale: tuple[float, float] = (1.0, 1.0)
    # The prior of eq. 6.1: D_a (and D_s) steps per batch, each on fresh N(0, I) samples (the
    # thesis: 1), and an MMD penalty between each batch's content codes and N(0, I) samples
    # (model.mmd_to_standard_normal; 0: none, the thesis's adversary alone).
    discriminator_steps: int = 1
    mmd_weight: float = 0.0
    # A weights-only checkpoint (checkpoints/<id>/weights.pt, relative to the repository) whose
    # weights start the run instead of a fresh initialisation: the shipped models are fine-tuned
    # with the generalisation recipe from their previous weights (train.warm_start_). Empty: none.
    warm_start: str = ""
    # Other people (issue 24): this share of every batch is windows of the other-performers
    # archive's train-allowed part (prepare-performers writes them beside the cache), appended
    # to the batch_size labelled ones. They carry no labels, so they take part in the losses
    # that need none (reconstruction, Δ, D_a, MMD) and are skipped by the style and content
    # adversaries; a conditional model's one-hot is zero for them. 0: the training data alone.
    unlabelled_fraction: float = 0.0
    # Style transfer that keeps the content (issue 25), DASAE only; not in the thesis. Cycle
    # consistency: each window's content code decoded with another window's style code (a
    # transfer), re-encoded, should give back that content code and that style code; the
    # weight multiplies the mean squared distance of both codes (targets detached), on the
    # scale of the weighted reconstruction (recon_scale × z-scored MSE, ~0.003 here).
    cycle_weight: float = 0.0
    # An adversary D_k that predicts the window's content from its style code, its gradient
    # reversed into the encoder (as D_s removes style from the content code, §7.1.3): the
    # style code then cannot carry what was done. Trained on the labelled windows only.
    content_adversary_weight: float = 0.0
    # Classifiers in the loss (issue 25): each window's transfer (its content code decoded with
    # another window's style code, as the cycle's) is read by frozen LSTM classifiers trained on
    # the training split alone (shipped.LOSS_CLASSIFIERS: other seeds than the judges, never the
    # judges, which stay the instrument), and the cross-entropy of the content one against the
    # source window's content label, of the style one against the target window's style label,
    # weighs in with these weights (on the scale of D_c's, table 8.7's 1e-2). Labelled windows only.
    transfer_content_weight: float = 0.0
    transfer_style_weight: float = 0.0
    # The folder of the loss classifiers' weights-only checkpoints (<name>/weights.pt), relative
    # to the working directory (the repository's checkpoints/ when run from its root), read when
    # either weight above is positive.
    loss_classifiers: str = "checkpoints"
    epochs: int = 40
    time_budget_minutes: float = 30.0  # stop (and keep the best checkpoint) when spent; CPU time on a CPU (loop.py)
    grad_clip: float = 25.0
    threads: int = 0  # torch CPU threads; 0 = torch's default
    seed: int = 0
    name: str = ""  # run name; derived from the kind when empty

    def __post_init__(self) -> None:
        if self.kind not in MODEL_KINDS:
            raise ConfigError(f"unknown model {self.kind!r}; expected one of {', '.join(MODEL_KINDS)}")
        self.encoder_sizes = tuple(self.encoder_sizes)
        self.decoder_sizes = tuple(self.decoder_sizes)
        self.discriminator_sizes = tuple(self.discriminator_sizes)
        if self.init not in ("keras", "torch"):
            raise ConfigError(f"unknown init {self.init!r}; expected 'keras' or 'torch'")
        if self.delta is None:
            self.delta = not self.predictor
        if self.delta and self.predictor:
            raise ConfigError(f"{self.kind} is a frame predictor: the Δ loss is for the autoencoders")
        if self.standardize_code is None:
            self.standardize_code = self.kind not in ("sae", "svae") + PREDICTOR_KINDS
        sizes = PREDICTOR_SIZES.get(self.kind, ((), (), ()))
        self.frame_encoder_sizes = tuple(sizes[0] if self.frame_encoder_sizes is None else self.frame_encoder_sizes)
        self.frame_lstm_sizes = tuple(sizes[1] if self.frame_lstm_sizes is None else self.frame_lstm_sizes)
        self.frame_decoder_sizes = tuple(sizes[2] if self.frame_decoder_sizes is None else self.frame_decoder_sizes)
        if self.predictor and not self.frame_lstm_sizes:
            raise ConfigError(f"{self.kind}: frame_lstm_sizes is empty; a frame predictor needs an LSTM")
        # Floats, also from a JSON file's lists; cast: their length stays the one given, as before
        self.time_scale = cast(tuple[float, float], tuple(float(v) for v in self.time_scale))
        self.bone_scale = cast(tuple[float, float], tuple(float(v) for v in self.bone_scale))
        problems = check_limits(self)
        if problems:
            raise ConfigError(
                f"augmentation outside the training limits (the benchmark's perturbations lie beyond "
                f"them): {'; '.join(problems)}"
            )
        if not 1 <= self.code_segments <= self.window:
            raise ConfigError(f"code_segments {self.code_segments}: between 1 and the window ({self.window} frames)")
        if self.code_segments > 1 and (self.predictor or self.kind == "svae"):
            raise ConfigError(f"{self.kind}: code_segments is for the autoencoders with a plain code (not SVAE)")
        if not 0.0 <= self.unlabelled_fraction < 1.0:
            raise ConfigError(f"unlabelled_fraction {self.unlabelled_fraction}: in [0, 1)")
        transfer_terms = (
            self.cycle_weight,
            self.content_adversary_weight,
            self.transfer_content_weight,
            self.transfer_style_weight,
        )
        if any(transfer_terms) and self.kind != "dasae":
            raise ConfigError(
                f"{self.kind}: cycle_weight, content_adversary_weight and the transfer_* weights are "
                "DASAE's (a style code)"
            )
        if self.discriminator_steps < 1:
            raise ConfigError(f"discriminator_steps {self.discriminator_steps}: at least 1")
        if self.loss_weights is None:
            self.loss_weights = THESIS_LOSS_WEIGHTS[self.kind]
        self.loss_weights = cast(tuple[float, float, float, float], tuple(float(w) for w in self.loss_weights))
        if not self.name:
            self.name = self.default_name()

    def default_name(self) -> str:
        base = f"dasae-d{self.style_code_dim}" if self.kind == "dasae" else self.kind
        return base + ("-delta" if self.delta else "")

    @property
    def code_dim(self) -> int:
        """The content code's size: latent_dim per segment (code_segments of them)."""
        return self.latent_dim * self.code_segments

    @property
    def predictor(self) -> bool:
        return self.kind in PREDICTOR_KINDS

    @property
    def conditional_encoder(self) -> bool:
        return self.kind == "casae"

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict, source: str = "config") -> TrainConfig:
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"{source}: unknown config field(s) {unknown}")
        return cls(**data)

    @classmethod
    def from_file(cls, path: Path, **overrides) -> TrainConfig:
        try:
            data = json.loads(Path(path).read_text())
        except FileNotFoundError:
            raise ConfigError(f"{path}: no such config file") from None
        except json.JSONDecodeError as error:
            raise ConfigError(f"{path}: not valid JSON ({error})") from None
        data.update({k: v for k, v in overrides.items() if v is not None})
        return cls.from_dict(data, str(path))
