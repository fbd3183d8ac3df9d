#!/usr/bin/python3
"""Reference rotation fits from scipy's Rotation.align_vectors for rotkit's tests.

Run with Debian's interpreter and python3-scipy (1.10):
    /usr/bin/python3 scripts/gen_fit_vectors.py > tests/estimate/data/align_vectors.txt

scipy's align_vectors(a, b, weights) returns C minimizing
1/2 sum_i w_i |a_i - C b_i|^2, i.e. a = C b: a is rotkit's target, b its
source, and C is rotkit's R (target = R * source). The vectors are NOT
normalized by scipy; the "directions" cases pass unit vectors, so they are
also Wahba problems.

Output, one case after another:
    case NAME N
    sx sy sz tx ty tz w        (N lines)
    expect qw qx qy qz rssd    (scipy's quaternion, reordered from xyzw)
"""
import sys

import numpy as np
import scipy
from scipy.spatial.transform import Rotation


def emit(name, source, target, weights, out):
    rot, rssd = Rotation.align_vectors(target, source, weights=weights)
    x, y, z, w = rot.as_quat()
    if w < 0:
        x, y, z, w = -x, -y, -z, -w
    out.write("case %s %d\n" % (name, len(source)))
    for s, t, wt in zip(source, target, weights):
        out.write("%.17g %.17g %.17g %.17g %.17g %.17g %.17g\n" % (s[0], s[1], s[2], t[0], t[1], t[2], wt))
    out.write("expect %.17g %.17g %.17g %.17g %.17g\n" % (w, x, y, z, rssd))


def main():
    out = sys.stdout
    out.write("# scipy %s Rotation.align_vectors references (scripts/gen_fit_vectors.py)\n" % scipy.__version__)
    rng = np.random.default_rng(20240611)
    for k, n in enumerate([2, 3, 5, 10, 50, 200]):
        truth = Rotation.random(random_state=rng.integers(1 << 31))
        source = rng.normal(size=(n, 3))
        source /= np.linalg.norm(source, axis=1)[:, None]
        target = truth.apply(source) + 0.01 * rng.normal(size=(n, 3))
        target /= np.linalg.norm(target, axis=1)[:, None]
        weights = rng.uniform(0.5, 2.0, size=n)
        emit("directions_%d" % k, source, target, weights, out)
    for k, n in enumerate([3, 10, 100]):
        truth = Rotation.random(random_state=rng.integers(1 << 31))
        source = rng.normal(scale=3.0, size=(n, 3))
        target = truth.apply(source) + 0.05 * rng.normal(size=(n, 3))
        weights = np.ones(n)
        emit("points_%d" % k, source, target, weights, out)
    # scipy issue 10444 (match_vectors returned an improper matrix before the
    # Kabsch correction of PR 10531): two vectors, a = C b.
    a = np.array([[0.89299824, -0.44372674, 0.07523779], [0.60221789, -0.47564102, -0.64117021]])
    b = np.array([[0.02386536, -0.82176463, 0.5693271], [-0.27654929, -0.95191427, -0.13183212]])
    emit("scipy_issue_10444", b, a, np.ones(2), out)


if __name__ == "__main__":
    main()
