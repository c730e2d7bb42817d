"""Figures of the evaluation report, drawn from eval.json alone (so they can be redrawn
without recomputing anything): forecast curves with intervals (table 8.3 as a plot) and the
prior-fit bars (Gaussian KL and MMD p-value per model)."""

from __future__ import annotations

from pathlib import Path


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_forecast(report: dict, path: Path) -> Path:
    plt = _pyplot()
    table = report["tables"]["forecast"]
    ms = table["horizons_ms"]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for k, (name, entry) in enumerate(table["models"].items()):
        cm = entry["cm"]
        ax.plot(ms, [e["value"] for e in cm], marker="o", color=f"C{k}", label=name)
        ax.fill_between(ms, [e["low"] for e in cm], [e["high"] for e in cm], color=f"C{k}", alpha=0.2)
    ax.set_xlabel("ms after the 0.5 s prefix")
    ax.set_ylabel("error, cm per joint (the body in place)")
    ax.set_title(f"Forecasting on {table['windows']} test windows (95 % intervals by clip)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def draw_prior_fit(report: dict, path: Path) -> Path:
    plt = _pyplot()
    table = report["tables"]["prior_fit"]["models"]
    names = list(table)
    fig, (left, right) = plt.subplots(1, 2, figsize=(8.0, 3.6))
    left.barh(names, [table[n]["gaussian_kl_nats"] for n in names], color="C0")
    left.set_xlabel("Gaussian KL of test codes to the prior (nats)")
    right.barh(names, [table[n]["mmd"]["p_value"] for n in names], color="C1")
    right.axvline(0.01, color="k", lw=0.8, ls="--")
    right.set_xscale("log")
    right.set_xlabel("MMD test p-value (dashed: 0.01)")
    right.set_yticks([])
    fig.suptitle("Do encoded test codes look like the samples the app draws?", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def draw_eval_plots(report: dict, folder: Path, stem: str) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    return [
        draw_forecast(report, folder / f"{stem}-forecast.png"),
        draw_prior_fit(report, folder / f"{stem}-prior-fit.png"),
    ]
