#!/usr/bin/env python3
"""Speed of rotkit.Rotation beside scipy.spatial.transform.Rotation and beside
rotkit's C++ core, in the same run, on the same arrays.

  PYTHONPATH=build/python /usr/bin/python3 bench/python_vs_scipy.py [N] [--quick]

Per operation: rotkit's time per element (the Python class: argument checks,
shape handling and the C++ kernel), scipy's (each the minimum over 25 short
batches, see best()), the
ratio scipy / rotkit (> 1: rotkit faster), and the C++ core's time per
element for the same core calls in a plain C++ loop (``_rotkit._time_core``,
compiled into the module: the same compiler flags and the same core
templates, without numpy or Python) with the ratio rotkit / core (the
target is <= 1.5 at N = 1e5). Where the binding makes one core batch call
(as_quat, as_mrp, from_euler: core's scipy_convention.h; from_matrix: core's
matrix kernel) the reference is that same call on preallocated buffers, so
the ratio is the cost of the Python layer alone; the core's inputs are its
own random rotations and N(0, 1) angles, not the benchmark's arrays (libm's
sin/cos/atan2 cost depends on the values). Operations that scipy 1.10 lacks (``**``,
Davenport angles, scalar_first) are compared with scipy's equivalent
(from_rotvec(n * as_rotvec()), Euler angles of the same axes, a column roll).
The methods of python/rotkit/_rotation_ops.py (mean, reduce, align_vectors)
are timed when they are implemented on this branch; they have no core
reference here ("-").
"""

import sys
import timeit

import numpy as np
import scipy
from scipy.spatial.transform import Rotation as S

from rotkit import Rotation as R
from rotkit import _rotkit


def best(fn, repeats=25, min_batch=2e-4):
    """Seconds per call: the minimum over `repeats` short batches (each at
    least min_batch seconds). Short batches and the minimum, like the C++
    loop's best of 5, so that on a shared machine both sides report their
    undisturbed time rather than the share of the CPU they got."""
    number = 1
    while timeit.timeit(fn, number=number) < min_batch:
        number *= 2
    return min(timeit.repeat(fn, number=number, repeat=repeats)) / number


def canonical_scipy(s):
    """scipy 1.10's as_quat() made canonical (w >= 0; 1.10 has no `canonical`)."""
    q = s.as_quat()
    q[q[:, 3] < 0] *= -1
    return q


def svd_project(m):
    """The closest rotations U V^T, as current scipy's from_matrix computes them."""
    u, _, vt = np.linalg.svd(m)
    return u @ vt


def checked_from_matrix(m):
    """Current scipy's from_matrix on scipy 1.10: det > 0 and Gramian checks first."""
    if np.any(np.linalg.det(m) <= 0):
        raise ValueError("non-positive determinant")
    np.all(np.isclose(m @ np.swapaxes(m, -1, -2), np.eye(3), atol=1e-12), axis=(-2, -1))
    return S.from_matrix(m)


