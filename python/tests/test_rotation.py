"""rotkit.Rotation against scipy's documented behaviour (main branch).

References: scipy 1.10 where 1.10 already behaves as the current docs say
(quaternion, matrix, rotvec, MRP and Euler conversions of 1-D batches,
composition, apply, random's stream), closed forms and numpy's longdouble
otherwise (scalar_first, canonical, N-D shapes, broadcasting, davenport,
powers, gimbal lock, the closest rotation of a non-orthogonal matrix).
"""

import pickle
import unittest
import warnings

from support import np, needs_scipy, Rotation as SciPyRotation  # noqa: F401

from rotkit import Rotation as R

SEQS = [a + b + c for a in "xyz" for b in "xyz" for c in "xyz" if a != b and b != c]
ALL_SEQS = SEQS + [s.upper() for s in SEQS]


def random_quats(n, seed=0):
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def hamilton_xyzw(p, q):
    """Hamilton product of scalar-last quaternions (closed form, numpy)."""
    px, py, pz, pw = np.moveaxis(p, -1, 0)
    qx, qy, qz, qw = np.moveaxis(q, -1, 0)
    return np.stack([pw * qx + qw * px + py * qz - pz * qy,
                     pw * qy + qw * py + pz * qx - px * qz,
                     pw * qz + qw * pz + px * qy - py * qx,
                     pw * qw - px * qx - py * qy - pz * qz], axis=-1)


def matrix_longdouble(q):
    """Rotation matrix of a scalar-last unit quaternion in long double."""
    x, y, z, w = [np.longdouble(c) for c in q]
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def axis_matrix(axis, angle):
    c, s = np.cos(angle), np.sin(angle)
    i = "xyz".index(axis.lower())
    m = np.eye(3)
    j, k = (i + 1) % 3, (i + 2) % 3
    m[j, j], m[j, k], m[k, j], m[k, k] = c, -s, s, c
    return m


def euler_matrix(seq, angles):
    """Closed form: intrinsic R0 R1 R2, extrinsic R2 R1 R0."""
    ms = [axis_matrix(a, t) for a, t in zip(seq, angles)]
    out = np.eye(3)
    for m in (ms if seq.isupper() else ms[::-1]):
        out = out @ m
    return out


class QuaternionTest(unittest.TestCase):
    def test_sign_kept_and_normalized(self):
        q = np.array([[0, 0, 0, -2.0], [1, 2, 3, -4.0]])
        r = R.from_quat(q)
        np.testing.assert_allclose(r.as_quat(), q / np.linalg.norm(q, axis=1, keepdims=True), atol=1e-16)
        self.assertLess(r.as_quat()[0, 3], 0)

    def test_scalar_first_round_trip(self):
        q = random_quats(7)
        wxyz = np.roll(q, 1, axis=1)
        r = R.from_quat(wxyz, scalar_first=True)
        np.testing.assert_allclose(r.as_quat(), q, rtol=0, atol=3e-16)
        np.testing.assert_allclose(r.as_quat(scalar_first=True), wxyz, rtol=0, atol=3e-16)
        np.testing.assert_allclose(R(wxyz, scalar_first=True).as_quat(), q, rtol=0, atol=3e-16)
        np.testing.assert_array_equal(R(wxyz, normalize=False, scalar_first=True).as_quat(), q)

    def test_canonical_rule(self):
        # scipy's rule: w > 0, else the first non-zero of x, y, z positive.
        cases = [([0, 0, 0, -1], [0, 0, 0, 1]), ([-1, 0, 0, 0], [1, 0, 0, 0]),
                 ([0, -1, 0, 0], [0, 1, 0, 0]), ([0, 0, -1, 0], [0, 0, 1, 0]),
                 ([0, -0.6, 0.8, 0], [0, 0.6, -0.8, 0]), ([0.6, -0.8, 0, 0], [0.6, -0.8, 0, 0]),
                 ([0.5, 0.5, 0.5, -0.5], [-0.5, -0.5, -0.5, 0.5])]
        for q, expected in cases:
            np.testing.assert_array_equal(R.from_quat(q).as_quat(canonical=True), expected)
            np.testing.assert_array_equal(R.from_quat(q).as_quat(canonical=True, scalar_first=True),
                                          np.roll(expected, 1))
        self.assertEqual(R.from_quat([0, 0, 0, -1]).as_quat()[3], -1)

    def test_zero_norm_refused(self):
        with self.assertRaisesRegex(ValueError, "Found zero norm quaternions in `quat`."):
            R.from_quat([[0, 0, 0, 1], [0, 0, 0, 0]])

    def test_bad_shape(self):
        with self.assertRaisesRegex(ValueError, r"Expected `quat` to have shape \(\.\.\., 4\), got \(3,\)"):
            R.from_quat([1, 2, 3])

    def test_integer_non_contiguous_and_huge_input(self):
        q = np.arange(40, dtype=np.int32).reshape(5, 8)[:, ::2] + 1
        np.testing.assert_allclose(R.from_quat(q).as_quat(), q / np.linalg.norm(q, axis=1, keepdims=True),
                                   rtol=1e-15)
        big = R.from_quat([1e300, 0, 0, 1e300]).as_quat()
        np.testing.assert_allclose(big, [2 ** -0.5, 0, 0, 2 ** -0.5], rtol=1e-15)
        np.testing.assert_allclose(R.from_quat([1e-320, 0, 0, 0]).as_quat(), [1, 0, 0, 0])

    def test_nd_and_empty(self):
        q = random_quats(24).reshape(2, 3, 4, 4)
        r = R.from_quat(q)
        self.assertEqual(r.shape, (2, 3, 4))
        self.assertFalse(r.single)
        self.assertEqual(len(r), 2)
        np.testing.assert_allclose(r.as_quat(), q, rtol=0, atol=3e-16)
        e = R.from_quat(np.zeros((0, 4)))
        self.assertEqual(e.shape, (0,))
        self.assertEqual(len(e), 0)
        self.assertTrue(bool(e))
        for out, shape in [(e.as_matrix(), (0, 3, 3)), (e.as_rotvec(), (0, 3)), (e.as_mrp(), (0, 3)),
                           (e.as_euler("xyz"), (0, 3)), (e.magnitude(), (0,)), (e.inv().as_quat(), (0, 4)),
                           (e.apply(np.zeros((0, 3))), (0, 3)), ((e * e).as_quat(), (0, 4)),
                           ((e ** 0.5).as_quat(), (0, 4)), (R.from_matrix(np.zeros((0, 3, 3))).as_quat(), (0, 4))]:
            self.assertEqual(out.shape, shape)


