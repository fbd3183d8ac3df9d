"""rotkit.correlated_standard_error: the standard error of a mean with
correlated readings, against AR(1) noise whose effective sample size is known
(n (1 - phi) / (1 + phi)) and against the Monte Carlo spread of the means of
replicate series (numpy only: an independent computation)."""

import math
import unittest

import numpy as np

from support import rotkit


def exp_wxyz(v):
    """Quaternions (w, x, y, z) of rotation vectors v (N, 3), numpy only."""
    theta = np.linalg.norm(v, axis=1)
    half = 0.5 * theta
    # sin(theta/2)/theta with its series near 0.
    s = np.where(theta > 1e-8, np.sin(half) / np.where(theta > 0, theta, 1), 0.5 - theta**2 / 48)
    return np.column_stack([np.cos(half), v * s[:, None]])


def ar1(n, phi, sigma, rng):
    x = np.empty(n)
    x[0] = rng.normal(0, sigma / math.sqrt(1 - phi * phi))
    e = rng.normal(0, sigma, n)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + e[i]
    return x


def readings(n, phis, sigma, rng):
    """Readings exp(e_i) about the identity, axis k an AR(1) of phis[k]."""
    e = np.column_stack([ar1(n, p, sigma, rng) for p in phis])
    return exp_wxyz(e), e


class CorrelatedStandardError(unittest.TestCase):
    def test_ar1_effective_sample_size(self):
        rng = np.random.default_rng(1)
        n, phis = 4000, (0.0, 0.5, 0.9)
        ess = np.zeros(3)
        reps = 20
        for _ in range(reps):
            q, _ = readings(n, phis, 0.01, rng)
            ess += rotkit.correlated_standard_error(q)["effective_sample_size"]
        ess /= reps
        for k, phi in enumerate(phis):
            expected = n * (1 - phi) / (1 + phi)
            self.assertAlmostEqual(ess[k] / expected, 1.0, delta=0.15, msg=f"phi {phi}")

    def test_standard_error_against_monte_carlo(self):
        rng = np.random.default_rng(2)
        n, phis, reps = 1500, (0.0, 0.7, 0.9), 200
        errors, se, se_indep = [], [], []
        for _ in range(reps):
            q, _ = readings(n, phis, 0.01, rng)
            mean = rotkit.chordal_mean(q)
            r = rotkit.correlated_standard_error(q, mean)
            w, x, y, z = mean.quaternion  # the mean's error (the truth is the identity)
            errors.append(2 * np.array([x, y, z]) * np.sign(w))
            se.append(r["standard_error_rad"])
            se_indep.append(r["independent_standard_error_rad"])
            self.assertTrue(r["correlated"])  # phi = 0.9: sqrt(19) = 4.4x
            self.assertIn("axis z", r["warning"])
        mc = np.sqrt(np.mean(np.square(errors), axis=0))
        rms_se = np.sqrt(np.mean(np.square(se), axis=0))
        rms_indep = np.sqrt(np.mean(np.square(se_indep), axis=0))
        for k, phi in enumerate(phis):
            self.assertAlmostEqual(rms_se[k] / mc[k], 1.0, delta=0.18, msg=f"phi {phi}")
            self.assertAlmostEqual(mc[k] / rms_indep[k], math.sqrt((1 + phi) / (1 - phi)),
                                   delta=0.18 * math.sqrt((1 + phi) / (1 - phi)))

    def test_independent_readings_do_not_warn_and_mean_forms_agree(self):
        rng = np.random.default_rng(3)
        q, _ = readings(3000, (0, 0, 0), 0.02, rng)
        r = rotkit.correlated_standard_error(q)
        self.assertFalse(r["correlated"])
        self.assertIsNone(r["warning"])
        self.assertGreater(r["effective_count"], 0.75 * 3000)
        # A MeanResult, its quaternion, and None (the Karcher mean) give one tau.
        m = rotkit.karcher_mean(q)
        a = rotkit.correlated_standard_error(q, m)
        b = rotkit.correlated_standard_error(q, m.quaternion)
        np.testing.assert_allclose(a["autocorrelation_time"], r["autocorrelation_time"], rtol=1e-9)
        np.testing.assert_allclose(b["autocorrelation_time"], r["autocorrelation_time"], rtol=1e-9)
        # xyzw order is the same readings.
        c = rotkit.correlated_standard_error(q[:, [1, 2, 3, 0]], order="xyzw")
        np.testing.assert_allclose(c["autocorrelation_time"], r["autocorrelation_time"], rtol=1e-9)

    def test_bad_input(self):
        q = np.array([[1.0, 0, 0, 0]])
        with self.assertRaises(rotkit.InvalidInput):
            rotkit.correlated_standard_error(q)
        q2 = np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0], [1, 0, 0, 0]])
        with self.assertRaises(rotkit.InvalidInput):
            rotkit.correlated_standard_error(q2, weights=[1.0, 2.0])
        with self.assertRaises(rotkit.InvalidInput):
            rotkit.correlated_standard_error(q2, mean="karcher")
        with self.assertRaises(rotkit.InvalidInput):
            rotkit.correlated_standard_error(np.array([[2.0, 0, 0, 0], [1, 0, 0, 0]]))


if __name__ == "__main__":
    unittest.main()
