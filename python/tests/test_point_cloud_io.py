"""rotkit.read_point_cloud in Python: files written here with numpy alone
(binary PCD and big-endian PLY byte by byte), normals, errors with FILE:LINE,
the real bunny scans of ../shared/data, and clouds written by Open3D (binary
PCD, compressed PCD, binary PLY) when open3d is installed (skipped with a
message otherwise)."""

import os
import tempfile
import unittest
import warnings

import numpy as np

from support import rotkit

SHARED = os.environ.get("ROTKIT_SHARED_DATA_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..",
                                                               "shared", "data"))
try:
    import open3d  # noqa: F401
    HAVE_OPEN3D = True
except ImportError:
    HAVE_OPEN3D = False


def pcd_header(fields, size, type_, count, n, data):
    return (f"VERSION 0.7\nFIELDS {fields}\nSIZE {size}\nTYPE {type_}\nCOUNT {count}\nWIDTH {n}\nHEIGHT 1\n"
            f"VIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n").encode()


class ReadPointCloud(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        rng = np.random.default_rng(7)
        self.points = rng.normal(size=(50, 3))
        normals = rng.normal(size=(50, 3))
        self.normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)

    def tearDown(self):
        self.dir.cleanup()

    def write(self, name, data):
        path = os.path.join(self.dir.name, name)
        with open(path, "wb") as f:
            f.write(data)
        return path

    def test_binary_pcd_built_with_numpy(self):
        # x y z float64, a 2-value uint8 field passed over, normals float32.
        record = np.dtype([("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("pad", "u1", (2,)),
                           ("normal_x", "<f4"), ("normal_y", "<f4"), ("normal_z", "<f4")])
        a = np.zeros(len(self.points), dtype=record)
        a["x"], a["y"], a["z"] = self.points.T
        a["normal_x"], a["normal_y"], a["normal_z"] = self.normals.T
        path = self.write("c.pcd", pcd_header("x y z pad normal_x normal_y normal_z", "8 8 8 1 4 4 4",
                                              "F F F U F F F", "1 1 1 2 1 1 1", len(a), "binary") + a.tobytes())
        points, normals = rotkit.read_point_cloud(path)
        self.assertEqual(points.shape, (50, 3))
        np.testing.assert_array_equal(points, self.points)  # float64: bit-exact
        stored = self.normals.astype(np.float32).astype(np.float64)
        expected = stored / np.linalg.norm(stored, axis=1, keepdims=True)
        self.assertLess(np.abs(normals - expected).max(), 1e-15)

    def test_gzip_compressed_binary_pcd(self):
        import gzip
        header = pcd_header("x y z", "8 8 8", "F F F", "1 1 1", len(self.points), "binary")
        path = self.write("c.pcd.gz", gzip.compress(header + self.points.astype("<f8").tobytes()))
        try:
            points, _ = rotkit.read_point_cloud(path)
        except rotkit.InvalidInput as e:
            if "without zlib" in str(e):
                self.skipTest("rotkit was built without zlib")
            raise
        np.testing.assert_array_equal(points, self.points)

    def test_big_endian_ply_built_with_numpy(self):
        header = (b"ply\nformat binary_big_endian 1.0\nelement vertex 50\nproperty float x\nproperty float y\n"
                  b"property float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_indices\n"
                  b"end_header\n")
        record = np.dtype([("x", ">f4"), ("y", ">f4"), ("z", ">f4"), ("red", "u1")])
        a = np.zeros(50, dtype=record)
        a["x"], a["y"], a["z"] = self.points.T
        face = np.array([3], dtype="u1").tobytes() + np.array([0, 1, 2], dtype=">i4").tobytes()
        points, normals = rotkit.read_point_cloud(self.write("c.ply", header + a.tobytes() + face), format="ply")
        np.testing.assert_array_equal(points, self.points.astype(np.float32).astype(np.float64))
        self.assertIsNone(normals)

    def test_text_formats_by_extension_and_nan_normals_warn(self):
        rows = "".join(f"{x!r},{y!r},{z!r}\n" for x, y, z in self.points)
        points, normals = rotkit.read_point_cloud(self.write("c.csv", b"x,y,z\n" + rows.encode()))
        np.testing.assert_array_equal(points, self.points)
        self.assertIsNone(normals)
        pcd = b"FIELDS x y z normal_x normal_y normal_z\nPOINTS 2\nDATA ascii\n1 2 3 0 0 1\n4 5 6 nan nan nan\n"
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            points, normals = rotkit.read_point_cloud(self.write("n.pcd", pcd))
        self.assertEqual(points.shape, (2, 3))
        self.assertIsNone(normals)
        self.assertTrue(any("normals were dropped" in str(w.message) for w in caught))

    def test_bad_files_raise_parse_error_with_file_and_line(self):
        truncated = pcd_header("x y z", "4 4 4", "F F F", "1 1 1", 2, "binary") + np.zeros(5, "<f4").tobytes()
        path = self.write("t.pcd", truncated)
        with self.assertRaisesRegex(rotkit.ParseError, rf"^{path}:10: truncated: .* ends in point 1"):
            rotkit.read_point_cloud(path)
        with self.assertRaisesRegex(rotkit.InvalidInput, "unknown format 'las'"):
            rotkit.read_point_cloud(path, format="las")

    def test_real_bunny_scans(self):
        path = os.path.join(SHARED, "point-clouds", "bun0.pcd")
        if not os.path.exists(path):
            self.skipTest(f"{path} is absent: shared data not here")
        points, normals = rotkit.read_point_cloud(path)
        self.assertEqual(points.shape, (397, 3))
        self.assertEqual(normals.shape, (397, 3))
        with open(path) as f:
            lines = f.read().splitlines()
        first = lines[lines.index("DATA ascii") + 1].split()
        np.testing.assert_array_equal(points[0], [float(v) for v in first[:3]])

    @unittest.skipUnless(HAVE_OPEN3D, "skipped: install python3-open3d to read clouds Open3D writes")
    def test_clouds_written_by_open3d(self):
        import open3d as o3d
        cloud = o3d.geometry.PointCloud()
        cloud.points = o3d.utility.Vector3dVector(self.points)
        cloud.normals = o3d.utility.Vector3dVector(self.normals)
        cases = [("binary.pcd", dict(write_ascii=False, compressed=False)),
                 ("compressed.pcd", dict(write_ascii=False, compressed=True)),
                 ("ascii.pcd", dict(write_ascii=True)),
                 ("binary.ply", dict(write_ascii=False)),
                 ("ascii.ply", dict(write_ascii=True))]
        for name, options in cases:
            with self.subTest(file=name):
                path = os.path.join(self.dir.name, name)
                self.assertTrue(o3d.io.write_point_cloud(path, cloud, **options))
                back = o3d.io.read_point_cloud(path)  # what Open3D itself reads back
                points, normals = rotkit.read_point_cloud(path)
                np.testing.assert_allclose(points, np.asarray(back.points), rtol=0, atol=1e-6 if "ascii" in name else 0)
                self.assertIsNotNone(normals)
                self.assertLess(np.abs(normals - np.asarray(back.normals)).max(), 1e-6)


if __name__ == "__main__":
    unittest.main()
