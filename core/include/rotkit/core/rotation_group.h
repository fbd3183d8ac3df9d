// The finite rotation groups and reduction by them (scipy's
// Rotation.create_group and Rotation.reduce).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace rotkit {

/// The rotations of a finite group as scalar-last quaternions (x, y, z, w), in
/// scipy's create_group order and signs (4 values per rotation):
///  - 'T' (12): the Klein group {1, i, j, k} (pi about x, y, z, identity) and
///    the 8 quaternions (1/2)(1, +-1, +-1, +-1) (x = 1/2, w's sign outermost);
///  - 'O' (24): T, the 6 quarter turns about +-x, +-y, +-z and the 6 half
///    turns about the face diagonals (e_i +- e_j) / sqrt 2;
///  - 'I' (60): T and the 48 quaternions (1/2)(+-phi, +-1, +-1/phi, 0) under
///    the even permutations of the four components, one of each +-q pair (first
///    non-zero component positive) (Conway and Smith, "On Quaternions and
///    Octonions", 2003, ch. 3: the binary icosahedral group), in scipy's
///    order (lexicographic, components ranked +a < +b < +c < -a < -b < -c < 0
///    for a = 1/2, b = 1/(2 phi), c = phi/2; x, y, z, w);
///  - 'C' (order n): rotations by 2 pi k / n about `axis` (0, 1, 2 = x, y, z),
///    w = cos(pi k / n) (negative past pi, as scipy's from_rotvec);
///  - 'D' (2 n): C_n with w >= 0, then the n half turns about the axes
///    perpendicular to `axis` at angles pi k / n from the next coordinate axis
///    (w = cos(pi / 2), scipy's rounding).
/// Throws InvalidInput for another symbol, order < 1 (C, D) or axis outside 0..2.
std::vector<double> rotation_group_quats(char symbol, int order = 1, int axis = 2);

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
