"""Memory layout is not meaning: strided, negative-stride, Fortran-ordered,
transposed, broadcast (zero-stride), byte-swapped and read-only arrays give
exactly the answer of their C-contiguous copies. Empty batches are empty
results where a map is asked for and a clear InvalidInput where a set is
needed (a mean, a fit, a spline); 0-d arrays are refused with their shape."""

import unittest

import numpy as np

from support import Rotation, needs_scipy, rotkit, same_rotation_quat, wxyz_from_xyzw

RNG = np.random.default_rng(11)
Q = rotkit.random_rotations(9, seed=12)
NEAR = rotkit.perturb_gaussian(np.tile(Q[0], (9, 1)), 0.1, seed=13)
V = RNG.normal(size=(9, 3))
M = rotkit.matrix_from_quat(Q)
P = RNG.normal(size=(9, 3))
TARGET = rotkit.rotate(Q[1], P) + 0.01 * RNG.normal(size=(9, 3))
BEARINGS = P / np.linalg.norm(P, axis=1, keepdims=True)
BEARING_TARGET = rotkit.rotate(Q[1], BEARINGS)


def layouts(a):
    """The values of `a` (C-contiguous float64) in other layouts, each with its name."""
    out = {
        "fortran": np.asfortranarray(a),
        "negative strides": np.flip(np.flip(a, axis=0).copy(), axis=0),
        "negative strides, last axis": np.flip(np.flip(a, axis=-1).copy(), axis=-1),
        "byte-swapped": a.astype(a.dtype.newbyteorder(">" if a.dtype.byteorder in "=<" else "<")),
    }
    wide = np.zeros(a.shape[:-1] + (3 * a.shape[-1],))
    wide[..., 1::3] = a
    out["every third element"] = wide[..., 1::3]
    rows = np.zeros((2 * a.shape[0],) + a.shape[1:])
    rows[::2] = a
    out["every other row"] = rows[::2]
    if a.ndim == 3:
        out["transposed storage"] = np.ascontiguousarray(a.transpose(0, 2, 1)).transpose(0, 2, 1)
    read_only = a.copy()
    read_only.flags.writeable = False
    out["read-only"] = read_only
    return out


def as_arrays(result):
    """The arrays a function returns (mean and fit results by their fields)."""
    if isinstance(result, rotkit.MeanResult):
        return [result.quaternion, result.residuals_rad, result.scatter_covariance]
    if isinstance(result, rotkit.FitResult):
        return [result.matrix, np.asarray(result.quaternion)]
    if isinstance(result, tuple):
        return [np.asarray(r) for r in result]
    return [np.asarray(result)]


# (name, function of one array, the array)
CALLS = [
    ("canonical", rotkit.canonical, Q),
    ("matrix_from_quat", rotkit.matrix_from_quat, Q),
    ("quat_from_matrix", rotkit.quat_from_matrix, M),
    ("log", rotkit.log, M),
    ("euler_from_matrix", lambda m: rotkit.euler_from_matrix(m, "ZYX"), M),
    ("exp", rotkit.exp, V),
    ("quat_from_euler", lambda v: rotkit.quat_from_euler(v, "xyz"), V),
    ("right_jacobian_inverse", rotkit.right_jacobian_inverse, V),
    ("compose, left", lambda q: rotkit.compose(q, Q), Q),
    ("compose, right", lambda q: rotkit.compose(Q, q), Q),
    ("rotate", lambda p: rotkit.rotate(Q, p), P),
    ("slerp", lambda q: rotkit.slerp(Q, q, np.linspace(0, 1, 9)), Q),
    ("slerp t", lambda t: rotkit.slerp(Q, NEAR, t[:, 0]), V),
    ("geodesic_distance", lambda q: rotkit.geodesic_distance(q, Q), Q),
    ("karcher_mean", rotkit.karcher_mean, NEAR),
    ("chordal_mean weights", lambda w: rotkit.chordal_mean(NEAR, weights=np.abs(w[:, 0])), V),
    ("robust_mean", rotkit.robust_mean, NEAR),
    ("ChordalAccumulator", lambda q: _accumulated(rotkit.ChordalAccumulator, q), NEAR),
    ("kabsch source", lambda p: rotkit.kabsch(p, TARGET), P),
    ("kabsch target", lambda p: rotkit.kabsch(P, p), TARGET),
    ("umeyama", lambda p: rotkit.umeyama(p, TARGET), P),
    ("quest", lambda b: rotkit.quest(b, BEARING_TARGET), BEARINGS),
    ("bearing_rotation_only", lambda b: rotkit.bearing_rotation_only(BEARINGS, b), BEARING_TARGET),
    ("ceres_fit", lambda p: rotkit.ceres_fit(p, TARGET, loss="huber:0.1"), P),
    ("CubicBSpline keyframes", lambda q: rotkit.CubicBSpline(np.arange(9.0), q)(np.linspace(0, 8, 5)), NEAR),
    ("attitude_covariance", lambda b: rotkit.attitude_covariance(b, np.full(9, 0.01)), BEARINGS),
]


def _accumulated(cls, q):
    acc = cls()
    acc.add(q)
    return acc.result()


