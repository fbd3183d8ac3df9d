"""What the Python means take and what they give back, against the command
line: a reading whose norm is off 1 by more than the tolerance (1e-6, as
`rotkit average`) is refused naming the row rather than silently normalized,
and a mean that is not unique raises rotkit.DegenerateInput with the reason
unless allow_degenerate=True asks for it."""

import json
import math
import os
import subprocess
import tempfile
import unittest

import numpy as np

from support import Rotation, needs_scipy, rotkit, same_rotation_quat

MEANS = {
    "chordal_mean": rotkit.chordal_mean,
    "quaternion_eigen_mean": rotkit.quaternion_eigen_mean,
    "nlerp_mean": rotkit.nlerp_mean,
    "karcher_mean": rotkit.karcher_mean,
    "l1_median": rotkit.l1_median,
    "robust_mean": rotkit.robust_mean,
    "robust_mean_ceres": rotkit.robust_mean_ceres,
}
# The same methods under the command line's names.
CLI_METHODS = {"chordal_mean": "chordal", "quaternion_eigen_mean": "quat-eigen", "nlerp_mean": "nlerp",
               "karcher_mean": "karcher", "l1_median": "l1", "robust_mean": "huber"}


def streamed(cls):
    def mean(q, **kw):
        acc = cls()
        acc.add(q, **{k: v for k, v in kw.items() if k in ("weights", "order", "tolerance")})
        return acc.result(**{k: v for k, v in kw.items() if k in ("order", "allow_degenerate")})
    return mean


EVERY_MEAN = dict(MEANS, ChordalAccumulator=streamed(rotkit.ChordalAccumulator),
                  QuaternionEigenAccumulator=streamed(rotkit.QuaternionEigenAccumulator))


def near_identity(n, seed):
    rng = np.random.default_rng(seed)
    q = np.hstack([np.ones((n, 1)), 0.05 * rng.normal(size=(n, 3))])
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def with_row(q, k, row):
    q = q.copy()
    q[k] = row
    return q


# Ceres stops at its own function tolerance: robust_mean_ceres agrees with the others to ~1e-9 rad (mean.h).
def agreement(name):
    return 1e-9 if name == "robust_mean_ceres" else 1e-14


class UnitNormReadings(unittest.TestCase):
    def test_readings_off_unit_norm_are_refused_naming_the_row(self):
        base = near_identity(5, seed=1)
        cases = [
            (with_row(base, 3, 2.0 * base[3]), r"^quaternions\[3\] has norm 2, not 1 \(tolerance 1e-06\)$"),
            (with_row(base, 0, 1e-300 * base[0]), r"^quaternions\[0\] has norm"),
            (with_row(base, 4, 1e300 * base[4]), r"^quaternions\[4\] has norm"),
            (with_row(base, 2, (1 - 2e-6) * base[2]), r"^quaternions\[2\] has norm 0.999998, not 1"),
            (with_row(base, 1, [0.0, 0.0, 0.0, 0.0]), r"^quaternions\[1\] has zero norm"),
        ]
        for name, mean in EVERY_MEAN.items():
            for q, pattern in cases:
                with self.subTest(mean=name, pattern=pattern):
                    with self.assertRaisesRegex(rotkit.InvalidInput, pattern):
                        mean(q)
                    # The rows are checked in the caller's order too.
                    with self.assertRaisesRegex(rotkit.InvalidInput, pattern):
                        mean(q[:, [1, 2, 3, 0]], order="xyzw")

    def test_rounding_noise_within_the_tolerance_is_normalized(self):
        q = near_identity(7, seed=2)
        noisy = q * (1.0 + 9e-7 * np.sign(np.random.default_rng(3).normal(size=(7, 1))))
        for name, mean in EVERY_MEAN.items():
            with self.subTest(mean=name):
                self.assertLess(same_rotation_quat(mean(noisy).quaternion, mean(q).quaternion), agreement(name))

    def test_a_tolerance_argument_widens_or_narrows_the_rule(self):
        q = near_identity(4, seed=4)
        for name, mean in EVERY_MEAN.items():
            with self.subTest(mean=name):
                widened = mean(1.5 * q, tolerance=0.75).quaternion
                self.assertLess(same_rotation_quat(widened, mean(q).quaternion), agreement(name))
                # Tolerances are in [0, 1) everywhere in rotkit: at 1 a zero row would pass.
                for too_wide in (1.0, 1.5, np.inf):
                    with self.assertRaisesRegex(rotkit.InvalidInput, r"outside \[0, 1\)"):
                        mean(1e-300 * q, tolerance=too_wide)
                with self.assertRaisesRegex(rotkit.InvalidInput, r"quaternions\[0\] has norm"):
                    mean(q * (1 + 1e-9), tolerance=1e-12)
                for bad in (-1e-6, np.nan):
                    with self.assertRaisesRegex(rotkit.InvalidInput, "^tolerance must be >= 0"):
                        mean(q, tolerance=bad)

    def test_a_refused_batch_adds_nothing_to_an_accumulator(self):
        for cls in (rotkit.ChordalAccumulator, rotkit.QuaternionEigenAccumulator):
            acc = cls()
            acc.add(near_identity(3, seed=5))
            with self.assertRaisesRegex(rotkit.InvalidInput, r"quaternions\[1\] has norm 2"):
                acc.add(np.array([[1.0, 0, 0, 0], [2.0, 0, 0, 0]]))
            self.assertEqual(acc.count, 3)

    @needs_scipy
    def test_accepted_readings_give_scipys_mean(self):
        # scipy's Rotation.mean is the quaternion-eigen mean (Markley 2007); it normalizes
        # silently, so it is given unit rows.
        q = near_identity(30, seed=6)
        expected = Rotation.from_quat(q[:, [1, 2, 3, 0]]).mean().as_quat()[[3, 0, 1, 2]]
        self.assertLess(same_rotation_quat(rotkit.quaternion_eigen_mean(q * (1 + 5e-7)).quaternion, expected), 1e-12)


