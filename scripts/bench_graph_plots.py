#!/usr/bin/python3
"""Plots of `rotkit bench graph` (run by the benchmark itself).

Usage: bench_graph_plots.py GRAPH_RESULTS_JSON OUT_DIR

- graph_noise_<topology>.png: RMS error against noise, one line per method
  (the Ceres peer dashed), and the Cramer-Rao bound of the same graphs as a
  black line, drawn from the records' crb_rms_deg, i.e. computed by the
  benchmark (never typed here);
- graph_outliers_<topology>_<kind>.png: median error against the outlier
  fraction, one line per method;
- graph_size.png: time per solve against the number of views;
- graph_speed.png: time per real dataset, every method beside the Ceres peer
  and SE-Sync's published time on this machine.
Failed runs have no point. Prints the name of every file written, one per line.
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def finite(v):
    return v is not None and v == v and v not in (float("inf"), float("-inf"))


def methods_in(records):
    out = []
    for r in records:
        if r["method"] not in out:
            out.append(r["method"])
    return out


def style(method, peer_name):
    return {"linestyle": "--", "color": "0.4"} if method == peer_name else {}


def line_plot(records, key, value, xlabel, ylabel, title, path, peer_name, bound=False, logx=False):
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    drawn = False
    for m in methods_in(records):
        pts = sorted((r[key], r[value]) for r in records if r["method"] == m and finite(r[value]) and r[value] > 0)
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=m, **style(m, peer_name))
            drawn = True
    if bound:
        seen = {}
        for r in records:
            if finite(r.get("crb_rms_deg")) and r["crb_rms_deg"] > 0:
                seen[r[key]] = r["crb_rms_deg"]
        if seen:
            xs = sorted(seen)
            ax.plot(xs, [seen[x] for x in xs], color="black", linewidth=2, label="Cramer-Rao bound")
            drawn = True
    if not drawn:
        plt.close(fig)
        return False
    ax.set_yscale("log")
    if logx:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def speed_plot(results, path):
    datasets = [d for d in results["datasets"] if d["present"] and d["skipped"] is None]
    if not datasets:
        return False
    methods = list(results["methods"]) + [results["peer"]]
    fig, ax = plt.subplots(figsize=(max(6.4, 0.9 * len(datasets) + 2), 4.6))
    width = 0.8 / (len(methods) + 1)
    drawn = False
    for k, m in enumerate(methods):
        xs, ys = [], []
        for i, d in enumerate(datasets):
            runs = [r for r in d["runs"] if r["method"] == m]
            if m == results["peer"] and d["ceres_peer"] is not None:
                runs = [d["ceres_peer"]]
            if runs and runs[0]["ok"] and finite(runs[0]["seconds"]) and runs[0]["seconds"] > 0:
                xs.append(i + (k - len(methods) / 2) * width)
                ys.append(runs[0]["seconds"])
        if xs:
            kw = {"color": "0.4", "hatch": "//"} if m == results["peer"] else {}
            ax.bar(xs, ys, width=width, label=m, **kw)
            drawn = True
    sx = [i for i, d in enumerate(datasets) if finite(d["sesync_seconds"])]
    if sx:
        ax.scatter(sx, [datasets[i]["sesync_seconds"] for i in sx], marker="_", s=400, color="black", zorder=3,
                   label="SE-Sync (published, this machine)")
    if not drawn:
        plt.close(fig)
        return False
    ax.set_yscale("log")
    ax.set_xticks(range(len(datasets)))
    ax.set_xticklabels([d["name"] for d in datasets], rotation=35, ha="right", fontsize=8)
    ax.set_ylabel("seconds per solve")
    ax.set_title("Time per dataset (single thread)")
    ax.grid(True, axis="y", which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: bench_graph_plots.py GRAPH_RESULTS_JSON OUT_DIR")
    with open(sys.argv[1]) as f:
        results = json.load(f)
    out = sys.argv[2]
    peer = results["peer"]
    synthetic = results["synthetic"]
    written = []
    for topology in ("erdos-renyi", "cycle-chords"):
        recs = [r for r in synthetic if r["sweep"] == "noise" and r["topology"] == topology]
        name = "graph_noise_%s.png" % topology
        if recs and line_plot(recs, "noise_deg", "rms_error_deg", "edge noise sigma (deg)", "RMS error (deg)",
                              "Error vs noise, %s graph, n = %d" % (topology, recs[0]["views"]),
                              os.path.join(out, name), peer, bound=True, logx=True):
            written.append(name)
        for kind in ("uniform", "adversarial"):
            recs = [r for r in synthetic if r["sweep"] == "outliers" and r["topology"] == topology
                    and r["outliers"] == kind]
            name = "graph_outliers_%s_%s.png" % (topology, kind)
            if recs and line_plot(recs, "outlier_fraction", "median_error_deg", "outlier edge fraction",
                                  "median error (deg)",
                                  "Error vs %s outliers, %s graph, n = %d, %g deg" %
                                  (kind, topology, recs[0]["views"], recs[0]["noise_deg"]),
                                  os.path.join(out, name), peer):
                written.append(name)
    recs = [dict(r, method="%s (%s)" % (r["method"], r["topology"])) for r in synthetic if r["sweep"] == "size"]
    if recs and line_plot(recs, "views", "seconds", "views", "seconds per solve", "Time vs size (2 deg noise)",
                          os.path.join(out, "graph_size.png"), peer + " (erdos-renyi)", logx=True):
        written.append("graph_size.png")
    if speed_plot(results, os.path.join(out, "graph_speed.png")):
        written.append("graph_speed.png")
    for name in written:
        print(name)


if __name__ == "__main__":
    main()
