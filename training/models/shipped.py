"""Which models are trained and which are shipped, side by side.

`train-shipped` trains TRAINED_BY_TRAIN_SHIPPED, the shipped set with today's recipe.
`train-all` trains TRAINED_BY_TRAIN_ALL (the recipe of the thesis): the shipped set and the DASAE style-size sweep
(d2, d3, d5, d8). `train-baselines` trains TRAINED_BY_TRAIN_BASELINES, what the evaluation
of thesis chapter 8 compares them with (§8.1.2, tables 8.8-8.10): SVAE, ERD, LSTM3LR, the
non-Δ ASAE and CASAE, and DASAE-d3/d5-Δ with the shipped DASAE-d8-Δ's settings. `export`
ships EXPORTED_MODEL_IDS from their weights-only checkpoints (`checkpoints/<id>/weights.pt`,
written by `promote`) plus the style classifier. The shipped DASAE is d8 (best transfer
among those within 15 % of SAE's reconstruction, picked by `sanity`); `export --dasae <id>`
ships another one in its place.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from .config import TrainConfig, style_input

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

# Each 30 minutes on one thread, the shipped models' budget; 200 epochs so the budget is what
# stops them, as it stopped the shipped ones. The DASAEs as checkpoints/dasae-d8-delta's
# config: Keras initialisation, standardised content code (the defaults now, spelt out here).
_BUDGET: dict[str, Any] = dict(epochs=200, time_budget_minutes=30.0, threads=1)
TRAINED_BY_TRAIN_BASELINES = (
    TrainConfig(kind="svae", delta=False, **_BUDGET),
    TrainConfig(kind="erd", **_BUDGET),
    TrainConfig(kind="lstm3lr", **_BUDGET),
    TrainConfig(kind="asae", delta=False, **_BUDGET),
    TrainConfig(kind="casae", delta=False, **_BUDGET),
    TrainConfig(kind="dasae", style_code_dim=3, init="keras", standardize_code=True, **_BUDGET),
    TrainConfig(kind="dasae", style_code_dim=5, init="keras", standardize_code=True, **_BUDGET),
)

# The models `train-folds` trains on each leave-family-out fold, with their shipped configs.
FOLD_MODEL_IDS = ("asae-delta", "dasae-d8-delta")

# The training recipe of the shipped models since the generalisation issue, chosen on the
# selection fold (data.dataset.SELECTION_FOLDS) at an equal budget: docs/results/recipes.json
# (`python -m training compare-recipes`, the configs in training/recipes/). Augmentation for
# every model; the MMD prior penalty for those sampled from N(0, I) (SAE keeps its Gaussian
# fitted to the training codes, so it has no prior to match).
GENERALISATION_RECIPE: dict[str, Any] = dict(
    std_floor_deg=5.0,
    mirror=True,
    offset_max_deg=15.0,
    offset_joint_fraction=0.5,
    time_scale=(0.87, 1.15),
    bone_scale=(0.95, 1.05),
)
PRIOR_RECIPE: dict[str, Any] = dict(mmd_weight=1.0)
TRAINED_BY_TRAIN_SHIPPED = (
    TrainConfig(kind="sae", delta=False, **GENERALISATION_RECIPE, **_BUDGET),
    TrainConfig(kind="asae", **GENERALISATION_RECIPE, **PRIOR_RECIPE, **_BUDGET),
    TrainConfig(kind="casae", **GENERALISATION_RECIPE, **PRIOR_RECIPE, **_BUDGET),
    TrainConfig(kind="asfsae", **GENERALISATION_RECIPE, **PRIOR_RECIPE, **_BUDGET),
    TrainConfig(kind="dasae", style_code_dim=8, **GENERALISATION_RECIPE, **PRIOR_RECIPE, **_BUDGET),
)

# The next release (the other-people and style-transfer issues), chosen on validation data at
# an equal budget (docs/results/people-screen.json, docs/results/transfer-screen.json): other
# people's motion as 10 % of every batch (the archive's train-allowed part, unlabelled: the
# screen's best for other people at the least cost on the training data), and for DASAE+ the
# content adversary D_k at 0.05 (the screen's most content kept, with more target style). Each
# model fine-tunes the shipped one's weights (DASAE+ DASAE-d8-Δ's, with a fresh D_k). Not for
# the one-hot kinds (CASAE, ASFSAE): an unlabelled window would teach them a style input (the
# zero one-hot) the page never gives, and the screen trained ASAE only.
PEOPLE_RECIPE: dict[str, Any] = dict(unlabelled_fraction=0.1)
DASAE_PLUS_ID = "dasae-plus-d8-delta"
TRAINED_BY_TRAIN_RELEASE = tuple(
    replace(
        c,
        **({} if style_input(c.kind) == "one-hot" else PEOPLE_RECIPE),
        warm_start=f"checkpoints/{c.name}/weights.pt",
    )
    for c in TRAINED_BY_TRAIN_SHIPPED
) + (
    TrainConfig(
        kind="dasae",
        style_code_dim=8,
        content_adversary_weight=0.05,
        name=DASAE_PLUS_ID,
        warm_start="checkpoints/dasae-d8-delta/weights.pt",
        **GENERALISATION_RECIPE,
        **PRIOR_RECIPE,
        **PEOPLE_RECIPE,
        **_BUDGET,
    ),
)

# DASAE+ ships beside the DASAE it was fine-tuned from, which stays selectable with the weights
# of the release before (the style-transfer issue). train-release fine-tunes that DASAE too, and
# its run is not shipped: on the test split its transfers took the target style far less often
# than the shipped weights' and kept no more content, though it reconstructed other people's
# idling better (docs/results/release/dasae-d8-delta-finetune.json).
SHIPPED_DASAE_ID = "dasae-d8-delta"
EXPORTED_MODEL_IDS = ("sae", "asae-delta", "casae-delta", "asfsae-delta", SHIPPED_DASAE_ID, DASAE_PLUS_ID)
# The page's name for a model that is its kind with losses the thesis lacks (else the thesis's)
MODEL_LABELS = {DASAE_PLUS_ID: "DASAE+"}
STYLE_CLASSIFIER_ID = "style-classifier"
# The page reads the motion shown with both of judge pair a's classifiers (below): the style
# classifier's verdict and, since the style-transfer issue, the content classifier's, so a
# user sees whether a restyled walk is still a walk.
PAGE_CLASSIFIER_IDS = {"style": STYLE_CLASSIFIER_ID, "content": "content-classifier"}
# The frozen classifiers that judge style transfer (eval/transfer.py): trained on the training
# split only and used in no model's loss. Pair "a" is the shipped style classifier and a content
# classifier of the same architecture; pair "b" (another seed, narrower layers) is reported
# beside it, so that a model tuned against one classifier's quirks shows it. `train-judges`
# trains the missing ones into runs/<name>; `promote runs/<name>` ships their weights.
JUDGES: dict[str, dict[str, dict[str, Any]]] = {
    "a": {"style": dict(label="style"), "content": dict(label="content")},
    "b": {
        "style": dict(label="style", seed=1, sizes=(64, 64), name="judge-b-style"),
        "content": dict(label="content", seed=1, sizes=(64, 64), name="judge-b-content"),
    },
}
# The classifiers a loss may read (config.transfer_content_weight, transfer_style_weight): trained
# like the judges on the training split alone, with another seed, and never judges themselves,
# so a model that learns to please them is still judged by classifiers it never saw.
# `train-judges` trains them too.
LOSS_CLASSIFIERS: dict[str, dict[str, Any]] = {
    "style": dict(label="style", seed=2, name="loss-style"),
    "content": dict(label="content", seed=2, name="loss-content"),
}


def exported_ids(dasae: str | None = None) -> list[str]:
    """EXPORTED_MODEL_IDS, with `dasae` (a run id) in place of the shipped DASAE (not DASAE+) when given."""
    return [dasae if dasae and model_id == SHIPPED_DASAE_ID else model_id for model_id in EXPORTED_MODEL_IDS]
