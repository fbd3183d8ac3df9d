"""rotkit's means in Python: agreement with scipy's Rotation.mean, the
defining properties of the Karcher mean and the L1 median, robustness to
outliers, streaming accumulators against the batch means, and bad input."""

import math
import unittest

import numpy as np

from support import Rotation, needs_scipy, rotkit, same_rotation_quat, wxyz_from_xyzw


def noisy_readings(n, sigma, seed, center=None):
    center = rotkit.random_rotations(1, seed=seed)[0] if center is None else center
    q = rotkit.perturb_gaussian(np.tile(center, (n, 1)), sigma, seed=seed + 1)
    # Random signs: the means must not care about q versus -q.
    signs = np.where(np.random.default_rng(seed).random(n) < 0.5, -1.0, 1.0)
    return q * signs[:, None], center


class Means(unittest.TestCase):
    @needs_scipy
    def test_chordal_and_eigen_means_match_scipy(self):
        q, _ = noisy_readings(300, 0.3, seed=1)
        w = np.random.default_rng(2).uniform(0.1, 3.0, size=len(q))
        for weights in (None, w):
            expected = wxyz_from_xyzw(Rotation.from_quat(q[:, [1, 2, 3, 0]]).mean(weights=weights).as_quat())
            for mean in (rotkit.chordal_mean, rotkit.quaternion_eigen_mean):
                with self.subTest(mean=mean.__name__, weighted=weights is not None):
                    self.assertLess(same_rotation_quat(mean(q, weights).quaternion, expected), 1e-12)

    def test_rotation_only_gives_the_same_rotation_without_statistics(self):
        q, _ = noisy_readings(300, 0.05, seed=4)
        for name in ("chordal", "quat-eigen", "karcher", "l1", "nlerp", "huber"):
            with self.subTest(method=name):
                full = rotkit.mean(q, method=name)
                alone = rotkit.mean(q, method=name, rotation_only=True)
                self.assertLess(same_rotation_quat(alone.quaternion, full.quaternion), 1e-15)
                self.assertTrue(math.isnan(alone.rms_residual_rad))
        # Two readings pi apart: no mean is unique; rotation_only reports it and does not raise.
        pair = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
        self.assertRaises(rotkit.DegenerateInput, rotkit.karcher_mean, pair)
        self.assertFalse(rotkit.karcher_mean(pair, rotation_only=True).unique)

    def test_karcher_mean_zeroes_the_sum_of_residual_logs(self):
        q, _ = noisy_readings(200, 0.4, seed=3)
        m = rotkit.karcher_mean(q)
        self.assertTrue(m.converged)
        e = rotkit.log_quat(rotkit.between(np.tile(m.quaternion, (len(q), 1)), q))
        self.assertLess(np.linalg.norm(e.mean(axis=0)), 1e-10)
        self.assertAlmostEqual(m.rms_residual_rad, math.sqrt(np.mean(np.sum(e * e, axis=1))), delta=1e-12)
        self.assertLess(np.abs(m.residuals_rad - np.linalg.norm(e, axis=1)).max(), 1e-12)

    def test_l1_median_zeroes_the_sum_of_unit_residuals(self):
        q, _ = noisy_readings(150, 0.2, seed=4)
        m = rotkit.l1_median(q)
        e = rotkit.log_quat(rotkit.between(np.tile(m.quaternion, (len(q), 1)), q))
        unit = e / np.linalg.norm(e, axis=1, keepdims=True)
        self.assertLess(np.linalg.norm(unit.sum(axis=0)) / len(q), 1e-8)

    def test_robust_means_ignore_outliers(self):
        inliers, center = noisy_readings(70, math.radians(1.0), seed=5)
        outliers = rotkit.random_rotations(30, seed=6)
        q = np.vstack([inliers, outliers])
        plain = rotkit.chordal_mean(q)
        self.assertGreater(rotkit.geodesic_distance(plain.quaternion, center), math.radians(2))
        for loss in ("huber", "cauchy", "geman-mcclure", "tls"):
            for mean in (rotkit.robust_mean, rotkit.robust_mean_ceres):
                with self.subTest(loss=loss, mean=mean.__name__):
                    # Flag beyond 6 sigma: an inlier's angle (chi with 3 dof) is never that far.
                    m = mean(q, loss=loss, scale_rad=math.radians(3), outlier_threshold_rad=math.radians(6))
                    self.assertLess(rotkit.geodesic_distance(m.quaternion, center), math.radians(0.5))
                    flagged = set(m.outliers)
                    self.assertTrue(set(range(70, 100)) <= flagged, loss)
                    self.assertFalse(flagged & set(range(70)), loss)

    def test_uncertainty_matches_the_spread(self):
        sigma, n = 0.02, 400
        errors = []
        for seed in range(40):
            q, center = noisy_readings(n, sigma, seed=100 + seed)
            m = rotkit.karcher_mean(q)
            errors.append(rotkit.log_quat(rotkit.between(m.quaternion, center)))
            # Per-axis standard error sigma / sqrt(n).
            self.assertLess(np.abs(np.diag(m.mean_covariance) / (sigma ** 2 / n) - 1).max(), 0.3)
        rms = math.sqrt(np.mean(np.sum(np.array(errors) ** 2, axis=1)))
        self.assertAlmostEqual(rms / (math.sqrt(3) * sigma / math.sqrt(n)), 1.0, delta=0.25)

    def test_xyzw_order_and_result_fields(self):
        q, _ = noisy_readings(50, 0.1, seed=7)
        a = rotkit.quaternion_eigen_mean(q)
        b = rotkit.quaternion_eigen_mean(q[:, [1, 2, 3, 0]], order="xyzw")
        self.assertLess(np.abs(b.quaternion[[3, 0, 1, 2]] - a.quaternion).max(), 1e-15)
        self.assertEqual(a.count, 50)
        self.assertTrue(a.unique)
        self.assertGreater(a.eigengap, 0.5)
        self.assertLess(np.abs(a.matrix - rotkit.matrix_from_quat(a.quaternion)).max(), 1e-15)
        self.assertEqual(a.scatter_covariance.shape, (3, 3))

    def test_a_circle_of_optima_is_not_unique(self):
        # Rotations by 0 and pi about z: every rotation about z is optimal... for the
        # chordal cost the two quaternions (1,0,0,0) and (0,0,0,1) span a circle.
        q = np.array([[1.0, 0, 0, 0], [0, 0, 0, 1.0]])
        with self.assertRaisesRegex(rotkit.DegenerateInput, "not unique: the two largest eigenvalues"):
            rotkit.chordal_mean(q)
        m = rotkit.chordal_mean(q, allow_degenerate=True)
        self.assertFalse(m.unique)
        self.assertNotEqual(m.reason, "")