class LayoutIsNotMeaning(unittest.TestCase):
    def test_every_layout_gives_the_answer_of_the_contiguous_copy(self):
        for name, f, a in CALLS:
            expected = as_arrays(f(np.ascontiguousarray(a)))
            for layout, view in layouts(a).items():
                with self.subTest(function=name, layout=layout):
                    self.assertFalse(view.flags.c_contiguous and view.dtype.isnative and view.flags.writeable)
                    for got, want in zip(as_arrays(f(view)), expected):
                        np.testing.assert_array_equal(got, want)

    def test_broadcast_zero_stride_rows(self):
        one = np.broadcast_to(Q[2], (5, 4))
        self.assertEqual(one.strides[0], 0)
        np.testing.assert_array_equal(rotkit.matrix_from_quat(one), rotkit.matrix_from_quat(np.tile(Q[2], (5, 1))))

    def test_a_column_slice_of_a_wider_table(self):
        # A (N, 4) quaternion block cut out of a (N, 8) log table: rows 64 bytes apart.
        table = np.hstack([RNG.normal(size=(9, 2)), Q, RNG.normal(size=(9, 2))])
        block = table[:, 2:6]
        self.assertFalse(block.flags.c_contiguous)
        np.testing.assert_array_equal(rotkit.log_quat(block), rotkit.log_quat(Q.copy()))

    @needs_scipy
    def test_a_reversed_batch_matches_scipy(self):
        reversed_q = Q[::-1]  # negative stride, values in reversed order
        expected = Rotation.from_quat(np.ascontiguousarray(reversed_q)[:, [1, 2, 3, 0]]).as_matrix()
        self.assertLess(np.abs(rotkit.matrix_from_quat(reversed_q) - expected).max(), 1e-15)
        stack = expected[::-1]  # negative stride along the batch, in the original order again
        want = wxyz_from_xyzw(Rotation.from_matrix(np.ascontiguousarray(stack)).as_quat())
        self.assertLess(same_rotation_quat(rotkit.quat_from_matrix(stack), want), 1e-15)


class EmptyAndZeroDimensional(unittest.TestCase):
    def test_empty_batches_of_maps_are_empty_results(self):
        cases = [
            (rotkit.canonical, (0, 4), (0, 4)),
            (rotkit.rotvec_from_quat, (0, 4), (0, 3)),
            (rotkit.exp, (0, 3), (0, 3, 3)),
            (rotkit.log, (0, 3, 3), (0, 3)),
            (lambda q: rotkit.geodesic_distance(q, Q[0]), (0, 4), (0,)),
            (lambda q: rotkit.compose(Q[0], q), (0, 4), (0, 4)),
            (lambda q: rotkit.is_rotation(q), (0, 3, 3), (0,)),
        ]
        for f, shape, out in cases:
            with self.subTest(shape=shape, out=out):
                self.assertEqual(np.asarray(f(np.zeros(shape))).shape, out)

    def test_empty_sets_are_refused_clearly(self):
        cases = [
            (lambda: rotkit.karcher_mean(np.zeros((0, 4))), "no samples"),
            (lambda: rotkit.chordal_mean(np.empty((0, 4))), "no samples"),
            (lambda: rotkit.robust_mean_ceres(np.empty((0, 4))), "no samples"),
            (lambda: rotkit.ChordalAccumulator().result(), ""),
            (lambda: rotkit.kabsch(np.zeros((0, 3)), np.zeros((0, 3))), "no correspondences"),
            (lambda: rotkit.q_method(np.zeros((0, 3)), np.zeros((0, 3))), ""),
            (lambda: rotkit.ransac_point_cloud(np.zeros((0, 3)), np.zeros((0, 3))), ""),
            (lambda: rotkit.attitude_covariance(np.zeros((0, 3)), np.zeros(0)), ""),
            (lambda: rotkit.CubicBSpline(np.zeros(0), np.zeros((0, 4))), ""),
            (lambda: rotkit.karcher_mean([]), r"shape \(4,\) or \(N, 4\), got \(0,\)"),
        ]
        for call, pattern in cases:
            with self.subTest(pattern=pattern):
                with self.assertRaisesRegex(rotkit.InvalidInput, pattern):
                    call()

    def test_an_empty_batch_adds_nothing(self):
        acc = rotkit.QuaternionEigenAccumulator()
        acc.add(np.zeros((0, 4)))
        self.assertEqual(acc.count, 0)

    def test_zero_dimensional_arrays_are_refused_with_their_shape(self):
        zero_d = np.array(0.5)
        cases = [
            (lambda: rotkit.canonical(zero_d), r"^q must have shape \(4,\) or \(N, 4\), got \(\)$"),
            (lambda: rotkit.exp(zero_d), r"^w must have shape \(3,\) or \(N, 3\), got \(\)$"),
            (lambda: rotkit.log(zero_d), r"^matrix must have shape \(3, 3\) or \(N, 3, 3\), got \(\)$"),
            (lambda: rotkit.karcher_mean(zero_d), r"^quaternions must have shape"),
            (lambda: rotkit.kabsch(zero_d, zero_d), r"^source must have shape"),
            (lambda: rotkit.chordal_mean(Q, weights=zero_d), "^weights must have one entry per row"),
            (lambda: rotkit.CubicBSpline(zero_d, Q), "1-D array of times"),
            (lambda: rotkit.attitude_covariance(BEARINGS, zero_d), "^sigmas_rad must be a 1-D array"),
        ]
        for call, pattern in cases:
            with self.subTest(pattern=pattern):
                with self.assertRaisesRegex(rotkit.InvalidInput, pattern):
                    call()
        # Where a number is asked for, a 0-d array is that number.
        np.testing.assert_array_equal(rotkit.slerp(Q[0], Q[1], np.array(0.25)), rotkit.slerp(Q[0], Q[1], 0.25))


if __name__ == "__main__":
    unittest.main()
