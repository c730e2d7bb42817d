"""bench/results/ik-scaling.png from bench/results/ik-scaling.json (written by bench/ik_scaling.ts).

    .venv/bin/python bench/ik_scaling_plot.py <ik-scaling.json> <out.png>

Left: ms per frame against the number of clusters M (log-log), one line per number of
pinned effectors, JDLS as dashed horizontal references. Right: ms per frame against the
pinned effectors, one line per method.
"""

import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def main(source: str, out: str) -> None:
    with open(source) as f:
        data = json.load(f)
    rows = data["rows"]
    counts = sorted({len(r["pinned"]) for r in rows})
    methods = list(dict.fromkeys(r["method"] for r in rows))
    ms = {(r["method"], len(r["pinned"])): r["ms_per_frame"] for r in rows}
    clusters = data["clusters"]
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    for p in counts:
        line = left.plot(clusters, [ms[(f"MGIK-{m}", p)] for m in clusters], marker="o", label=f"{p} pinned")[0]
        left.axhline(ms[("JDLS", p)], color=line.get_color(), linestyle=":", linewidth=0.8)
    left.set_xscale("log")
    left.set_yscale("log")
    left.set_xticks(clusters, [str(m) for m in clusters])
    left.set_xlabel("clusters M")
    left.set_ylabel("ms per frame (median over clips)")
    left.set_title("MGIK cost vs clusters (dotted: JDLS)")
    left.legend(fontsize=8)
    for method in methods:
        right.plot(
            counts,
            [ms[(method, p)] for p in counts],
            marker="o",
            label=method,
            linestyle="--" if method == "JDLS" else "-",
        )
    right.set_yscale("log")
    right.set_xticks(counts)
    right.set_xlabel("pinned effectors")
    right.set_title("cost vs pinned effectors")
    right.legend(fontsize=8)
    load = data["machine"]["load_average_1min"]
    fig.suptitle(
        f"IK cost per frame, {data['clips']} test clips ({data['frames']} frames), {data['machine']['cores']} × {data['machine']['cpu']}, "
        f"load {load['before']}–{load['after']}",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