class Threads(unittest.TestCase):
    def test_means_and_fits_run_concurrently_with_the_same_answers(self):
        # The solves release the GIL: threads overlap and must not interfere.
        import threading
        q, _ = noisy_readings(20000, 0.2, seed=30)
        src = np.random.default_rng(31).normal(size=(5000, 3))
        tgt = src @ rotkit.matrix_from_quat(q[0]).T
        expected_mean = rotkit.karcher_mean(q).quaternion
        expected_fit = rotkit.ceres_fit(src, tgt, loss="cauchy:0.1").matrix
        results, errors = [], []

        def work():
            try:
                results.append((rotkit.karcher_mean(q).quaternion, rotkit.ceres_fit(src, tgt, loss="cauchy:0.1").matrix))
            except Exception as e:  # pragma: no cover - reported below
                errors.append(e)

        threads = [threading.Thread(target=work) for _ in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        self.assertEqual(errors, [])
        self.assertEqual(len(results), 4)
        for mean, fit in results:
            self.assertLess(np.abs(mean - expected_mean).max(), 1e-15)
            self.assertLess(np.abs(fit - expected_fit).max(), 1e-15)


class Accumulators(unittest.TestCase):
    def test_streaming_equals_batch_in_any_chunking(self):
        q, _ = noisy_readings(1000, 0.3, seed=8)
        w = np.random.default_rng(9).uniform(0.0, 2.0, size=len(q))
        for cls, batch in ((rotkit.ChordalAccumulator, rotkit.chordal_mean),
                           (rotkit.QuaternionEigenAccumulator, rotkit.quaternion_eigen_mean)):
            whole = batch(q, w)
            a, b = cls(), cls()
            a.add(q[:333], w[:333])
            for i in range(333, 700):
                a.add(q[i], [w[i]])  # one (4,) reading at a time
            b.add(q[700:], w[700:])
            a.merge(b)
            self.assertEqual(a.count, 1000)
            self.assertAlmostEqual(a.total_weight, w.sum(), delta=1e-9)
            self.assertLess(same_rotation_quat(a.result().quaternion, whole.quaternion), 1e-12)
            self.assertIsNone(a.result().within_uniqueness_ball)  # a stream cannot know it
            self.assertTrue(whole.within_uniqueness_ball)

    def test_a_bad_row_leaves_the_accumulator_unchanged(self):
        acc = rotkit.ChordalAccumulator()
        acc.add(rotkit.random_rotations(3, seed=1))
        with self.assertRaisesRegex(rotkit.InvalidInput, r"quaternions\[1\] has zero norm"):
            acc.add(np.array([[1.0, 0, 0, 0], [0, 0, 0, 0]]))
        # The accumulator's own check (the 4th sample added): the first row is good, the second is not.
        with self.assertRaisesRegex(rotkit.InvalidInput, r"sample 4 has weight -1: weights must be finite and >= 0"):
            acc.add(np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]]), [1.0, -1.0])
        self.assertEqual(acc.count, 3)
        self.assertEqual(acc.total_weight, 3.0)


