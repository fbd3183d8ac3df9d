"""Python without copies (issue 13): a float64 C-contiguous (N, 4) array is
read in place by the means and the accumulators, in either quaternion order;
other dtypes and layouts are converted once; and the answers are the same
whatever the layout.

Peak memory is measured in a fresh interpreter per function (VmHWM of
/proc/self/status, the resident high-water mark: it sees C++ allocations,
which tracemalloc does not), as the growth over the resident size just before
the call, with the input already made. The bound: 0.2 times the input (issue
13: a peak of at most 1.2 times the input) plus a fixed 3 MB (allocator
slack); a copy of the input (1.0 times) cannot fit. A mean of readings read in
place stores no per-reading doubles during the call: residuals_rad (and the
robust means' robust_weights and outlier_indices) are computed when first
asked for, after the call; the accumulators and point fits have no such arrays.
"""

import json
import os
import subprocess
import sys
import unittest

import numpy as np

from support import rotkit, same_rotation_quat

ROWS = 250_000  # 8 MB of float64 quaternions: a copy (8 MB) is far above the 0.2 x 8 + 3 MB allowance
FIXED_MB = 3.0

CHILD = r"""
import json, sys, numpy as np, rotkit

def vm(key):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1]) * 1024
    raise RuntimeError(key)

def reset_peak():
    # Linux >= 4.0: writing 5 to clear_refs resets VmHWM to the current RSS.
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False

name, order, layout, rows = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
rng = np.random.default_rng(1)
q = 0.01 * rng.normal(size=(rows, 4))
q[:, 0] += 1.0  # clustered readings (about a degree): every mean is unique
q /= np.linalg.norm(q, axis=1, keepdims=True)
if layout == "fortran":
    q = np.asfortranarray(q)
inputs = q.nbytes
if name.startswith("fit."):
    # Point fits: two (N, 3) float64 C-order arrays, the quaternions dropped.
    rows3 = rows * 4 // 3  # the same 8 MB per array as the quaternions
    src = rng.normal(size=(rows3, 3))
    angle = 0.3
    rot = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    tgt = src @ rot.T + 0.01 * rng.normal(size=src.shape) + np.array([1.0, 2.0, 3.0])
    if layout == "fortran":
        src, tgt = np.asfortranarray(src), np.asfortranarray(tgt)
    del q
    q = None
    inputs = src.nbytes + tgt.nbytes
calls = {
    "chordal_mean": lambda: rotkit.chordal_mean(q, order=order),
    "quaternion_eigen_mean": lambda: rotkit.quaternion_eigen_mean(q, order=order),
    "nlerp_mean": lambda: rotkit.nlerp_mean(q, order=order),
    "karcher_mean": lambda: rotkit.karcher_mean(q, order=order),
    "l1_median": lambda: rotkit.l1_median(q, order=order),
    "robust_mean": lambda: rotkit.robust_mean(q, order=order),
    "mean": lambda: rotkit.mean(q, method="huber", order=order),
    "ChordalAccumulator.add": lambda: rotkit.ChordalAccumulator().add(q, order=order),
    "QuaternionEigenAccumulator.add": lambda: rotkit.QuaternionEigenAccumulator().add(q, order=order),
    "fit.kabsch": lambda: rotkit.kabsch(src, tgt),
    "fit.horn": lambda: rotkit.horn(src, tgt),
    "fit.umeyama": lambda: rotkit.umeyama(src, tgt),
    "fit.q_method": lambda: rotkit.q_method(src, tgt),
    "fit.quest": lambda: rotkit.quest(src, tgt),
}
call = calls[name]
rotkit.chordal_mean(np.array([[1.0, 0, 0, 0]] * 100), order="wxyz")
before = vm("VmRSS")
resettable = reset_peak()
r = call()
peak = vm("VmHWM")
print(json.dumps({"input": inputs, "growth": peak - before, "resettable": resettable}))
"""


