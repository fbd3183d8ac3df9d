"""rotkit.register in Python: bad input raises the library's message, every
argument type is checked; with the registration library merged (branches
reg-icp, reg-global, reg-formats) the known transform is recovered from arrays
and files, the answers equal the command line's (same options) to 1e-12, and
the call releases the GIL."""

import json
import math
import os
import subprocess
import tempfile
import threading
import time
import unittest

import numpy as np

from support import angle_between, rotkit

CLI = os.environ.get("ROTKIT_CLI")
needs_cli = unittest.skipUnless(CLI, "ROTKIT_CLI (the built command line) is not set")


def surface(side=30, seed=7):
    """A smooth, asymmetric height field over [-1, 1]^2 (jittered grid): all
    six directions of a rigid motion are constrained (as tests/cli/test_register.cpp)."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(side), np.arange(side), indexing="ij")
    step = 2.0 / (side - 1)
    x = -1.0 + step * (i + rng.uniform(-0.3, 0.3, i.shape))
    y = -1.0 + step * (j + rng.uniform(-0.3, 0.3, j.shape))
    z = 0.25 * np.sin(2.1 * x + 0.3) * np.cos(1.7 * y) + 0.15 * x * y + 0.1 * x * x - 0.05 * y ** 3
    return np.ascontiguousarray(np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1))


def rotation_about(deg, axis):
    axis = np.asarray(axis, float)
    return rotkit.exp(math.radians(deg) * axis / np.linalg.norm(axis))


TRUTH_R = rotation_about(6.0, [0.3, -0.5, 0.8])
TRUTH_T = np.array([0.04, -0.03, 0.02])


def write_xyz(path, points):
    np.savetxt(path, points, fmt="%.17g")


def call(*args, **kwargs):
    """rotkit.register."""
    return rotkit.register(*args, **kwargs)


class BadInput(unittest.TestCase):
    """Refused before any registration runs: no library implementation needed."""

    @classmethod
    def setUpClass(cls):
        cls.src = surface(8)
        cls.tgt = cls.src @ TRUTH_R.T + TRUTH_T

    def refuses(self, pattern, *args, error=rotkit.InvalidInput, **kwargs):
        with self.assertRaisesRegex(error, pattern):
            rotkit.register(*args, **kwargs)

    def test_errors_are_value_errors_with_the_message(self):
        self.assertTrue(issubclass(rotkit.InvalidInput, ValueError))
        s, t = self.src, self.tgt
        self.refuses("method must be point-to-point, point-to-plane, generalized or global, got 'icp'", s, t,
                     method="icp")
        self.refuses("method global takes no initial guess", s, t, method="global", init=np.eye(4))
        self.refuses("translation=False applies to point-to-point", s, t, method="global", translation=False)
        self.refuses(r"source must have shape .*\(N, 3\)", s[:, :2], t)
        self.refuses(r"target must have shape \(N, 3\)", s, t[0])
        self.refuses("the source cloud is empty", np.zeros((0, 3)), t)
        bad = s.copy()
        bad[5, 1] = np.nan
        self.refuses("point 5 of the source cloud is not finite", bad, t)
        self.refuses("voxel_sizes must be in descending order", s, t, voxel=[0.1, 0.2])
        self.refuses("voxel_sizes must be finite and > 0", s, t, voxel=-0.1)
        self.refuses(r"voxel\[0\] is not finite", s, t, voxel=float("inf"))
        self.refuses("max_distance must be finite and > 0", s, t, max_distance=0.0)
        self.refuses("max_distance must be finite and > 0", s, t, max_distance=-1.0)
        self.refuses("needs a scale", s, t, loss="huber")
        self.refuses("loss", s, t, loss="bogus:1")
        self.refuses(r"overlap must be in \(0, 1\]", s, t, overlap=0.0)
        self.refuses(r"overlap must be in \(0, 1\]", s, t, overlap=1.5)
        self.refuses("max_iterations must be >= 1", s, t, max_iterations=0)
        self.refuses("threads must be >= 0", s, t, threads=-1)

    def test_argument_types_are_checked_by_name(self):
        s, t = self.src, self.tgt
        self.refuses("max_iterations must be an integer, got float", s, t, max_iterations=2.5)
        self.refuses("threads must be an integer, got bool", s, t, threads=True)
        self.refuses("translation", s, t, translation=1)
        self.refuses("method must be a str", s, t, method=3)
        self.refuses("loss must be a str", s, t, loss=None)
        self.refuses("source must be real numbers", np.array([["a", "b", "c"]]), t)
        self.refuses("source must be real numbers", s.astype(complex), t)
        self.refuses("source_format applies to a file path", s, t, source_format="xyz")

    def test_initial_guesses_are_checked(self):
        s, t = self.src, self.tgt
        self.refuses(r"init must be a \(4, 4\) transform", s, t, init=np.eye(3))
        last = np.eye(4)
        last[3, 2] = 1.0
        self.refuses("the last row of a 4x4 transform must be 0 0 0 1", s, t, init=last)
        reflection = np.eye(4)
        reflection[2, 2] = -1.0
        self.refuses(r"init: the rotation has det -1 < 0 \(a reflection\)", s, t, init=reflection)
        self.refuses(r"init: the rotation is not orthonormal", s, t, init=(2.0 * np.eye(3), np.zeros(3)))
        self.refuses(r"needs t of shape \(3,\)", s, t, init=(np.eye(3), np.zeros(4)))
        self.refuses(r"needs R of shape \(3, 3\)", s, t, init=(np.eye(4), np.zeros(3)))
        self.refuses("the translation is not finite", s, t, init=(np.eye(3), np.array([0, np.nan, 0])))

    def test_initial_guess_from_a_file_is_the_array_guess(self):
        s, t = self.src, self.tgt
        guess = np.eye(4)
        guess[:3, :3] = rotkit.Rotation.from_rotvec([0.0, 0.0, 0.05]).as_matrix()
        guess[:3, 3] = [0.01, -0.02, 0.0]
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "init.txt")
            np.savetxt(path, guess, fmt="%.17g")
            from_file = rotkit.register(s, t, method="point-to-plane", init=path)
            from_array = rotkit.register(s, t, method="point-to-plane", init=guess)
            self.assertTrue(np.array_equal(from_file.transformation, from_array.transformation))
            self.assertEqual(from_file.iterations, from_array.iterations)
            bad = os.path.join(d, "bad_init.txt")
            with open(bad, "w") as f:
                f.write("1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 2\n")
            self.refuses(r"^%s:4: the last row of a 4x4 transform must be 0 0 0 1" % bad, s, t, init=bad,
                         error=rotkit.ParseError)

    def test_bad_files_raise_parse_errors_with_file_and_line(self):
        with tempfile.TemporaryDirectory() as d:
            bad = os.path.join(d, "bad.xyz")
            with open(bad, "w") as f:
                f.write("0 0 0\n1 0 x\n")
            self.refuses(r"^%s:2: " % bad, bad, self.tgt, error=rotkit.ParseError)
            empty = os.path.join(d, "empty.xyz")
            with open(empty, "w") as f:
                f.write("# no points\n")
            self.refuses("empty.xyz: no points", self.src, empty)
            self.refuses("cannot|No such file", os.path.join(d, "none.xyz"), self.tgt)
            # A format given by name overrides the extension.
            self.refuses(r"^%s:1: " % bad, bad, self.tgt, source_format="pcd", error=rotkit.ParseError)
            self.refuses("unknown format 'tum'|no point-cloud reader", bad, self.tgt, source_format="tum")

    @needs_cli
    def test_methods_are_the_registry_of_the_command_line(self):
        names = [m["name"] for m in rotkit.registration_methods()]
        self.assertEqual(names, ["point-to-point", "point-to-plane", "generalized", "global"][:len(names)])
        text = subprocess.run([CLI, "register", "--help"], capture_output=True, text=True, check=True).stdout
        for m in rotkit.registration_methods():
            self.assertIn("  %s " % m["name"], text)
            self.assertIn(m["summary"], text)
            self.assertIsInstance(m["needs_initial_guess"], bool)


    @needs_cli
    def test_gicp_covariance_models_are_the_registry_of_the_command_line(self):
        models = rotkit.gicp_covariance_models()
        self.assertGreaterEqual(len(models), 3)
        text = subprocess.run([CLI, "register", "--help"], capture_output=True, text=True, check=True).stdout
        for m in models:
            self.assertIn("%s: %s" % (m["name"], m["summary"]), text)
        names = [m["name"] for m in models]
        self.assertIn("plane", names)
        self.refuses("gicp_covariance must be .*plane.*, got 'bogus'", self.src, self.tgt, method="generalized",
                     gicp_covariance="bogus")
        self.refuses("gicp_covariance applies to method generalized", self.src, self.tgt, method="point-to-plane",
                     gicp_covariance="plane")
        self.refuses("gicp_covariance", self.src, self.tgt, method="generalized", gicp_covariance=3)


class Recovery(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.src = surface()
        cls.tgt = np.ascontiguousarray(cls.src @ TRUTH_R.T + TRUTH_T)

    def test_known_transform_from_arrays_every_local_method(self):
        for m in rotkit.registration_methods():
            if not m["needs_initial_guess"]:
                continue
            with self.subTest(method=m["name"]):
                r = call(self.src, self.tgt, method=m["name"], max_distance=0.3)
                self.assertLess(math.degrees(angle_between(r.matrix, TRUTH_R)), 0.1)
                self.assertLess(np.abs(r.translation - TRUTH_T).max(), 1e-3)
                self.assertGreater(r.fitness, 0.99)
                self.assertTrue(r.converged)
                self.assertEqual(r.method, m["name"])
                if m["name"] == "generalized":
                    for model in rotkit.gicp_covariance_models():
                        g = call(self.src, self.tgt, method="generalized", max_distance=0.3,
                                 gicp_covariance=model["name"])
                        self.assertLess(math.degrees(angle_between(g.matrix, TRUTH_R)), 0.1, model["name"])
                # The result's views agree with each other.
                np.testing.assert_allclose(r.matrix, r.rotation.as_matrix(), rtol=0, atol=1e-12)
                self.assertGreaterEqual(r.quaternion[0], 0.0)
                self.assertLess(np.abs(rotkit.matrix_from_quat(r.quaternion) - r.matrix).max(), 1e-12)
                T = r.transformation
                self.assertEqual(T.shape, (4, 4))
                np.testing.assert_array_equal(T[:3, :3], r.matrix)
                np.testing.assert_array_equal(T[:3, 3], r.translation)
                np.testing.assert_array_equal(T[3], [0, 0, 0, 1])
                self.assertEqual(r.covariance.shape, (6, 6))
                np.testing.assert_allclose(r.covariance, r.covariance.T, rtol=1e-12, atol=0)
                self.assertFalse(r.degeneracy.degenerate)
                self.assertEqual(r.degeneracy.free_directions, [])
                self.assertIsNone(r.coarse)
                self.assertIsInstance(r.warnings, list)

    def test_layouts_and_dtypes_give_the_same_answer(self):
        expected = call(self.src, self.tgt, max_distance=0.3)
        for name, src in [("fortran", np.asfortranarray(self.src)), ("strided", np.repeat(self.src, 2, axis=0)[::2]),
                          ("list", self.src.tolist())]:
            with self.subTest(layout=name):
                r = call(src, self.tgt, max_distance=0.3)
                np.testing.assert_array_equal(r.transformation, expected.transformation)
        r32 = call(self.src.astype(np.float32), self.tgt.astype(np.float32), max_distance=0.3)
        self.assertLess(math.degrees(angle_between(r32.matrix, TRUTH_R)), 0.1)

    def test_every_form_of_init_is_the_same_guess(self):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = TRUTH_R, TRUTH_T
        forms = {"4x4": T, "3x4": T[:3], "(R, t)": (TRUTH_R, TRUTH_T), "[R, t]": [TRUTH_R, TRUTH_T],
                 "(Rotation, t)": (rotkit.Rotation.from_matrix(TRUTH_R), TRUTH_T)}
        results = {k: call(self.src, self.tgt, init=v, max_iterations=1, max_distance=0.3) for k, v in forms.items()}
        for k, r in results.items():
            with self.subTest(init=k):
                # One iteration from the truth stays at the truth.
                self.assertLess(math.degrees(angle_between(r.matrix, TRUTH_R)), 1e-6)
                np.testing.assert_allclose(r.transformation, results["4x4"].transformation, rtol=0, atol=1e-12)

    def test_translation_false_keeps_the_initial_translation(self):
        tgt = self.src @ TRUTH_R.T
        for m in rotkit.registration_methods():
            if not m["needs_initial_guess"] or m["name"] == "point-to-point":
                continue  # point-to-point: below
            with self.subTest(method=m["name"]):
                r = call(self.src, tgt, method=m["name"], translation=False, max_distance=0.3)
                np.testing.assert_array_equal(r.translation, [0, 0, 0])
                self.assertLess(math.degrees(angle_between(r.matrix, TRUTH_R)), 0.1)

    @unittest.skip("known library bug (reg-icp at 4319afd): rotation-only point-to-point without voxels stops short "
                   "(tests/cli/test_register.cpp DISABLED_NoTranslationPointToPointWithoutVoxels)")
    def test_translation_false_point_to_point(self):
        r = call(self.src, self.src @ TRUTH_R.T, translation=False, max_distance=0.3)
        np.testing.assert_array_equal(r.translation, [0, 0, 0])
        self.assertLess(math.degrees(angle_between(r.matrix, TRUTH_R)), 0.1)

    def test_global_at_a_large_rotation(self):
        big = rotation_about(150.0, [-0.2, 0.9, 0.4])
        r = call(self.src, self.src @ big.T + [0.5, -0.2, 0.3], method="global")
        self.assertLess(math.degrees(angle_between(r.matrix, big)), 1.0)
        self.assertIsNotNone(r.coarse)
        self.assertEqual(r.coarse["rotation"].shape, (3, 3))
        self.assertLessEqual(r.coarse["inliers"], r.coarse["feature_matches"])
        self.assertGreater(r.coarse["voxel_size"], 0.0)

    def test_the_gil_is_released_during_the_call(self):
        # Another Python thread keeps running while register() is in C++.
        src = surface(120, seed=3)
        tgt = src @ TRUTH_R.T + TRUTH_T
        window, ticks, errors = [], [], []

        def work():
            try:
                t0 = time.perf_counter()
                call(src, tgt, max_distance=0.3, threads=1)
                window.append((t0, time.perf_counter()))
            except BaseException as e:  # unittest.SkipTest included: re-raised below
                errors.append(e)

        worker = threading.Thread(target=work)
        worker.start()
        while worker.is_alive():
            ticks.append(time.perf_counter())
            time.sleep(0.001)
        worker.join()
        if errors:
            raise errors[0]
        t0, t1 = window[0]
        inside = [t for t in ticks if t0 < t < t1]
        self.assertGreater(len(inside), 0, "no Python ran during a %.0f ms register()" % (1e3 * (t1 - t0)))


@needs_cli
class SameAsTheCommandLine(unittest.TestCase):
    """The same options through the CLI (--json, 17 digits) and Python: equal to 1e-12."""

    OPTIONS = [
        ({"method": "point-to-point", "max_distance": 0.3}, ["--method", "point-to-point", "--max-distance", "0.3"]),
        ({"method": "point-to-plane", "loss": "huber:0.01", "overlap": 0.9},
         ["--method", "point-to-plane", "--loss", "huber:0.01", "--overlap", "0.9"]),
        ({"method": "generalized", "voxel": [0.2, 0.1], "max_iterations": 30},
         ["--method", "generalized", "--voxel", "0.2,0.1", "--max-iterations", "30"]),
        ({"method": "point-to-point", "translation": False}, ["--no-translation"]),
        ({"method": "generalized", "gicp_covariance": "plane", "max_distance": 0.3},
         ["--method", "generalized", "--gicp-covariance", "plane", "--max-distance", "0.3"]),
        ({"method": "generalized", "gicp_covariance": "raw", "max_distance": 0.3},
         ["--method", "generalized", "--gicp-covariance", "raw", "--max-distance", "0.3"]),
    ]

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory()
        cls.src_path = os.path.join(cls.dir.name, "source.xyz")
        cls.tgt_path = os.path.join(cls.dir.name, "target.xyz")
        write_xyz(cls.src_path, surface())
        write_xyz(cls.tgt_path, surface() @ TRUTH_R.T + TRUTH_T)

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def cli(self, args):
        p = subprocess.run([CLI, "register", "--json", *args, self.src_path, self.tgt_path],
                           capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stderr)
        return json.loads(p.stdout)

    def assert_same(self, j, r):
        np.testing.assert_allclose(r.matrix, j["matrix"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(r.quaternion, j["quaternion"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(r.translation, j["translation"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(r.transformation, j["transformation"], rtol=0, atol=1e-12)
        self.assertAlmostEqual(r.fitness, j["fitness"], delta=1e-12)
        self.assertAlmostEqual(r.inlier_rmse, j["inlier_rmse"], delta=1e-12)
        self.assertAlmostEqual(r.max_distance, j["max_distance"], delta=1e-12)
        self.assertEqual(r.correspondences, j["correspondences"])
        self.assertEqual(r.iterations, j["iterations"])
        self.assertEqual(r.converged, j["converged"])
        if j["covariance"] is None:
            self.assertIsNone(r.covariance)
        else:
            scale = np.abs(np.asarray(j["covariance"])).max()
            np.testing.assert_allclose(r.covariance, j["covariance"], rtol=0, atol=1e-12 * max(scale, 1.0))
            np.testing.assert_allclose(np.sqrt(np.diag(r.covariance)[:3]) * 180 / math.pi, j["sigma_rotation_deg"],
                                       rtol=1e-12)
            np.testing.assert_allclose(np.sqrt(np.diag(r.covariance)[3:]), j["sigma_translation"], rtol=1e-12)
        self.assertEqual(r.degeneracy.degenerate, j["degeneracy"]["degenerate"])
        self.assertEqual(r.degeneracy.free_directions, j["degeneracy"]["free_directions"])
        self.assertEqual(r.warnings, j["warnings"])
        self.assertEqual(r.method, j["method"])

    def test_files_and_arrays_equal_the_command_line(self):
        arrays = (np.loadtxt(self.src_path), np.loadtxt(self.tgt_path))
        for kwargs, args in self.OPTIONS:
            with self.subTest(options=args):
                j = self.cli(args)
                self.assert_same(j, call(self.src_path, self.tgt_path, **kwargs))
                self.assert_same(j, call(*arrays, **kwargs))

    def test_init_file_and_init_array_are_the_same_guess(self):
        init_path = os.path.join(self.dir.name, "init.txt")
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = rotation_about(3.0, [1, 1, 0]), [0.02, 0.0, -0.01]
        np.savetxt(init_path, T, fmt="%.17g")
        j = self.cli(["--init", init_path, "--method", "point-to-plane"])
        self.assert_same(j, call(self.src_path, self.tgt_path, init=np.loadtxt(init_path), method="point-to-plane"))

    def test_the_output_transform_of_the_command_line_reads_back_in_python(self):
        out = os.path.join(self.dir.name, "T.txt")
        p = subprocess.run([CLI, "register", "--max-distance", "0.3", "-o", out, self.src_path, self.tgt_path],
                           capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stderr)
        r = call(self.src_path, self.tgt_path, max_distance=0.3)
        np.testing.assert_array_equal(np.loadtxt(out), r.transformation)


class BunnyScans(unittest.TestCase):
    """bun0 and bun4: two real scans of the Stanford bunny (PCL's test data)."""

    def test_registered_from_identity(self):
        d = os.path.join(os.environ.get("ROTKIT_SHARED_DATA_DIR", ""), "point-clouds")
        bun0, bun4 = os.path.join(d, "bun0.pcd"), os.path.join(d, "bun4.pcd")
        if not (os.path.exists(bun0) and os.path.exists(bun4)):
            self.skipTest("bun0.pcd / bun4.pcd not found under ROTKIT_SHARED_DATA_DIR/point-clouds")
        r = call(bun0, bun4, method="point-to-plane")
        self.assertGreater(r.fitness, 0.9)
        self.assertIsInstance(repr(r), str)


if __name__ == "__main__":
    unittest.main()