def opposite_readings():
    """The identity and a rotation by pi about x: every rotation about x by pi/2 (and more) is as good a mean."""
    return np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])


ROBUST = ("robust_mean", "robust_mean_ceres")


class NonUniqueMeans(unittest.TestCase):
    def check_opposite_readings_raise(self, names):
        for name in names:
            mean = EVERY_MEAN[name]
            with self.subTest(mean=name):
                with self.assertRaises(rotkit.DegenerateInput) as raised:
                    mean(opposite_readings())
                message = str(raised.exception)
                self.assertIn("not unique", message)
                self.assertIn("allow_degenerate=True", message)
                # The reason is the one the result carries.
                r = mean(opposite_readings(), allow_degenerate=True)
                self.assertFalse(r.unique)
                self.assertTrue(r.reason)
                self.assertIn(r.reason, message)

    def test_opposite_readings_raise_degenerate_input_with_the_reason(self):
        self.check_opposite_readings_raise([n for n in EVERY_MEAN if n not in ROBUST])

    def test_opposite_readings_raise_for_the_robust_means_too(self):
        # Known problem of rotkit::average (not of the bindings): from the non-unique L1 start the
        # robust means keep the first reading, flag the other as an outlier and report unique=True,
        # although swapping the two readings gives the other answer at the same cost. Python trusts
        # the diagnosis; when average reports these as not unique this test passes: remove the decorator.
        self.check_opposite_readings_raise(ROBUST)

    def test_the_degenerate_answer_is_one_of_the_optima_when_asked_for(self):
        # The two readings are pi apart, theta_1 + theta_2 >= pi (triangle inequality): the L2
        # optima have theta_1 = theta_2 = pi/2, the L1 optima fill the arc (theta_1 + theta_2 = pi).
        # Angles by numpy alone: theta = 2 acos(|q . q_i|).
        for name in ("karcher_mean", "l1_median", "nlerp_mean"):
            with self.subTest(mean=name):
                r = EVERY_MEAN[name](opposite_readings(), allow_degenerate=True)
                angles = 2 * np.arccos(np.clip(np.abs(opposite_readings() @ r.quaternion), 0, 1))
                if name == "l1_median":
                    self.assertAlmostEqual(angles.sum(), math.pi, delta=1e-9)
                else:
                    self.assertLess(np.abs(angles - math.pi / 2).max(), 1e-9)

    def test_a_whole_circle_of_optima(self):
        # Four readings spread evenly over a great circle of quaternions: the eigengap is 0.
        q = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0], [0, 0, 0, 1.0]])
        for name in ("chordal_mean", "quaternion_eigen_mean", "ChordalAccumulator", "QuaternionEigenAccumulator"):
            with self.subTest(mean=name):
                with self.assertRaisesRegex(rotkit.DegenerateInput, "eigenvalues"):
                    EVERY_MEAN[name](q)

    def test_a_unique_mean_does_not_raise(self):
        q = near_identity(20, seed=7)
        for name, mean in EVERY_MEAN.items():
            with self.subTest(mean=name):
                r = mean(q)
                self.assertTrue(r.unique)
                self.assertEqual(r.reason, "")

    def test_allow_degenerate_must_be_a_flag(self):
        with self.assertRaisesRegex(rotkit.InvalidInput, "^allow_degenerate must be True or False"):
            rotkit.karcher_mean(near_identity(3, seed=8), allow_degenerate="yes")


