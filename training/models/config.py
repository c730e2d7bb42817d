"""Training configuration: one dataclass, thesis defaults (tables 8.5 and 8.7), recorded
in every checkpoint so a run can be resumed or exported without guessing."""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

from ..errors import MotionLabError

MODEL_KINDS = ("sae", "asae", "casae", "asfsae", "dasae")

# Table 8.7, in the order [reconstruction, D_a, D_s, D_c].
THESIS_LOSS_WEIGHTS = {
    "sae": (1.0, 0.0, 0.0, 0.0),
    "asae": (1.0, 1e-3, 0.0, 0.0),
    "casae": (1.0, 1e-3, 0.0, 0.0),
    "asfsae": (1.0, 1e-3, 1e-3, 0.0),
    "dasae": (1.0, 1e-3, 5e-4, 1e-2),
}


class ConfigError(MotionLabError):
    pass


@dataclass
class TrainConfig:
    kind: str = "asae"
    delta: bool = True  # "-Δ": add the first-difference reconstruction loss (thesis §6.5)
    style_code_dim: int = 3  # DASAE-dk: size k of the style code
    latent_dim: int = 50  # table 8.5: Dense 'linear' (1, dim of latent codes); thesis: 50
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
    # models with a prior discriminator, off for SAE.
    standardize_code: bool | None = None
    init: str = "keras"  # weight initialisation: "keras" (the thesis's, see model.keras_init_) or "torch"
    epochs: int = 40
    time_budget_minutes: float = 30.0  # stop (and keep the best checkpoint) when spent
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
        if self.standardize_code is None:
            self.standardize_code = self.kind != "sae"
        if self.loss_weights is None:
            self.loss_weights = THESIS_LOSS_WEIGHTS[self.kind]
        self.loss_weights = tuple(float(w) for w in self.loss_weights)
        if not self.name:
            self.name = self.default_name()

    def default_name(self) -> str:
        base = f"dasae-d{self.style_code_dim}" if self.kind == "dasae" else self.kind
        return base + ("-delta" if self.delta else "")

    @property
    def conditional_encoder(self) -> bool:
        return self.kind == "casae"

    @property
    def conditional_decoder(self) -> bool:
        return self.kind in ("casae", "asfsae")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict, source: str = "config") -> "TrainConfig":
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"{source}: unknown config field(s) {unknown}")
        return cls(**data)

    @classmethod
    def from_file(cls, path: Path, **overrides) -> "TrainConfig":
        try:
            data = json.loads(Path(path).read_text())
        except FileNotFoundError:
            raise ConfigError(f"{path}: no such config file") from None
        except json.JSONDecodeError as error:
            raise ConfigError(f"{path}: not valid JSON ({error})") from None
        data.update({k: v for k, v in overrides.items() if v is not None})
        return cls.from_dict(data, str(path))