def peak_of(name, order="wxyz", layout="c"):
    env = dict(os.environ)
    out = subprocess.run([sys.executable, "-c", CHILD, name, order, layout, str(ROWS)], env=env,
                         capture_output=True, text=True, timeout=300)
    if out.returncode != 0:
        raise AssertionError(f"{name}: child failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


SANITIZED = "LD_PRELOAD" in os.environ and "asan" in os.environ.get("LD_PRELOAD", "")


@unittest.skipUnless(os.path.exists("/proc/self/clear_refs"), "needs Linux /proc (VmHWM and clear_refs)")
@unittest.skipIf(SANITIZED, "AddressSanitizer's shadow memory and quarantine hide the program's own peak")
class PeakMemory(unittest.TestCase):
    def check(self, name, order="wxyz", layout="c", copies_allowed=0.0):
        m = peak_of(name, order, layout)
        if not m["resettable"]:
            self.skipTest("cannot reset VmHWM (/proc/self/clear_refs)")
        budget = (0.2 + copies_allowed) * m["input"] + FIXED_MB * 2**20
        self.assertLessEqual(
            m["growth"], budget,
            f"{name} ({order}, {layout}): peak grew by {m['growth'] / 2**20:.1f} MB for a "
            f"{m['input'] / 2**20:.1f} MB input (budget {budget / 2**20:.1f} MB)")
        return m

    def test_means_read_float64_rows_in_place_in_either_order(self):
        cases = [(name, "wxyz") for name in ("chordal_mean", "quaternion_eigen_mean", "nlerp_mean", "karcher_mean",
                                              "l1_median", "robust_mean", "mean")]
        cases += [("karcher_mean", "xyzw"), ("chordal_mean", "xyzw")]
        for name, order in cases:
            with self.subTest(name=name, order=order):
                self.check(name, order)

    def test_accumulators_add_in_place(self):
        for name in ("ChordalAccumulator.add", "QuaternionEigenAccumulator.add"):
            with self.subTest(name=name):
                self.check(name)

    def test_fits_read_float64_points_in_place(self):
        # The fits take estimate::PointsView: (N, 3) float64 C order is read
        # where it lies; neither point set is copied.
        for name in ("fit.kabsch", "fit.horn", "fit.umeyama", "fit.q_method", "fit.quest"):
            with self.subTest(name=name):
                self.check(name)
        # Fortran order: each array converted once.
        self.check("fit.kabsch", layout="fortran", copies_allowed=1.0)

    def test_another_layout_is_converted_once(self):
        # Fortran order: one C-contiguous copy (1.0 times the input), freed
        # after the call, which therefore stores residuals_rad itself (0.25).
        self.check("karcher_mean", layout="fortran", copies_allowed=1.25)
        # The accumulators convert a block of rows at a time: no copy at all.
        self.check("ChordalAccumulator.add", layout="fortran")


def clustered(n, seed, sigma=0.03):
    """Noisy readings of one rotation (random signs): every mean is unique."""
    rng = np.random.default_rng(seed)
    center = rotkit.random_rotations(1, seed=seed)[0]
    q = rotkit.perturb_gaussian(np.tile(center, (n, 1)), sigma, seed=seed + 1)
    return q * np.where(rng.random(n) < 0.5, -1.0, 1.0)[:, None]


MEANS = ("chordal_mean", "quaternion_eigen_mean", "nlerp_mean", "karcher_mean", "l1_median", "robust_mean")
FIELDS = ("count", "total_weight", "effective_count", "rms_residual_rad", "median_residual_rad", "max_residual_rad",
          "iterations", "converged", "unique", "eigengap", "enclosing_radius_rad", "within_uniqueness_ball")


def same_result(test, a, b, tol, what):
    test.assertLessEqual(same_rotation_quat(a.quaternion, b.quaternion), tol, what)
    for field in FIELDS:
        x, y = getattr(a, field), getattr(b, field)
        if isinstance(x, float) and isinstance(y, float):
            test.assertAlmostEqual(x, y, delta=tol * max(1.0, abs(x)), msg=f"{what}: {field}")
        else:
            test.assertEqual(x, y, f"{what}: {field}")
    for field in ("residuals_rad", "scatter_covariance", "mean_covariance", "robust_weights"):
        x, y = getattr(a, field), getattr(b, field)
        if x is None or y is None:
            test.assertIs(x, y, f"{what}: {field}")
        else:
            test.assertLessEqual(np.abs(np.asarray(x) - np.asarray(y)).max(initial=0.0), tol, f"{what}: {field}")
    test.assertEqual(list(a.outlier_indices), list(b.outlier_indices), what)


class SameAnswerInEveryLayout(unittest.TestCase):
    """float64 C-contiguous (read in place), Fortran order, strided views,
    negative strides, float32 and integers (converted once): the same answer;
    and wxyz rows (read through the isometry of rows.h) agree with xyzw rows
    (read as Eigen's storage) to rounding."""

    def test_layouts_and_dtypes_give_identical_results(self):
        q = clustered(300, seed=2)
        w = np.random.default_rng(3).uniform(0.5, 2.0, size=len(q))
        wide = np.zeros((len(q), 9))
        wide[:, ::2][:, :4] = q  # a strided view: every other column
        variants = {
            "fortran": np.asfortranarray(q),
            "strided": wide[:, ::2][:, :4],
            "reversed rows": q[::-1][::-1],
            "list": q.tolist(),
        }
        for name in MEANS:
            f = getattr(rotkit, name)
            reference = f(q, w)
            for label, variant in variants.items():
                with self.subTest(mean=name, layout=label):
                    same_result(self, f(variant, w), reference, 0.0, f"{name} {label}")

    def test_float32_and_integers_equal_their_float64_values(self):
        q32 = clustered(200, seed=4).astype(np.float32)
        ints = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [0, 0, 0, -1]] * 10)
        for name in MEANS:
            f = getattr(rotkit, name)
            with self.subTest(mean=name, dtype="float32"):
                same_result(self, f(q32, tolerance=1e-6), f(q32.astype(np.float64), tolerance=1e-6), 0.0, name)
            for dtype in (np.int64, np.int32, np.uint8):
                with self.subTest(mean=name, dtype=dtype.__name__):
                    a = ints.astype(dtype) if dtype is not np.uint8 else np.abs(ints).astype(dtype)
                    same_result(self, f(a, allow_degenerate=True), f(a.astype(np.float64), allow_degenerate=True),
                                0.0, name)

    def test_wxyz_rows_read_in_place_agree_with_xyzw_rows(self):
        for seed, spread in ((5, 0.05), (6, 1.0)):  # clustered, and spread widely (not unique: allowed)
            rng = np.random.default_rng(seed)
            q = clustered(400, seed, sigma=spread)
            w = rng.uniform(0.5, 2.0, size=len(q))
            xyzw = np.ascontiguousarray(q[:, [1, 2, 3, 0]])
            # Ceres' solver is not itself invariant (Jacobi scaling), but its
            # answer, polished to the same minimum, is.
            for name in MEANS + ("robust_mean_ceres",):
                f = getattr(rotkit, name)
                with self.subTest(mean=name, spread=spread):
                    a = f(q, w, order="wxyz", allow_degenerate=True)
                    b = f(xyzw, w, order="xyzw", allow_degenerate=True)
                    self.assertLess(same_rotation_quat(a.quaternion, b.quaternion[[3, 0, 1, 2]]), 1e-12)
                    b_as_wxyz = f(xyzw, w, order="xyzw", allow_degenerate=True)
                    for field in ("scatter_covariance", "mean_covariance"):
                        x, y = getattr(a, field), getattr(b_as_wxyz, field)
                        if x is None:
                            self.assertIsNone(y)
                            continue
                        self.assertLess(np.abs(x - y).max(), 1e-12 * max(1.0, np.abs(y).max()), field)
                    self.assertLess(np.abs(a.residuals_rad - b.residuals_rad).max(), 1e-12)
                    self.assertEqual(a.unique, b.unique)
                    self.assertEqual(list(a.outlier_indices), list(b.outlier_indices))
                    self.assertAlmostEqual(a.eigengap, b.eigengap, delta=1e-12)

    def test_registry_mean_in_place_matches_the_named_function(self):
        q = clustered(150, seed=7)
        for method, f in (("chordal", rotkit.chordal_mean), ("karcher", rotkit.karcher_mean),
                          ("l1", rotkit.l1_median), ("huber", rotkit.robust_mean), ("nlerp", rotkit.nlerp_mean)):
            with self.subTest(method=method):
                same_result(self, rotkit.mean(q, method=method), f(q), 0.0, method)

    def test_the_callers_array_is_never_written(self):
        # Rows within the tolerance but not unit to rounding are normalized into
        # rotkit's own copy; the caller's array keeps its values.
        q = clustered(50, seed=8) * (1 + 1e-8)
        before = q.copy()
        m = rotkit.karcher_mean(q)
        self.assertTrue(np.array_equal(q, before))
        self.assertLess(same_rotation_quat(m.quaternion, rotkit.karcher_mean(q / np.linalg.norm(q, axis=1)[:, None]).quaternion),
                        1e-15)
        q.flags.writeable = False  # a read-only array is read in place too
        rotkit.chordal_mean(q)

    def test_misaligned_buffer_is_read_correctly(self):
        # A float64 view starting 8 bytes into a buffer: not aligned for Eigen, copied once.
        q = clustered(64, seed=9)
        raw = np.zeros(q.size + 1)
        shifted = raw[1:].reshape(q.shape)
        shifted[:] = q
        for name in MEANS:
            f = getattr(rotkit, name)
            with self.subTest(mean=name):
                same_result(self, f(shifted), f(q), 1e-14, name)  # a copy in Eigen order: rounding apart

    def test_accumulator_add_in_blocks_equals_add_of_the_float64_array(self):
        # Other dtypes and layouts are converted 16384 rows at a time: the same
        # sums, bit for bit, and a bad row beyond the first block is named by
        # its index in the whole array, and adds nothing.
        q = clustered(40000, seed=11)
        w = np.random.default_rng(12).uniform(0.5, 2.0, size=len(q))
        for cls in (rotkit.ChordalAccumulator, rotkit.QuaternionEigenAccumulator):
            reference = cls()
            reference.add(q, w)
            for label, variant in (("fortran", np.asfortranarray(q)), ("strided", np.repeat(q, 2, axis=0)[::2])):
                with self.subTest(cls=cls.__name__, layout=label):
                    a = cls()
                    a.add(variant, w)
                    self.assertEqual(a.state, reference.state)
            q32 = q.astype(np.float32)
            a, b = cls(), cls()
            a.add(q32, w)
            b.add(q32.astype(np.float64), w)
            self.assertEqual(a.state, b.state)
            bad = np.asfortranarray(q.copy())
            bad[20000] = [2.0, 0, 0, 0]
            a = cls()
            with self.assertRaisesRegex(rotkit.InvalidInput, r"quaternions\[20000\]"):
                a.add(bad)
            self.assertEqual(a.count, 0)

    def test_residuals_are_a_read_only_view_that_keeps_the_result(self):
        q = clustered(20, seed=10)
        residuals = rotkit.karcher_mean(q).residuals_rad  # the result itself is gone
        self.assertEqual(residuals.shape, (20,))
        self.assertFalse(residuals.flags.writeable)
        expected = rotkit.karcher_mean(q).residuals_rad
        self.assertTrue(np.array_equal(residuals, expected))


