"""Plots of a trajectory evaluation (matplotlib): the trajectories overlaid in
top (x-y) and side (x-z) views, the estimate coloured by its error, and the
error over time.

Used by ``rotkit evaluate --plot FILE.png`` (``python3 .../rotkit/plot.py DATA OUT
TITLE LABEL``, numpy and matplotlib only; exit code 3 when matplotlib is missing) and by
``EvaluationResult.plot(path)``.
"""

import os
import sys
import tempfile

try:
    import numpy as np
except ImportError:  # reported by main() as a missing dependency
    np = None

MISSING_MATPLOTLIB = 3


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")  # files only, no display
    import matplotlib.pyplot as plt

    return plt


def _figure(times, reference_xyz, estimate_xyz, translation, rotation_deg, title, label):
    plt = _pyplot()
    has_positions = reference_xyz is not None and np.isfinite(reference_xyz).any()
    fig = plt.figure(figsize=(12, 8) if has_positions else (10, 4.5))
    colour = translation if has_positions and translation is not None and np.isfinite(translation).any() \
        else rotation_deg
    colour_label = f"{label}, translation (m)" if colour is translation else f"{label}, rotation (deg)"
    if has_positions:
        for k, (a, b, name) in enumerate([(0, 1, "top view (x-y)"), (0, 2, "side view (x-z)")]):
            ax = fig.add_subplot(2, 2, k + 1)
            ax.plot(reference_xyz[:, a], reference_xyz[:, b], "-", color="0.6", lw=1.0, label="reference")
            ok = np.isfinite(colour)
            ax.plot(estimate_xyz[:, a], estimate_xyz[:, b], "-", color="tab:blue", lw=0.5, alpha=0.4)
            sc = ax.scatter(estimate_xyz[ok, a], estimate_xyz[ok, b], c=colour[ok], s=4, cmap="viridis",
                            label="estimate (aligned)")
            ax.set_xlabel("xyz"[a] + " (m)")
            ax.set_ylabel("xyz"[b] + " (m)")
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_title(name)
            ax.legend(loc="best", fontsize=8)
            fig.colorbar(sc, ax=ax, label=colour_label)
        axes = [fig.add_subplot(2, 2, 3), fig.add_subplot(2, 2, 4)]
    else:
        axes = [None, fig.add_subplot(1, 1, 1)]
    t = times - times[0] if len(times) else times
    if axes[0] is not None and translation is not None:
        ok = np.isfinite(translation)
        axes[0].plot(t[ok], translation[ok], lw=0.8)
        axes[0].set_xlabel("time (s from the first matched pose)")
        axes[0].set_ylabel("translation error (m)")
        axes[0].set_title(f"{label}: translation")
    ok = np.isfinite(rotation_deg)
    axes[1].plot(t[ok], rotation_deg[ok], lw=0.8, color="tab:red")
    axes[1].set_xlabel("time (s from the first matched pose)")
    axes[1].set_ylabel("rotation error (deg)")
    axes[1].set_title(f"{label}: rotation")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def _save(fig, path, atomic):
    plt = _pyplot()
    if not atomic:
        fig.savefig(path, format="png", dpi=110)
        plt.close(fig)
        return
    # Never a half-written file under the target's name: a temporary file beside it, then a rename.
    folder = os.path.dirname(os.path.abspath(path))
    fd, temp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".tmp-", dir=folder)
    try:
        with os.fdopen(fd, "wb") as out:
            fig.savefig(out, format="png", dpi=110)
        os.replace(temp, path)
    except BaseException:
        if os.path.exists(temp):
            os.unlink(temp)
        raise
    finally:
        plt.close(fig)


def plot_evaluation(result, path, title=None):
    """Writes the plots of an EvaluationResult (rotkit.evaluate) to ``path`` (PNG), atomically."""
    n = int(result.matched)
    times = np.asarray(result.matched_times, dtype=float)
    if times.size != n:
        times = np.arange(n, dtype=float)
    # The error of each pose (APE) or of the first pair it starts (RPE, KITTI).
    position = {int(r): k for k, r in enumerate(result.reference_index)}
    translation = np.full(n, np.nan)
    rotation = np.full(n, np.nan)
    e = result.errors
    for k in range(len(e["rotation"]) - 1, -1, -1):
        m = position[int(e["reference_index"][k])]
        rotation[m] = np.degrees(e["rotation"][k])
        if e["translation"] is not None:
            translation[m] = e["translation"][k]
    label = "absolute error" if result.metric == "ape" else "relative error"
    fig = _figure(times, result.reference_positions, result.estimate_positions,
                  translation if e["translation"] is not None else None, rotation,
                  title or f"{result.metric}, align {result.alignment['kind']}", label)
    _save(fig, os.fspath(path), atomic=True)


def main(argv):
    if len(argv) != 4:
        print("usage: python3 plot.py DATA.csv OUT.png TITLE LABEL", file=sys.stderr)
        return 2
    try:
        if np is None:
            raise ImportError("numpy")
        _pyplot()
    except ImportError:
        print("rotkit.plot: numpy and matplotlib are needed for " + sys.executable, file=sys.stderr)
        return MISSING_MATPLOTLIB
    data_path, out_path, title, label = argv
    table = np.genfromtxt(data_path, delimiter=",", names=True)
    table = np.atleast_1d(table)
    xyz = lambda prefix: np.column_stack([table[prefix + "_x"], table[prefix + "_y"], table[prefix + "_z"]])
    translation = table["translation_m"]
    fig = _figure(table["time_s"], xyz("ref"), xyz("est"),
                  translation if np.isfinite(translation).any() else None, table["rotation_deg"], title, label)
    # The command line hands over its own temporary file and renames it: write it in place.
    _save(fig, out_path, atomic=False)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
