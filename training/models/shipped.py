"""Which models are trained and which are shipped, side by side.

`train-all` trains TRAINED_BY_TRAIN_ALL: the shipped set and the DASAE style-size sweep
(d2, d3, d5, d8). `export` ships EXPORTED_MODEL_IDS from their weights-only checkpoints
(`checkpoints/<id>/weights.pt`, written by `promote`) plus the style classifier. The shipped
DASAE is d8 (best transfer among those within 15 % of SAE's reconstruction, picked by
`sanity`); `export --dasae <id>` ships another one in its place.
"""
from __future__ import annotations

from .config import TrainConfig

TRAINED_BY_TRAIN_ALL = (
    TrainConfig(kind="sae", delta=False),
    TrainConfig(kind="asae"),
    TrainConfig(kind="casae"),
    TrainConfig(kind="asfsae"),
    TrainConfig(kind="dasae", style_code_dim=2),
    TrainConfig(kind="dasae", style_code_dim=3),
    TrainConfig(kind="dasae", style_code_dim=5),
    TrainConfig(kind="dasae", style_code_dim=8),
)

EXPORTED_MODEL_IDS = ("sae", "asae-delta", "casae-delta", "asfsae-delta", "dasae-d8-delta")
STYLE_CLASSIFIER_ID = "style-classifier"


def exported_ids(dasae: str | None = None) -> list[str]:
    """EXPORTED_MODEL_IDS, with `dasae` (a run id) in place of the shipped DASAE when given."""
    return [dasae if dasae and model_id.startswith("dasae") else model_id for model_id in EXPORTED_MODEL_IDS]