class ResidualsOnDemand(unittest.TestCase):
    # Arrays read in place: the call stores no residuals; residuals_rad is
    # computed from the readings and the rotation when asked for. Above 4096
    # readings the median comes from histogram bins (the samples of its bin
    # recomputed): it must still be the median of these residuals, exactly.
    def test_residuals_rad_are_the_angles_to_each_reading(self):
        from scipy.spatial.transform import Rotation
        q = clustered(5000, seed=21, sigma=0.2)
        q[::50] = rotkit.random_rotations(100, seed=5)  # 2% far readings: outliers of the robust means
        xyzw = np.ascontiguousarray(q[:, [1, 2, 3, 0]])
        for method in ("karcher", "l1", "nlerp", "huber", "tukey"):
            for order, rows in (("wxyz", q), ("xyzw", xyzw)):
                with self.subTest(method=method, order=order):
                    r = rotkit.mean(rows, method=method, order=order, allow_degenerate=True)
                    m = r.quaternion(order="xyzw")
                    expected = (Rotation.from_quat(m).inv() * Rotation.from_quat(xyzw)).magnitude()
                    got = r.residuals_rad
                    self.assertEqual(got.shape, (5000,))
                    self.assertLess(np.abs(got - expected).max(), 1e-12)
                    self.assertEqual(r.median_residual_rad, np.median(got))  # exact
                    self.assertEqual(r.max_residual_rad, got.max())
                    self.assertTrue(np.shares_memory(r.residuals_rad, got))  # computed once, then kept
                    # A Fortran copy (the same doubles, converted once) has them
                    # stored by the call: the same numbers, bitwise.
                    stored = rotkit.mean(np.asfortranarray(rows), method=method, order=order, allow_degenerate=True)
                    np.testing.assert_array_equal(stored.residuals_rad, got)
                    self.assertEqual(stored.median_residual_rad, r.median_residual_rad)
                    if method in ("huber", "tukey"):
                        self.assertEqual(r.outlier_indices, stored.outlier_indices)
                        self.assertEqual(r.outlier_indices, [i for i, f in enumerate(r.outlier_flags) if f])
                        self.assertGreater(len(r.outlier_indices), 0)
                        np.testing.assert_array_equal(r.robust_weights, stored.robust_weights)


if __name__ == "__main__":
    unittest.main()
