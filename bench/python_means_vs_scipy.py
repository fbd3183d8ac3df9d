#!/usr/bin/env python3
"""Every rotkit mean from Python beside scipy's Rotation.mean, same arrays, same run.

  PYTHONPATH=build/python /usr/bin/python3 bench/python_means_vs_scipy.py [N]

For each registry method (rotkit.mean_methods(), the Ceres variants skipped:
they are the same estimates by another solver) on clustered (10 degrees) and
on uniformly random readings: ns per sample of rotkit.mean(q, method, ...)
with all statistics, of the same with rotation_only where offered, of the
streaming accumulator's add + result, and of scipy's Rotation.mean (the
chordal L2 mean, scipy 1.10) on the same (N, 4) float64 array (scipy's
x, y, z, w order; rotkit is given order="xyzw", read in place). Warm (the
arrays exist, the first call is not timed); for each method its calls and
scipy's alternate (7 rounds), and the ratio is of the two fastest. Times
are the process's CPU time (time.process_time: both are single-threaded
calls), so that other processes on a loaded machine do not count, and
interleaving lets cache and memory contention slow both alike. On
N >= 16384 the L1 median and the robust means iterate on an 8192-sample
subsample and finish with Newton steps over every sample (about 4 full
passes when Newton applies, the early ones in single precision for huber,
soft_l1, cauchy, arctan and Geman-McClure); tukey and tls finish over the active samples
alone (those within the scale plus a margin, at most 1/8 of them: cut
Newton steps, else Anderson-accelerated IRLS) and confirm the answer with
the statistics pass; the ratio says how they compare with a one-pass closed
form, not with the same estimator.
"""

import sys
import time

import numpy as np
from scipy.spatial.transform import Rotation

import rotkit


def best_alternating(fns, rounds=7):
    """The fastest of `rounds` calls of each of fns, called in turn."""
    for fn in fns:
        fn()
    times = [[] for _ in fns]
    for _ in range(rounds):
        for fn, t in zip(fns, times):
            t0 = time.process_time()
            fn()
            t.append(time.process_time() - t0)
    return [min(t) for t in times]


def readings(n, clustered, rng):
    if clustered:
        center = Rotation.random(random_state=rng)
        noise = Rotation.from_rotvec(rng.normal(scale=np.radians(10), size=(n, 3)))
        q = (center * noise).as_quat()
    else:
        q = Rotation.random(n, random_state=rng).as_quat()
    return np.ascontiguousarray(q)


def main():
    n = int(float(sys.argv[1])) if len(sys.argv) > 1 else 1_000_000
    rng = np.random.default_rng(7)
    methods = [m["name"] for m in rotkit.mean_methods() if not m["uses_ceres"]]
    print(f"rotkit means (Python) vs scipy {Rotation.__module__.split('.')[0]} Rotation.mean, N = {n}, ns per sample")
    for label, clustered in (("clustered 10 deg", True), ("uniform", False)):
        q = readings(n, clustered, rng)
        scipy_call = lambda: Rotation.from_quat(q).mean()  # noqa: E731
        print(f"\n=== {label} readings ===   ns per sample; scipy Rotation.from_quat(q).mean() timed beside each")
        print(f"  {'method':<16}{'all stats':>12}{'rotation only':>15}{'scipy':>9}{'scipy/rotkit':>14}")
        for name in methods:
            full, alone, scipy_s = best_alternating([
                lambda: rotkit.mean(q, method=name, order="xyzw", allow_degenerate=True),
                lambda: rotkit.mean(q, method=name, order="xyzw", allow_degenerate=True, rotation_only=True),
                scipy_call])
            full, alone, scipy_ns = full / n * 1e9, alone / n * 1e9, scipy_s / n * 1e9
            print(f"  {name:<16}{full:12.1f}{alone:15.1f}{scipy_ns:9.1f}{scipy_ns / full:14.2f}")
        acc, scipy_s = best_alternating([lambda: _accumulate(q), scipy_call])
        print(f"  {'accumulator':<16}{acc / n * 1e9:12.1f}{'-':>15}{scipy_s / n * 1e9:9.1f}{scipy_s / acc:14.2f}"
              "   (QuaternionEigenAccumulator add + result)")


def _accumulate(q):
    a = rotkit.QuaternionEigenAccumulator()
    a.add(q, order="xyzw")
    return a.result(allow_degenerate=True)


if __name__ == "__main__":
    main()
