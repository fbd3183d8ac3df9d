"""rotkit's fits in Python: exact recovery, agreement with scipy's
align_vectors, the Wahba solvers with each other and with Shuster's
covariance, outliers (RANSAC, Ceres with a Cauchy loss), bearing vectors
through OpenGV, degenerate and bad input."""

import math
import unittest

import numpy as np

from support import Rotation, angle_between, needs_scipy, rotkit

RNG = np.random.default_rng(17)
WAHBA = ("q_method", "quest", "wahba_svd", "flae")


def random_rotation_matrix(seed):
    return rotkit.matrix_from_quat(rotkit.random_rotations(1, seed=seed)[0])


def unit_rows(n):
    v = RNG.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


class PointSets(unittest.TestCase):
    def test_noise_free_recovery_including_pi(self):
        truths = [random_rotation_matrix(s) for s in range(5)]
        truths += [rotkit.exp(math.pi * np.array([0.0, 0.6, 0.8])), np.diag([-1.0, -1.0, 1.0])]
        for r in truths:
            src = RNG.normal(size=(20, 3))
            t = np.array([1.0, -2.0, 0.5])
            for fit in (rotkit.kabsch, rotkit.horn, rotkit.umeyama):
                with self.subTest(fit=fit.__name__):
                    f = fit(src, 2.0 * (src @ r.T) + t if fit is rotkit.umeyama else src @ r.T + t)
                    self.assertLess(angle_between(f.matrix, r), 1e-12)
                    self.assertAlmostEqual(np.linalg.det(f.matrix), 1.0, delta=1e-14)
                    self.assertLess(np.abs(f.translation - t).max(), 1e-11)
                    if fit is rotkit.umeyama:
                        self.assertAlmostEqual(f.scale, 2.0, delta=1e-12)
                    else:
                        self.assertIsNone(f.scale)

    @needs_scipy
    def test_kabsch_matches_scipy_align_vectors(self):
        r = random_rotation_matrix(11)
        src = RNG.normal(size=(100, 3))
        tgt = src @ r.T + 0.05 * RNG.normal(size=(100, 3))
        w = RNG.uniform(0.2, 2.0, size=100)
        f = rotkit.kabsch(src, tgt, weights=w, translation=False)
        expected, _ = Rotation.align_vectors(tgt, src, weights=w)
        self.assertLess(angle_between(f.matrix, expected.as_matrix()), 1e-12)
        # With translation: scipy on the centered sets.
        f = rotkit.kabsch(src, tgt + [3.0, 0.0, -1.0])
        expected, _ = Rotation.align_vectors(tgt - tgt.mean(axis=0), src - src.mean(axis=0))
        self.assertLess(angle_between(f.matrix, expected.as_matrix()), 1e-12)
        self.assertLess(np.abs(f.translation - ((tgt.mean(axis=0) + [3.0, 0.0, -1.0]) - f.matrix @ src.mean(axis=0))).max(),
                        1e-12)

    def test_reflection_and_coplanar_cases_are_reported(self):
        src = RNG.normal(size=(10, 3))
        mirrored = src * [1.0, 1.0, -1.0]
        f = rotkit.kabsch(src, mirrored, translation=False)
        self.assertTrue(f.reflection_fits_better)
        self.assertAlmostEqual(np.linalg.det(f.matrix), 1.0, delta=1e-14)
        planar = src.copy()
        planar[:, 2] = 0.0
        f = rotkit.kabsch(planar, planar @ random_rotation_matrix(3).T)
        self.assertTrue(f.coplanar)
        self.assertEqual(f.singular_values.shape, (3,))

    def test_covariance_matches_monte_carlo(self):
        r = random_rotation_matrix(5)
        src = RNG.normal(size=(30, 3))
        sigma = 0.01
        errors, predicted = [], None
        for _ in range(2000):
            tgt = src @ r.T + sigma * RNG.normal(size=src.shape)
            f = rotkit.kabsch(src, tgt, weights=np.full(30, sigma ** -2), inverse_variances=True)
            errors.append(rotkit.log(r.T @ f.matrix))  # e with R_hat = R exp(e); sign irrelevant for the covariance
            predicted = f.covariance
        empirical = np.cov(np.array(errors).T)
        self.assertLess(np.abs(np.diag(empirical) / np.diag(predicted) - 1).max(), 0.1)


