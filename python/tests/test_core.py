"""rotkit's core in Python against scipy's Rotation and closed forms:
conversions, Euler angles (24 sequences), exp/log, composition,
interpolation, distances, projection, random rotations, the spline and the
errors for bad input."""

import itertools
import math
import unittest

import numpy as np

from support import (Rotation, Slerp, angle_between, needs_scipy, rotkit, same_rotation_quat, wxyz_from_xyzw,
                     xyzw_from_wxyz)

RNG = np.random.default_rng(7)


def hard_rotvecs():
    """Angles 0, tiny, near pi and pi about random and coordinate axes, plus random ones."""
    axes = RNG.normal(size=(12, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    axes = np.vstack([np.eye(3), axes])
    angles = [0.0, 1e-12, 1e-7, 0.3, 2.0, math.pi - 1e-7, math.pi - 1e-12, math.pi]
    vecs = [a * ax for a in angles for ax in axes]
    vecs += list(RNG.uniform(-1.8, 1.8, size=(50, 3)))
    return np.array(vecs)


class Conversions(unittest.TestCase):
    @needs_scipy
    def test_against_scipy(self):
        w = hard_rotvecs()
        ref = Rotation.from_rotvec(w)
        q = rotkit.quat_from_rotvec(w)
        self.assertLess(same_rotation_quat(q, wxyz_from_xyzw(ref.as_quat())), 1e-14)
        self.assertLess(np.abs(rotkit.matrix_from_rotvec(w) - ref.as_matrix()).max(), 1e-14)
        self.assertLess(np.abs(rotkit.matrix_from_quat(q) - ref.as_matrix()).max(), 1e-14)
        self.assertLess(same_rotation_quat(rotkit.quat_from_matrix(ref.as_matrix()), q), 1e-14)
        # MRPs: scipy's as_mrp picks the shadow set with |p| <= 1 as rotkit does.
        inside = np.linalg.norm(w, axis=1) < math.pi - 1e-6
        self.assertLess(np.abs(rotkit.mrp_from_quat(q)[inside] - ref.as_mrp()[inside]).max(), 1e-13)
        self.assertLess(same_rotation_quat(rotkit.quat_from_mrp(ref.as_mrp()), q), 1e-14)

    def test_round_trips_near_zero_and_pi(self):
        w = hard_rotvecs()
        q = rotkit.quat_from_rotvec(w)
        back = rotkit.rotvec_from_quat(q)
        # Rotation vectors are unique except at exactly pi (w and -w).
        theta = np.linalg.norm(w, axis=1)
        unique = theta < math.pi - 1e-9
        self.assertLess(np.abs(back[unique] - w[unique]).max(), 1e-13)
        self.assertLess(angle_between(rotkit.matrix_from_rotvec(back), rotkit.matrix_from_rotvec(w)), 1e-13)
        r = rotkit.matrix_from_quat(q)
        self.assertLess(angle_between(rotkit.matrix_from_rotvec(rotkit.rotvec_from_matrix(r)), r), 1e-13)
        self.assertLess(np.abs(rotkit.exp(rotkit.log(r)) - r).max(), 1e-13)
        self.assertLess(same_rotation_quat(rotkit.exp_quat(rotkit.log_quat(q)), q), 1e-14)
        self.assertTrue(np.all(np.linalg.norm(back, axis=1) <= math.pi + 1e-15))

    def test_outputs_are_canonical_and_antipodes_agree(self):
        q = rotkit.random_rotations(200, seed=3)
        self.assertTrue(np.all(q[:, 0] >= 0))
        np.testing.assert_array_equal(rotkit.canonical(-q), q)
        self.assertLess(np.abs(rotkit.matrix_from_quat(-q) - rotkit.matrix_from_quat(q)).max(), 1e-15)
        # w == 0: the first non-zero of x, y, z is positive.
        self.assertEqual(list(rotkit.canonical([0.0, 0.0, -1.0, 0.0])), [0.0, 0.0, 1.0, 0.0])
        # Unnormalized input is normalized, not rejected.
        self.assertLess(np.abs(rotkit.canonical([2.0, 0.0, 0.0, 0.0]) - [1, 0, 0, 0]).max(), 1e-16)

    @needs_scipy
    def test_xyzw_order_is_scipys(self):
        q_xyzw = Rotation.random(20, random_state=1).as_quat()
        r = rotkit.matrix_from_quat(q_xyzw, order="xyzw")
        self.assertLess(np.abs(r - Rotation.from_quat(q_xyzw).as_matrix()).max(), 1e-15)
        self.assertLess(same_rotation_quat(rotkit.quat_from_matrix(r, order="xyzw"), q_xyzw), 1e-15)
        self.assertLess(np.abs(wxyz_from_xyzw(rotkit.canonical(q_xyzw, order="xyzw"))
                               - rotkit.canonical(wxyz_from_xyzw(q_xyzw))).max(), 1e-16)

    def test_degrees(self):
        w = np.array([0.1, -0.2, 0.3])
        self.assertLess(np.abs(rotkit.quat_from_rotvec(np.degrees(w), degrees=True) - rotkit.quat_from_rotvec(w)).max(),
                        1e-15)
        self.assertLess(np.abs(rotkit.rotvec_from_quat(rotkit.quat_from_rotvec(w), degrees=True) - np.degrees(w)).max(),
                        1e-12)


ALL_SEQUENCES = ["".join(p) for p in itertools.product("XYZ", repeat=3) if p[0] != p[1] and p[1] != p[2]]
ALL_SEQUENCES += [s.lower() for s in ALL_SEQUENCES]


def wrapped(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


class EulerAngles(unittest.TestCase):
    def test_there_are_24_sequences(self):
        self.assertEqual(len(ALL_SEQUENCES), 24)

    @needs_scipy
    def test_every_sequence_against_scipy(self):
        ref = Rotation.random(300, random_state=11)
        q = wxyz_from_xyzw(ref.as_quat())
        for seq in ALL_SEQUENCES:
            with self.subTest(seq=seq):
                angles = rotkit.euler_from_quat(q, seq)
                expected = ref.as_euler(seq)
                self.assertLess(np.abs(wrapped(angles - expected)).max(), 1e-12)
                self.assertLess(same_rotation_quat(rotkit.quat_from_euler(expected, seq),
                                                   wxyz_from_xyzw(Rotation.from_euler(seq, expected).as_quat())), 1e-14)
                self.assertLess(np.abs(rotkit.matrix_from_euler(expected, seq) -
                                       Rotation.from_euler(seq, expected).as_matrix()).max(), 1e-14)
                deg = rotkit.euler_from_matrix(ref.as_matrix(), seq, degrees=True)
                self.assertLess(np.abs(wrapped(np.radians(deg) - expected)).max(), 1e-12)

    def test_gimbal_lock_is_reported_and_reproduces_the_rotation(self):
        for seq in ALL_SEQUENCES:
            proper = seq[0].lower() == seq[2].lower()
            for middle in ([0.0, math.pi] if proper else [math.pi / 2, -math.pi / 2]):
                angles = np.array([0.7, middle, -0.4])
                q = rotkit.quat_from_euler(angles, seq)
                got, locked = rotkit.euler_from_quat(q, seq, return_gimbal_lock=True)
                with self.subTest(seq=seq, middle=middle):
                    self.assertTrue(locked)
                    self.assertEqual(got[2], 0.0)
                    self.assertLess(same_rotation_quat(rotkit.quat_from_euler(got, seq), q), 1e-14)
        # Away from the lock the flag is clear, for a batch too.
        q = rotkit.quat_from_euler(np.array([[0.1, 0.2, 0.3], [0.3, 0.2, 0.1]]), "ZYX")
        _, locked = rotkit.euler_from_quat(q, "ZYX", return_gimbal_lock=True)
        self.assertEqual(list(locked), [False, False])


class Composition(unittest.TestCase):
    @needs_scipy
    def test_compose_inverse_between_rotate_against_scipy(self):
        a, b = Rotation.random(50, random_state=2), Rotation.random(50, random_state=3)
        qa, qb = wxyz_from_xyzw(a.as_quat()), wxyz_from_xyzw(b.as_quat())
        self.assertLess(same_rotation_quat(rotkit.compose(qa, qb), wxyz_from_xyzw((a * b).as_quat())), 1e-15)
        self.assertLess(same_rotation_quat(rotkit.inverse(qa), wxyz_from_xyzw(a.inv().as_quat())), 1e-15)
        self.assertLess(same_rotation_quat(rotkit.between(qa, qb), wxyz_from_xyzw((a.inv() * b).as_quat())), 1e-15)
        p = RNG.normal(size=(50, 3))
        self.assertLess(np.abs(rotkit.rotate(qa, p) - a.apply(p)).max(), 1e-14)
        # One rotation applied to many points, and one composed with many.
        self.assertLess(np.abs(rotkit.rotate(qa[0], p) - a[0].apply(p)).max(), 1e-14)
        self.assertLess(same_rotation_quat(rotkit.compose(qa[0], qb), wxyz_from_xyzw((a[0] * b).as_quat())), 1e-15)

    def test_mismatched_batches_are_refused(self):
        q = rotkit.random_rotations(3)
        with self.assertRaisesRegex(rotkit.InvalidInput, "a has 3 rows and b 2"):
            rotkit.compose(q, q[:2])


class Interpolation(unittest.TestCase):
    @needs_scipy
    def test_slerp_against_scipy(self):
        key = Rotation.random(2, random_state=5)
        t = np.linspace(0, 1, 11)
        expected = Slerp([0, 1], key)(t)
        q0, q1 = wxyz_from_xyzw(key.as_quat())
        got = rotkit.slerp(q0, q1, t)
        self.assertEqual(got.shape, (11, 4))
        self.assertLess(same_rotation_quat(got, wxyz_from_xyzw(expected.as_quat())), 1e-14)

    def test_slerp_takes_the_short_way_and_hits_the_ends(self):
        q0 = rotkit.quat_from_rotvec([0.0, 0.0, 0.1])
        q1 = -rotkit.quat_from_rotvec([0.0, 0.0, 0.3])  # antipodal representative
        mid = rotkit.slerp(q0, q1, 0.5)
        self.assertLess(np.abs(rotkit.rotvec_from_quat(mid) - [0, 0, 0.2]).max(), 1e-15)
        self.assertLess(same_rotation_quat(rotkit.slerp(q0, q1, 0.0), q0), 1e-15)
        self.assertLess(same_rotation_quat(rotkit.nlerp(q0, q1, 1.0), q1), 1e-15)

    def test_spline_passes_through_keyframes_with_consistent_velocity(self):
        times = np.array([0.0, 0.5, 1.0, 2.0, 2.5])
        # A random walk with steps of 0.9 rad (the fit's reach: spline.h).
        steps = RNG.normal(size=(5, 3))
        steps *= 0.9 / np.linalg.norm(steps, axis=1, keepdims=True)
        keys = [rotkit.quat_from_rotvec(steps[0])]
        for s in steps[1:]:
            keys.append(rotkit.compose(keys[-1], rotkit.quat_from_rotvec(s)))
        keys = np.array(keys)
        spline = rotkit.CubicBSpline(times, keys)
        self.assertTrue(spline.fit_report.converged)
        self.assertLess(same_rotation_quat(spline(times), keys), 1e-12)
        # Body angular velocity = vee(R^T dR/dt), by central differences.
        t, h = 1.3, 1e-6
        r0, r1 = rotkit.matrix_from_quat(spline(t - h)), rotkit.matrix_from_quat(spline(t + h))
        numeric = rotkit.log(r0.T @ r1) / (2 * h)
        self.assertLess(np.abs(spline.angular_velocity(t) - numeric).max(), 1e-6)
        with self.assertRaisesRegex(rotkit.InvalidInput, "increase strictly"):
            rotkit.CubicBSpline(times[::-1], keys)


class LieGroup(unittest.TestCase):
    def test_hat_vee_and_jacobians(self):
        w = np.array([0.3, -1.2, 0.8])
        np.testing.assert_array_equal(rotkit.vee(rotkit.hat(w)), w)
        self.assertLess(np.abs(rotkit.hat(w) @ [1.0, 2.0, 3.0] - np.cross(w, [1.0, 2.0, 3.0])).max(), 1e-15)
        # exp(w + d) ~ exp(w) exp(J_r(w) d): the right Jacobian by differences.
        h = 1e-6
        jr = rotkit.right_jacobian(w)
        numeric = np.column_stack([
            (rotkit.log(rotkit.exp(w).T @ rotkit.exp(w + h * e)) - rotkit.log(rotkit.exp(w).T @ rotkit.exp(w - h * e)))
            / (2 * h) for e in np.eye(3)])
        self.assertLess(np.abs(jr - numeric).max(), 1e-8)
        self.assertLess(np.abs(rotkit.right_jacobian_inverse(w) @ jr - np.eye(3)).max(), 1e-13)
        self.assertLess(np.abs(rotkit.left_jacobian(w) - jr.T).max(), 1e-15)
        self.assertLess(np.abs(rotkit.left_jacobian_inverse(w) @ rotkit.left_jacobian(w) - np.eye(3)).max(), 1e-13)


class Distances(unittest.TestCase):
    def test_against_closed_forms(self):
        axis = np.array([1.0, 2.0, -2.0]) / 3.0
        for theta in [0.0, 1e-9, 0.5, 3.0, math.pi]:
            a = rotkit.random_rotations(1, seed=9)[0]
            b = rotkit.compose(a, rotkit.quat_from_rotvec(theta * axis))
            self.assertAlmostEqual(rotkit.geodesic_distance(a, b), theta, delta=1e-14 + 1e-15 * theta)
            self.assertAlmostEqual(rotkit.chordal_distance(a, b), 2 * math.sqrt(2) * math.sin(theta / 2), delta=1e-14)
            r = np.linalg.norm(rotkit.matrix_from_quat(a) - rotkit.matrix_from_quat(b))
            self.assertAlmostEqual(rotkit.chordal_distance(a, b), r, delta=1e-14)
            self.assertAlmostEqual(rotkit.quaternion_distance(a, -b), min(np.linalg.norm(a - b), np.linalg.norm(a + b)),
                                   delta=1e-15)
        q = rotkit.random_rotations(4, seed=1)
        self.assertEqual(rotkit.geodesic_distance(q, q[0]).shape, (4,))


class Projection(unittest.TestCase):
    def test_closest_rotation_is_the_svd_polar_factor(self):
        m = RNG.normal(size=(20, 3, 3))
        r = rotkit.closest_rotation(m)
        for mi, ri in zip(m, r):
            u, _, vt = np.linalg.svd(mi)
            d = np.sign(np.linalg.det(u @ vt))
            self.assertLess(np.abs(ri - u @ np.diag([1, 1, d]) @ vt).max(), 1e-12)
            self.assertAlmostEqual(np.linalg.det(ri), 1.0, delta=1e-14)
        self.assertTrue(np.all(rotkit.is_rotation(r)))
        self.assertFalse(rotkit.is_rotation(np.diag([1.0, 1.0, -1.0])))


class RandomRotations(unittest.TestCase):
    def test_uniform_and_reproducible(self):
        q = rotkit.random_rotations(40000, seed=4)
        np.testing.assert_array_equal(q, rotkit.random_rotations(40000, seed=4))
        # Haar measure: E[R] = 0 and the angle has density (1 - cos t) / pi, mean pi/2 + 2/pi.
        r = rotkit.matrix_from_quat(q)
        self.assertLess(np.abs(r.mean(axis=0)).max(), 0.02)  # s.e. ~ 1/sqrt(3 N) = 0.003
        theta = np.linalg.norm(rotkit.rotvec_from_quat(q), axis=1)
        self.assertAlmostEqual(theta.mean(), math.pi / 2 + 2 / math.pi, delta=0.02)

    def test_gaussian_perturbation_has_the_asked_spread(self):
        q = np.tile([1.0, 0.0, 0.0, 0.0], (20000, 1))
        sigma = 0.01
        e = rotkit.rotvec_from_quat(rotkit.perturb_gaussian(q, sigma, seed=2))
        self.assertLess(np.abs(e.std(axis=0) / sigma - 1).max(), 0.03)


class BadInput(unittest.TestCase):
    def test_errors_say_what_and_which_row(self):
        cases = [
            (lambda: rotkit.matrix_from_quat([1.0, 2.0, 3.0]), r"q must have shape \(4,\) or \(N, 4\), got \(3,\)"),
            (lambda: rotkit.matrix_from_quat([[1, 0, 0, 0], [0, 0, 0, 0]]), r"q\[1\] has zero norm"),
            (lambda: rotkit.matrix_from_quat([[1, 0, 0, 0], [np.nan, 0, 0, 1]]), r"q\[1\] has a non-finite component"),
            (lambda: rotkit.quat_from_matrix(np.diag([1.0, 1.0, -1.0])), r"matrix has det -1 < 0"),
            (lambda: rotkit.quat_from_matrix(2 * np.eye(3)), "not orthonormal"),
            (lambda: rotkit.quat_from_matrix(np.zeros((2, 3))), r"matrix must have shape \(3, 3\) or \(N, 3, 3\)"),
            (lambda: rotkit.quat_from_rotvec([0.0, np.inf, 0.0]), "rotvec has a non-finite component"),
            (lambda: rotkit.quat_from_euler([0.1, 0.2, 0.3], "XXY"), "XXY"),
            (lambda: rotkit.canonical([1, 0, 0, 0], order="wxzy"), "order must be 'wxyz' or 'xyzw'"),
            (lambda: rotkit.slerp([1, 0, 0, 0], [0, 1, 0, 0], np.nan), r"t\[0\] is not finite"),
            (lambda: rotkit.matrix_from_quat("abc"), r"q must be real numbers \(integer or floating dtype\), got str"),
            (lambda: rotkit.random_rotations(-1), "n must be >= 0"),
        ]
        for call, pattern in cases:
            with self.subTest(pattern=pattern):
                with self.assertRaisesRegex(rotkit.InvalidInput, pattern):
                    call()
        self.assertTrue(issubclass(rotkit.InvalidInput, ValueError))
        self.assertTrue(issubclass(rotkit.DegenerateInput, rotkit.InvalidInput))

    def test_nearly_orthonormal_matrices_are_projected(self):
        r = rotkit.matrix_from_quat(rotkit.random_rotations(20, seed=8))
        drifted = r + 1e-8 * RNG.normal(size=r.shape)  # float32 round trips, text files
        self.assertLess(angle_between(rotkit.matrix_from_quat(rotkit.quat_from_matrix(drifted)), r), 3e-8)
        with self.assertRaisesRegex(rotkit.InvalidInput, r"matrix\[3\] is not orthonormal"):
            bad = r.copy()
            bad[3] += 1e-3
            rotkit.quat_from_matrix(bad)

    def test_empty_batches_give_empty_results(self):
        self.assertEqual(rotkit.matrix_from_quat(np.zeros((0, 4))).shape, (0, 3, 3))
        self.assertEqual(rotkit.quat_from_matrix(np.zeros((0, 3, 3))).shape, (0, 4))


if __name__ == "__main__":
    unittest.main()
