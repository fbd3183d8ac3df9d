#!/usr/bin/env python3
"""Peak memory of every rotkit mean from Python, as a multiple of its input.

  PYTHONPATH=build/python /usr/bin/python3 bench/python_means_memory.py [N]

For each registry method (rotkit.mean_methods(), the Ceres variants skipped)
and for scipy's Rotation.from_quat(q).mean() beside them, on clustered (10
degrees) and uniformly random (N, 4) float64 readings (x, y, z, w, read in
place by rotkit with order="xyzw"): one fresh interpreter per call, the
resident high-water mark (VmHWM of /proc/self/status, which sees C++
allocations as well as numpy's) reset to the resident size just before the
call (Linux >= 4.0: clear_refs 5). Printed: the total peak over the input,
(input + growth) / input, where growth = VmHWM after the call - VmRSS before.
The result's on-demand arrays (residuals_rad, robust_weights) are not asked
for: they are allocated when read, after the call.
"""

import json
import subprocess
import sys

CHILD = r"""
import json, sys, numpy as np, rotkit
from scipy.spatial.transform import Rotation

def vm(key):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1]) * 1024
    raise RuntimeError(key)

method, clustered, n = sys.argv[1], sys.argv[2] == "1", int(sys.argv[3])
rng = np.random.default_rng(7)
if clustered:
    center = Rotation.random(random_state=rng)
    q = (center * Rotation.from_rotvec(rng.normal(scale=np.radians(10), size=(n, 3)))).as_quat()
else:
    q = Rotation.random(n, random_state=rng).as_quat()
q = np.ascontiguousarray(q)
call = (lambda: Rotation.from_quat(q).mean()) if method == "scipy" else (
    lambda: rotkit.mean(q, method=method, order="xyzw", allow_degenerate=True))
rotkit.chordal_mean(np.array([[1.0, 0, 0, 0]] * 100))  # warm the module
before = vm("VmRSS")
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")
r = call()
print(json.dumps({"input": q.nbytes, "growth": vm("VmHWM") - before}))
"""


def peak(method, clustered, n):
    out = subprocess.run([sys.executable, "-c", CHILD, method, "1" if clustered else "0", str(n)],
                         capture_output=True, text=True, timeout=600, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    import rotkit
    n = int(float(sys.argv[1])) if len(sys.argv) > 1 else 1_000_000
    methods = [m["name"] for m in rotkit.mean_methods() if not m["uses_ceres"]] + ["scipy"]
    print(f"peak memory / input, N = {n} ({n * 32 / 2**20:.0f} MB of float64 quaternions), one process per call")
    print(f"  {'method':<16}{'clustered':>11}{'uniform':>10}")
    for name in methods:
        cells = []
        for clustered in (True, False):
            m = peak(name, clustered, n)
            cells.append((m["input"] + m["growth"]) / m["input"])
        print(f"  {name:<16}{cells[0]:11.3f}{cells[1]:10.3f}")


if __name__ == "__main__":
    main()