def works(fn):
    try:
        fn()
        return True
    except NotImplementedError:
        return False


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    quick = "--quick" in sys.argv
    n = int(float(args[0])) if args else 100_000
    rng = np.random.default_rng(1)
    qx = rng.normal(size=(n, 4))
    qx /= np.linalg.norm(qx, axis=1, keepdims=True)
    r, s = R.from_quat(qx), S.from_quat(qx)
    r2 = R.from_quat(np.roll(qx, 1, axis=0))
    s2 = S.from_quat(np.roll(qx, 1, axis=0))
    m = s.as_matrix()
    m_noisy = m * 1.01  # not orthogonal: both project (SVD)
    rotvec = s.as_rotvec()
    mrp = s.as_mrp()
    euler = s.as_euler("zyx")
    v = rng.normal(size=(n, 3))
    r0, s0 = r[0], s[0]
    axes = np.array([[0.0, 0, 1], [0, 1, 0], [1, 0, 0]])
    idx = rng.integers(0, n, size=n)
    parts_r = [r[: n // 2], r[n // 2:]]
    parts_s = [s[: n // 2], s[n // 2:]]

    # (name, rotkit, scipy, core op name or None)
    rows = [
        ("from_quat", lambda: R.from_quat(qx), lambda: S.from_quat(qx), "from_quat"),
        ("as_quat(canonical)*", lambda: r.as_quat(canonical=True), lambda: canonical_scipy(s), "as_quat"),
        ("as_quat(scalar_first)*", lambda: r.as_quat(scalar_first=True),
         lambda: np.roll(s.as_quat(), 1, axis=-1), "as_quat_scalar_first"),
        ("inv", lambda: r.inv(), lambda: s.inv(), "inv"),
        ("as_matrix", lambda: r.as_matrix(), lambda: s.as_matrix(), "as_matrix"),
        # The core reference of from_matrix is core's batch conversion alone
        # (no tests), although rotkit's from_matrix also makes scipy's
        # determinant and Gram tests in the same pass:
        ("from_matrix (orthogonal)", lambda: R.from_matrix(m), lambda: S.from_matrix(m), "from_matrix"),
        # scipy 1.10 skips the determinant and orthogonality checks that the
        # current docs (and rotkit) make; with them (numpy, as current scipy),
        # and beside the core kernel with the same tests:
        ("from_matrix (with checks)*", lambda: R.from_matrix(m), lambda: checked_from_matrix(m),
         "from_matrix_checked"),
        # scipy 1.10 does not project a non-orthogonal matrix (current scipy
        # does, by numpy's SVD: U V^T): that is the equivalent timed.
        ("from_matrix (projected)*", lambda: R.from_matrix(m_noisy), lambda: S.from_matrix(svd_project(m_noisy)),
         "from_matrix_project"),
        ("from_rotvec", lambda: R.from_rotvec(rotvec), lambda: S.from_rotvec(rotvec), "from_rotvec"),
        ("as_rotvec", lambda: r.as_rotvec(), lambda: s.as_rotvec(), "as_rotvec"),
        ("from_mrp", lambda: R.from_mrp(mrp), lambda: S.from_mrp(mrp), "from_mrp"),
        ("as_mrp", lambda: r.as_mrp(), lambda: s.as_mrp(), "as_mrp"),
        ("from_euler zyx", lambda: R.from_euler("zyx", euler), lambda: S.from_euler("zyx", euler), "from_euler"),
        ("as_euler zyx", lambda: r.as_euler("zyx"), lambda: s.as_euler("zyx"), "as_euler"),
        ("from_davenport*", lambda: R.from_davenport(axes, "e", euler), lambda: S.from_euler("zyx", euler),
         "from_davenport"),
        ("as_davenport*", lambda: r.as_davenport(axes, "e"), lambda: s.as_euler("zyx"), "as_davenport"),
        ("apply (N pairs)", lambda: r.apply(v), lambda: s.apply(v), "apply"),
        ("apply (1 rotation, N vectors)", lambda: r0.apply(v), lambda: s0.apply(v), "apply_single"),
        ("apply inverse (N pairs)", lambda: r.apply(v, inverse=True), lambda: s.apply(v, inverse=True), "apply"),
        ("* (N pairs)", lambda: r * r2, lambda: s * s2, "mul"),
        ("** 0.5*", lambda: r ** 0.5, lambda: S.from_rotvec(0.5 * s.as_rotvec()), "pow"),
        ("magnitude", lambda: r.magnitude(), lambda: s.magnitude(), "magnitude"),
        ("approx_equal*", lambda: r.approx_equal(r2), lambda: (s2 * s.inv()).magnitude() < 1e-8, "approx_equal"),
        ("random", lambda: R.random(n, rng=3), lambda: S.random(n, random_state=3), "random"),
        ("identity", lambda: R.identity(n), lambda: S.identity(n), None),
        ("getitem (index array)", lambda: r[idx], lambda: s[idx], None),
        ("concatenate (2 halves)", lambda: R.concatenate(parts_r), lambda: S.concatenate(parts_s), None),
    ]
    # Hook for the methods of _rotation_ops.py (another part of issue 11):
    # timed only where they run on this branch.
    small = min(n, 10_000)
    a_vec, b_vec = v[:small], r0.apply(v[:small])
    optional = [
        ("mean", lambda: r.mean(), lambda: s.mean()),
        ("reduce (group O)", lambda: r.reduce(R.create_group("O")), lambda: s.reduce(S.create_group("O"))),
        (f"align_vectors (N = {small})", lambda: R.align_vectors(a_vec, b_vec), lambda: S.align_vectors(a_vec, b_vec)),
    ]
    counts = {}
    for name, ours, theirs in optional:
        if works(ours):
            rows.append((name, ours, theirs, None))
            counts[name] = small if name.startswith("align_vectors") else n
        else:
            print(f"(skipped, not implemented on this branch: {name})")

    print(f"rotkit.Rotation vs scipy {scipy.__version__} Rotation vs rotkit's C++ core, N = {n}, ns per element")
    print("(* scipy 1.10 lacks the operation: its equivalent is timed)")
    print(f"  {'operation':32s} {'rotkit':>9s} {'scipy':>9s} {'scipy/rotkit':>13s} {'C++ core':>9s} {'rotkit/core':>12s}")
    repeats = 10 if quick else 25
    for name, ours, theirs, op in rows:
        count = counts.get(name, n)
        a = best(ours, repeats) / count * 1e9
        b = best(theirs, repeats) / count * 1e9
        if op is None:
            core, ratio = "-", "-"
        else:
            c = min(_rotkit._time_core(op, n) for _ in range(3 if quick else 5)) * 1e9
            core, ratio = f"{c:9.1f}", f"{a / c:12.2f}"
        print(f"  {name:32s} {a:9.1f} {b:9.1f} {b / a:13.2f} {core:>9s} {ratio:>12s}")


if __name__ == "__main__":
    main()
