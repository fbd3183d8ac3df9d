"""examples/dask_average.py: a partitioned data set averaged by a dask.bag
reduction of rotkit accumulators (pickled between worker processes) gives the
single-machine answer to 1e-12, and scipy's Rotation.mean too."""

import contextlib
import io
import os
import sys
import tempfile
import unittest

import numpy as np

from support import Rotation, needs_scipy, rotkit, same_rotation_quat, wxyz_from_xyzw

try:
    import dask  # noqa: F401
    import dask.bag  # noqa: F401
except ImportError:  # pragma: no cover
    print("SKIP: dask is not installed for", sys.executable, "(Debian: apt-get install python3-dask)")
    sys.exit(77)

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples"))
import dask_average  # noqa: E402


def write_partitions(folder, sizes, seed, order="wxyz", weighted=True):
    """Noisy readings of one orientation (random signs) in one CSV file per
    partition; returns the glob and all the readings (wxyz) and weights."""
    rng = np.random.default_rng(seed)
    center = rotkit.random_rotations(1, seed=seed)[0]
    all_q, all_w = [], []
    for k, n in enumerate(sizes):
        q = rotkit.perturb_gaussian(np.tile(center, (max(n, 1), 1)), 0.4, seed=seed + 1 + k)[:n]
        q = q * np.where(rng.random(n) < 0.5, -1.0, 1.0)[:, None]
        w = rng.uniform(0.1, 3.0, size=n)
        stored = q if order == "wxyz" else q[:, [1, 2, 3, 0]]
        with open(os.path.join(folder, f"part-{k:03d}.csv"), "w") as f:
            f.write("# w,x,y,z,weight\n\n" if order == "wxyz" else "# x,y,z,w,weight\n")
            for row, weight in zip(stored, w):
                f.write(",".join(f"{v:.17g}" for v in row) + (f",{weight:.17g}" if weighted else "") + "\n")
        all_q.append(q)
        all_w.append(w if weighted else np.ones(n))
    return os.path.join(folder, "part-*.csv"), np.concatenate(all_q), np.concatenate(all_w)


class DaskAverage(unittest.TestCase):
    def setUp(self):
        self.folder = tempfile.TemporaryDirectory()
        self.addCleanup(self.folder.cleanup)

    def test_worker_processes_give_the_single_machine_answer(self):
        # Uneven partitions, one empty (only a comment), files also split in
        # blocks: every partial accumulator crosses a process boundary by pickle.
        paths, q, w = write_partitions(self.folder.name, [300, 1, 0, 120, 57], seed=1)
        # One method in worker processes (about a second to start them), the other in threads.
        for method, scheduler in (("quaternion_eigen", "processes"), ("chordal", "threads")):
            with self.subTest(method=method):
                got = dask_average.dask_average(paths, method, scheduler=scheduler, blocksize=4096, num_workers=2)
                local = dask_average.single_machine_average(paths, method)
                self.assertEqual(got.count, len(q))
                self.assertAlmostEqual(got.total_weight, w.sum(), delta=1e-12 * w.sum())
                self.assertLess(dask_average.angle_between_quaternions(got.quaternion, local.quaternion), 1e-12)
                self.assertLess(same_rotation_quat(got.quaternion, rotkit.quaternion_eigen_mean(q, w).quaternion), 1e-12)

    @needs_scipy
    def test_agrees_with_scipy_and_reads_xyzw(self):
        paths, q, w = write_partitions(self.folder.name, [80, 200, 33], seed=2, order="xyzw")
        expected_xyzw = Rotation.from_quat(q[:, [1, 2, 3, 0]]).mean(weights=w).as_quat()
        got = dask_average.dask_average(paths, order="xyzw", scheduler="threads")
        self.assertLess(same_rotation_quat(got.quaternion, expected_xyzw), 1e-12)
        got_wxyz = dask_average.dask_average(paths, order="xyzw", scheduler="sync").quaternion
        self.assertLess(same_rotation_quat(wxyz_from_xyzw(got_wxyz), wxyz_from_xyzw(expected_xyzw)), 1e-12)

    def test_unweighted_lines(self):
        paths, q, _ = write_partitions(self.folder.name, [40, 41], seed=3, weighted=False)
        got = dask_average.dask_average(paths, scheduler="sync")
        self.assertEqual(got.total_weight, 81.0)
        self.assertLess(same_rotation_quat(got.quaternion, rotkit.quaternion_eigen_mean(q).quaternion), 1e-12)

    def test_a_bad_line_names_itself(self):
        path = os.path.join(self.folder.name, "bad.csv")
        with open(path, "w") as f:
            f.write("1,0,0,0\n1,0,0\n")
        with self.assertRaises(ValueError) as caught:
            dask_average.dask_average(path, scheduler="sync")
        self.assertIn("line 2 has 3 fields", str(caught.exception))
        with open(path, "w") as f:
            f.write("1,0,0,0\n2,0,0,0\n")  # norm 2: not a unit quaternion
        with self.assertRaises(rotkit.InvalidInput):
            dask_average.dask_average(path, scheduler="sync")

    def test_the_script_on_its_demo_set(self):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            self.assertEqual(dask_average.main(["--scheduler", "sync"]), 0)
        last = out.getvalue().strip().splitlines()[-1]
        self.assertIn("angle to the single-machine quaternion_eigen mean", last)
        self.assertLess(float(last.split(":")[1].split()[0]), 1e-12)


if __name__ == "__main__":
    unittest.main()
