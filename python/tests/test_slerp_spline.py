"""rotkit.Slerp and rotkit.RotationSpline against scipy 1.10 (whose Slerp and
RotationSpline already behave as scipy's current documentation says) and
against independent references: closed forms (constant rate, pi rotations),
interpolation of the keyframes, finite differences of the interpolated
rotations for the angular rate and acceleration.
"""

import unittest

from support import HAVE_SCIPY, needs_scipy, np
from xyzw_support import angle_between, quat_multiply, random_quats

from rotkit import Rotation, RotationSpline, Slerp

if HAVE_SCIPY:
    from scipy.spatial.transform import Rotation as SciRotation
    from scipy.spatial.transform import RotationSpline as SciRotationSpline
    from scipy.spatial.transform import Slerp as SciSlerp


def conjugate(q):
    return q * np.array([-1, -1, -1, 1.0])


def rotvec_of(q):
    """log of xyzw rows, |r| <= pi (numpy)."""
    q = np.where(q[..., 3:] < 0, -q, q)
    s = np.linalg.norm(q[..., :3], axis=-1, keepdims=True)
    angle = 2 * np.arctan2(s, q[..., 3:])
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(s > 0, angle / s, 2.0)
    return q[..., :3] * scale


class SlerpTest(unittest.TestCase):
    @needs_scipy
    def test_matches_scipy_including_the_sign(self):
        rng = np.random.default_rng(20)
        q = random_quats(8, rng)
        times = np.cumsum(rng.uniform(0.1, 2, size=8))
        t = np.concatenate([rng.uniform(times[0], times[-1], size=200), times])
        got = Slerp(times, Rotation.from_quat(q))(t).as_quat()
        want = SciSlerp(times, SciRotation.from_quat(q))(t).as_quat()
        np.testing.assert_allclose(got, want, atol=1e-13)
        single = Slerp(times, Rotation.from_quat(q))(times[3] + 0.01)
        self.assertTrue(single.single)
        np.testing.assert_allclose(single.as_quat(), SciSlerp(times, SciRotation.from_quat(q))(times[3] + 0.01).as_quat(),
                                   atol=1e-13)

    @needs_scipy
    def test_attributes_as_scipy(self):
        rng = np.random.default_rng(24)
        q = random_quats(5, rng)
        times = [0, 1, 3, 4, 7]
        ours, ref = Slerp(times, Rotation.from_quat(q)), SciSlerp(times, SciRotation.from_quat(q))
        np.testing.assert_array_equal(ours.times, ref.times)
        np.testing.assert_array_equal(ours.timedelta, ref.timedelta)
        np.testing.assert_allclose(ours.rotvecs, ref.rotvecs, atol=1e-14)
        np.testing.assert_array_equal(ours.rotations.as_quat(), ref.rotations.as_quat())

    def test_constant_rate_and_keyframes(self):
        rng = np.random.default_rng(21)
        q = random_quats(2, rng)
        s = Slerp([0, 2], Rotation.from_quat(q))
        # the keyframes: the first with its sign, the last up to sign (q0 exp(log(q0^-1 q1)), as scipy)
        np.testing.assert_allclose(s(0).as_quat(), q[0], atol=1e-15)
        self.assertLess(angle_between(s(2).as_quat(), q[1])[0], 1e-7)
        total = angle_between(q[0], q[1])[0]
        t = np.linspace(0, 2, 9)
        along = angle_between(s(t).as_quat(), np.broadcast_to(q[0], (9, 4)))
        np.testing.assert_allclose(along, total * t / 2, atol=1e-12)

    def test_pi_rotation_and_antipodal_keyframes(self):
        # a pi rotation between the keyframes: the midpoint is pi/2 about the same axis. At
        # exactly pi the direction is scipy's canonical sign of q0^-1 q1 (current scipy: the
        # conjugate as inverse, (1, 0, 0, 0) kept, +x); scipy 1.10's inv negated w instead
        # and went the other way (-x), so the reference here is the closed form.
        s = Slerp([0, 1], Rotation.from_quat([[0, 0, 0, 1.0], [1.0, 0, 0, 0]]))
        np.testing.assert_allclose(s(0.5).as_quat(), [np.sqrt(0.5), 0, 0, np.sqrt(0.5)], atol=1e-15)
        s = Slerp([0, 1], Rotation.from_quat([[0, 0, 0, 1.0], [-1.0, 0, 0, 0]]))
        np.testing.assert_allclose(s(0.5).as_quat(), [np.sqrt(0.5), 0, 0, np.sqrt(0.5)], atol=1e-15)
        # just short of pi either way round: the shorter arc, (pi - |eps|) / 2 about +-x at the midpoint
        for eps in (1e-9, -1e-9):
            q1 = np.array([np.cos(eps / 2), 0, 0, np.sin(eps / 2)])
            mid = Slerp([0, 1], Rotation.from_quat([[0, 0, 0, 1.0], q1]))(0.5).as_quat()
            quarter = (np.pi - abs(eps)) / 4
            np.testing.assert_allclose(mid, [np.sign(eps) * np.sin(quarter), 0, 0, np.cos(quarter)], atol=1e-15)
        # q and -q: the same rotation, no motion
        q = random_quats(1, np.random.default_rng(22))[0]
        s = Slerp([0, 1], Rotation.from_quat(np.vstack([q, -q])))
        self.assertLess(angle_between(s(np.linspace(0, 1, 5)).as_quat(), q).max(), 1e-7)

    def test_errors(self):
        r = Rotation.from_quat(random_quats(3, np.random.default_rng(23)))
        with self.assertRaisesRegex(TypeError, "must be a `Rotation` instance"):
            Slerp([0, 1], np.eye(4)[:2])
        with self.assertRaisesRegex(ValueError, "at least 2 rotations"):
            Slerp([0], Rotation.from_quat([[0, 0, 0, 1.0]]))
        with self.assertRaisesRegex(ValueError, "at least 2 rotations"):
            Slerp([0], Rotation.from_quat([0, 0, 0, 1.0]))
        with self.assertRaisesRegex(ValueError, "more than 1 leading"):
            Slerp([0, 1], Rotation.from_quat(np.ones((2, 2, 4))))
        with self.assertRaisesRegex(ValueError, "1 dimensional array"):
            Slerp([[0, 1, 2]], r)
        with self.assertRaisesRegex(ValueError, "3 rotations and 2 timestamps"):
            Slerp([0, 1], r)
        for times in ([0, 2, 1], [0, 1, 1], [0, np.nan, 2]):
            with self.assertRaisesRegex(ValueError, "strictly increasing"):
                Slerp(times, r)
        with self.assertRaisesRegex(ValueError, "finite"):
            Slerp([0, 1, np.inf], r)
        s = Slerp([0, 1, 2], r)
        for t in (-0.1, 2.1, np.nan, np.inf, [0.5, 3]):
            with self.assertRaisesRegex(ValueError, "within the range"):
                s(t)
        with self.assertRaisesRegex(ValueError, "at most 1-dimensional"):
            s([[0.5]])


