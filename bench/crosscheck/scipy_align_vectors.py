#!/usr/bin/python3
"""Cross-check of the scipy rows of rotkit_bench_estimate, written apart from
bench/estimate_scipy_align.py (no shared code): each call timed alone, by
wall time (time.perf_counter_ns) and by this thread's CPU time
(time.thread_time_ns; BLAS is held to one thread), the median call of each,
in two allocator states of glibc. On a loaded machine the wall time of a
10 ms call includes other processes' time slices; the CPU time does not.

  default  the Python process as it starts; align_vectors' temporaries of
           N = 1e5 (2.4 MB arrays) are freed at the top of the heap and
           trimmed back to the kernel, so each call faults in fresh pages;
  settled  GLIBC_TUNABLES raises the mmap (32 MiB) and trim (1 GiB)
           thresholds, as rotkit_bench_estimate's warm rows do with mallopt:
           the freed blocks are reused.

Each state runs in its own child process (the tunables are read at start).
The ratio to rotkit's kabsch is rotkit_bench_estimate's (same run); this
program checks that scipy's own time moves with the allocator's state.

    /usr/bin/python3 bench/crosscheck/scipy_align_vectors.py [N]
"""
import os
import subprocess
import sys
import time

SETTLED = "glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=1073741824"


def child(n):
    import numpy as np
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(8080)
    b = rng.uniform(-4.0, 4.0, size=(n, 3))
    a = Rotation.from_rotvec([0.3, -1.2, 0.7]).apply(b) + 2e-3 * rng.standard_normal((n, 3))
    for _ in range(3):
        Rotation.align_vectors(a, b)
    calls = max(21, int(3e6 // n))
    wall, cpu = [], []
    for _ in range(calls):
        w0, c0 = time.perf_counter_ns(), time.thread_time_ns()
        Rotation.align_vectors(a, b)
        cpu.append(time.thread_time_ns() - c0)
        wall.append(time.perf_counter_ns() - w0)
    wall.sort()
    cpu.sort()
    print("%.3f %.3f %d" % (wall[len(wall) // 2] / n, cpu[len(cpu) // 2] / n, calls))


def main():
    if len(sys.argv) > 2 and sys.argv[1] == "--child":
        child(int(sys.argv[2]))
        return
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100000
    print("crosscheck: scipy Rotation.align_vectors, N = %d, median call" % n)
    print("  %-8s %7s %14s %14s" % ("state", "calls", "wall ns/point", "cpu ns/point"))
    figures = {}
    for state in ("default", "settled"):
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
        env.pop("GLIBC_TUNABLES", None)
        if state == "settled":
            env["GLIBC_TUNABLES"] = SETTLED
        out = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", str(n)], env=env,
                             capture_output=True, text=True, check=True).stdout.split()
        figures[state] = (float(out[0]), float(out[1]))
        print("  %-8s %7s %14.3f %14.3f" % (state, out[2], figures[state][0], figures[state][1]))
    print("  default / settled: wall %.2f, cpu %.2f" % (figures["default"][0] / figures["settled"][0],
                                                       figures["default"][1] / figures["settled"][1]))


if __name__ == "__main__":
    main()
