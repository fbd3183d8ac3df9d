"""Only real numbers are numbers: integer and floating arrays (any width,
any layout) are converted to float64; strings, bytes, datetimes, timedeltas,
complex numbers, objects and booleans raise rotkit.InvalidInput naming the
argument and the dtype, where a forced cast to float would have parsed the
strings, counted the datetime ticks or dropped the imaginary parts."""

import unittest

import numpy as np

from support import Rotation, needs_scipy, rotkit, same_rotation_quat

Q = np.array([[0.5, 0.5, 0.5, 0.5], [1.0, 0.0, 0.0, 0.0], [0.0, 0.6, 0.0, 0.8]])


def non_real_versions(a):
    """The values of `a` in each dtype that is not a real number, with the
    dtype's name as the message shows it."""
    ints = np.round(a).astype(np.int64)
    mixed = a.tolist()  # the last number as a str: numpy infers a str dtype for the whole
    if a.ndim == 1:
        mixed[-1] = str(mixed[-1])
    else:
        mixed[-1][-1] = str(mixed[-1][-1])
    return {
        "<U": a.astype(str),
        "nested list of str": a.astype(str).tolist(),
        "|S": a.astype(bytes),
        "datetime64": ints.astype("datetime64[s]"),
        "timedelta64": ints.astype("timedelta64[s]"),
        "complex128": a.astype(np.complex128),  # imaginary part exactly zero: still refused
        "complex64 with imaginary part": (a + 1j).astype(np.complex64),
        "object": a.astype(object),
        "bool": a.astype(bool),
        "list mixing numbers and str": mixed,
    }


# (function, argument name, how to call it with the bad value v)
ARRAY_ARGUMENTS = [
    ("canonical", "q", lambda v: rotkit.canonical(v)),
    ("matrix_from_quat", "q", lambda v: rotkit.matrix_from_quat(v)),
    ("compose", "b", lambda v: rotkit.compose(Q, v)),
    ("geodesic_distance", "a", lambda v: rotkit.geodesic_distance(v, Q)),
    ("karcher_mean", "quaternions", lambda v: rotkit.karcher_mean(v)),
    ("robust_mean", "quaternions", lambda v: rotkit.robust_mean(v)),
    ("ChordalAccumulator.add", "quaternions", lambda v: rotkit.ChordalAccumulator().add(v)),
    ("CubicBSpline", "keyframes", lambda v: rotkit.CubicBSpline([0.0, 1.0, 2.0], v)),
    ("perturb_gaussian", "q", lambda v: rotkit.perturb_gaussian(v, 0.1)),
]
VECTOR_ARGUMENTS = [
    ("quat_from_rotvec", "rotvec", lambda v: rotkit.quat_from_rotvec(v)),
    ("exp", "w", lambda v: rotkit.exp(v)),
    ("quat_from_euler", "angles", lambda v: rotkit.quat_from_euler(v, "XYZ")),
    ("rotate", "points", lambda v: rotkit.rotate(Q[0], v)),
    ("kabsch", "source", lambda v: rotkit.kabsch(v, np.eye(3))),
    ("q_method", "target", lambda v: rotkit.q_method(np.eye(3), v)),
    ("bearing_rotation_only", "source_bearings", lambda v: rotkit.bearing_rotation_only(v, np.eye(3))),
    ("attitude_covariance", "source_directions", lambda v: rotkit.attitude_covariance(v, [0.1, 0.1, 0.1])),
]
WEIGHT_ARGUMENTS = [
    ("karcher_mean", "weights", lambda v: rotkit.karcher_mean(Q, weights=v)),
    ("chordal_mean", "weights", lambda v: rotkit.chordal_mean(Q, weights=v)),
    ("kabsch", "weights", lambda v: rotkit.kabsch(np.eye(3), np.eye(3), weights=v)),
    ("slerp", "t", lambda v: rotkit.slerp(Q, Q, v)),
    ("CubicBSpline", "times", lambda v: rotkit.CubicBSpline(v, Q)),
    ("attitude_covariance", "sigmas_rad", lambda v: rotkit.attitude_covariance(np.eye(3), v)),
]


