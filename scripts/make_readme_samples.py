#!/usr/bin/python3
"""Make the small synthetic trajectories of data/samples/ that README.md's examples read.

Usage (from the project root): /usr/bin/python3 scripts/make_readme_samples.py [OUT_DIR]
(default data/samples). Deterministic (numpy's default_rng(17)): the same files every run.

What is made (data/samples/README.md describes them):
  tum_groundtruth.txt, tum_estimate.txt    TUM `t tx ty tz qx qy qz qw`, 240 poses at 10 Hz
  kitti_groundtruth.txt, kitti_estimate.txt, kitti_times.txt
                                            the same poses as KITTI 3x4 row-major [R|t]
                                            (pose 0 = identity) and their times
  keyframes.csv                             `t,w,x,y,z`, 8 keyframes 1.5 s apart

The ground truth drives at 6 m/s along an S-curve (heading 50 deg sin(2 pi s / 120 m),
gentle pitch and roll), 143 m in all, so the KITTI drift metric has its 100 m
segments. The estimate is what a visual odometry might give: 1 % scale error, a heading
drift of 0.3 deg per 10 m, 1 cm position and 0.2 deg orientation noise per axis; the TUM
estimate is written in another world frame (yaw 30 deg, offset (2, -1, 0.5) m), which
--align se3 removes. Rotations are body -> world (p_world = R p_body + p).
"""
import os
import sys

import numpy as np

POSES = 240
RATE_HZ = 10.0
SPEED = 6.0


def rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def exp_so3(w):
    """Rodrigues' formula: exp(hat(w))."""
    theta = np.linalg.norm(w)
    k = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    if theta < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + np.sin(theta) / theta * k + (1 - np.cos(theta)) / theta ** 2 * k @ k


def quat_wxyz(r):
    """Unit quaternion (w, x, y, z), w >= 0, of a rotation matrix (Shepperd's branches)."""
    t = np.trace(r)
    if t > 0:
        s = 2.0 * np.sqrt(1.0 + t)
        q = np.array([0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s])
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = np.zeros(4)
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + k] = (r[k, i] + r[i, k]) / s
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def drive(rng, scale, drift_per_m, position_noise, angle_noise_rad):
    """Poses (R_i, p_i) of the drive; the estimate integrates its own scaled, drifting motion."""
    step = SPEED / RATE_HZ
    rotations, positions = [], []
    p = np.zeros(3)
    for i in range(POSES):
        s = i * step
        heading = np.radians(50.0) * np.sin(2 * np.pi * s / 120.0) + drift_per_m * s
        pitch = np.radians(3.0) * np.sin(2 * np.pi * s / 45.0)
        roll = np.radians(2.0) * np.sin(2 * np.pi * s / 30.0)
        r = rz(heading) @ ry(pitch) @ rx(roll)
        if i > 0:
            p = p + scale * step * r[:, 0]  # forward along the body x axis
        rotations.append(r @ exp_so3(rng.normal(scale=angle_noise_rad, size=3)) if angle_noise_rad else r)
        positions.append(p + rng.normal(scale=position_noise, size=3) if position_noise else p.copy())
    return rotations, positions


def write(path, lines, header=None):
    with open(path, "w") as f:
        if header:
            f.write(header + "\n")
        f.write("\n".join(lines) + "\n")


def main(out_dir):
    rng = np.random.default_rng(17)
    times = np.arange(POSES) / RATE_HZ + 1305031100.0  # TUM-style epoch seconds
    gt_r, gt_p = drive(rng, 1.0, 0.0, 0.0, 0.0)
    est_r, est_p = drive(rng, 1.01, np.radians(0.3) / 10.0, 0.01, np.radians(0.2))

    def tum(rs, ps, world_r, world_p):
        out = []
        for t, r, p in zip(times, rs, ps):
            rw, pw = world_r @ r, world_r @ p + world_p
            w, x, y, z = quat_wxyz(rw)
            out.append("%.4f %.4f %.4f %.4f %.7f %.7f %.7f %.7f" % (t, pw[0], pw[1], pw[2], x, y, z, w))
        return out

    write(os.path.join(out_dir, "tum_groundtruth.txt"), tum(gt_r, gt_p, np.eye(3), np.zeros(3)),
          "# timestamp tx ty tz qx qy qz qw (synthetic ground truth, scripts/make_readme_samples.py)")
    write(os.path.join(out_dir, "tum_estimate.txt"), tum(est_r, est_p, rz(np.radians(30.0)), np.array([2.0, -1.0, 0.5])),
          "# timestamp tx ty tz qx qy qz qw (synthetic estimate in another world frame, scripts/make_readme_samples.py)")

    def kitti(rs, ps):
        # KITTI: camera i -> camera 0, so pose 0 is the identity.
        r0, p0 = rs[0], ps[0]
        out = []
        for r, p in zip(rs, ps):
            rr, pp = r0.T @ r, r0.T @ (p - p0)
            m = np.hstack([rr, pp[:, None]])
            out.append(" ".join("%.6f" % v for v in m.reshape(-1)).replace("-0.000000", "0.000000"))
        return out

    write(os.path.join(out_dir, "kitti_groundtruth.txt"), kitti(gt_r, gt_p))
    write(os.path.join(out_dir, "kitti_estimate.txt"), kitti(est_r, est_p))
    write(os.path.join(out_dir, "kitti_times.txt"), ["%.2f" % (t - times[0]) for t in times])

    keys = []
    for k in range(8):
        t = 1.5 * k
        r = rz(np.radians(40.0) * np.sin(0.5 * t)) @ ry(np.radians(15.0) * np.cos(0.7 * t)) @ rx(np.radians(10.0 * k))
        w, x, y, z = quat_wxyz(r)
        keys.append("%.1f,%.7f,%.7f,%.7f,%.7f" % (t, w, x, y, z))
    write(os.path.join(out_dir, "keyframes.csv"), keys, "# t,w,x,y,z (scripts/make_readme_samples.py)")


if __name__ == "__main__":
    if len(sys.argv) > 2:
        sys.exit("usage: make_readme_samples.py [OUT_DIR]")
    main(sys.argv[1] if len(sys.argv) == 2 else "data/samples")