class Wahba(unittest.TestCase):
    @needs_scipy
    def test_solvers_agree_with_each_other_and_scipy(self):
        for trial in range(20):
            r = random_rotation_matrix(100 + trial)
            if trial % 5 == 0:
                r = rotkit.exp(math.pi * unit_rows(1)[0])  # angle exactly pi
            n = 3 + trial
            src = unit_rows(n)
            tgt = src @ r.T + 0.02 * RNG.normal(size=(n, 3))
            tgt /= np.linalg.norm(tgt, axis=1, keepdims=True)
            w = RNG.uniform(0.5, 2.0, size=n)
            expected, _ = Rotation.align_vectors(tgt, src, weights=w)
            for name in WAHBA:
                with self.subTest(solver=name, trial=trial):
                    f = getattr(rotkit, name)(src, tgt, weights=w)
                    self.assertLess(angle_between(f.matrix, expected.as_matrix()), 1e-10)
                    self.assertIsNone(f.translation)
                    self.assertEqual(f.method, {"q_method": "q-method", "wahba_svd": "svd"}.get(name, name))

    def test_anti_parallel_vectors_give_a_pi_rotation(self):
        src = np.array([[1.0, 0, 0], [0, 1.0, 0]])
        for name in WAHBA:
            f = getattr(rotkit, name)(src, -src)
            with self.subTest(solver=name):
                self.assertLess(angle_between(f.matrix, np.diag([-1.0, -1.0, 1.0])), 1e-12)

    def test_covariance_is_shusters_with_inverse_variance_weights(self):
        src = unit_rows(6)
        sigmas = np.array([0.001, 0.002, 0.001, 0.003, 0.002, 0.001])
        f = rotkit.quest(src, src, weights=sigmas ** -2, inverse_variances=True)
        p = np.linalg.inv(sum((np.eye(3) - np.outer(s, s)) / sg ** 2 for s, sg in zip(src, sigmas)))
        self.assertLess(np.abs(f.covariance - p).max() / np.abs(p).max(), 1e-10)
        self.assertLess(np.abs(rotkit.attitude_covariance(src, sigmas) - p).max() / np.abs(p).max(), 1e-10)

    def test_parallel_directions_are_degenerate(self):
        src = np.array([[1.0, 0, 0], [2.0, 0, 0], [-3.0, 0, 0]])
        for name in WAHBA:
            with self.subTest(solver=name):
                with self.assertRaisesRegex(rotkit.DegenerateInput, "non-parallel"):
                    getattr(rotkit, name)(src, src)


class Outliers(unittest.TestCase):
    def setUp(self):
        self.r = random_rotation_matrix(21)
        self.t = np.array([0.3, -0.1, 2.0])
        self.src = RNG.uniform(-1, 1, size=(100, 3))
        self.tgt = self.src @ self.r.T + self.t + 1e-3 * RNG.normal(size=(100, 3))
        self.bad = RNG.choice(100, size=35, replace=False)
        self.tgt[self.bad] = RNG.uniform(-3, 3, size=(35, 3))

    def test_ransac_finds_the_inliers(self):
        f = rotkit.ransac_point_cloud(self.src, self.tgt, threshold=0.01)
        self.assertLess(angle_between(f.matrix, self.r), 1e-2)
        self.assertFalse(set(f.inliers) & set(self.bad.tolist()))
        self.assertGreaterEqual(len(f.inliers), 60)

    def test_ceres_with_a_cauchy_loss_survives_outliers(self):
        plain = rotkit.kabsch(self.src, self.tgt)
        robust = rotkit.ceres_fit(self.src, self.tgt, loss="cauchy:0.01")
        self.assertGreater(angle_between(plain.matrix, self.r), 0.05)
        self.assertLess(angle_between(robust.matrix, self.r), 2e-3)
        self.assertEqual(robust.method, "ceres")
        self.assertEqual(robust.covariance.shape, (3, 3))
        # Both manifolds reach the same optimum.
        other = rotkit.ceres_fit(self.src, self.tgt, loss="cauchy:0.01", manifold="eigen-quaternion")
        self.assertLess(angle_between(other.matrix, robust.matrix), 1e-8)
        refined = rotkit.refine_rotation(self.src, self.tgt, plain, loss="huber:0.01")
        self.assertLess(angle_between(refined.matrix, self.r), 5e-3)

    def test_ceres_takes_every_core_loss(self):
        # Started from RANSAC's answer (the redescending losses are local),
        # each loss keeps the outliers out: far better than least squares.
        plain = rotkit.kabsch(self.src, self.tgt)
        start = rotkit.ransac_point_cloud(self.src, self.tgt, threshold=0.01)
        for loss in ("huber", "soft_l1", "cauchy", "arctan", "geman-mcclure", "tukey", "tls"):
            with self.subTest(loss=loss):
                f = rotkit.refine_rotation(self.src, self.tgt, start, loss=loss + ":0.01")
                self.assertLess(angle_between(f.matrix, self.r),
                                0.1 * angle_between(plain.matrix, self.r))
                self.assertFalse(set(f.inliers) & set(self.bad.tolist()))