@needs_scipy
class ConversionsAgainstScipyTest(unittest.TestCase):
    def setUp(self):
        self.q = random_quats(200, seed=1)
        self.r = R.from_quat(self.q)
        self.s = SciPyRotation.from_quat(self.q)

    def test_matrix(self):
        np.testing.assert_allclose(self.r.as_matrix(), self.s.as_matrix(), atol=1e-15)
        for q in self.q[:20]:
            np.testing.assert_allclose(R.from_quat(q).as_matrix(), matrix_longdouble(q).astype(float), atol=4e-16)

    def test_from_matrix_sign_and_value(self):
        m = self.s.as_matrix()
        # Half-turns exercise the diagonal branches of Markley's method.
        halfturns = np.array([np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1])])
        for mats in (m, halfturns, SciPyRotation.from_rotvec(np.pi * random_quats(20)[:, :3]).as_matrix()):
            ours = R.from_matrix(mats).as_quat()
            theirs = SciPyRotation.from_matrix(mats).as_quat()
            np.testing.assert_allclose(ours, theirs, atol=2e-15)

    def test_from_matrix_projects_to_closest_rotation(self):
        rng = np.random.default_rng(3)
        m = self.s.as_matrix()[:50] + 0.05 * rng.normal(size=(50, 3, 3))
        u, _, vt = np.linalg.svd(m)
        closest = u @ vt
        self.assertTrue(np.all(np.linalg.det(closest) > 0))
        np.testing.assert_allclose(R.from_matrix(m).as_matrix(), closest, atol=1e-14)
        doc = np.array([[0, -0.5, 0], [0.5, 0, 0], [0, 0, 0.5]])
        np.testing.assert_allclose(R.from_matrix(doc).as_matrix(), [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
        # assume_valid skips the projection
        np.testing.assert_allclose(R.from_matrix(self.s.as_matrix(), assume_valid=True).as_quat(),
                                   SciPyRotation.from_matrix(self.s.as_matrix()).as_quat(), atol=2e-15)

    def test_from_matrix_non_positive_determinant(self):
        m = np.stack([np.eye(3), np.diag([1.0, 1, -1])])
        with self.assertRaisesRegex(ValueError, r"Non-positive determinant \(left-handed or null coordinate "
                                                r"frame\) in rotation matrix 1"):
            R.from_matrix(m)
        with self.assertRaisesRegex(ValueError, "Non-positive determinant"):
            R.from_matrix(np.zeros((3, 3)))

    def test_from_matrix_batch_kernel_hard_cases(self):
        # The batched kernel (4 matrices per register, a tail of n % 4) against
        # scipy 1.10's from_matrix, value and sign: exact pivot ties (signed
        # permutations, 2 pi / 3 about (+-1, +-1, +-1): all four decisions tie,
        # scipy makes x positive whatever the sign of w; half turns about
        # diagonals), angles near 0 and near pi, random rotations, every tail
        # length and batches across the size where the GIL is released.
        perms = []
        for p in ([1, 2, 0], [2, 0, 1]):
            for signs in range(8):
                m = np.zeros((3, 3))
                m[np.arange(3), p] = [-1.0 if signs >> i & 1 else 1.0 for i in range(3)]
                if np.linalg.det(m) > 0:
                    perms.append(m)
        axes = np.array([[1, 1, 0], [1, 0, -1], [0, -1, 1], [1, 1, 1], [-1, 1, 1]], float)
        axes /= np.linalg.norm(axes, axis=1, keepdims=True)
        angles = np.array([0, 1e-300, 1e-12, 1e-6, 0.5, np.pi - 1e-6, np.pi - 1e-12, np.pi])
        rotvecs = (axes[:, None, :] * angles[None, :, None]).reshape(-1, 3)
        mats = np.concatenate([np.array(perms), SciPyRotation.from_rotvec(rotvecs).as_matrix(),
                               SciPyRotation.from_quat(random_quats(5000, seed=4)).as_matrix()])
        for n in list(range(1, 10)) + [2047, 2049, len(mats)]:
            np.testing.assert_allclose(R.from_matrix(mats[:n]).as_quat(), SciPyRotation.from_matrix(mats[:n]).as_quat(),
                                       rtol=0, atol=2e-15, err_msg=f"n = {n}")
        # The expected signs written out (scipy 1.10's output for these two):
        np.testing.assert_array_equal(R.from_matrix([[0, 0, 1], [1, 0, 0], [0, 1, 0]]).as_quat(), [0.5, 0.5, 0.5, 0.5])
        np.testing.assert_array_equal(R.from_matrix([[0, -1, 0], [0, 0, 1], [-1, 0, 0]]).as_quat(),
                                      [0.5, -0.5, -0.5, -0.5])

    def test_from_matrix_flagged_members_of_a_large_batch(self):
        # Non-orthogonal members anywhere in a batch the kernel runs in one
        # pass (GIL released) are projected; the others are untouched; the
        # first non-positive determinant is the one reported.
        rng = np.random.default_rng(8)
        m = SciPyRotation.from_quat(random_quats(5001, seed=5)).as_matrix()
        noisy = [3, 2048, 4999, 5000]
        m[noisy] += 0.05 * rng.normal(size=(len(noisy), 3, 3))
        u, _, vt = np.linalg.svd(m[noisy])
        got = R.from_matrix(m).as_matrix()
        np.testing.assert_allclose(got[noisy], u @ vt, atol=1e-14)
        clean = np.setdiff1d(np.arange(len(m)), noisy)
        np.testing.assert_allclose(R.from_matrix(m).as_quat()[clean], SciPyRotation.from_matrix(m[clean]).as_quat(),
                                   atol=2e-15)
        # A Gramian off by 2e-12 (off-diagonal) is beyond atol=1e-12: projected; 5e-13 is within: kept as given.
        for eps, projected in [(2e-12, True), (5e-13, False)]:
            b = m[:8].copy()
            b[5, 1] += eps * b[5, 0]  # G_01 = eps
            ours = R.from_matrix(b).as_quat()[5]
            kept = SciPyRotation.from_matrix(b[5]).as_quat()
            if projected:
                u, _, vt = np.linalg.svd(b[5])
                kept = SciPyRotation.from_matrix(u @ vt).as_quat()
            np.testing.assert_allclose(ours, kept, atol=2e-15)
        bad = m.copy()
        bad[4000] = np.diag([1.0, 1, -1])
        bad[4500] = 0
        with self.assertRaisesRegex(ValueError, r"in rotation matrix 4000"):
            R.from_matrix(bad)
        # assume_valid: no tests, scipy's q / |q| of the branch even for a reflection.
        np.testing.assert_allclose(R.from_matrix(bad[:4001], assume_valid=True).as_quat(),
                                   SciPyRotation.from_matrix(bad[:4001]).as_quat(), atol=2e-15)

    def test_from_matrix_non_finite_and_huge(self):
        # NaN/Inf entries give NaN quaternions (as scipy 1.10), never a number;
        # entries beyond the square-safe range are no rotation: projected
        # (scale free) unless assume_valid, which converts R * 2^-e (finite).
        for v in (np.nan, np.inf, -np.inf):
            m = np.repeat(np.eye(3)[None], 9, axis=0)
            m[6, 0, 1] = v
            q = R.from_matrix(m).as_quat()
            self.assertTrue(np.all(np.isnan(q[6])))
            np.testing.assert_array_equal(q[[0, 5, 7, 8]], np.tile([0.0, 0, 0, 1], (4, 1)))
        r = SciPyRotation.from_quat(random_quats(6, seed=6)).as_matrix()
        for scale in (1e200, 1e300, np.finfo(float).max / 2):
            np.testing.assert_allclose(R.from_matrix(r * scale).as_matrix(), r, atol=1e-15)
            q = R.from_matrix(r * scale, assume_valid=True).as_quat()
            self.assertTrue(np.all(np.isfinite(q)))
            np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1, atol=1e-15)

    def test_rotvec_and_mrp(self):
        np.testing.assert_allclose(self.r.as_rotvec(), self.s.as_rotvec(), atol=1e-14)
        np.testing.assert_allclose(self.r.as_rotvec(degrees=True), self.s.as_rotvec(degrees=True), atol=1e-12)
        np.testing.assert_allclose(self.r.as_mrp(), self.s.as_mrp(), atol=1e-15)
        v = 4 * np.random.default_rng(2).normal(size=(100, 3))  # angles beyond pi too
        np.testing.assert_allclose(R.from_rotvec(v).as_quat(), SciPyRotation.from_rotvec(v).as_quat(), atol=1e-15)
        np.testing.assert_allclose(R.from_rotvec(v, degrees=True).as_quat(),
                                   SciPyRotation.from_rotvec(v, degrees=True).as_quat(), atol=1e-15)
        np.testing.assert_allclose(R.from_mrp(v).as_quat(), SciPyRotation.from_mrp(v).as_quat(), atol=1e-15)

    def test_near_zero_and_pi(self):
        for angle in [0.0, 1e-300, 1e-12, 1e-8, 1e-4, np.pi - 1e-8, np.pi - 1e-12, np.pi]:
            axis = np.array([2.0, -3.0, 6.0]) / 7
            r = R.from_rotvec(angle * axis)
            self.assertAlmostEqual(r.magnitude(), angle, delta=4e-16 * max(angle, 1e-300))
            np.testing.assert_allclose(r.as_rotvec(), angle * axis, atol=1e-15 * max(angle, 1e-300))
            np.testing.assert_allclose(np.linalg.norm(r.as_mrp()), np.tan(angle / 4), rtol=1e-14, atol=1e-300)
        # At pi the MRP keeps the stored sign (scipy: v / (1 + 0))
        np.testing.assert_array_equal(R.from_quat([0, -1, 0, 0]).as_mrp(), [0, -1, 0])

    def test_from_euler_matches_scipy_quaternions(self):
        rng = np.random.default_rng(4)
        angles = rng.uniform(-4, 4, size=(30, 3))
        for seq in ALL_SEQS:
            np.testing.assert_allclose(R.from_euler(seq, angles).as_quat(),
                                       SciPyRotation.from_euler(seq, angles).as_quat(), atol=1e-15)
        for seq in ["x", "Z", "xy", "ZX", "yz"]:
            a = angles[:, :len(seq)]
            np.testing.assert_allclose(R.from_euler(seq, a, degrees=True).as_quat(),
                                       SciPyRotation.from_euler(seq, a, degrees=True).as_quat(), atol=1e-15)

    def test_as_euler_matches_scipy_away_from_lock(self):
        for seq in ALL_SEQS:
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                ours = self.r.as_euler(seq)
            np.testing.assert_allclose(ours, self.s.as_euler(seq), atol=1e-11)
            np.testing.assert_allclose(self.r.as_euler(seq, degrees=True), self.s.as_euler(seq, degrees=True),
                                       atol=1e-9)

    def test_composition_and_apply(self):
        q2 = random_quats(200, seed=9)
        np.testing.assert_allclose((self.r * R.from_quat(q2)).as_quat(),
                                   (self.s * SciPyRotation.from_quat(q2)).as_quat(), atol=1e-15)
        v = np.random.default_rng(5).normal(size=(200, 3))
        np.testing.assert_allclose(self.r.apply(v), self.s.apply(v), atol=1e-14)
        np.testing.assert_allclose(self.r.apply(v, inverse=True), self.s.apply(v, inverse=True), atol=1e-14)
        np.testing.assert_allclose(self.r[3].apply(v), self.s[3].apply(v), atol=1e-14)
        np.testing.assert_allclose(self.r.apply(v[0]), self.s.apply(v[0]), atol=1e-14)

    def test_random_streams(self):
        # Legacy positional / random_state: scipy 1.10's exact stream.
        np.testing.assert_allclose(R.random(5, 1234).as_quat(), SciPyRotation.random(5, 1234).as_quat(), rtol=1e-15)
        np.testing.assert_allclose(R.random(random_state=7).as_quat(), SciPyRotation.random(random_state=7).as_quat(),
                                   rtol=1e-15)
        # rng=: numpy.random.default_rng's normal draws, normalized (scipy's sampler)
        g = np.random.default_rng(42).normal(size=(3, 2, 4))
        np.testing.assert_allclose(R.random(shape=(3, 2), rng=42).as_quat(),
                                   g / np.linalg.norm(g, axis=-1, keepdims=True), rtol=1e-15)


class EulerTest(unittest.TestCase):
    def test_from_euler_closed_form(self):
        angles = np.array([0.3, -1.2, 2.5])
        for seq in ALL_SEQS:
            np.testing.assert_allclose(R.from_euler(seq, angles).as_matrix(), euler_matrix(seq, angles), atol=1e-15)

    def test_shapes(self):
        self.assertTrue(R.from_euler("x", 90, degrees=True).single)
        self.assertEqual(R.from_euler("x", [90, 45]).shape, (2,))
        self.assertEqual(R.from_euler("x", [[90]]).shape, (1,))
        self.assertTrue(R.from_euler("zyx", [90, 45, 30]).single)
        self.assertEqual(R.from_euler("zyx", [[90, 45, 30]]).shape, (1,))
        self.assertEqual(R.from_euler("zy", np.zeros((2, 3, 2))).shape, (2, 3))
        with self.assertRaises(ValueError):
            R.from_euler("zyx", [1, 2])
        with self.assertRaisesRegex(ValueError, "Expected consecutive axes to be different"):
            R.from_euler("zzx", [1, 2, 3])
        with self.assertRaisesRegex(ValueError, "Expected axes from `seq`"):
            R.from_euler("xYz", [1, 2, 3])
        with self.assertRaisesRegex(ValueError, "Expected 3 axes"):
            R.identity().as_euler("xy")
        # N-D angles (scipy's array-API path): the last dimension is the axes, even for one axis
        self.assertEqual(R.from_euler("x", np.zeros((2, 3, 1))).shape, (2, 3))
        for seq, shape in (("xyz", (2, 2, 2)), ("x", (2, 2, 2))):
            with self.assertRaisesRegex(ValueError, "Expected last dimension of `angles` to match number of sequence"):
                R.from_euler(seq, np.zeros(shape))
        with self.assertRaisesRegex(ValueError, r"Expected `angles` parameter to have shape \(N, 1\)"):
            R.from_euler("x", np.zeros((2, 3)))
        with self.assertRaisesRegex(ValueError, "Expected `angles` to match number of axes"):
            R.from_davenport(np.eye(3), "e", np.zeros((4, 2)))

    def test_round_trip_and_ranges(self):
        r = R.from_quat(random_quats(300, seed=6))
        for seq in ALL_SEQS:
            a = r.as_euler(seq)
            self.assertTrue(np.all(np.abs(a[:, [0, 2]]) <= np.pi))
            if seq[0].lower() == seq[2].lower():
                self.assertTrue(np.all((a[:, 1] >= 0) & (a[:, 1] <= np.pi)))
            else:
                self.assertTrue(np.all(np.abs(a[:, 1]) <= np.pi / 2))
            self.assertTrue(np.all(R.from_euler(seq, a).approx_equal(r, atol=1e-13)))

    def test_gimbal_lock_every_sequence(self):
        # second angle at its singular values (0, pi for proper, +-pi/2 for
        # Tait-Bryan), exactly and 1e-9 rad off (inside scipy's 1e-7 band)
        for seq in ALL_SEQS:
            proper = seq[0].lower() == seq[2].lower()
            for lock in ([0.0, np.pi] if proper else [np.pi / 2, -np.pi / 2]):
                for offset in (0.0, 1e-9 if lock <= 0 or proper and lock == 0 else -1e-9):
                    r = R.from_euler(seq, [0.4, lock + offset, -0.7])
                    with self.assertWarnsRegex(UserWarning, "Gimbal lock detected"):
                        a = r.as_euler(seq)
                    self.assertEqual(a[2], 0.0, seq)
                    # reproduces the rotation to the band's width (2 * offset)
                    self.assertLess(R.from_euler(seq, a).inv().__mul__(r).magnitude(), 2 * abs(offset) + 2e-15, seq)
                    with warnings.catch_warnings():
                        warnings.simplefilter("error")
                        r.as_euler(seq, suppress_warnings=True)

    def test_gimbal_lock_two_axis_rotation(self):
        # a pure rotation about one axis in a proper sequence: second angle 0
        r = R.from_euler("z", 0.8)
        with self.assertWarns(UserWarning):
            a = r.as_euler("ZXZ")
        np.testing.assert_allclose(a, [0.8, 0, 0], atol=1e-15)


class DavenportTest(unittest.TestCase):
    def test_canonical_axes_are_euler(self):
        ez, ey, ex = [0, 0, 1], [0, 1, 0], [1, 0, 0]
        angles = np.random.default_rng(7).uniform(-3, 3, size=(20, 3))
        for axes, seq in [([ez, ey, ex], "zyx"), ([ex, ey, ex], "xyx"), ([ey, ez, ex], "yzx")]:
            for order, s in [("extrinsic", seq), ("i", seq.upper())]:
                np.testing.assert_allclose(R.from_davenport(axes, order, angles).as_quat(),
                                           R.from_euler(s, angles).as_quat(), atol=1e-15)
                r = R.from_euler(s, angles)
                np.testing.assert_allclose(r.as_davenport(axes, order), r.as_euler(s), atol=1e-12)

    def test_arbitrary_axes_round_trip(self):
        axes = np.array([[2.0, 0, 0], [0, 1, 0], [1, 0, 1]])
        doc = R.from_davenport(axes, "extrinsic", [90, 45, 30], degrees=True).as_quat()
        np.testing.assert_allclose(doc, [0.701057, 0.430459, -0.092296, 0.560986], atol=1e-6)
        unit = axes / np.linalg.norm(axes, axis=1, keepdims=True)
        angles = np.array([0.3, 0.9, -1.1])
        expected = np.eye(3)
        for n, t in zip(unit, angles):  # extrinsic: R = R3 R2 R1
            k = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
            expected = (np.eye(3) + np.sin(t) * k + (1 - np.cos(t)) * k @ k) @ expected
        np.testing.assert_allclose(R.from_davenport(axes, "e", angles).as_matrix(), expected, atol=1e-15)
        r = R.from_quat(random_quats(100, seed=8))
        lam = np.pi / 4  # angle between the first and third axes
        for order in ("e", "i"):
            a = r.as_davenport(axes, order)
            # extrinsic: [-lambda, pi - lambda]; intrinsic (axes reversed, the
            # alternative set as scipy): its mirror [lambda - pi, lambda]
            low, high = (-lam, np.pi - lam) if order == "e" else (lam - np.pi, lam)
            self.assertTrue(np.all((a[:, 1] >= low - 1e-12) & (a[:, 1] <= high + 1e-12)))
            self.assertTrue(np.all(R.from_davenport(axes, order, a).approx_equal(r, atol=1e-12)))

    def test_errors(self):
        with self.assertRaisesRegex(ValueError, "Consecutive axes must be orthogonal."):
            R.from_davenport([[1, 0, 0], [1, 1, 0]], "e", [1, 2])
        with self.assertRaisesRegex(ValueError, "order should be"):
            R.from_davenport([1, 0, 0], "x", 1.0)
        with self.assertRaisesRegex(ValueError, "Expected up to 3 axes"):
            R.from_davenport(np.eye(4)[:, :3], "e", [1, 2, 3, 4])
        with self.assertRaisesRegex(ValueError, "Expected 3 axes"):
            R.identity().as_davenport([[1, 0, 0], [0, 1, 0]], "e")


class OperationsTest(unittest.TestCase):
    def test_composition_broadcasting_and_sign(self):
        p = R.from_quat(np.tile([0, 0, 1, 1], (5, 1, 1)))
        q = R.from_quat(np.tile([1, 0, 0, 1], (1, 6, 1)))
        self.assertEqual((p * q).shape, (5, 6))
        a, b = random_quats(12, 1).reshape(3, 4, 4), random_quats(4, 2)
        np.testing.assert_allclose((R.from_quat(a) * R.from_quat(b)).as_quat(), hamilton_xyzw(a, b), atol=1e-15)
        self.assertTrue((R.from_quat(a[0, 0]) * R.from_quat(b[0])).single)
        # antipodal inputs: the product's sign follows the inputs (double cover)
        np.testing.assert_allclose((R.from_quat(-a) * R.from_quat(b)).as_quat(), -hamilton_xyzw(a, b), atol=1e-15)
        with self.assertRaisesRegex(ValueError, "Cannot broadcast"):
            R.from_quat(random_quats(3)) * R.from_quat(random_quats(2))
        self.assertIs(R.identity().__mul__(3), NotImplemented)

    def test_apply_broadcasting(self):
        r = R.from_rotvec(np.tile([0, 0, np.pi / 4], (5, 1, 4, 1)))
        v = np.ones((3, 4, 3))
        out = r.apply(v)
        self.assertEqual(out.shape, (5, 3, 4, 3))
        np.testing.assert_allclose(out[2, 1, 3], axis_matrix("z", np.pi / 4) @ v[1, 3], atol=1e-15)
        np.testing.assert_allclose(r.apply(out, inverse=True)[:, 0], np.broadcast_to(v, (5, 3, 4, 3))[:, 0], atol=1e-14)
        self.assertEqual(R.identity().apply([1, 2, 3]).shape, (3,))
        self.assertEqual(R.identity(1).apply([1, 2, 3]).shape, (1, 3))
        with self.assertRaisesRegex(ValueError, "Expected input of shape"):
            R.identity().apply([1, 2])
        with self.assertRaisesRegex(ValueError, "rotations"):
            R.identity(3).apply(np.ones((2, 3)))
        # integer and strided vectors
        v_int = np.arange(18).reshape(3, 6)[:, ::2]
        np.testing.assert_allclose(R.from_euler("z", 90, degrees=True).apply(v_int),
                                   v_int @ axis_matrix("z", np.pi / 2).T, atol=1e-13)

    def test_pow(self):
        p = R.from_rotvec([1.0, 0, 0])
        np.testing.assert_allclose((p ** 2).as_rotvec(), [2, 0, 0], atol=1e-15)
        np.testing.assert_allclose((p ** 0.5).as_rotvec(), [0.5, 0, 0], atol=1e-15)
        np.testing.assert_allclose((p ** -1.5).as_rotvec(), [-1.5, 0, 0], atol=1e-15)
        p120 = R.from_rotvec([0, 0, 120], degrees=True)
        np.testing.assert_allclose(((p120 ** 2) ** 0.5).as_rotvec(degrees=True), [0, 0, -60], atol=1e-12)
        r = R.from_quat(random_quats(10, 3).reshape(2, 5, 4))
        np.testing.assert_array_equal((r ** 0).as_quat(), np.broadcast_to([0, 0, 0, 1.0], (2, 5, 4)))
        np.testing.assert_array_equal((r ** -1).as_quat(), r.inv().as_quat())
        np.testing.assert_array_equal((r ** 1).as_quat(), r.as_quat())
        self.assertTrue(((r ** 3).approx_equal(r * r * r, atol=1e-13)).all())
        self.assertTrue((p ** np.array([2.0])).approx_equal(p * p))
        with self.assertRaisesRegex(ValueError, "Array exponent must be a scalar"):
            p ** np.array([1.0, 2.0])
        with self.assertRaisesRegex(NotImplementedError, "modulus not supported"):
            pow(p, 2, 3)

    def test_inv_magnitude_approx_equal(self):
        r = R.from_quat(random_quats(6, 4))
        q = r.as_quat()
        np.testing.assert_array_equal(r.inv().as_quat(), q * [-1, -1, -1, 1])
        mags = R.from_quat(np.eye(4)).magnitude()
        np.testing.assert_allclose(mags, [np.pi, np.pi, np.pi, 0])
        self.assertIsInstance(R.from_quat(np.eye(4))[0].magnitude(), np.floating)
        p = R.from_quat([0, 0, 0, 1])
        np.testing.assert_array_equal(p.approx_equal(R.from_quat(np.eye(4))), [False, False, False, True])
        self.assertFalse(p.approx_equal(R.from_quat(np.eye(4))[0]))
        self.assertTrue(R.from_quat([0, 0, 0, -1]).approx_equal(p))  # antipodal: same rotation
        small = R.from_rotvec([0, 0, 1e-3])
        self.assertTrue(small.approx_equal(p, atol=0.1, degrees=True))
        self.assertFalse(small.approx_equal(p, atol=0.01, degrees=True))
        with self.assertWarnsRegex(UserWarning, "atol must be set to use the degrees flag"):
            small.approx_equal(p, degrees=True)


class NdShapesTest(unittest.TestCase):
    def test_every_representation_keeps_the_shape(self):
        q = random_quats(24, 12).reshape(2, 3, 4, 4)
        r = R.from_quat(q)
        for out, item in [(r.as_matrix(), (3, 3)), (r.as_rotvec(), (3,)), (r.as_mrp(), (3,)),
                          (r.as_euler("zyx"), (3,)), (r.as_quat(canonical=True), (4,))]:
            self.assertEqual(out.shape, (2, 3, 4) + item)
        flat = R.from_quat(q.reshape(-1, 4))
        np.testing.assert_array_equal(r.as_euler("XYZ").reshape(-1, 3), flat.as_euler("XYZ"))
        np.testing.assert_array_equal(r.magnitude().reshape(-1), flat.magnitude())
        self.assertTrue(R.from_matrix(r.as_matrix()).approx_equal(r, atol=1e-14).all())
        self.assertTrue(R.from_rotvec(r.as_rotvec()).approx_equal(r, atol=1e-14).all())
        self.assertTrue(R.from_mrp(r.as_mrp()).approx_equal(r, atol=1e-14).all())
        self.assertEqual(R.from_euler("zyx", r.as_euler("zyx")).shape, (2, 3, 4))
        self.assertEqual((r * r[0]).shape, (2, 3, 4))
        self.assertEqual((r ** 0.5).shape, (2, 3, 4))
        self.assertEqual(r.approx_equal(r[:, :1]).shape, (2, 3, 4))
        axes = np.broadcast_to(np.array([[0.0, 0, 1], [0, 1, 0], [1, 0, 0]]), (4, 3, 3))
        np.testing.assert_allclose(r.as_davenport(axes, "e"), r.as_euler("zyx"), atol=1e-12)

    def test_nan_propagates_as_scipy(self):
        # scipy refuses only the zero quaternion; NaN input gives NaN rotations
        self.assertTrue(np.isnan(R.from_quat([np.nan, 0, 0, 1]).as_quat()).all())
        # Inf / Inf: NaN where the infinite component was (numpy's division)
        with np.errstate(invalid="ignore"):
            expected = np.array([np.inf, 0, 0, 1]) / np.linalg.norm([np.inf, 0, 0, 1])
        np.testing.assert_array_equal(R.from_quat([np.inf, 0, 0, 1]).as_quat(), expected)


class ContainerTest(unittest.TestCase):
    def setUp(self):
        self.q = random_quats(5, 11)
        self.r = R.from_quat(self.q, )
        self.q = self.r.as_quat()

    def test_indexing(self):
        np.testing.assert_array_equal(self.r[1].as_quat(), self.q[1])
        self.assertTrue(self.r[1].single)
        self.assertEqual(self.r[1:3].shape, (2,))
        mask = np.array([True, False, True, False, True])
        np.testing.assert_array_equal(self.r[mask].as_quat(), self.q[mask])
        np.testing.assert_array_equal(self.r[np.array([4, 0, 4])].as_quat(), self.q[[4, 0, 4]])
        np.testing.assert_array_equal(self.r[[1, 2]].as_quat(), self.q[[1, 2]])
        np.testing.assert_array_equal(self.r[-1].as_quat(), self.q[-1])
        with self.assertRaises(IndexError):
            self.r[5]
        with self.assertRaisesRegex(IndexError, "cannot do a non-empty take from an empty axes."):
            R.identity(0)[np.array([0])]
        nd = R.from_quat(random_quats(6).reshape(2, 3, 4))
        self.assertEqual(nd[1].shape, (3,))
        self.assertTrue(nd[1, 2].single)
        with self.assertRaisesRegex(TypeError, "Single rotation is not subscriptable."):
            self.r[0][0]

    def test_indexing_ellipsis_none_and_too_many_indices(self):
        # scipy's __getitem__ takes an Ellipsis (its documented index types:
        # int, slice, Ellipsis, None); on the rotation shape numpy's rules
        # apply, checked here against the same index of the quaternion array.
        q = random_quats(24, 3).reshape(2, 3, 4, 4)
        nd = R.from_quat(q)
        q = nd.as_quat()
        for index in [Ellipsis, (Ellipsis, 0), (0, Ellipsis), (Ellipsis, 1, 2), (None, Ellipsis, None),
                      (slice(None), 0), (0, 1, 2), (None, 1), (np.array([1, 0]), Ellipsis, 3)]:
            # numpy on each component's array of the rotation shape
            expected = np.stack([q[..., k][index] for k in range(4)], axis=-1)
            got = nd[index]
            np.testing.assert_array_equal(got.as_quat(), expected)
            self.assertEqual(got.single, expected.ndim == 1)
        np.testing.assert_array_equal(self.r[...].as_quat(), self.q)
        for index in [(0, 1, 2, 3), (0, 0, 0, slice(None))]:
            with self.assertRaisesRegex(IndexError, "too many indices"):
                nd[index]
        with self.assertRaisesRegex(IndexError, "too many indices"):
            self.r[1, :]  # a (4,) slice of the quaternion itself is not a rotation index
        r = R.identity(3)
        r[...] = R.from_euler("z", [0.1, 0.2, 0.3])
        np.testing.assert_allclose(r.magnitude(), [0.1, 0.2, 0.3], rtol=1e-15)
        grid = R.identity(shape=(2, 3))
        grid[..., 1] = R.from_euler("z", 0.5)
        np.testing.assert_allclose(grid.magnitude(), [[0, 0.5, 0], [0, 0.5, 0]], rtol=1e-15)

    def test_setitem(self):
        r = R.from_quat(self.q)
        r[1] = R.identity()
        np.testing.assert_array_equal(r.as_quat()[1], [0, 0, 0, 1])
        r[2:4] = R.from_quat(self.q[:2])
        np.testing.assert_array_equal(r.as_quat()[2:4], self.q[:2])
        r[np.array([True, False, False, False, True])] = R.identity()
        np.testing.assert_array_equal(r.as_quat()[4], [0, 0, 0, 1])
        with self.assertRaisesRegex(TypeError, "value must be a Rotation object"):
            r[0] = [0, 0, 0, 1]
        with self.assertRaisesRegex(TypeError, "Single rotation is not subscriptable."):
            R.identity()[0] = R.identity()

    def test_len_iter_single(self):
        with self.assertRaisesRegex(TypeError, r"Single rotation has no len\(\)."):
            len(R.identity())
        with self.assertRaisesRegex(TypeError, "Single rotation is not iterable."):
            iter(R.identity()).__next__()
        self.assertTrue(bool(R.identity()))
        parts = list(self.r)
        self.assertEqual(len(parts), 5)
        self.assertTrue(all(p.single for p in parts))
        np.testing.assert_array_equal(R.concatenate(parts).as_quat(), self.q)
        self.assertTrue(R.identity().single and R.identity().shape == ())

    def test_identity_random_concatenate(self):
        self.assertTrue(R.identity().single)
        self.assertEqual(R.identity(3).shape, (3,))
        self.assertEqual(R.identity(shape=(2, 3)).shape, (2, 3))
        self.assertEqual(R.identity(shape=4).shape, (4,))
        self.assertEqual(R.random(shape=(2, 3)).shape, (2, 3))
        self.assertTrue(R.random().single)
        self.assertEqual(R.random(4, rng=0).shape, (4,))
        np.testing.assert_allclose(np.linalg.norm(R.random(100, rng=1).as_quat(), axis=1), 1, rtol=1e-15)
        for f in (R.identity, R.random):
            with self.assertRaisesRegex(ValueError, "Only one of `num` or `shape` can be specified."):
                f(2, shape=(2,))
        with self.assertRaises(TypeError):
            R.random(2, 1, rng=1)
        c = R.concatenate([R.identity(), R.from_quat(self.q[:2])])
        self.assertEqual(c.shape, (3,))
        self.assertTrue(R.concatenate(R.identity()).single)
        with self.assertRaisesRegex(TypeError, "input must contain Rotation objects only"):
            R.concatenate([R.identity(), 1])

    def test_pickle_repr(self):
        for r in (self.r, self.r[0], R.from_quat(random_quats(6).reshape(2, 3, 4))):
            back = pickle.loads(pickle.dumps(r))
            np.testing.assert_array_equal(back.as_quat(), r.as_quat())
            self.assertEqual(back.single, r.single)
        self.assertTrue(repr(R.identity()).startswith("Rotation.from_matrix(array([[1., 0., 0.],"))
        self.assertEqual(repr(R.identity()).splitlines()[1], " " * 21 + "       [0., 1., 0.],")


if __name__ == "__main__":
    unittest.main()