class NoNaNInResults(unittest.TestCase):
    """What a mean does not know is None (as within_uniqueness_ball and FitResult.covariance), not NaN."""

    def test_every_number_a_mean_reports_is_finite_or_none(self):
        for q in (near_identity(1, seed=10), near_identity(2, seed=11), near_identity(40, seed=12)):
            for name, mean in EVERY_MEAN.items():
                r = mean(q, allow_degenerate=True)  # two readings: the L1 median is a whole arc
                for field in (f for f in dir(r) if not f.startswith("_")):
                    value = getattr(r, field)
                    if value is None or isinstance(value, (bool, str, list)):
                        continue
                    if isinstance(value, rotkit.Rotation):  # .rotation; its numbers are .quaternion and .matrix
                        value = value.as_quat()
                    with self.subTest(mean=name, n=len(q), field=field):
                        self.assertTrue(np.isfinite(np.asarray(value, dtype=float)).all(), value)

    def test_what_is_unknown_is_none(self):
        one = near_identity(1, seed=13)
        self.assertIsNone(rotkit.karcher_mean(one).mean_covariance)  # n_eff = 1: no standard error
        # The eigengap is a property of the data, reported by every batch mean.
        for mean in (rotkit.karcher_mean, rotkit.chordal_mean, rotkit.l1_median):
            self.assertGreater(mean(near_identity(5, seed=14)).eigengap, 0.5)
        acc = rotkit.ChordalAccumulator()
        acc.add(near_identity(5, seed=15))
        r = acc.result()
        for field in ("median_residual_rad", "max_residual_rad", "enclosing_radius_rad", "within_uniqueness_ball"):
            with self.subTest(field=field):
                self.assertIsNone(getattr(r, field))  # a stream keeps no samples


CLI = os.environ.get("ROTKIT_CLI", "")


@unittest.skipUnless(CLI and os.path.exists(CLI), "the rotkit command line is not built (ROTKIT_CLI)")
class SameRefusalsAsTheCommandLine(unittest.TestCase):
    def run_cli(self, q, method):
        with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
            for row in q:
                f.write(",".join(repr(float(x)) for x in row) + "\n")
            path = f.name
        try:
            done = subprocess.run([CLI, "average", "--method", method, path], capture_output=True, text=True,
                                  timeout=60)
        finally:
            os.unlink(path)
        return done

    def test_the_python_means_refuse_what_rotkit_average_refuses(self):
        base = near_identity(6, seed=9)
        cases = {
            "unit": base,
            "within tolerance": base * (1 + 8e-7),
            "norm 2": with_row(base, 2, 2 * base[2]),
            "norm 1e-300": with_row(base, 5, 1e-300 * base[5]),
            "norm 1 - 2e-6": with_row(base, 1, (1 - 2e-6) * base[1]),
            "norm 1 + 1.1e-6": with_row(base, 0, (1 + 1.1e-6) * base[0]),
            "zero": with_row(base, 3, np.zeros(4)),
        }
        for case, q in cases.items():
            for name, method in CLI_METHODS.items():
                with self.subTest(case=case, mean=name):
                    done = self.run_cli(q, method)
                    try:
                        got = MEANS[name](q)
                        refused = None
                    except rotkit.InvalidInput as e:
                        refused = str(e)
                    self.assertEqual(done.returncode == 2, refused is not None, (done.stderr, refused))
                    if refused is None:
                        cli_q = json.loads(done.stdout)["quaternion"]
                        self.assertLess(same_rotation_quat(got.quaternion, cli_q), 1e-12)
                    else:
                        # "FILE:LINE: quaternion has norm 2, ..." and "quaternions[K] has norm 2, ...":
                        # the row is the line, and what follows is the same words.
                        line = int(done.stderr.split(":")[1])
                        cli_what = done.stderr.strip().split(": ", 1)[1].split(" [--tolerance", 1)[0]  # without the hint
                        self.assertTrue(refused.startswith(f"quaternions[{line - 1}] "), refused)
                        self.assertEqual(refused.split("] ", 1)[1], cli_what.split("quaternion ", 1)[1])


if __name__ == "__main__":
    unittest.main()
