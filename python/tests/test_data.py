"""rotkit.read_rotations in Python: formats against an independent parse with
numpy, FILE:LINE errors, lenient reading, and a real TUM RGB-D trajectory
from ../shared/data (skipped with a message where it is absent)."""

import os
import tempfile
import unittest

import numpy as np

from support import rotkit, same_rotation_quat

SHARED = os.environ.get("ROTKIT_SHARED_DATA_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..",
                                                               "shared", "data"))


class ReadRotations(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.dir.cleanup()

    def write(self, name, text):
        path = os.path.join(self.dir.name, name)
        with open(path, "w") as f:
            f.write(text)
        return path

    def test_csv_with_times_weights_and_representations(self):
        q = rotkit.random_rotations(5, seed=3)
        rows = "\n".join(f"{i * 0.1},{a},{b},{c},{d},{i + 1}" for i, (a, b, c, d) in enumerate(q))
        got = rotkit.read_rotations(self.write("q.csv", "t,w,x,y,z,weight\n" + rows + "\n"), times=True, weights=True)
        self.assertLess(same_rotation_quat(got["quaternions"], q), 1e-15)
        self.assertLess(np.abs(got["times"] - 0.1 * np.arange(5)).max(), 1e-15)
        self.assertEqual(list(got["weights"]), [1, 2, 3, 4, 5])
        self.assertEqual(list(got["lines"]), [2, 3, 4, 5, 6])
        self.assertIsNone(got["translations"])
        euler = rotkit.euler_from_quat(q, "ZYX", degrees=True)
        text = "\n".join(" ".join(repr(v) for v in row) for row in euler) + "\n"
        got = rotkit.read_rotations(self.write("e.txt", text), representation="euler:ZYX", degrees=True)
        self.assertLess(same_rotation_quat(got["quaternions"], q), 1e-13)
        got = rotkit.read_rotations(self.write("x.csv", rows.replace(",", " ") + "\n"), order="xyzw", times=True,
                                    weights=True)
        # The numbers a b c d read as x y z w and written back as x y z w: the
        # same numbers up to the canonical sign, which now follows d.
        self.assertLess(same_rotation_quat(got["quaternions"], q), 1e-15)
        self.assertTrue(np.all(got["quaternions"][:, 3] >= 0))

    def test_tum_rows_against_numpy(self):
        q = rotkit.random_rotations(4, seed=5)
        lines = [f"{10 + i} {i} {2 * i} {3 * i} {x} {y} {z} {w}" for i, (w, x, y, z) in enumerate(q)]
        got = rotkit.read_rotations(self.write("t.txt", "# timestamp tx ty tz qx qy qz qw\n" + "\n".join(lines)),
                                    format="tum")
        raw = np.loadtxt(os.path.join(self.dir.name, "t.txt"))
        self.assertLess(same_rotation_quat(got["quaternions"], raw[:, [7, 4, 5, 6]]), 1e-15)
        np.testing.assert_array_equal(got["translations"], raw[:, 1:4])
        np.testing.assert_array_equal(got["times"], raw[:, 0])

    def test_g2o_edges(self):
        info = " ".join(["1 0 0 0 0 0", "1 0 0 0 0", "1 0 0 0", "4 0 0", "4 0", "4"])
        text = ("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 1 1 0 0 0 0 0.7071067811865476 0.7071067811865476\n"
                f"EDGE_SE3:QUAT 0 1 1 0 0 0 0 0.7071067811865476 0.7071067811865476 {info}\n")
        path = self.write("g.g2o", text)
        edges = rotkit.read_rotations(path, format="g2o", graph="edges")
        self.assertEqual((edges["from_ids"][0], edges["to_ids"][0]), (0, 1))
        self.assertLess(np.abs(rotkit.rotvec_from_quat(edges["quaternions"][0]) - [0, 0, np.pi / 2]).max(), 1e-15)
        # g2o's information is for q.vec ~ e/2: rotation entries 4 are 1 rad^-2, weight = 3 / trace(Sigma) = 1.
        self.assertAlmostEqual(edges["weights"][0], 1.0, delta=1e-12)
        vertices = rotkit.read_rotations(path, format="g2o")
        self.assertEqual(list(vertices["ids"]), [0, 1])

    def test_errors_name_the_file_and_line(self):
        path = self.write("bad.csv", "1 0 0 0\n1 0 0\n")
        with self.assertRaisesRegex(rotkit.ParseError, r"bad\.csv:2: quat needs 4 numbers, found 3"):
            rotkit.read_rotations(path)
        got = rotkit.read_rotations(path, lenient=True)
        self.assertEqual(got["quaternions"].shape, (1, 4))
        self.assertEqual(got["skipped"], 1)
        self.assertIn("bad.csv:2", got["skipped_messages"][0])
        self.assertTrue(issubclass(rotkit.ParseError, rotkit.InvalidInput))
        with self.assertRaisesRegex(rotkit.InvalidInput, "unknown format 'xml'"):
            rotkit.read_rotations(path, format="xml")
        with self.assertRaisesRegex(rotkit.InvalidInput, "missing.csv"):
            rotkit.read_rotations(os.path.join(self.dir.name, "missing.csv"))

    def test_file_formats_is_the_registry_read_rotations_takes(self):
        formats = rotkit.file_formats()
        names = [f["name"] for f in formats]
        self.assertEqual(len(names), len(set(names)))
        readers = [f["name"] for f in formats if f["reads_rotations"]]
        self.assertIn("tum", readers)
        self.assertIn("pcd", names)
        # Every rotation reader of the table is accepted, and only those: an
        # empty file reads as no rows, a point-cloud format is refused by name.
        path = self.write("empty.txt", "")
        for f in formats:
            if f["reads_rotations"]:
                got = rotkit.read_rotations(path, format=f["name"])
                self.assertEqual(got["quaternions"].shape, (0, 4), f["name"])
            else:
                with self.assertRaisesRegex(rotkit.InvalidInput, f"format '{f['name']}' has no rotation reader"):
                    rotkit.read_rotations(path, format=f["name"])
        # The unknown-format message names every reader, in the table's order.
        with self.assertRaises(rotkit.InvalidInput) as caught:
            rotkit.read_rotations(path, format="xml")
        self.assertIn("(expected " + ", ".join(readers) + ")", str(caught.exception))
        for f in formats:
            self.assertTrue(f["summary"])
            self.assertTrue(all(e.startswith(".") for e in f["extensions"]), f)
            self.assertEqual(f["reads_points"], "points" in f["holds"], f["name"])
        self.assertIn("csv", [f["name"] for f in formats if f["caller_columns"]])

    def test_real_tum_trajectory(self):
        path = os.path.join(SHARED, "trajectories", "freiburg1_xyz-groundtruth.txt")
        if not os.path.exists(path):
            self.skipTest(f"shared data not found: {path} (tests read ../shared/data; see the README)")
        got = rotkit.read_rotations(path, format="tum")
        raw = np.loadtxt(path)
        self.assertEqual(len(got["quaternions"]), len(raw))
        expected = raw[:, [7, 4, 5, 6]] / np.linalg.norm(raw[:, 4:8], axis=1, keepdims=True)
        self.assertLess(same_rotation_quat(got["quaternions"], expected), 1e-15)
        # The trajectory's orientations average to one with a finite spread.
        m = rotkit.chordal_mean(got["quaternions"])
        self.assertTrue(m.unique)
        self.assertEqual(m.count, len(raw))


if __name__ == "__main__":
    unittest.main()