class NonRealDtypesAreRefused(unittest.TestCase):
    def check(self, table, values):
        for dtype, bad in non_real_versions(values).items():
            for function, argument, call in table:
                with self.subTest(function=function, argument=argument, dtype=dtype):
                    with self.assertRaises(rotkit.InvalidInput) as raised:
                        call(bad)
                    message = str(raised.exception)
                    self.assertRegex(message, rf"^{argument} must be real numbers \(integer or floating dtype\), got ")
                    if not dtype.startswith(("nested", "list")):
                        self.assertIn(dtype.split()[0], message)

    def test_quaternion_arguments(self):
        self.check(ARRAY_ARGUMENTS, Q)

    def test_vector_and_point_arguments(self):
        self.check(VECTOR_ARGUMENTS, np.array([[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]]))

    def test_weights_times_and_parameters(self):
        self.check(WEIGHT_ARGUMENTS, np.array([1.0, 2.0, 3.0]))

    def test_the_complaint_says_why(self):
        with self.assertRaisesRegex(rotkit.InvalidInput, "imaginary part would be dropped"):
            rotkit.exp([1j, 0, 0])
        with self.assertRaisesRegex(rotkit.InvalidInput, r"astype\(float\)"):
            rotkit.karcher_mean(Q, weights=[True, False, True])
        with self.assertRaisesRegex(rotkit.InvalidInput, r"got list \(numpy reads it as dtype <U"):
            rotkit.canonical(["1", "0", "0", "0"])

    def test_masked_entries_are_not_values(self):
        masked = np.ma.array(Q, mask=np.zeros_like(Q, dtype=bool))
        np.testing.assert_array_equal(rotkit.chordal_mean(masked).quaternion, rotkit.chordal_mean(Q).quaternion)
        masked[1, 2] = np.ma.masked
        with self.assertRaisesRegex(rotkit.InvalidInput, "^quaternions is a masked array with masked entries"):
            rotkit.chordal_mean(masked)
        with self.assertRaisesRegex(rotkit.InvalidInput, "^weights is a masked array with masked entries"):
            rotkit.chordal_mean(Q, weights=np.ma.array([1.0, 2.0, 3.0], mask=[0, 1, 0]))

    def test_numeric_options_refuse_strings_and_booleans(self):
        cases = [
            (lambda: rotkit.robust_mean(Q, scale_rad="0.1"), "scale_rad"),
            (lambda: rotkit.robust_mean(Q, scale_rad=True), "scale_rad"),
            (lambda: rotkit.perturb_gaussian(Q, 0.1j), "sigma_rad"),
            (lambda: rotkit.is_rotation(np.eye(3), tolerance=np.datetime64(1, "s")), "tolerance"),
            (lambda: rotkit.ransac_point_cloud(np.eye(3), np.eye(3), threshold="0.1"), "threshold"),
        ]
        for call, argument in cases:
            with self.subTest(argument=argument):
                with self.assertRaisesRegex(rotkit.InvalidInput, rf"^{argument} must be real numbers"):
                    call()


class RealDtypesAreNumbers(unittest.TestCase):
    @needs_scipy
    def test_every_integer_and_float_width_matches_scipy(self):
        # Integer quaternions (not unit: matrix_from_quat normalizes, as scipy's from_quat does).
        q = np.array([[1, 2, 3, 4], [0, 0, 0, 7], [5, -1, 0, 2], [-3, 0, 1, 0]])
        expected = Rotation.from_quat(q.astype(np.float64)).as_matrix()  # scipy: x, y, z, w
        for dtype in (np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint16, np.uint32, np.uint64,
                      np.float16, np.float32, np.float64, np.longdouble):
            values = np.abs(q) if np.issubdtype(dtype, np.unsignedinteger) else q
            reference = Rotation.from_quat(values.astype(np.float64)).as_matrix() if values is not q else expected
            with self.subTest(dtype=np.dtype(dtype).name):
                got = rotkit.matrix_from_quat(values.astype(dtype), order="xyzw")
                self.assertEqual(got.dtype, np.float64)
                self.assertLess(np.abs(got - reference).max(), 1e-15)

    def test_float32_values_are_taken_as_they_are(self):
        # float32 0.1 is not double 0.1: the conversion must keep the float32 value exactly.
        w32 = np.array([0.1, -0.2, 0.3], dtype=np.float32)
        np.testing.assert_array_equal(rotkit.exp(w32), rotkit.exp(w32.astype(np.float64)))

    def test_python_numbers_and_numpy_scalars_as_options(self):
        q = rotkit.perturb_gaussian(np.tile([1.0, 0, 0, 0], (50, 1)), 0.05, seed=1)
        reference = rotkit.robust_mean(q, scale_rad=0.1, max_iterations=50).quaternion
        for scale in (np.float32(0.1), np.float64(0.1), np.array(0.1)):
            np.testing.assert_array_equal(
                rotkit.robust_mean(q, scale_rad=scale, max_iterations=50).quaternion,
                rotkit.robust_mean(q, scale_rad=float(scale), max_iterations=50).quaternion)
        for iterations in (50, np.int64(50), np.int32(50), np.uint8(50)):
            np.testing.assert_array_equal(rotkit.robust_mean(q, scale_rad=0.1, max_iterations=iterations).quaternion,
                                          reference)
        self.assertEqual(rotkit.random_rotations(np.int16(3)).shape, (3, 4))
        self.assertTrue(rotkit.is_rotation(np.eye(3), tolerance=0))  # an int tolerance is a number

    def test_values_beyond_double_range_are_not_finite(self):
        # longdouble 1e4000 has no double: the cast gives inf, which is refused as non-finite.
        w = np.array([np.longdouble("1e4000"), 0, 0], dtype=np.longdouble)
        with np.errstate(over="ignore"):
            if np.isfinite(w.astype(np.float64)).all():  # pragma: no cover - longdouble is double here
                self.skipTest("longdouble is no wider than double on this platform")
            with self.assertRaisesRegex(rotkit.InvalidInput, "rotvec has a non-finite component"):
                rotkit.quat_from_rotvec(w)

    @needs_scipy
    def test_uint64_components_beyond_int64(self):
        q = np.array([2 ** 63 + 2 ** 62, 0, 0, 2 ** 63], dtype=np.uint64)  # x, y, z, w
        expected = Rotation.from_quat([2.0 ** 63 + 2.0 ** 62, 0.0, 0.0, 2.0 ** 63]).as_quat()
        self.assertLess(same_rotation_quat(rotkit.canonical(q, order="xyzw"), expected), 1e-15)

if __name__ == "__main__":
    unittest.main()