class Registry(unittest.TestCase):
    """rotkit.mean and rotkit.mean_methods: the C++ registry (rotkit::average::mean_methods)."""

    def test_every_method_is_listed_once_with_its_traits(self):
        methods = rotkit.mean_methods()
        names = [m["name"] for m in methods]
        self.assertEqual(len(names), len(set(names)))
        for old in ("chordal", "quat-eigen", "karcher", "l1", "nlerp", "huber", "cauchy", "geman-mcclure", "tls",
                    "huber-ceres"):
            self.assertIn(old, names)
        for m in methods:
            self.assertTrue(m["summary"])
            self.assertEqual(m["robust"], m["loss"] is not None, m["name"])
            if m["robust"]:
                self.assertTrue(m["iterative"] and m["geodesic"], m["name"])
                self.assertEqual(m["name"], m["loss"] + ("-ceres" if m["uses_ceres"] else ""))

    def test_mean_by_name_equals_the_named_functions(self):
        inliers, center = noisy_readings(40, math.radians(2.0), seed=41)
        q = np.vstack([inliers, rotkit.random_rotations(5, seed=42)])
        w = np.random.default_rng(43).uniform(0.5, 2.0, size=len(q))
        scale = math.radians(12)  # 6 sigma: no inlier is flagged by tls or tukey, whose threshold is the scale
        # The outliers put the readings outside every ball of 90 degrees: the
        # geodesic L2 means are not certified unique, and say so.
        a = {"allow_degenerate": True}
        direct = {"chordal": lambda: rotkit.chordal_mean(q, w, **a),
                  "quat-eigen": lambda: rotkit.quaternion_eigen_mean(q, w, **a),
                  "karcher": lambda: rotkit.karcher_mean(q, w, **a), "l1": lambda: rotkit.l1_median(q, w, **a),
                  "nlerp": lambda: rotkit.nlerp_mean(q, w, **a)}
        for m in rotkit.mean_methods():
            name = m["name"]
            with self.subTest(method=name):
                got = rotkit.mean(q, method=name, weights=w, scale_rad=scale, **a)
                if m["robust"]:
                    function = rotkit.robust_mean_ceres if m["uses_ceres"] else rotkit.robust_mean
                    expected = function(q, w, loss=m["loss"], scale_rad=scale, **a)
                else:
                    expected = direct[name]()
                np.testing.assert_array_equal(got.quaternion, expected.quaternion)
                self.assertEqual(got.outlier_indices, expected.outlier_indices)
                if m["robust"]:
                    self.assertLess(rotkit.geodesic_distance(got.quaternion, center), math.radians(2))
                    self.assertEqual(got.outlier_indices, list(range(40, 45)))
                    self.assertEqual(got.outliers, got.outlier_indices)  # the older name
                    self.assertEqual([i for i, f in enumerate(got.outlier_flags) if f], got.outlier_indices)
                else:
                    self.assertEqual(got.outlier_indices, [])
                    self.assertEqual(got.outlier_flags, [])
                if not m["iterative"]:
                    self.assertEqual(got.iterations, 0)

    def test_streamable_methods_match_their_accumulator(self):
        q, _ = noisy_readings(60, 0.2, seed=44)
        accumulators = {"chordal": rotkit.ChordalAccumulator, "quat-eigen": rotkit.QuaternionEigenAccumulator}
        streamable = [m["name"] for m in rotkit.mean_methods() if m["streamable"]]
        self.assertEqual(sorted(streamable), sorted(accumulators))
        for name in streamable:
            acc = accumulators[name]()
            acc.add(q)
            self.assertLess(same_rotation_quat(acc.result().quaternion, rotkit.mean(q, method=name).quaternion), 1e-13)

    def test_every_robust_loss_of_core_is_accepted(self):
        inliers, center = noisy_readings(50, math.radians(1.0), seed=45)
        q = np.vstack([inliers, rotkit.random_rotations(10, seed=46)])
        for loss in ("huber", "soft_l1", "cauchy", "arctan", "geman-mcclure", "geman_mcclure", "tukey", "tls"):
            with self.subTest(loss=loss):
                m = rotkit.robust_mean(q, loss=loss, scale_rad=math.radians(5))
                self.assertLess(rotkit.geodesic_distance(m.quaternion, center), math.radians(1.0))


