// The covariance and the degeneracy report of an ICP answer (registration.h).
//
// Both work on the Hessian expressed about the source centroid c with the
// translation in units of the cloud's RMS radius L: with xi = (e, d) the
// header's tangent and x = (e, d'/L), d = d' + c x e,
//     xi = A S x,   A = [I 0; [c]x I],   S = diag(1, 1, 1, L, L, L),
// so H~ = (A S)^T H (A S) has blocks of the same units and no coupling from
// the data's offset: its eigenvalues can be compared with one threshold
// (Gelfand et al. 2003, "Geometrically stable sampling for the ICP
// algorithm", do the same scaling), and its inverse is accurate.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "icp_detail.h"
#include "rotkit/core/error.h"
#include "rotkit/core/so3.h"

namespace rotkit {
namespace estimate {
namespace registration {

namespace {

/// Below this ratio to the largest eigenvalue the Hessian is singular (its
/// inverse would be rounding noise).
constexpr double kSingular = 1e-12;

Matrix6d to_header(const FinalHessian& h) {
  const double radius = h.rms_radius > 0.0 ? h.rms_radius : 1.0;
  Matrix6d a = Matrix6d::Identity();
  a.block<3, 3>(3, 0) = so3::hat(h.centroid);
  Matrix6d scale = Matrix6d::Identity();
  scale.block<3, 3>(3, 3) *= radius;
  return a * scale;
}

/// A number for a direction's text: 3 significant digits, no "-0".
std::string short_number(double v, double zero_below) {
  if (std::abs(v) < zero_below) v = 0.0;
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g", v + 0.0);  // + 0.0: no "-0"
  return buffer;
}

std::string vector_text(const Eigen::Vector3d& v, double zero_below) {
  return "(" + short_number(v.x(), zero_below) + ", " + short_number(v.y(), zero_below) + ", " +
         short_number(v.z(), zero_below) + ")";
}

/// Components of a unit direction below this print as 0 (the words say
/// "along (0, 0, 1)" for an axis tilted by noise; the vectors keep them).
constexpr double kPrintZero = 0.01;

/// The first component that prints as non-zero positive.
Eigen::Vector3d canonical_sign(const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) {
    if (std::abs(v(i)) >= kPrintZero) return v(i) < 0.0 ? Eigen::Vector3d(-v) : v;
  }
  return v;
}

/// An orthonormal basis of span(basis) (3 x m, orthonormal columns) made of
/// the coordinate axes' projections, largest first (Gram-Schmidt): the
/// basis a reader expects (x then y for a plane z = 0) whenever one exists.
std::vector<Eigen::Vector3d> readable_basis(const Eigen::MatrixXd& basis) {
  std::vector<Eigen::Vector3d> out;
  const Eigen::Index m = basis.cols();
  if (m == 0) return out;
  const Eigen::Matrix3d projector = basis * basis.transpose();
  for (Eigen::Index k = 0; k < m; ++k) {
    Eigen::Vector3d best = Eigen::Vector3d::Zero();
    double best_norm = -1.0;
    for (int axis = 0; axis < 3; ++axis) {
      Eigen::Vector3d v = projector.col(axis);
      for (const Eigen::Vector3d& u : out) v -= u.dot(v) * u;
      const double norm = v.norm();
      if (norm > best_norm + 1e-9) {
        best_norm = norm;
        best = v;
      }
    }
    out.push_back(canonical_sign(best / best_norm));
  }
  return out;
}

/// Orthonormal basis of the column span of m (3 x k) with singular values above `floor`.
Eigen::MatrixXd column_span(const Eigen::MatrixXd& m, double floor) {
  if (m.cols() == 0) return Eigen::MatrixXd(3, 0);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(m, Eigen::ComputeThinU);
  Eigen::Index rank = 0;
  while (rank < svd.singularValues().size() && svd.singularValues()(rank) > floor) ++rank;
  return svd.matrixU().leftCols(rank);
}

}  // namespace

bool icp_covariance(const FinalHessian& h, bool rotation_only, Matrix6d* covariance) {
  covariance->setZero();
  const double parameters = rotation_only ? 3.0 : 6.0;
  const double dof = h.weight_sum - parameters;
  if (!(dof > 0.0) || !h.hessian.allFinite()) return false;
  const double sigma2 = h.weighted_squared_residuals / dof;
  if (rotation_only) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(Eigen::Matrix3d(h.hessian.topLeftCorner<3, 3>()));
    const Eigen::Vector3d l = eigen.eigenvalues();
    if (!(l(2) > 0.0) || !(l(0) > kSingular * l(2))) return false;
    covariance->topLeftCorner<3, 3>() =
        sigma2 * eigen.eigenvectors() * l.cwiseInverse().asDiagonal() * eigen.eigenvectors().transpose();
    return true;
  }
  const Matrix6d m = to_header(h);
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(Matrix6d(m.transpose() * h.hessian * m));
  const Vector6d l = eigen.eigenvalues();
  if (!(l(5) > 0.0) || !(l(0) > kSingular * l(5))) return false;
  const Matrix6d inverse = eigen.eigenvectors() * l.cwiseInverse().asDiagonal() * eigen.eigenvectors().transpose();
  *covariance = sigma2 * m * inverse * m.transpose();
  *covariance = 0.5 * (*covariance + covariance->transpose()).eval();
  return true;
}

void describe_free_directions(DegeneracyReport* report) {
  const double radius = report->radius;
  const double zero_axis = kPrintZero;
  // A point prints as 0 below a millionth of the cloud's size, or below the
  // rounding of coordinates as large as the centre's (georeferenced data).
  const double zero_point = 1e-6 * radius + 1e-12 * report->center.cwiseAbs().maxCoeff();
  report->free_directions.clear();
  for (const Eigen::Vector3d& direction : report->free_translations)
    report->free_directions.push_back("translation along " + vector_text(direction, zero_axis));
  for (std::size_t k = 0; k < report->free_rotation_axes.size(); ++k) {
    const double pitch = report->free_rotation_pitches[k];
    const bool screw = std::abs(pitch) > 0.05 * radius;
    std::string text = (screw ? "screw motion about " : "rotation about ") +
                       vector_text(report->free_rotation_axes[k], zero_axis) + " through " +
                       vector_text(report->free_rotation_points[k], zero_point);
    if (screw) text += ", pitch " + format_number(pitch) + " per radian";
    report->free_directions.push_back(text);
  }
}

std::string degeneracy_warning(const DegeneracyReport& report) {
  std::string text = "degenerate geometry, not constrained: ";
  for (std::size_t k = 0; k < report.free_directions.size(); ++k) text += (k ? "; " : "") + report.free_directions[k];
  return text;
}

DegeneracyReport degeneracy_report(const FinalHessian& h, bool rotation_only, double relative_threshold) {
  DegeneracyReport report;
  report.relative_threshold = relative_threshold;
  Matrix6d scaled = Matrix6d::Zero();
  if (rotation_only) {
    // Rotations about the origin only; the fixed translation is never free.
    report.center.setZero();
    report.radius = h.rms_radius > 0.0 ? h.rms_radius : 1.0;
    const Eigen::Matrix3d rr = h.hessian.topLeftCorner<3, 3>();
    scaled.topLeftCorner<3, 3>() = rr;
    const double largest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(rr, Eigen::EigenvaluesOnly).eigenvalues()(2);
    scaled.bottomRightCorner<3, 3>() = std::max(largest, 0.0) * Eigen::Matrix3d::Identity();
  } else {
    report.center = h.centroid;
    report.radius = h.rms_radius > 0.0 ? h.rms_radius : 1.0;
    const Matrix6d m = to_header(h);
    scaled = m.transpose() * h.hessian * m;
  }
  const Eigen::SelfAdjointEigenSolver<Matrix6d> eigen(scaled);
  report.eigenvalues = eigen.eigenvalues();
  report.eigenvectors = eigen.eigenvectors();
  const double largest = report.eigenvalues(5);
  std::vector<Eigen::Index> free;
  for (Eigen::Index k = 0; k < 6; ++k)
    if (!(largest > 0.0) || report.eigenvalues(k) < relative_threshold * largest) free.push_back(k);
  report.degenerate = !free.empty();
  if (free.empty()) return report;

  // The free eigenspace V (6 x k): rotation rows V_e = U Sigma W^T. A
  // combination V w_j with sigma_j^2 > 1/2 is mostly a rotation (about U_j),
  // the others mostly translations; the combinations are orthonormal, so
  // the translation parts of the rotations are orthogonal to the free
  // translations (a rotation's axis point is fixed modulo those).
  Eigen::MatrixXd v(6, static_cast<Eigen::Index>(free.size()));
  for (std::size_t k = 0; k < free.size(); ++k) v.col(static_cast<Eigen::Index>(k)) = report.eigenvectors.col(free[k]);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(v.topRows(3), Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::VectorXd sigma = svd.singularValues();
  const Eigen::MatrixXd combos = v * svd.matrixV();  // 6 x k, orthonormal
  std::vector<Eigen::Index> rotations, translations;
  for (Eigen::Index j = 0; j < combos.cols(); ++j) {
    const double s = j < sigma.size() ? sigma(j) : 0.0;
    (s * s > 0.5 ? rotations : translations).push_back(j);
  }
  const double radius = report.radius;

  Eigen::MatrixXd translation_parts(3, static_cast<Eigen::Index>(translations.size()));
  for (std::size_t k = 0; k < translations.size(); ++k)
    translation_parts.col(static_cast<Eigen::Index>(k)) = combos.col(translations[k]).tail<3>();
  report.free_translations = readable_basis(column_span(translation_parts, 0.1));

  Eigen::MatrixXd rotation_axes(3, static_cast<Eigen::Index>(rotations.size()));
  for (std::size_t k = 0; k < rotations.size(); ++k)
    rotation_axes.col(static_cast<Eigen::Index>(k)) = svd.matrixU().col(rotations[k]);
  for (const Eigen::Vector3d& axis : readable_basis(rotation_axes)) {
    // The free combination whose rotation part is exactly `axis`:
    // x = sum_j c_j V w_j with c_j = (U_j . axis) / sigma_j.
    Vector6d x = Vector6d::Zero();
    for (Eigen::Index j : rotations) x += (svd.matrixU().col(j).dot(axis) / sigma(j)) * combos.col(j);
    // A twist (e, d') about the centre is the rotation about the axis through
    // centre + e x d' / |e|^2, plus a slide e . d' / |e| along it (a screw).
    const Eigen::Vector3d e = x.head<3>();
    const Eigen::Vector3d d = radius * x.tail<3>();
    const double e2 = std::max(e.squaredNorm(), 1e-300);
    report.free_rotation_axes.push_back(axis);
    report.free_rotation_points.push_back(report.center + e.cross(d) / e2);
    report.free_rotation_pitches.push_back(e.dot(d) / e2);  // units per radian
  }
  describe_free_directions(&report);
  return report;
}

}  // namespace registration
}  // namespace estimate
}  // namespace rotkit
