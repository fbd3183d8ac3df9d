#!/usr/bin/python3
"""Times scipy's Rotation.align_vectors, the peer of rotkit's Kabsch/Wahba benchmark.

    /usr/bin/python3 bench/estimate_scipy_align.py N [N ...]

Prints one line per N: "scipy_align_vectors N ns_per_point ns_per_call" (process CPU
time, best of 5 repeats of a timeit loop; seeded data, a = R b + noise).
"""
import sys
import time
import timeit

import numpy as np
from scipy.spatial.transform import Rotation


def main():
    rng = np.random.default_rng(5)
    for n in [int(a) for a in sys.argv[1:]] or [100000]:
        b = rng.normal(size=(n, 3))
        a = Rotation.random(random_state=7).apply(b) + 1e-3 * rng.normal(size=(n, 3))
        loops = max(1, int(2e5 // n))
        best = min(timeit.repeat(lambda: Rotation.align_vectors(a, b), number=loops, repeat=5,
                                 timer=time.process_time)) / loops
        print("scipy_align_vectors %d %.3f %.1f" % (n, best * 1e9 / n, best * 1e9))


if __name__ == "__main__":
    main()