class BadInput(unittest.TestCase):
    def test_errors(self):
        q = rotkit.random_rotations(5, seed=2)
        cases = [
            (lambda: rotkit.chordal_mean(np.zeros((0, 4))), ""),
            (lambda: rotkit.chordal_mean(q[0]), r"shape \(N, 4\)"),
            (lambda: rotkit.karcher_mean(q, weights=[1.0, 2.0]), "one entry per row"),
            (lambda: rotkit.karcher_mean(q, weights=[1, 1, np.nan, 1, 1]), "weight"),
            (lambda: rotkit.quaternion_eigen_mean(q, weights=np.zeros(5)), "weight"),
            (lambda: rotkit.robust_mean(q, loss="bogus"), "bogus"),
            # The library's own checks (rotkit::average::validate), naming the method and the field.
            (lambda: rotkit.robust_mean(q, scale_rad=0.0), r"^robust_mean: loss.scale .*must be finite and > 0"),
            (lambda: rotkit.robust_mean_ceres(q, scale_rad=math.inf), r"^robust_mean_ceres: loss.scale"),
            (lambda: rotkit.robust_mean(q, outlier_threshold_rad=-1.0), r"^robust_mean: outlier_threshold_rad"),
            (lambda: rotkit.robust_mean(q, loss="none"), r"^robust_mean: loss must be a robust loss"),
            (lambda: rotkit.karcher_mean(q, tolerance_rad=-1.0), r"^karcher_mean: tolerance_rad must be finite"),
            (lambda: rotkit.l1_median(q, tolerance_rad=math.nan), r"^l1_median: tolerance_rad must be finite"),
            (lambda: rotkit.mean(q, method="bogus"), r"unknown averaging method 'bogus' \(expected chordal, "),
            (lambda: rotkit.mean(q, method="tls", scale_rad=-1.0), r"^robust_mean: loss.scale"),
            (lambda: rotkit.l1_median(np.vstack([q, [np.inf, 0, 0, 0]])), r"quaternions\[5\]"),
        ]
        for call, pattern in cases:
            with self.subTest(pattern=pattern):
                with self.assertRaisesRegex(rotkit.InvalidInput, pattern):
                    call()


if __name__ == "__main__":
    unittest.main()


class RobustWeightsOnDemand(unittest.TestCase):
    # robust_weights are computed from residuals_rad and the loss when asked
    # for (the call keeps no second array): rho'(theta^2) of each reading,
    # checked against the losses' closed forms.
    def test_weights_are_the_loss_derivative_of_the_residuals(self):
        rng = np.random.default_rng(3)
        q = np.hstack([np.ones((500, 1)), 0.2 * rng.normal(size=(500, 3))])
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        c = 0.1
        for loss, weight in (("huber", lambda r: np.where(r <= c, 1.0, c / r)),
                             ("cauchy", lambda r: 1.0 / (1.0 + r * r / (c * c))),
                             ("tukey", lambda r: np.where(r <= c, (1 - r * r / (c * c)) ** 2, 0.0))):
            for r in (rotkit.robust_mean(q, loss=loss, scale_rad=c, allow_degenerate=True),
                      rotkit.mean(q, method=loss, scale_rad=c, allow_degenerate=True)):
                w = np.asarray(r.robust_weights)
                self.assertEqual(w.shape, (500,))
                np.testing.assert_allclose(w, weight(np.asarray(r.residuals_rad)), rtol=1e-12, atol=0)
        self.assertEqual(len(rotkit.mean(q, method="karcher").robust_weights), 0)
