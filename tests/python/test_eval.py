"""`python -m training eval --quick` on the real cache: the whole pipeline on a tiny subset
(it checks the pipeline, not the numbers), its resumption, and its refusal of a checkpoint
trained on another split."""

import json
import shutil

import numpy as np
import pytest

from conftest import REPO
from training.__main__ import main
from training.commandline import OTHER_PERFORMERS
from training.eval.suite import STRENGTHS, Sizes, run_suite, stages
from training.models.checkpoint import load_checkpoint, save_checkpoint
from training.models.shipped import EXPORTED_MODEL_IDS

# The quick report measures the archive when there is one (the CLI's default); reruns on its
# stage folder pass the same, or the stage's key differs.
PERFORMERS = (REPO / OTHER_PERFORMERS) if (REPO / OTHER_PERFORMERS).exists() else None


@pytest.fixture(scope="module")
def quick_report(real_cache, tmp_path_factory):
    out = tmp_path_factory.mktemp("eval")
    main(
        [
            "eval",
            "--quick",
            "--data",
            str(real_cache),
            "--runs",
            str(out / "no-runs"),
            "--work",
            str(out / "work"),
            "--out",
            str(out / "eval.json"),
            "--threads",
            "1",
        ]
    )
    return out, json.loads((out / "eval.json").read_text())


def test_quick_eval_writes_every_table_and_its_figures(quick_report):
    out, report = quick_report
    assert report["quick"] and set(report["tables"]) == set(stages(thesis_tables=False))
    assert set(report["models"]) == set(EXPORTED_MODEL_IDS)
    assert report["not_trained"], "with no runs folder every baseline is listed as not trained"
    t = report["tables"]
    assert t["reconstruction"]["mean_pose_cm"]["value"] > 0
    for model_id in EXPORTED_MODEL_IDS:
        rec = t["reconstruction"]["models"][model_id]["cm_per_joint"]
        assert rec["low"] <= rec["value"] <= rec["high"]
        assert t["distances"]["models"][model_id]["g2t_cm"]["value"] > 0
        assert 0 < t["prior_fit"]["models"][model_id]["mmd"]["p_value"] <= 1
        assert t["skating"]["models"][model_id]["generated"]["contact_steps"] > 0
    assert set(t["forecast"]["models"]) >= {"zero-velocity", "asae-delta"}
    assert len(t["forecast"]["models"]["asae-delta"]["cm"]) == len(t["forecast"]["horizons_frames"])
    transferring = ("casae-delta", "asfsae-delta", "dasae-d8-delta", "dasae-plus-d8-delta")
    assert set(t["style"]["models"]) == {"identity", "replace", *transferring}
    for model_id in transferring:
        residual = t["style"]["models"][model_id]["residual"]
        assert set(residual) == set(t["style"]["judges"]) and 0 <= residual["a"]["content_accuracy"]["value"] <= 1
    for model_id in ("dasae-d8-delta", "dasae-plus-d8-delta"):  # the strength control: only a style code has one
        strengths = t["style"]["models"][model_id]["strengths"]
        assert set(strengths) == {str(k) for k in STRENGTHS}
        assert all(0 <= row[pair]["style_accuracy"]["value"] <= 1 for row in strengths.values() for pair in row)
    assert "strengths" not in t["style"]["models"]["casae-delta"]
    codes = t["codes"]["models"]
    assert set(codes["dasae-d8-delta"]) == {"content_code", "style_code"} and set(codes["sae"]) == {"content_code"}
    assert all(0 <= probe["value"] <= 1 for row in codes.values() for part in row.values() for probe in part.values())
    if PERFORMERS is not None:  # the quick subset's test part holds a CMU subject 7 walk
        for model_id in transferring:
            walks = t["performers"]["models"][model_id]["test"]["transfer"]
            assert set(walks) == {"windows", "plain", "residual", "identity"} and walks["windows"] > 0
            for pair in t["style"]["judges"]:
                assert walks["identity"][pair]["geodesic_rad"]["value"] < 1e-9
                restyled = walks["plain"][pair]["windows"]  # every window to every style
                assert restyled == walks["residual"][pair]["windows"] and restyled % walks["windows"] == 0
                assert walks["residual"][pair]["geodesic_rad"]["value"] > 0
        assert "transfer" not in t["performers"]["models"]["sae"]["test"]
    for figure in ("eval-forecast.png", "eval-prior-fit.png"):
        assert (out / figure).stat().st_size > 1000


