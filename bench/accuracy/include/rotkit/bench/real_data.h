// Accuracy on real recordings.
//
// BROAD (Laidig et al. 2021, CC-BY-4.0), trial 05: in every still segment the
// optical (motion-capture) readings of one orientation are averaged by every
// method, and the spread between the methods is reported; the IMU attitude
// from gravity and the magnetic field (Wahba's problem with the segment's
// mean accelerometer and magnetometer directions) is compared with it. The
// world references: "up" (0, 0, 1) of the optical ENU-like frame, and the
// local magnetic field, which the dataset does not give: it is calibrated on
// the first still segment as R_optical * mean(mag) and evaluated on the others.
//
// TUM RGB-D / EuRoC trajectories: estimates matched to the ground truth by
// nearest timestamp, aligned by a rotation + translation fit of the positions
// (Kabsch; target = ground truth), then orientation errors
// theta_i = |log((R_align R_est_i)^T R_gt_i)|; and with the constant
// body-to-sensor offset B (the chordal mean of (R_align R_est_i)^T R_gt_i)
// removed, for estimates of a different body frame than the ground truth.
#pragma once

#include <string>
#include <vector>

namespace rotkit {
namespace bench {

struct RealDataSection {
  bool ran = false;
  std::string markdown;  ///< a section of the report (with a skip message if !ran)
  std::string json;      ///< a JSON value (object), "null" when skipped
  std::vector<std::string> messages;
};

/// `path`: a BROAD CSV (.csv or .csv.gz). Skips (ran = false) with a message
/// when it does not exist.
RealDataSection broad_section(const std::string& path);

/// `dir`: ../shared/data/trajectories (freiburg1_xyz-groundtruth.txt with
/// freiburg1_xyz-rgbdslam.txt, V102_groundtruth.csv with V102.txt).
RealDataSection trajectory_section(const std::string& dir);

// The default places of the data: HarnessPaths (rotkit/bench/paths.h).

}  // namespace bench
}  // namespace rotkit