class RotationSplineTest(unittest.TestCase):
    def setUp(self):
        rng = np.random.default_rng(30)
        self.times = np.array([0, 0.7, 1.5, 2.0, 3.4, 4.0])
        # a random walk with steps up to ~1.5 rad
        steps = random_quats(6, rng) * 0.6 + np.array([0, 0, 0, 1.0])
        steps /= np.linalg.norm(steps, axis=1, keepdims=True)
        self.q = np.empty((6, 4))
        self.q[0] = steps[0]
        for k in range(1, 6):
            self.q[k] = quat_multiply(self.q[k - 1], steps[k])
        self.q[3] *= -1  # a keyframe given with the other sign
        self.spline = RotationSpline(self.times, Rotation.from_quat(self.q))

    @needs_scipy
    def test_matches_scipy(self):
        ref = SciRotationSpline(self.times, SciRotation.from_quat(self.q))
        t = np.concatenate([np.linspace(-0.5, 4.5, 101), self.times])
        np.testing.assert_allclose(self.spline(t).as_quat(), ref(t).as_quat(), atol=1e-10)
        np.testing.assert_allclose(self.spline(t, 1), ref(t, 1), atol=1e-9)
        np.testing.assert_allclose(self.spline(t, 2), ref(t, 2), atol=1e-8)
        self.assertTrue(self.spline(1.0).single)
        self.assertEqual(self.spline(1.0, 1).shape, (3,))
        # two keyframes: the constant-rate case
        two = RotationSpline([0, 1], Rotation.from_quat(self.q[:2]))
        np.testing.assert_allclose(two([0.25, 0.5], 1), SciRotationSpline([0, 1], SciRotation.from_quat(self.q[:2]))(
            [0.25, 0.5], 1), atol=1e-12)

    def test_passes_through_keyframes(self):
        got = self.spline(self.times).as_quat()
        self.assertLess(angle_between(got, self.q).max(), 1e-12)

    def test_derivatives_are_finite_differences(self):
        # omega with R^T dR/dt = [omega]_x: central difference log(R(t-h)^T R(t+h)) / 2h;
        # the acceleration as the central difference of omega.
        h = 1e-5
        t = np.array([0.3, 0.9, 1.51, 2.7, 3.9])
        q_minus, q_plus = self.spline(t - h).as_quat(), self.spline(t + h).as_quat()
        q_mid = self.spline(t).as_quat()
        # the body-frame increment: R(t)^T R(t+h) ~ exp(omega h)
        fd_rate = (rotvec_of(quat_multiply(conjugate(q_mid), q_plus)) -
                   rotvec_of(quat_multiply(conjugate(q_mid), q_minus))) / (2 * h)
        np.testing.assert_allclose(self.spline(t, 1), fd_rate, atol=1e-6)
        fd_accel = (self.spline(t + h, 1) - self.spline(t - h, 1)) / (2 * h)
        np.testing.assert_allclose(self.spline(t, 2), fd_accel, atol=1e-5)

    def test_rate_and_acceleration_continuous_at_knots(self):
        eps = 1e-9
        for k in self.times[1:-1]:
            np.testing.assert_allclose(self.spline(k - eps, 1), self.spline(k + eps, 1), atol=1e-6)
            np.testing.assert_allclose(self.spline(k - eps, 2), self.spline(k + eps, 2), atol=1e-5)

    def test_constant_rotation_rate_is_exact(self):
        # keyframes on exp(omega t) about a fixed axis: rate omega, acceleration 0
        omega = np.array([0.3, -0.2, 0.5])
        times = np.array([0.0, 0.5, 1.7, 2.0, 3.0])
        rv = times[:, None] * omega
        angle = np.linalg.norm(rv, axis=1, keepdims=True)
        q = np.concatenate([np.sin(angle / 2) * rv / np.where(angle > 0, angle, 1), np.cos(angle / 2)], axis=1)
        s = RotationSpline(times, Rotation.from_quat(q))
        t = np.linspace(0, 3, 13)
        np.testing.assert_allclose(s(t, 1), np.broadcast_to(omega, (13, 3)), atol=1e-9)
        np.testing.assert_allclose(s(t, 2), 0, atol=1e-8)

    @needs_scipy
    def test_small_and_zero_steps(self):
        # steps of 1e-6 rad (the small-angle series of every coefficient) and repeated keyframes
        rng = np.random.default_rng(31)
        base = random_quats(1, rng)[0]
        times = np.array([0.0, 1.0, 2.0, 3.0])
        rv = np.cumsum(rng.normal(size=(4, 3)) * 1e-6, axis=0)
        half = np.linalg.norm(rv, axis=1, keepdims=True) / 2
        steps = np.concatenate([np.sin(half) * rv / (2 * half), np.cos(half)], axis=1)
        q = quat_multiply(np.broadcast_to(base, (4, 4)), steps)
        t = np.linspace(-0.2, 3.2, 23)
        ours, ref = RotationSpline(times, Rotation.from_quat(q)), SciRotationSpline(times, SciRotation.from_quat(q))
        np.testing.assert_allclose(ours(t).as_quat(), ref(t).as_quat(), atol=1e-14)
        np.testing.assert_allclose(ours(t, 1), ref(t, 1), atol=1e-14)
        np.testing.assert_allclose(ours(t, 2), ref(t, 2), atol=1e-13)
        still = RotationSpline(times, Rotation.from_quat(np.broadcast_to(base, (4, 4)).copy()))
        self.assertLess(angle_between(still(t).as_quat(), base).max(), 1e-15)
        np.testing.assert_array_equal(still(t, 1), 0)
        np.testing.assert_array_equal(still(t, 2), 0)

    def test_errors(self):
        r = Rotation.from_quat(self.q[:3])
        with self.assertRaisesRegex(TypeError, "must be a `Rotation` instance"):
            RotationSpline([0, 1], self.q[:2])
        with self.assertRaisesRegex(ValueError, "at least 2 rotations"):
            RotationSpline([0], Rotation.from_quat(self.q[:1]))
        with self.assertRaisesRegex(ValueError, "must be a sequence of rotations"):
            RotationSpline([0], Rotation.from_quat(self.q[0]))
        with self.assertRaisesRegex(ValueError, "more than 1 leading"):
            RotationSpline([0, 1], Rotation.from_quat(np.ones((2, 2, 4))))
        with self.assertRaisesRegex(ValueError, "1-dimensional"):
            RotationSpline([[0, 1, 2]], r)
        with self.assertRaisesRegex(ValueError, "3 rotations and 2 timestamps"):
            RotationSpline([0, 1], r)
        for times in ([0, 2, 1], [0, 1, 1]):
            with self.assertRaisesRegex(ValueError, "strictly increasing"):
                RotationSpline(times, r)
        with self.assertRaisesRegex(ValueError, "overflows double precision"):
            self.spline(1e300, 1)
        with self.assertRaisesRegex(ValueError, "finite"):
            self.spline([1.0, np.nan])
        with self.assertRaisesRegex(ValueError, "`order` must be 0, 1 or 2"):
            self.spline(1.0, 3)
        with self.assertRaisesRegex(ValueError, "`order` must be 0, 1 or 2"):
            self.spline(1.0, 1.5)
        # scipy tests `order in [0, 1, 2]`, so 1.0 and True (== 1) are the angular rate
        rate = self.spline([0.5, 1.5], 1)
        np.testing.assert_array_equal(self.spline([0.5, 1.5], 1.0), rate)
        np.testing.assert_array_equal(self.spline([0.5, 1.5], True), rate)
        with self.assertRaisesRegex(ValueError, "at most 1-dimensional"):
            self.spline([[1.0]])


if __name__ == "__main__":
    unittest.main()