def test_a_rerun_keeps_finished_stages(quick_report, real_cache):
    out, report = quick_report
    lines = []
    again = run_suite(
        load_cache(real_cache),
        REPO / "checkpoints",
        out / "no-runs",
        out / "work",
        Sizes.quick(),
        "test",
        performers=PERFORMERS,
        log=lines.append,
    )
    assert lines == [], f"recomputed: {lines}"
    assert again["tables"] == report["tables"]


def test_the_reference_rows_measure_what_they_should(quick_report):
    """Identity transfer keeps every window, so its content accuracy is the judge's own on the
    real source windows and its rotations are the input's; a model's distance set is as large
    as the reference row's (validation windows)."""
    t = quick_report[1]["tables"]
    for pair in t["style"]["judges"]:
        identity = t["style"]["models"]["identity"][pair]
        assert identity["content_accuracy"]["value"] == pytest.approx(t["style"]["real"][pair]["content"]["value"])
        assert identity["geodesic_rad"]["value"] < 1e-9 < t["style"]["models"]["replace"][pair]["geodesic_rad"]["value"]
    assert t["distances"]["windows"] == quick_report[1]["windows"]["validation"]
    assert t["reconstruction"]["space"].startswith("cm")


def test_thesis_tables_add_parzen_and_nothing_else(quick_report, real_cache):
    out, report = quick_report
    lines = []
    again = run_suite(
        load_cache(real_cache),
        REPO / "checkpoints",
        out / "no-runs",
        out / "work",
        Sizes.quick(),
        "test",
        performers=PERFORMERS,
        log=lines.append,
        thesis_tables=True,
    )
    assert {line.split("/")[0] for line in lines} == {"parzen"}
    assert {k: v for k, v in again["tables"].items() if k != "parzen"} == report["tables"]
    for model_id in EXPORTED_MODEL_IDS:
        assert np.isfinite(again["tables"]["parzen"]["models"][model_id]["log_likelihood"]["value"])


def test_a_killed_run_resumes_at_the_missing_row(quick_report, real_cache):
    out, report = quick_report
    (out / "work" / "distances" / "asae-delta.json").unlink()
    lines = []
    again = run_suite(
        load_cache(real_cache),
        REPO / "checkpoints",
        out / "no-runs",
        out / "work",
        Sizes.quick(),
        "test",
        performers=PERFORMERS,
        log=lines.append,
    )
    assert [line.split(":")[0] for line in lines] == ["distances/asae-delta"]
    assert again["tables"]["distances"] == report["tables"]["distances"]


def test_only_computes_the_named_models_rows(quick_report, real_cache, tmp_path):
    out, report = quick_report
    shutil.copytree(out / "work", tmp_path / "work")
    for row in (tmp_path / "work").glob("*/sae.json"):
        row.unlink()
    lines = []
    run_suite(
        load_cache(real_cache),
        REPO / "checkpoints",
        out / "no-runs",
        tmp_path / "work",
        Sizes.quick(),
        "test",
        performers=PERFORMERS,
        log=lines.append,
        only={"asae-delta"},
    )
    assert lines == [], "the other models' rows are left alone"
    gathered = run_suite(
        load_cache(real_cache),
        REPO / "checkpoints",
        out / "no-runs",
        tmp_path / "work",
        Sizes.quick(),
        "test",
        performers=PERFORMERS,
        log=lines.append,
    )
    assert {line.split(":")[0].split("/")[1] for line in lines} == {"sae"}
    assert gathered["tables"] == report["tables"]


def test_rows_of_a_model_trained_elsewhere_are_carried_with_their_commit(quick_report, real_cache):
    out, report = quick_report
    previous = json.loads(json.dumps(report))
    previous["commit"] = "abc1234"
    previous["models"]["svae"] = report["models"]["sae"] | {"kind": "svae", "measured_at": "abc1234"}
    previous["tables"]["distances"]["models"]["svae"] = report["tables"]["distances"]["models"]["sae"]
    again = run_suite(
        load_cache(real_cache),
        REPO / "checkpoints",
        out / "no-runs",
        out / "work",
        Sizes.quick(),
        "test",
        performers=PERFORMERS,
        previous=previous,
    )
    assert again["models"]["svae"]["measured_at"] == "abc1234" and "svae" not in again["not_trained"]
    assert again["tables"]["distances"]["models"]["svae"] == report["tables"]["distances"]["models"]["sae"]
    previous["split_hash"] = "0" * 64
    other = run_suite(
        load_cache(real_cache),
        REPO / "checkpoints",
        out / "no-runs",
        out / "work",
        Sizes.quick(),
        "test",
        performers=PERFORMERS,
        previous=previous,
    )
    assert "svae" not in other["models"], "rows of another split are not carried"


