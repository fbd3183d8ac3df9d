"""One meaning of ``.rotation`` across result types (issue 17, item 11), the
inlier statistics of robust means (item 8) and the one input-tolerance rule
of the readers (item 3)."""

import math
import os
import tempfile
import unittest

import numpy as np

from support import rotkit


def angle(q1, q2):
    """Geodesic angle between two wxyz quaternions (sign-blind)."""
    return 2 * math.acos(min(1.0, abs(float(np.dot(q1, q2)))))


class RotationMeaning(unittest.TestCase):
    def setUp(self):
        self.q = rotkit.perturb_gaussian(np.tile(rotkit.quat_from_rotvec([0.3, -0.2, 0.5]), (40, 1)),
                                         math.radians(1), seed=3)
        rng = np.random.default_rng(4)
        self.src = rng.normal(size=(30, 3))
        self.R = rotkit.matrix_from_quat(rotkit.quat_from_rotvec([0.1, 0.7, -0.4]))
        self.fit = rotkit.kabsch(self.src, self.src @ self.R.T + [1, 2, 3])

    def test_rotation_is_a_rotkit_rotation_for_means_and_fits(self):
        m = rotkit.karcher_mean(self.q)
        for result in (m, self.fit):
            self.assertIsInstance(result.rotation, rotkit.Rotation)
            # .matrix and .quaternion beside it say the same rotation.
            np.testing.assert_allclose(result.rotation.as_matrix(), result.matrix, atol=1e-15)
            np.testing.assert_allclose(rotkit.matrix_from_quat(result.quaternion("wxyz")), result.matrix, atol=1e-15)
        np.testing.assert_allclose(self.fit.matrix, self.R, atol=1e-12)
        self.assertLess(np.abs(self.fit.rotation.as_matrix() - self.R).max(), 1e-12)

    def test_quaternion_follows_the_order_and_can_be_asked_in_another(self):
        a = rotkit.karcher_mean(self.q)
        b = rotkit.karcher_mean(self.q[:, [1, 2, 3, 0]], order="xyzw")
        self.assertEqual((a.order, b.order), ("wxyz", "xyzw"))
        np.testing.assert_array_equal(b.quaternion, b.quaternion("xyzw"))
        np.testing.assert_allclose(b.quaternion("wxyz"), a.quaternion, atol=1e-15)
        np.testing.assert_allclose(a.quaternion("xyzw"), a.quaternion[[1, 2, 3, 0]], atol=0)
        self.assertGreaterEqual(a.quaternion[0], 0.0)  # canonical
        # Fits: wxyz, as before; the array still reads as one.
        f = self.fit.quaternion
        self.assertEqual(np.asarray(f).shape, (4,))
        np.testing.assert_array_equal(f("xyzw"), np.asarray(f)[[1, 2, 3, 0]])
        self.assertLess(angle(f, rotkit.quat_from_matrix(self.R)), 1e-12)
        # The same rotation, whatever the accessor.
        self.assertLess(angle(self.fit.rotation.as_quat(scalar_first=True), f), 1e-15)
        with self.assertRaises(rotkit.InvalidInput):
            a.quaternion("zyxw")

    def test_printing_respects_the_order(self):
        b = rotkit.karcher_mean(self.q[:, [1, 2, 3, 0]], order="xyzw")
        text = repr(b)
        self.assertIn("xyzw", text)
        self.assertNotIn("wxyz", text)
        # Every printed component reads back as the exact double.
        inside = text[text.index("[") + 1:text.index("]")]
        printed = [float(v) for v in inside.split(",")]
        np.testing.assert_array_equal(printed, b.quaternion)
        self.assertIn("wxyz", repr(rotkit.karcher_mean(self.q)))
        self.assertIn("wxyz", repr(self.fit))

    def test_quaternion_is_read_only_and_pickles(self):
        import pickle
        m = rotkit.karcher_mean(self.q)
        with self.assertRaises(ValueError):
            m.quaternion[0] = 2.0
        back = pickle.loads(pickle.dumps(m.quaternion))
        np.testing.assert_array_equal(back, m.quaternion)
        self.assertEqual(back.order, "wxyz")


