#!/usr/bin/python3
"""Plots of `rotkit bench accuracy` (run by the benchmark itself).

Usage: bench_plots.py RESULTS_JSON OUT_DIR

One PNG per (task, sweep, noise model): RMS angular error against the swept
value, one line per method (peers dashed), and the statistical limit as a
black reference line drawn from the records' limit_deg, i.e. computed by the
benchmark, never typed here. Plus headline.png, a 2x2 summary. Prints the name
of every file written, one per line.
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TITLES = {"average": "Single rotation averaging", "fit": "Point-set fitting", "wahba": "Wahba (vector observations)"}
AXES = {"noise": ("sigma_deg", "noise sigma (deg)"), "n": ("n", "N (samples)"),
        "outliers": ("outlier_fraction", "outlier fraction")}


def groups(records):
    out = {}
    for r in records:
        out.setdefault((r["task"], r["sweep"], r["noise"]), []).append(r)
    return out


def draw(ax, records, sweep, legend=True):
    key, label = AXES[sweep]
    methods = []
    for r in records:
        if r["method"] not in methods:
            methods.append(r["method"])
    for m in methods:
        pts = sorted((r[key], r["rms_error_deg"]) for r in records
                     if r["method"] == m and r["rms_error_deg"] is not None)
        if not pts:
            continue
        peer = any(r["peer"] for r in records if r["method"] == m)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "--" if peer else "-", marker="o", markersize=3,
                linewidth=1, label=m)
    limits = {}
    for r in records:
        if r["limit_deg"] is not None:
            limits.setdefault(r[key], r["limit_deg"])
    if limits:
        xs = sorted(limits)
        ax.plot(xs, [limits[x] for x in xs], color="black", linewidth=2.5, alpha=0.6, label="limit (computed)")
    if sweep in ("noise", "n"):
        ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(label)
    ax.set_ylabel("RMS error (deg)")
    ax.grid(True, which="both", alpha=0.3)
    if legend:
        ax.legend(fontsize=6, ncol=2)


def subtitle(records, sweep):
    r = records[0]
    if sweep == "noise":
        return "N = %d" % r["n"]
    if sweep == "n":
        return "sigma = %g deg" % r["sigma_deg"]
    return "sigma = %g deg, N = %d" % (r["sigma_deg"], r["n"])


def main(results_path, out_dir):
    with open(results_path) as f:
        results = json.load(f)
    records = results["records"]
    written = []
    by_group = groups(records)
    for (task, sweep, noise), recs in sorted(by_group.items()):
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        draw(ax, recs, sweep)
        ax.set_title("%s: %s noise, %s" % (TITLES[task], noise, subtitle(recs, sweep)), fontsize=9)
        name = "%s_%s_%s.png" % (task, sweep, noise)
        fig.tight_layout()
        fig.savefig(out_dir + "/" + name, dpi=110)
        plt.close(fig)
        written.append(name)
    panels = [("average", "noise", "gaussian"), ("average", "n", "gaussian"), ("average", "outliers", "gaussian"),
              ("wahba", "n", "gaussian")]
    panels = [p for p in panels if p in by_group]
    if panels:
        fig, axes = plt.subplots(2, 2, figsize=(11, 8))
        for ax, key in zip(axes.flat, panels):
            draw(ax, by_group[key], key[1], legend=True)
            ax.set_title("%s, %s (%s noise, %s)" % (TITLES[key[0]], AXES[key[1]][1], key[2],
                                                   subtitle(by_group[key], key[1])), fontsize=8)
        for ax in list(axes.flat)[len(panels):]:
            ax.axis("off")
        fig.suptitle("rotkit accuracy against ground truth and the computed statistical limit (black)", fontsize=10)
        fig.tight_layout()
        fig.savefig(out_dir + "/headline.png", dpi=110)
        plt.close(fig)
        written.append("headline.png")
    for name in written:
        print(name)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: bench_plots.py RESULTS_JSON OUT_DIR")
    main(sys.argv[1], sys.argv[2])
