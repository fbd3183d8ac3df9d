#!/usr/bin/env python3
"""Make data/samples/scan_a.xyz, scan_b.xyz and scan_c.xyz: three synthetic
scans of one object for the README's "Registering two scans".

The object is a "potato": the star-shaped surface r(u) = 1 + 0.25 Y(u)
+ 0.12 B(u) over unit directions u, Y a fixed smooth mix of low-order
harmonics and B bumps a few tenths across, stretched by (1.4, 1, 0.7) along
x, y, z, so that no rotation maps it onto itself and every direction of a
rigid motion is well constrained (a round, smooth object leaves its
rotations weakly constrained: the degeneracy report flags them). Each scan
is what a sensor looking at it from one side sees: points sampled independently (its own random directions, so
no point is shared between scans), only those whose direction faces the
sensor (u . v > 0.2, v the sensor's direction: 15 degrees from a's for
b, 25 degrees for c), with Gaussian noise of 0.005 per coordinate, expressed
in the sensor's own frame. Scan a's frame is the object's frame; scans b and
c are in frames moved by a known rigid transform, so registering a onto b
(target = R * source + t) should give

  scan_b: R = exp(15 deg about (0.3, 1, 0.2) normalized), t = (0.10, -0.05, 0.08)
  scan_c: R = exp(120 deg about (1, -0.4, 0.6) normalized), t = (0.3, 0.2, -0.1)

(printed by this script as 4x4 matrices). Scan b overlaps scan a largely
(a local method from the identity works), scan c is 120 degrees away (the
global method, no initial guess). Usage, from the project root:
  /usr/bin/python3 scripts/make_registration_sample.py [OUTPUT_DIR]
"""
import math
import os
import sys

import numpy as np

POINTS_PER_SCAN = 2000
NOISE = 0.005
AXES = np.array([1.4, 1.0, 0.7])
BUMPS = 0.12


def shape_radius(u):
    x, y, z = u[:, 0], u[:, 1], u[:, 2]
    mix = 0.8 * x * y + 0.6 * (z * z - 0.3) + 0.5 * x * (x * x - 3 * y * y) + 0.4 * y * z + 0.3 * x
    # Bumps a few tenths across: features for FPFH and for every rotation.
    bumps = np.sin(5.0 * x + 1.0) * np.sin(4.0 * y) * np.cos(3.0 * z + 0.5)
    return 1.0 + 0.25 * mix + BUMPS * bumps


def rotation(deg, axis):
    axis = np.asarray(axis, float)
    axis /= np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    a = math.radians(deg)
    return np.eye(3) + math.sin(a) * k + (1 - math.cos(a)) * k @ k


def scan(seed, view, R, t):
    """Points seen from direction `view` (object frame), mapped by p -> R p + t."""
    rng = np.random.default_rng(seed)
    out = []
    while sum(len(o) for o in out) < POINTS_PER_SCAN:
        u = rng.normal(size=(4 * POINTS_PER_SCAN, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        u = u[u @ view > 0.2]
        out.append(u * shape_radius(u)[:, None] * AXES)
    p = np.concatenate(out)[:POINTS_PER_SCAN]
    p = p + rng.normal(scale=NOISE, size=p.shape)
    return p @ R.T + t


def main():
    out_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join("data", "samples")
    view_a = np.array([0.0, 0.0, 1.0])
    # Scan b's sensor looks from 15 degrees away from a's, scan c's from 25
    # degrees (both overlap a largely); c's frame is turned by 120 degrees.
    scans = {
        "scan_a.xyz": (1, view_a, np.eye(3), np.zeros(3)),
        "scan_b.xyz": (2, rotation(15.0, [1, 0, 0]) @ view_a, rotation(15.0, [0.3, 1, 0.2]),
                       np.array([0.10, -0.05, 0.08])),
        "scan_c.xyz": (3, rotation(25.0, [0, 1, 0]) @ view_a, rotation(120.0, [1, -0.4, 0.6]),
                       np.array([0.3, 0.2, -0.1])),
    }
    for name, (seed, view, R, t) in scans.items():
        p = scan(seed, view, R, t)
        path = os.path.join(out_dir, name)
        with open(path, "w") as f:
            f.write("# %s: synthetic scan made by scripts/make_registration_sample.py (x y z)\n" % name)
            np.savetxt(f, p, fmt="%.4f")
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, t
        print("%s: %d points; target = T * scan_a with T =\n%s" % (path, len(p), np.array2string(T, precision=6)))


if __name__ == "__main__":
    main()