def test_a_checkpoint_of_another_split_is_refused_naming_both(real_cache, tmp_path):
    checkpoints = tmp_path / "checkpoints"
    shutil.copytree(REPO / "checkpoints", checkpoints)
    path = checkpoints / "sae" / "weights.pt"
    saved = load_checkpoint(path)
    saved["config"] = saved["config"].to_dict()
    saved["split_hash"] = "0" * 64
    save_checkpoint(path, {k: v for k, v in saved.items() if k not in ("format", "version")})
    with pytest.raises(Exception) as error:
        run_suite(load_cache(real_cache), checkpoints, tmp_path / "runs", tmp_path / "work", Sizes.quick(), "test")
    assert "0" * 64 in str(error.value) and load_cache(real_cache).split_hash in str(error.value)


@pytest.mark.parametrize("field, value", [("representation", "euler-xyz"), ("dim", 99)])
def test_a_checkpoint_of_other_data_is_refused_naming_both(real_cache, tmp_path, field, value):
    checkpoints = tmp_path / "checkpoints"
    shutil.copytree(REPO / "checkpoints", checkpoints)
    path = checkpoints / "asae-delta" / "weights.pt"
    saved = load_checkpoint(path)
    saved["config"] = saved["config"].to_dict()
    saved["data"] = saved["data"] | {field: value}
    save_checkpoint(path, {k: v for k, v in saved.items() if k not in ("format", "version")})
    with pytest.raises(Exception) as error:
        run_suite(load_cache(real_cache), checkpoints, tmp_path / "runs", tmp_path / "work", Sizes.quick(), "test")
    ours = load_cache(real_cache).meta[field]
    assert (
        f"{field} {value}" in str(error.value)
        and f"{field} {ours}" in str(error.value)
        and "asae-delta" in str(error.value)
    )


def load_cache(path):
    from training.data.dataset import load_cache as load

    return load(path)


def test_a_fold_row_measures_the_held_out_family_against_its_floor(real_cache, tmp_path):
    """The generalisation pipeline on a stand-in fold: the real cache re-split with the run
    family in test (normalisation not refit: this checks the pipeline, not the numbers) and
    the shipped ASAE-Δ weights relabelled as that fold's finished run."""
    fold = tmp_path / "caches" / "fold-c-run"
    fold.mkdir(parents=True)
    (fold / "poses.npy").symlink_to((real_cache / "poses.npy").resolve())
    shutil.copy(real_cache / "meta.json", fold / "meta.json")
    clips = json.loads((real_cache / "clips.json").read_text())
    for clip in clips:
        clip["split"] = "test" if clip["content"] == "run" else clip["split"]
    (fold / "clips.json").write_text(json.dumps(clips))
    split = json.loads((real_cache / "split.json").read_text()) | {"held_out_contents": ["run"]}
    (fold / "split.json").write_text(json.dumps(split))
    saved = load_checkpoint(REPO / "checkpoints" / "asae-delta" / "weights.pt")
    saved["config"] = saved["config"].to_dict()
    saved["split_hash"] = load_cache(fold).split_hash
    run = tmp_path / "runs" / "folds" / "fold-c-run" / "asae-delta"
    state = {k: v for k, v in saved.items() if k not in ("format", "version")}
    save_checkpoint(run / "best.pt", state)
    save_checkpoint(run / "last.pt", state | {"epoch": saved["config"]["epochs"]})
    report = run_suite(
        load_cache(real_cache),
        REPO / "checkpoints",
        tmp_path / "runs",
        tmp_path / "work",
        Sizes.quick(),
        "test",
        caches=tmp_path / "caches",
    )
    row = report["generalisation"]["folds"]["fold-c-run/asae-delta"]
    assert row["held_out_contents"] == ["run"] and "fold-c-run/asae-delta" in report["fold_models"]
    for group in ("held_out", "held_out_main_test", "seen_contents_test", "shipped_on_held_out_main_test"):
        assert row[group]["windows"] > 0 and row[group]["mean_pose_cm"]["value"] > 0
    # the same weights on the same clips and poses: the stand-in fold's error is the shipped model's
    assert row["held_out_main_test"]["cm_per_joint"]["value"] == pytest.approx(
        row["shipped_on_held_out_main_test"]["cm_per_joint"]["value"], rel=1e-6
    )
