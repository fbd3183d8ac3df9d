"""Shared by the rotkit Python tests: numpy is required (exit 77 = ctest skip
with a message when it is missing), scipy is the independent reference where
it is installed (tests that need it are skipped otherwise)."""

import sys

try:
    import numpy as np  # noqa: F401
except ImportError:  # pragma: no cover
    print("SKIP: numpy is not installed for", sys.executable, "(Debian: apt-get install python3-numpy)")
    sys.exit(77)

try:
    from scipy.spatial.transform import Rotation, Slerp  # noqa: F401
    HAVE_SCIPY = True
except ImportError:  # pragma: no cover
    Rotation = Slerp = None
    HAVE_SCIPY = False

import rotkit  # noqa: E402,F401  (built module on PYTHONPATH, set by ctest)

needs_scipy = __import__("unittest").skipUnless(HAVE_SCIPY, "scipy is not installed (Debian: python3-scipy)")


def wxyz_from_xyzw(q):
    q = np.asarray(q)
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


def xyzw_from_wxyz(q):
    q = np.asarray(q)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def same_rotation_quat(a, b):
    """Distance between quaternion rows up to sign: min(|a - b|, |a + b|)."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    return np.minimum(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1)).max()


def angle_between(r1, r2):
    """Largest geodesic angle between rotation matrices (stacks), by numpy
    alone: theta = 2 asin(||A - B||_F / (2 sqrt 2)), precise for small angles
    (arccos of the trace would lose half the digits)."""
    chord = np.linalg.norm(np.asarray(r1) - np.asarray(r2), axis=(-2, -1))
    return (2.0 * np.arcsin(np.clip(chord / (2.0 * np.sqrt(2.0)), 0.0, 1.0))).max()
