#!/usr/bin/env python3
"""Speed of rotkit's Python bindings beside scipy.spatial.transform.Rotation,
in the same run, on the same arrays (best of 7 repeats; ratio = scipy / rotkit).

  PYTHONPATH=build/python /usr/bin/python3 bench/python_vs_scipy.py [N]
"""

import sys
import timeit

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

import rotkit


def best(fn, repeats=7):
    number = 1
    while timeit.timeit(fn, number=number) < 0.05:
        number *= 2
    return min(timeit.repeat(fn, number=number, repeat=repeats)) / number


def accumulate(q):
    acc = rotkit.QuaternionEigenAccumulator()
    acc.add(q)
    return acc.result()


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    rng = np.random.default_rng(1)
    ref = Rotation.random(n, random_state=2)
    q_xyzw = ref.as_quat()
    q = rotkit.canonical(q_xyzw, order="xyzw")[:, [3, 0, 1, 2]]
    m = ref.as_matrix()
    w = ref.as_rotvec()
    noisy = Rotation.from_rotvec(0.05 * rng.normal(size=(n, 3))) * ref[0]
    noisy_q = noisy.as_quat()[:, [3, 0, 1, 2]]
    src = rng.normal(size=(n, 3))
    tgt = ref[0].apply(src) + 0.01 * rng.normal(size=(n, 3))
    t = np.linspace(0, 1, n)
    slerp = Slerp([0, 1], ref[:2])
    q0, q1 = q[0], q[1]

    rows = [
        ("matrix -> quaternion", lambda: rotkit.quat_from_matrix(m), lambda: Rotation.from_matrix(m).as_quat()),
        ("quaternion -> matrix", lambda: rotkit.matrix_from_quat(q), lambda: Rotation.from_quat(q_xyzw).as_matrix()),
        ("rotvec -> quaternion", lambda: rotkit.quat_from_rotvec(w), lambda: Rotation.from_rotvec(w).as_quat()),
        ("quaternion -> euler ZYX", lambda: rotkit.euler_from_quat(q, "ZYX"),
         lambda: Rotation.from_quat(q_xyzw).as_euler("ZYX")),
        ("slerp, N times", lambda: rotkit.slerp(q0, q1, t), lambda: slerp(t)),
        ("compose N pairs", lambda: rotkit.compose(q, q), lambda: ref * ref),
        # The batch mean also computes every sample's residual angle, their
        # median, the covariance and the uniqueness ball; the accumulator is
        # the mean alone, which is what scipy's mean computes.
        ("quaternion-eigen mean + stats", lambda: rotkit.quaternion_eigen_mean(noisy_q),
         lambda: Rotation.from_quat(noisy.as_quat()).mean()),
        ("quaternion-eigen accumulator", lambda: accumulate(noisy_q),
         lambda: Rotation.from_quat(noisy.as_quat()).mean()),
        ("Kabsch / align_vectors", lambda: rotkit.kabsch(src, tgt, translation=False),
         lambda: Rotation.align_vectors(tgt, src)),
    ]
    print(f"rotkit (Python bindings) vs scipy {__import__('scipy').__version__}, N = {n}, ns per item")
    print(f"  {'operation':28s} {'rotkit':>10s} {'scipy':>10s} {'scipy/rotkit':>13s}")
    for name, ours, theirs in rows:
        a, b = best(ours) / n * 1e9, best(theirs) / n * 1e9
        print(f"  {name:28s} {a:10.1f} {b:10.1f} {b / a:13.2f}")


if __name__ == "__main__":
    main()
