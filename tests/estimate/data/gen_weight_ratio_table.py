#!/usr/bin/python3
"""Reference table of Wahba problems with extreme weight ratios.

For each case the rotation of sum_i w_i |t_i - R s_i|^2 is computed twice:
 - exact: Davenport's K of B = sum_i w_i t_i s_i^T formed from the given
   doubles in 60-digit arithmetic (mpmath), its top eigenvector by mp.eigsy;
   this is the true optimum of the rounded input, free of the eps * ratio
   error that forming B in double adds;
 - scipy: scipy.spatial.transform.Rotation.align_vectors(t, s, w).
Quaternions are (w, x, y, z), Hamilton, w >= 0.

Usage: /usr/bin/python3 gen_weight_ratio_table.py > weight_ratio_table.txt
"""
import mpmath as mp
import numpy as np
from scipy.spatial.transform import Rotation

mp.mp.dps = 60


def unit(v):
    return v / np.linalg.norm(v)


def exact_quaternion(s, t, w):
    b = mp.matrix(3, 3)
    for i in range(len(w)):
        for r in range(3):
            for c in range(3):
                b[r, c] += mp.mpf(w[i]) * mp.mpf(t[i][r]) * mp.mpf(s[i][c])
    tr = b[0, 0] + b[1, 1] + b[2, 2]
    z = [b[2, 1] - b[1, 2], b[0, 2] - b[2, 0], b[1, 0] - b[0, 1]]
    k = mp.matrix(4, 4)
    k[0, 0] = tr
    for r in range(3):
        k[0, r + 1] = z[r]
        k[r + 1, 0] = z[r]
        for c in range(3):
            k[r + 1, c + 1] = b[r, c] + b[c, r] - (tr if r == c else 0)
    e, q = mp.eigsy(k)
    j = max(range(4), key=lambda i: e[i])
    v = [q[i, j] for i in range(4)]
    if v[0] < 0:
        v = [-x for x in v]
    return [float(x) for x in v]


def scipy_quaternion(s, t, w):
    r, _ = Rotation.align_vectors(np.array(t), np.array(s), np.array(w))
    x, y, z, qw = r.as_quat()
    q = [qw, x, y, z]
    if q[0] < 0:
        q = [-c for c in q]
    return q


def main():
    rng = np.random.default_rng(20261215)
    print("# Wahba cases with extreme weight ratios: exact (mpmath 60 digits) and scipy",
          "1.10 align_vectors optima (tests/estimate/data/gen_weight_ratio_table.py)")
    cases = []
    for ratio in [1.0, 1e3, 1e6, 1e9, 1e12]:
        for k in range(3):
            s = [unit(rng.normal(size=3)) for _ in range(2)]
            t = [unit(rng.normal(size=3)) for _ in range(2)]  # arbitrary: inconsistent pairs
            w = [ratio, 1.0] if k % 2 == 0 else [1.0, ratio]
            cases.append(("pairs2_%g_%d" % (ratio, k), s, t, w))
        for k in range(3):
            truth = Rotation.random(random_state=int(rng.integers(1 << 30)))
            s = [unit(rng.normal(size=3)) for _ in range(10)]
            t = [unit(truth.apply(v) + 0.05 * rng.normal(size=3)) for v in s]
            w = list(rng.uniform(0.5, 2.0, size=10))
            if k == 0:
                w[3] *= ratio  # one heavy
            elif k == 1:
                w = [x * (ratio if i % 2 else 1.0) for i, x in enumerate(w)]  # half heavy
            else:
                w = [x * (ratio if i != 7 else 1.0) for i, x in enumerate(w)]  # one light
            cases.append(("noisy10_%g_%d" % (ratio, k), s, t, w))
    for name, s, t, w in cases:
        print("case", name, len(w))
        for si, ti, wi in zip(s, t, w):
            print(" ".join(repr(float(x)) for x in list(si) + list(ti) + [wi]))
        print("exact", " ".join(repr(x) for x in exact_quaternion(s, t, w)))
        print("scipy", " ".join(repr(float(x)) for x in scipy_quaternion(s, t, w)))


if __name__ == "__main__":
    main()