class InlierStatistics(unittest.TestCase):
    def test_robust_means_report_their_inliers_beside_all_readings(self):
        truth = rotkit.quat_from_rotvec([0.2, 0.1, -0.3])
        q = rotkit.perturb_gaussian(np.tile(truth, (100, 1)), math.radians(0.5), seed=7)
        outliers = [4, 30, 31, 77]
        q[outliers] = rotkit.random_rotations(len(outliers), seed=8)
        m = rotkit.robust_mean(q, loss="cauchy", scale_rad=math.radians(2))
        self.assertEqual(sorted(m.outlier_indices), outliers)
        self.assertEqual(m.inlier_count, 96)
        keep = np.setdiff1d(np.arange(100), outliers)
        e = rotkit.log_quat(rotkit.between(np.tile(m.quaternion("wxyz"), (100, 1)), q))[keep]
        self.assertAlmostEqual(m.inlier_rms_residual_rad, math.sqrt(np.mean(np.sum(e * e, axis=1))), delta=1e-12)
        self.assertAlmostEqual(m.inlier_max_residual_rad, float(np.max(np.linalg.norm(e, axis=1))), delta=1e-12)
        np.testing.assert_allclose(m.inlier_scatter_covariance, e.T @ e / len(keep), atol=1e-15)
        self.assertGreater(m.rms_residual_rad, 10 * m.inlier_rms_residual_rad)
        plain = rotkit.karcher_mean(q, allow_degenerate=True)
        self.assertIsNone(plain.inlier_count)
        self.assertIsNone(plain.inlier_rms_residual_rad)
        self.assertIsNone(plain.inlier_scatter_covariance)


class ReaderTolerance(unittest.TestCase):
    def test_read_rotations_follows_the_tolerance_rule(self):
        rows = "1,0,0,0\n0.8,0.6001,0,0\n"  # the second off unit norm by 8e-5 (four decimals)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "q.csv")
            with open(path, "w") as f:
                f.write(rows)
            with self.assertRaises(rotkit.ParseError) as refused:
                rotkit.read_rotations(path)
            self.assertIn("q.csv:2:", str(refused.exception))
            got = rotkit.read_rotations(path, tolerance=1e-3)
            self.assertEqual(got["quaternions"].shape, (2, 4))
            np.testing.assert_allclose(np.linalg.norm(got["quaternions"], axis=1), 1.0, atol=1e-15)
            np.testing.assert_allclose(got["quaternions"][1], np.array([0.8, 0.6001, 0, 0]) / math.hypot(0.8, 0.6001),
                                       atol=1e-15)
            lenient = rotkit.read_rotations(path, lenient=True)
            self.assertEqual((lenient["quaternions"].shape[0], lenient["skipped"]), (1, 1))
            with self.assertRaises(rotkit.InvalidInput):
                rotkit.read_rotations(path, tolerance=-1.0)
        # The means take the same rule under the same name and default.
        q = np.array([[1, 0, 0, 0], [0.8, 0.6001, 0, 0]])
        with self.assertRaises(rotkit.InvalidInput):
            rotkit.karcher_mean(q)
        self.assertEqual(rotkit.karcher_mean(q, tolerance=1e-3).count, 2)

    def test_average_graph_follows_the_same_rule(self):
        edges = np.array([[1.0, 0, 0, 0], [0.8, 0.6001, 0, 0]])  # the second 8e-5 off unit norm
        with self.assertRaises(rotkit.InvalidInput) as refused:
            rotkit.average_graph([0, 1], [1, 2], edges, method="spanning-tree")
        self.assertIn("quaternions[1]", str(refused.exception))
        g = rotkit.average_graph([0, 1], [1, 2], edges, method="spanning-tree", tolerance=1e-3)
        np.testing.assert_allclose(np.linalg.norm(g.quaternions, axis=1), 1.0, atol=1e-15)
        expected = np.array([0.8, 0.6001, 0, 0]) / math.hypot(0.8, 0.6001)
        self.assertLess(angle(g.quaternions[2], expected), 1e-12)  # view 2 = view 1 * edge 1, view 1 = identity


if __name__ == "__main__":
    unittest.main()
