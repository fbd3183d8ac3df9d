#include "rotkit/core/rotation_group.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "rotkit/core/error.h"
#include "rotkit/core/scipy_convention.h"

namespace rotkit {

namespace {
using Quat = Eigen::Quaterniond;
constexpr double kPi = 3.14159265358979323846;

void append(std::vector<double>* rows, double x, double y, double z, double w) {
  rows->insert(rows->end(), {x, y, z, w});
}

void tetrahedral(std::vector<double>* rows) {
  for (int k = 0; k < 4; ++k) append(rows, k == 0, k == 1, k == 2, k == 3);
  for (double sw : {1.0, -1.0}) {
    for (double sy : {-1.0, 1.0}) {
      for (double sz : {-1.0, 1.0}) append(rows, 0.5, sy * 0.5, sz * 0.5, sw * 0.5);
    }
  }
}

void octahedral(std::vector<double>* rows) {
  tetrahedral(rows);
  const double c = std::sqrt(0.5);
  const double quarter[6][4] = {{c, 0, 0, c}, {0, c, 0, c}, {0, 0, c, c}, {0, 0, -c, c}, {0, -c, 0, c}, {-c, 0, 0, c}};
  const double diagonal[6][4] = {{0, c, c, 0}, {0, -c, c, 0}, {c, 0, c, 0}, {-c, 0, c, 0}, {c, c, 0, 0}, {-c, c, 0, 0}};
  for (const auto& q : quarter) append(rows, q[0], q[1], q[2], q[3]);
  for (const auto& q : diagonal) append(rows, q[0], q[1], q[2], q[3]);
}

void icosahedral(std::vector<double>* rows) {
  tetrahedral(rows);
  // A_4: the 12 even permutations of (0, 1, 2, 3).
  static const int even[12][4] = {{0, 1, 2, 3}, {0, 2, 3, 1}, {0, 3, 1, 2}, {1, 0, 3, 2}, {1, 2, 0, 3}, {1, 3, 2, 0},
                                  {2, 0, 1, 3}, {2, 1, 3, 0}, {2, 3, 0, 1}, {3, 0, 2, 1}, {3, 1, 0, 2}, {3, 2, 1, 0}};
  const double phi = (1 + std::sqrt(5.0)) / 2;
  const double values[3] = {0.5 * phi, 0.5, 0.5 / phi};
  // scipy lists the 48 rows in lexicographic order of their components, each
  // ranked +a < +b < +c < -a < -b < -c < 0 (a = 1/2, b = 1/(2 phi),
  // c = phi/2): the same order here, so that reduce's indices into this group
  // are scipy's. letter[j]: the rank of values[j] among a, b, c.
  const int letter[3] = {2, 0, 1};
  struct Row {
    std::array<int, 4> rank;
    std::array<double, 4> q;
  };
  std::vector<Row> found;
  for (const auto& perm : even) {
    for (int signs = 0; signs < 8; ++signs) {
      const int sign[3] = {(signs & 4) ? -1 : 1, (signs & 2) ? -1 : 1, (signs & 1) ? -1 : 1};
      Row row;
      for (int k = 0; k < 4; ++k) {
        const int j = perm[k];
        row.q[static_cast<std::size_t>(k)] = j == 3 ? 0.0 : values[j] * sign[j];
        row.rank[static_cast<std::size_t>(k)] = j == 3 ? 6 : letter[j] + (sign[j] < 0 ? 3 : 0);
      }
      const std::array<double, 4>& q = row.q;
      const double first = q[0] != 0 ? q[0] : q[1] != 0 ? q[1] : q[2] != 0 ? q[2] : q[3];
      if (first < 0) continue;  // one of each +-q pair
      found.push_back(row);
    }
  }
  std::sort(found.begin(), found.end(), [](const Row& x, const Row& y) { return x.rank < y.rank; });
  for (const Row& row : found) append(rows, row.q[0], row.q[1], row.q[2], row.q[3]);
}

void normalize_rows(std::vector<double>* rows) {
  for (std::size_t i = 0; i < rows->size(); i += 4) {
    Eigen::Map<Eigen::Vector4d> q(rows->data() + i);
    q /= q.norm();
  }
}

}  // namespace

std::vector<double> rotation_group_quats(char symbol, int order, int axis) {
  if (axis < 0 || axis > 2) throw InvalidInput("rotation_group_quats: axis must be 0, 1 or 2 (x, y, z)");
  std::vector<double> rows;
  if (symbol == 'T' || symbol == 'O' || symbol == 'I') {
    if (symbol == 'T') tetrahedral(&rows);
    if (symbol == 'O') octahedral(&rows);
    if (symbol == 'I') icosahedral(&rows);
    normalize_rows(&rows);
    return rows;
  }
  if (symbol != 'C' && symbol != 'D') {
    throw InvalidInput(std::string("rotation_group_quats: unknown group '") + symbol + "' (I, O, T, C or D)");
  }
  if (order < 1) throw InvalidInput("rotation_group_quats: the group order must be positive");
  // numpy's linspace(0, 2 pi, n, endpoint=False): theta_k = k (2 pi / n).
  const double step = 2 * kPi / order;
  for (int k = 0; k < order; ++k) {
    const double theta = k * step;
    double q[4] = {0, 0, 0, std::cos(theta / 2)};
    q[axis] = std::sin(theta / 2);
    if (symbol == 'D' && q[3] < 0) {
      for (double& x : q) x = -x;
    }
    append(&rows, q[0], q[1], q[2], q[3]);
  }
  if (symbol == 'D') {
    const double half_step = kPi / order;
    for (int k = 0; k < order; ++k) {
      const double theta = k * half_step;
      double q[4] = {0, 0, 0, std::cos(kPi / 2)};
      q[(axis + 1) % 3] = std::cos(theta);
      q[(axis + 2) % 3] = std::sin(theta);
      append(&rows, q[0], q[1], q[2], q[3]);
    }
  }
  return rows;
}

void reduce_by_groups(const double* p, std::size_t n, const double* l, std::size_t nl, const double* r,
                      std::size_t nr, double* o, std::int64_t* lo, std::int64_t* ro) {
  if (nl == 0 || nr == 0) throw InvalidInput("reduce_by_groups: the left and right groups must not be empty");
  std::vector<Quat> lefts(nl), rights(nr);
  for (std::size_t j = 0; j < nl; ++j) lefts[j] = scipy_convention::quat_from_xyzw(l + 4 * j);
  for (std::size_t k = 0; k < nr; ++k) rights[k] = scipy_convention::quat_from_xyzw(r + 4 * k);
  for (std::size_t i = 0; i < n; ++i) {
    const Quat pi = scipy_convention::quat_from_xyzw(p + 4 * i);
    double best = -1;
    std::size_t best_l = 0, best_r = 0;
    for (std::size_t j = 0; j < nl; ++j) {
      const Quat lp = lefts[j] * pi;
      for (std::size_t k = 0; k < nr; ++k) {
        const Quat& rk = rights[k];
        // w of (l p) r: w_a w_b - v_a . v_b
        const double s = std::abs(lp.w() * rk.w() - lp.vec().dot(rk.vec()));
        if (s > best) {
          best = s;
          best_l = j;
          best_r = k;
        }
      }
    }
    Eigen::Map<Eigen::Vector4d>(o + 4 * i) = Quat(lefts[best_l] * (pi * rights[best_r])).coeffs();
    lo[i] = static_cast<std::int64_t>(best_l);
    ro[i] = static_cast<std::int64_t>(best_r);
  }
}

}  // namespace rotkit
