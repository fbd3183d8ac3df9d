"""rotkit.evaluate on arrays and on files against a small numpy reference
written from the definitions (evo's APE and RPE, Umeyama's alignment in numpy's
SVD), on synthetic trajectories with a known similarity and clock offset and on
the shared TUM file (skipped with a message where it is absent)."""

import os
import tempfile
import unittest

import numpy as np

from support import rotkit

SHARED = os.environ.get("ROTKIT_SHARED_DATA_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..",
                                                               "shared", "data"))


# ---- the numpy reference ----
def quat_to_matrix(q):
    """(N, 4) w x y z -> (N, 3, 3)."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], 1)


def matrix_to_quat(r):
    """(N, 3, 3) -> (N, 4) w x y z, by the largest of the four squares."""
    out = []
    for m in r:
        t = np.trace(m)
        cands = [1 + t, 1 + 2 * m[0, 0] - t, 1 + 2 * m[1, 1] - t, 1 + 2 * m[2, 2] - t]
        k = int(np.argmax(cands))
        s = np.sqrt(cands[k]) * 2
        if k == 0:
            q = [s / 4, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
        elif k == 1:
            q = [(m[2, 1] - m[1, 2]) / s, s / 4, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
        elif k == 2:
            q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, s / 4, (m[1, 2] + m[2, 1]) / s]
        else:
            q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4]
        out.append(q)
    return np.array(out)


def poses(rotations, positions):
    t = np.tile(np.eye(4), (len(rotations), 1, 1))
    t[:, :3, :3] = rotations
    t[:, :3, 3] = positions
    return t


def angle(r):
    return np.arccos(np.clip((np.trace(r, axis1=1, axis2=2) - 1) / 2, -1, 1))


def umeyama(src, dst, with_scale):
    """Umeyama (1991) Eqs. 38-42: dst ~ c R src + t."""
    mu_s, mu_d = src.mean(0), dst.mean(0)
    a, b = src - mu_s, dst - mu_d
    cov = b.T @ a / len(src)
    u, d, vt = np.linalg.svd(cov)
    s = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        s[2, 2] = -1
    r = u @ s @ vt
    c = np.trace(np.diag(d) @ s) / (a ** 2).sum(1).mean() if with_scale else 1.0
    return r, mu_d - c * r @ mu_s, c


def stats(v):
    return {"rmse": np.sqrt(np.mean(v ** 2)), "mean": v.mean(), "median": np.median(v), "std": v.std(),
            "min": v.min(), "max": v.max(), "sse": (v ** 2).sum(), "p95": np.percentile(v, 95)}


def random_trajectory(n, rng):
    rot = [np.eye(3)]
    pos = [np.zeros(3)]
    w = np.array([0.2, -0.3, 0.4])
    v = np.array([1.0, 0, 0])
    for _ in range(n - 1):
        w = np.clip(w + 0.05 * rng.standard_normal(3), -1, 1)
        th = np.linalg.norm(w) * 0.05
        k = w / np.linalg.norm(w)
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        step = np.eye(3) + np.sin(th) * kx + (1 - np.cos(th)) * kx @ kx
        rot.append(rot[-1] @ step)
        v = v + 0.05 * rng.standard_normal(3)
        pos.append(pos[-1] + rot[-1] @ v * 0.05)
    return np.array(rot), np.array(pos)


class EvaluateArrays(unittest.TestCase):
    def setUp(self):
        rng = np.random.default_rng(3)
        self.rot, self.pos = random_trajectory(300, rng)
        self.times = 50.0 + 0.05 * np.arange(300)
        th = 0.9
        self.s_rot = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
        self.s_t = np.array([3.0, -2.0, 1.0])
        noise = 0.01 * rng.standard_normal((300, 3))
        self.est_rot = self.s_rot @ self.rot
        self.est_pos = 1.5 * (self.pos + noise) @ self.s_rot.T + self.s_t
        self.ref = {"times": self.times, "positions": self.pos, "quaternions": matrix_to_quat(self.rot)}
        self.est = {"times": self.times + 0.3, "positions": self.est_pos,
                    "quaternions": matrix_to_quat(self.est_rot)}

    def test_ape_sim3_against_numpy(self):
        res = rotkit.evaluate(self.ref, self.est, align="sim3", offset=-0.3)
        self.assertEqual(res.matched, 300)
        self.assertEqual(res.unmatched_estimate, 0)
        r, t, c = umeyama(self.est_pos, self.pos, True)
        np.testing.assert_allclose(res.alignment["rotation"], r, atol=1e-9)
        np.testing.assert_allclose(res.alignment["translation"], t, atol=1e-9)
        self.assertAlmostEqual(res.alignment["scale"], c, places=9)
        self.assertAlmostEqual(res.alignment["scale"], 1 / 1.5, places=2)
        # evo's APE: E_i = P_ref^-1 (S P_est).
        aligned = poses(r @ self.est_rot, c * self.est_pos @ r.T + t)
        e = np.linalg.inv(poses(self.rot, self.pos)) @ aligned
        translation = np.linalg.norm(e[:, :3, 3], axis=1)
        rotation = angle(e[:, :3, :3])
        full = np.linalg.norm(e - np.eye(4), axis=(1, 2))
        np.testing.assert_allclose(res.errors["translation"], translation, atol=1e-9)
        np.testing.assert_allclose(res.errors["rotation"], rotation, atol=1e-6)  # arccos near 0
        np.testing.assert_allclose(res.errors["full"], full, atol=1e-9)
        for key, value in stats(translation).items():
            self.assertAlmostEqual(res.statistics["translation"][key], value, places=9, msg=key)
        np.testing.assert_allclose(res.errors["time"], self.times)
        np.testing.assert_array_equal(res.errors["reference_index"], np.arange(300))

    def test_rpe_metres_against_numpy(self):
        res = rotkit.evaluate(self.ref, self.est, metric="rpe", delta=2.0, delta_unit="m", pairs="disjoint",
                              offset=-0.3, align="sim3")
        dist = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(self.pos, axis=0), axis=1))])
        pairs = []
        i = 0
        while True:
            later = np.flatnonzero(dist[i + 1:] - dist[i] >= 2.0)
            if not len(later):
                break
            j = i + 1 + int(later[0])
            pairs.append((i, j))
            i = j
        self.assertEqual(len(pairs), len(res.errors["rotation"]))
        r, t, c = res.alignment["rotation"], res.alignment["translation"], res.alignment["scale"]
        p = poses(r @ self.est_rot, c * self.est_pos @ r.T + t)
        q = poses(self.rot, self.pos)
        i, j = np.array(pairs).T
        e = np.linalg.inv(np.linalg.inv(q[i]) @ q[j]) @ (np.linalg.inv(p[i]) @ p[j])
        np.testing.assert_array_equal(res.errors["reference_index"], i)
        np.testing.assert_array_equal(res.errors["reference_index_2"], j)
        np.testing.assert_allclose(res.errors["translation"], np.linalg.norm(e[:, :3, 3], axis=1), atol=1e-9)

    def test_rotation_only_and_offset(self):
        b = quat_to_matrix(np.array([[np.cos(0.2), np.sin(0.2), 0, 0]]))[0]  # 0.4 rad about x
        est = {"times": self.times, "quaternions": matrix_to_quat(self.s_rot.T @ self.rot @ b.T)}
        res = rotkit.evaluate((self.times, None, matrix_to_quat(self.rot)), est, align="rotation",
                              remove_offset=True)
        self.assertFalse(res.has_positions)
        self.assertIsNone(res.statistics["translation"])
        self.assertLess(res.statistics["rotation"]["max"], 1e-6)
        self.assertAlmostEqual(res.rotation_offset["angle"], 0.4, places=6)
        np.testing.assert_allclose(res.alignment["rotation"], self.s_rot, atol=1e-6)

    def test_bad_input(self):
        with self.assertRaises(rotkit.InvalidInput):
            rotkit.evaluate(self.ref, self.est, align="se4")
        with self.assertRaises(rotkit.InvalidInput):
            rotkit.evaluate(self.ref, {"quaternions": self.est["quaternions"][:10], "times": self.times})
        late = dict(self.est, times=self.times + 1000)
        with self.assertRaisesRegex(rotkit.InvalidInput, "no pose matched"):
            rotkit.evaluate(self.ref, late)
        line = dict(self.ref, positions=np.outer(np.arange(300.0), [1, 0, 0]))
        with self.assertRaises(rotkit.DegenerateInput):
            rotkit.evaluate(line, line, align="se3")
        with self.assertRaises(rotkit.InvalidInput):
            rotkit.evaluate(self.ref, 42)


class EvaluateFiles(unittest.TestCase):
    def test_tum_and_kitti_files(self):
        rng = np.random.default_rng(5)
        rot, pos = random_trajectory(120, rng)
        q = matrix_to_quat(rot)
        times = 10 + 0.1 * np.arange(120)
        with tempfile.TemporaryDirectory() as d:
            tum = os.path.join(d, "ref.txt")
            np.savetxt(tum, np.column_stack([times, pos, q[:, 1:], q[:, :1]]), fmt="%.15g")
            kitti = os.path.join(d, "est.kitti")
            np.savetxt(kitti, np.concatenate([rot, pos[:, :, None]], axis=2).reshape(120, 12), fmt="%.15g")
            times_file = os.path.join(d, "times.txt")
            np.savetxt(times_file, times, fmt="%.15g")
            res = rotkit.evaluate(tum, kitti, estimate_format="kitti", times=times_file)
            self.assertEqual(res.matched, 120)
            self.assertLess(res.statistics["translation"]["max"], 1e-9)
            bad = os.path.join(d, "bad.txt")
            with open(bad, "w") as f:
                f.write("1 2 3\n")
            with self.assertRaisesRegex(rotkit.ParseError, "bad.txt:1:"):
                rotkit.evaluate(tum, bad)

    def test_shared_tum(self):
        gt = os.path.join(SHARED, "trajectories", "freiburg1_xyz-groundtruth.txt")
        est = os.path.join(SHARED, "trajectories", "freiburg1_xyz-rgbdslam.txt")
        if not (os.path.exists(gt) and os.path.exists(est)):
            self.skipTest("shared TUM trajectories not found under " + SHARED)
        res = rotkit.evaluate(gt, est, align="se3")
        a = np.loadtxt(gt)
        b = np.loadtxt(est)
        # associate.py in numpy: candidates within 0.01 s, greedy by |dt|.
        dt = np.abs(a[:, None, 0] - b[None, :, 0])
        i, j = np.nonzero(dt <= 0.01)
        order = np.lexsort((j, i, dt[i, j]))
        used_a, used_b, pairs = set(), set(), []
        for k in order:
            if i[k] in used_a or j[k] in used_b:
                continue
            used_a.add(i[k]); used_b.add(j[k]); pairs.append((i[k], j[k]))
        pairs.sort()
        ia, jb = np.array(pairs).T
        self.assertEqual(res.matched, len(pairs))
        r, t, _ = umeyama(b[jb, 1:4], a[ia, 1:4], False)
        err = np.linalg.norm(b[jb, 1:4] @ r.T + t - a[ia, 1:4], axis=1)
        self.assertAlmostEqual(res.statistics["translation"]["rmse"], np.sqrt(np.mean(err ** 2)), places=9)


class EvaluatePlot(unittest.TestCase):
    def test_plot_writes_a_png(self):
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            self.skipTest("matplotlib is not installed (Debian: python3-matplotlib)")
        rng = np.random.default_rng(7)
        rot, pos = random_trajectory(80, rng)
        traj = {"times": np.arange(80.0), "positions": pos, "quaternions": matrix_to_quat(rot)}
        res = rotkit.evaluate(traj, traj, metric="rpe")
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "e.png")
            res.plot(path)
            with open(path, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
            self.assertEqual(os.listdir(d), ["e.png"])


if __name__ == "__main__":
    unittest.main()
