#!/usr/bin/python3
"""Times scipy's Rotation.mean (Markley's quaternion-eigen mean), the peer of
rotkit's QuaternionEigenAccumulator in bench/average_speed.cpp.

    /usr/bin/python3 bench/scripts/average_scipy_mean.py N [N ...]

Prints one line per N: "scipy_rotation_mean N ns_per_sample" (best of 5 runs;
seeded rotations 10 degrees around a random centre, built once outside the
timing, as rotkit's benchmark does).
"""
import sys
import timeit

import numpy as np
from scipy.spatial.transform import Rotation


def main():
    rng = np.random.default_rng(2024)
    for n in [int(a) for a in sys.argv[1:]] or [1000000]:
        center = Rotation.random(random_state=rng)
        samples = center * Rotation.from_rotvec(rng.normal(0.0, np.radians(10.0), size=(n, 3)))
        loops = max(1, int(2e6 // n))
        best = min(timeit.repeat(lambda: samples.mean(), number=loops, repeat=5)) / loops
        print("scipy_rotation_mean %d %.3f" % (n, best * 1e9 / n))


if __name__ == "__main__":
    main()
