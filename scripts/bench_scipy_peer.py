#!/usr/bin/python3
"""scipy as a peer of `rotkit bench accuracy` (run by the benchmark itself).

Usage: bench_scipy_peer.py WORK_DIR

Reads WORK_DIR/scipy_manifest.txt (one problem per line: `kind offset n center`,
offsets in float64 units into WORK_DIR/scipy_problems.f64) and writes
WORK_DIR/scipy_answers.f64: per problem w, x, y, z of scipy's estimate and the
seconds its call took (time.perf_counter around the scipy calls only, the best
of 1 to 5 repetitions as for rotkit; the quaternion conversion from_quat is part
of using Rotation.mean and is timed).

  mean   n quaternions (w, x, y, z): Rotation.from_quat(xyzw).mean()
         (the quaternion-eigen mean of Markley et al. 2007)
  align  n target vectors then n source vectors (x, y, z):
         Rotation.align_vectors(target, source) finds R with target ~ R source;
         center=1 subtracts the centroids first (the Kabsch problem with
         translation), center=0 is Wahba's problem on directions.
A failed call writes zeros (the benchmark counts it as a failure).
"""
import sys
import time

import numpy as np
from scipy.spatial.transform import Rotation


def main(work_dir):
    data = np.fromfile(work_dir + "/scipy_problems.f64", dtype="<f8")
    answers = []
    with open(work_dir + "/scipy_manifest.txt") as manifest:
        for line_number, line in enumerate(manifest, 1):
            kind, offset, n, center = line.split()
            offset, n, center = int(offset), int(n), int(center)
            try:
                repetitions = min(max(20000 // max(n, 1), 1), 5)  # the benchmark's rule
                seconds = float("inf")
                for _ in range(repetitions):
                    if kind == "mean":
                        wxyz = data[offset:offset + 4 * n].reshape(n, 4)
                        xyzw = np.ascontiguousarray(wxyz[:, [1, 2, 3, 0]])
                        t0 = time.perf_counter()
                        q = Rotation.from_quat(xyzw).mean().as_quat()
                        seconds = min(seconds, time.perf_counter() - t0)
                    elif kind == "align":
                        block = data[offset:offset + 6 * n].reshape(2 * n, 3)
                        target, source = block[:n], block[n:]
                        t0 = time.perf_counter()
                        if center:
                            target = target - target.mean(axis=0)
                            source = source - source.mean(axis=0)
                        rotation, _ = Rotation.align_vectors(target, source)
                        q = rotation.as_quat()
                        seconds = min(seconds, time.perf_counter() - t0)
                    else:
                        raise ValueError("unknown problem kind %r" % kind)
                answers.extend([q[3], q[0], q[1], q[2], seconds])
            except (ValueError, np.linalg.LinAlgError) as error:
                print("%s/scipy_manifest.txt:%d: %s" % (work_dir, line_number, error), file=sys.stderr)
                answers.extend([0.0, 0.0, 0.0, 0.0, 0.0])
    np.asarray(answers, dtype="<f8").tofile(work_dir + "/scipy_answers.f64")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: bench_scipy_peer.py WORK_DIR")
    main(sys.argv[1])
