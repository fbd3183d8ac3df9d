#!/usr/bin/python3
"""Plots of `rotkit bench accuracy` (run by the benchmark itself).

Usage: bench_plots.py RESULTS_JSON OUT_DIR

One PNG per (task, sweep, noise model): on the left the RMS angular error
against the swept value, one line per method (peers dashed), and the
statistical limit as a black reference line drawn from the records' limit_deg,
i.e. computed by the benchmark, never typed here; on the right, where the
cells have a limit, the same errors divided by it (error / Cramer-Rao limit,
the records' ratio), where the lines of the near-efficient methods, which lie
on top of each other on the log-log panel, come apart. Each method keeps one
colour, marker and line style in every figure. Plus headline.png, a 2x2
summary of the ratios. Prints the name of every file written, one per line.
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


MARKERS = "os^vD<>pXh*P"
# rotkit's methods: solid, then dash-dot once the ten colours repeat; peers dashed.
LINESTYLES = ["-", "-."]


def style_of(method, peer, order):
    """One colour, marker and line style per method (by its place in `order`, the methods of its task)."""
    k = order.index(method)
    return dict(color="C%d" % (k % 10), marker=MARKERS[k % len(MARKERS)], markersize=4, linewidth=1.1,
                linestyle=(0, (4, 2)) if peer else LINESTYLES[(k // 10) % len(LINESTYLES)], label=method)


def methods_of(records):
    methods = []
    for r in records:
        if r["method"] not in methods:
            methods.append(r["method"])
    return methods


def draw(ax, records, sweep, order, value="rms", legend=True):
    key, label = AXES[sweep]
    field = "rms_error_deg" if value == "rms" else "ratio"
    drawn = False
    for m in methods_of(records):
        pts = sorted((r[key], r[field]) for r in records if r["method"] == m and r[field] is not None)
        if not pts:
            continue
        peer = any(r["peer"] for r in records if r["method"] == m)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], **style_of(m, peer, order))
        drawn = True
    if value == "rms":
        limits = {}
        for r in records:
            if r["limit_deg"] is not None:
                limits.setdefault(r[key], r["limit_deg"])
        if limits:
            xs = sorted(limits)
            ax.plot(xs, [limits[x] for x in xs], color="black", linewidth=2.5, alpha=0.6, label="limit (computed)")
        ax.set_yscale("log")
        ax.set_ylabel("RMS error (deg)")
    else:
        ax.axhline(1.0, color="black", linewidth=2.5, alpha=0.6, label="limit (ratio 1)")
        ratios = [r["ratio"] for r in records if r["ratio"] is not None]
        # Linear where every method stays near the limit; log once some break down.
        if ratios and max(ratios) > 5:
            ax.set_yscale("log")
        ax.set_ylabel("RMS error / statistical limit")
    if sweep in ("noise", "n"):
        ax.set_xscale("log")
    ax.set_xlabel(label)
    ax.grid(True, which="both", alpha=0.3)
    if legend and drawn:
        ax.legend(fontsize=6, ncol=2)


def has_ratio(records):
    return any(r["ratio"] is not None for r in records)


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
    # Per task: a method keeps its colour, marker and style in every figure of its task.
    orders = {}
    for r in records:
        orders.setdefault(r["task"], [])
        if r["method"] not in orders[r["task"]]:
            orders[r["task"]].append(r["method"])
    written = []
    by_group = groups(records)
    for (task, sweep, noise), recs in sorted(by_group.items()):
        ratio = has_ratio(recs)
        fig, axes = plt.subplots(1, 2 if ratio else 1, figsize=(12.4 if ratio else 6.4, 4.6), squeeze=False)
        order = orders[task]
        draw(axes[0][0], recs, sweep, order, "rms", legend=not ratio)
        if ratio:
            draw(axes[0][1], recs, sweep, order, "ratio")
            axes[0][1].set_title("error / limit", fontsize=9)
        fig.suptitle("%s: %s noise, %s" % (TITLES[task], noise, subtitle(recs, sweep)), fontsize=10)
        name = "%s_%s_%s.png" % (task, sweep, noise)
        fig.tight_layout()
        fig.savefig(out_dir + "/" + name, dpi=100)
        plt.close(fig)
        written.append(name)
    panels = [("average", "noise", "gaussian"), ("average", "n", "gaussian"), ("average", "outliers", "gaussian"),
              ("wahba", "n", "gaussian")]
    panels = [p for p in panels if p in by_group]
    if panels:
        fig, axes = plt.subplots(2, 2, figsize=(11, 8))
        for ax, key in zip(axes.flat, panels):
            ratio = has_ratio(by_group[key])
            draw(ax, by_group[key], key[1], orders[key[0]], "ratio" if ratio else "rms", legend=True)
            ax.set_title("%s, %s (%s noise, %s)" % (TITLES[key[0]], AXES[key[1]][1], key[2],
                                                   subtitle(by_group[key], key[1])), fontsize=8)
        for ax in list(axes.flat)[len(panels):]:
            ax.axis("off")
        fig.suptitle("rotkit accuracy: RMS error against ground truth / the computed statistical limit (1: "
                     "efficient)", fontsize=10)
        fig.tight_layout()
        fig.savefig(out_dir + "/headline.png", dpi=100)
        plt.close(fig)
        written.append("headline.png")
    for name in written:
        print(name)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: bench_plots.py RESULTS_JSON OUT_DIR")
    main(sys.argv[1], sys.argv[2])
