"""Helpers of the rotkit.Rotation tests on scalar-last (x, y, z, w) rows, in
numpy, independent of rotkit's kernels (imported by test_rotation_ops.py and
test_slerp_spline.py)."""

import numpy as np

def random_quats(n, rng):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def angle_between(q1, q2):
    """Geodesic angle between quaternion rows, up to sign: 4 asin(min(|a - b|, |a + b|) / 2)
    (the chord on S^3; full precision near 0, unlike an arccos of the dot product)."""
    a, b = np.atleast_2d(q1), np.atleast_2d(q2)
    chord = np.minimum(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1))
    return 4 * np.arcsin(np.clip(chord / 2, 0, 1))


def quat_multiply(p, q):
    """Hamilton product of xyzw rows (numpy, independent of the kernels)."""
    pv, pw = p[..., :3], p[..., 3:]
    qv, qw = q[..., :3], q[..., 3:]
    return np.concatenate([pw * qv + qw * pv + np.cross(pv, qv), pw * qw - np.sum(pv * qv, -1, keepdims=True)], -1)