class Bearings(unittest.TestCase):
    def test_rotation_only_and_eigensolver_recover_the_rotation(self):
        r = rotkit.exp(np.array([0.1, -0.2, 0.15]))
        points = RNG.uniform(-2, 2, size=(40, 3)) + [0.0, 0.0, 6.0]
        src = points / np.linalg.norm(points, axis=1, keepdims=True)
        tgt = src @ r.T
        f = rotkit.bearing_rotation_only(src, tgt)
        self.assertLess(angle_between(f.matrix, r), 1e-10)
        # A translating camera: target bearings of the moved points, seen all
        # around (a narrow field of view leaves the eigensolver its
        # rotation-translation ambiguity), started near the answer (it is local).
        around = unit_rows(50) * RNG.uniform(4.0, 8.0, size=(50, 1))
        t = np.array([0.3, 0.0, 0.1])
        moved = around @ r.T + t
        f = rotkit.bearing_eigensolver(around / np.linalg.norm(around, axis=1, keepdims=True),
                                       moved / np.linalg.norm(moved, axis=1, keepdims=True),
                                       initial_rotation=r @ rotkit.exp(np.array([0.05, -0.03, 0.02])))
        self.assertLess(angle_between(f.matrix, r), 1e-6)
        self.assertGreater(abs(f.translation @ t) / np.linalg.norm(t), 1 - 1e-6)
        # The eigensolver's own fields: M's eigenvalues (descending, the
        # smallest ~0 on noise-free data) and the starts run.
        ev = f.epipolar_eigenvalues
        self.assertTrue(ev[0] >= ev[1] >= ev[2])
        self.assertLess(abs(ev[2]), 1e-9 * ev[0])
        self.assertEqual(f.starts, 7)
        self.assertEqual(f.iterations, 0)
        f = rotkit.ransac_rotation_only(src, tgt, threshold=1e-4)
        self.assertLess(angle_between(f.matrix, r), 1e-10)


class BadInput(unittest.TestCase):
    def test_errors_say_what(self):
        p = RNG.normal(size=(5, 3))
        cases = [
            (lambda: rotkit.kabsch(p, p[:4]), "source has 5 rows and target 4"),
            (lambda: rotkit.kabsch(p[:, :2], p[:, :2]), r"source must have shape \(3,\) or \(N, 3\)"),
            (lambda: rotkit.kabsch(p[0], p[0]), r"shape \(N, 3\)"),
            (lambda: rotkit.kabsch(np.vstack([p, [np.nan, 0, 0]]), np.vstack([p, [0, 0, 0]])), "not finite"),
            (lambda: rotkit.kabsch(p, p, weights=[1, 1, 0, 1, 1]), "weight 2"),
            (lambda: rotkit.quest(p, p, weights=[1, 2]), "one entry per row"),
            (lambda: rotkit.q_method(np.zeros((3, 3)), p[:3]), "zero vector"),
            (lambda: rotkit.ceres_fit(p, p, loss="cauchy"), "cauchy"),
            (lambda: rotkit.ceres_fit(p, p, manifold="lie"), "manifold must be"),
            (lambda: rotkit.ransac_point_cloud(p, p, threshold=-1), "threshold must be finite and > 0"),
            # Validated by the library (InvalidInput naming the field).
            (lambda: rotkit.ransac_point_cloud(p, p, probability=1.0), "probability must be in"),
            (lambda: rotkit.ransac_rotation_only(p, p, max_iterations=0), "max_iterations must be >= 1"),
            (lambda: rotkit.ceres_fit(p, p, inlier_threshold=-1.0), "inlier_threshold must be finite and >= 0"),
            (lambda: rotkit.ceres_fit(p, p, max_iterations=0), "max_iterations must be >= 1"),
            (lambda: rotkit.kabsch(p, p, degeneracy_tolerance=float("nan")), "degeneracy_tolerance must be"),
            (lambda: rotkit.quest(p, p, max_newton_iterations=0), "max_newton_iterations must be >= 1"),
            (lambda: rotkit.kabsch(np.zeros((0, 3)), np.zeros((0, 3))), "no correspondences"),
        ]
        for call, pattern in cases:
            with self.subTest(pattern=pattern):
                with self.assertRaisesRegex(rotkit.InvalidInput, pattern):
                    call()
        line = np.outer(np.arange(5.0), [1.0, 2.0, 3.0])
        with self.assertRaisesRegex(rotkit.DegenerateInput, "collinear"):
            rotkit.kabsch(line, line)


if __name__ == "__main__":
    unittest.main()
