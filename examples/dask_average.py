#!/usr/bin/env python3
"""Average a partitioned data set of orientation readings with Dask.

Each partition (a file, or a block of one) is reduced to a rotkit streaming
accumulator: its sufficient statistics, the 10 numbers of K = sum w q q^T
plus the weight sums, O(1) memory whatever the partition's size. The partial
accumulators travel between workers by pickle (exactly: doubles as doubles)
and are merged; the mean of the merged accumulator is the mean of all the
readings, the same as one machine's rotkit.quaternion_eigen_mean (or
chordal_mean) over the whole set to rounding (the sums are merely added in
another order: about 1e-16 relative).

Usage (Debian: apt-get install python3-dask):

    python3 examples/dask_average.py 'readings/part-*.csv' [--order wxyz|xyzw]
        [--method quaternion_eigen|chordal] [--scheduler processes|threads|sync]
        [--blocksize BYTES]

Each line of a file is one reading, "w,x,y,z" (or "x,y,z,w" with --order
xyzw), optionally followed by a weight; blank lines and lines starting with #
are skipped. Without a file argument the example writes a demo data set to a
temporary folder and averages that. On a cluster, pass a distributed Client's
scheduler instead (dask.distributed): nothing else changes.

It prints the mean (in the order of the input), the number of readings, and
the angle between the Dask answer and the single-machine answer.
"""

import argparse
import glob
import math
import os
import sys
import tempfile

import numpy as np

import rotkit

# By name, looked up in rotkit when used: the per-partition functions are
# pickled to the workers (by value when this file runs as a script), and names
# travel where bound C++ functions cannot.
ACCUMULATORS = {
    "quaternion_eigen": ("QuaternionEigenAccumulator", "quaternion_eigen_mean"),
    "chordal": ("ChordalAccumulator", "chordal_mean"),
}


def accumulator_class(method):
    return getattr(rotkit, ACCUMULATORS[method][0])


def batch_mean(method):
    return getattr(rotkit, ACCUMULATORS[method][1])


def parse_lines(lines, where="partition"):
    """Lines "a,b,c,d[,weight]" as (N, 4) readings and (N,) weights."""
    rows = []
    for k, line in enumerate(lines):
        text = line.strip()
        if not text or text.startswith("#"):
            continue
        fields = text.split(",")
        if len(fields) not in (4, 5):
            raise ValueError(f"{where}: line {k + 1} has {len(fields)} fields, expected 4 (a quaternion) or 5 "
                             f"(and a weight): {text!r}")
        rows.append([float(f) for f in fields] + ([] if len(fields) == 5 else [1.0]))
    table = np.array(rows, dtype=np.float64).reshape(-1, 5)
    return table[:, :4], table[:, 4]


def partial_accumulator(lines, method="quaternion_eigen", order="wxyz"):
    """One partition's lines as a rotkit accumulator (the per-partition step)."""
    accumulator = accumulator_class(method)()
    q, w = parse_lines(list(lines))
    if len(q):
        accumulator.add(q, w, order=order)
    return accumulator


def merged(accumulators, method="quaternion_eigen"):
    """The aggregate step: one accumulator holding every partial's readings."""
    total = accumulator_class(method)()
    for a in accumulators:
        total.merge(a)
    return total


def dask_average(paths, method="quaternion_eigen", order="wxyz", scheduler="processes", blocksize=None,
                 num_workers=None):
    """The mean of every reading in the files `paths` (a glob or a list), by a
    dask.bag reduction over the files' partitions. Returns the merged
    accumulator's MeanResult (rotation in `order`)."""
    import dask
    import dask.bag as db

    if method not in ACCUMULATORS:
        raise ValueError(f"method must be one of {sorted(ACCUMULATORS)}, got {method!r}")
    lines = db.read_text(paths, blocksize=blocksize)
    reduction = lines.reduction(
        lambda part: partial_accumulator(part, method, order),
        lambda partials: merged(partials, method),
    )
    options = {"scheduler": scheduler}
    if num_workers is not None:
        options["num_workers"] = num_workers
    with dask.config.set(**options):
        return reduction.compute().result(order=order)


def single_machine_average(paths, method="quaternion_eigen", order="wxyz"):
    """The reference: every file read into one array and one batch mean."""
    files = sorted(glob.glob(paths)) if isinstance(paths, str) else list(paths)
    parts = []
    for path in files:
        with open(path) as f:
            parts.append(parse_lines(f, where=path))
    q = np.concatenate([p[0] for p in parts])
    w = np.concatenate([p[1] for p in parts])
    return batch_mean(method)(q, w, order=order)


def write_demo(folder, partitions=6, rows=2000, seed=1):
    """Readings of one orientation with noise and random signs, spread over
    `partitions` files of uneven sizes (wxyz, with weights)."""
    rng = np.random.default_rng(seed)
    center = rotkit.random_rotations(1, seed=seed)[0]
    sizes = rng.integers(rows // 4, rows, size=partitions)
    for k, n in enumerate(sizes):
        q = rotkit.perturb_gaussian(np.tile(center, (n, 1)), 0.3, seed=seed + 10 + k)
        q *= np.where(rng.random(n) < 0.5, -1.0, 1.0)[:, None]
        w = rng.uniform(0.1, 3.0, size=n)
        np.savetxt(os.path.join(folder, f"part-{k:03d}.csv"), np.column_stack([q, w]), delimiter=",", fmt="%.17g")
    return os.path.join(folder, "part-*.csv")


def angle_between_quaternions(a, b):
    """Geodesic angle between two unit quaternions (either order, any sign):
    2 atan2(|a - b|, |a + b|) for the nearer sign, precise near 0."""
    a, b = np.asarray(a), np.asarray(b)
    d, s = np.linalg.norm(a - b), np.linalg.norm(a + b)
    return 2.0 * math.atan2(min(d, s), max(d, s))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="?", help="glob of CSV files, one reading per line (default: a demo set)")
    parser.add_argument("--order", default="wxyz", choices=["wxyz", "xyzw"])
    parser.add_argument("--method", default="quaternion_eigen", choices=sorted(ACCUMULATORS))
    parser.add_argument("--scheduler", default="processes", choices=["processes", "threads", "sync"])
    parser.add_argument("--blocksize", type=int, default=None, help="split files into blocks of this many bytes")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        paths = args.files or write_demo(folder)
        if not glob.glob(paths):
            parser.error(f"no file matches {paths!r}")
        distributed = dask_average(paths, args.method, args.order, args.scheduler, args.blocksize)
        local = single_machine_average(paths, args.method, args.order)
    print(f"mean ({args.order}): {np.array2string(distributed.quaternion, precision=17)}")
    print(f"readings: {distributed.count}, total weight {distributed.total_weight:.17g}")
    print(f"angle to the single-machine {args.method} mean: {angle_between_quaternions(distributed.quaternion, local.quaternion):.3g} rad")
    return 0


if __name__ == "__main__":
    sys.exit(main())
