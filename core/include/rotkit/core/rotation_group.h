// Reduction of rotations by finite groups (scipy's Rotation.reduce).
#pragma once

#include <cstddef>
#include <cstdint>

namespace rotkit {

/// For each p_i of n scalar-last quaternions (x, y, z, w), the pair (l, r) of
/// left[0..nl) x right[0..nr) (nl, nr >= 1) for which l p_i r has the smallest
/// rotation angle, i.e. the largest |w(l p r)| (angle = 2 acos |w|); the first
/// maximum in l-major order (scipy's argmax over the flattened (l, r) table).
/// Writes l p_i r (its sign as the product gives, not canonical) and the two
/// indices. Brute force, O(n nl nr): the groups are small (at most 60).
/// Throws InvalidInput for an empty left or right set.
void reduce_by_groups(const double* p_xyzw, std::size_t n, const double* left_xyzw, std::size_t nl,
                      const double* right_xyzw, std::size_t nr, double* out_xyzw, std::int64_t* left_index,
                      std::int64_t* right_index);

}  // namespace rotkit
