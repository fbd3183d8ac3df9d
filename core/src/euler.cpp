#include "rotkit/core/euler.h"

#include <cctype>

#include "rotkit/core/error.h"

namespace rotkit {

EulerSequence EulerSequence::parse(std::string_view name) {
  const std::string shown(name);
  if (name.size() != 3) {
    throw InvalidInput("Euler sequence '" + shown +
                       "' must be three axis letters, e.g. ZYX (intrinsic) or xyz (extrinsic)");
  }
  // Letters first (so that "X1Z" is reported as a bad letter, not as mixed case).
  for (const char ch : name) {
    const char lower = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (lower < 'x' || lower > 'z') {
      throw InvalidInput("Euler sequence '" + shown + "' has '" + std::string(1, ch) +
                         "', not one of x, y, z");
    }
  }
  const bool upper = std::isupper(static_cast<unsigned char>(name[0])) != 0;
  EulerSequence seq;
  seq.intrinsic = upper;
  for (int n = 0; n < 3; ++n) {
    const char ch = name[n];
    const bool is_upper = std::isupper(static_cast<unsigned char>(ch)) != 0;
    if (is_upper != upper) {
      throw InvalidInput("Euler sequence '" + shown +
                         "' mixes upper case (intrinsic) and lower case (extrinsic) letters");
    }
    seq.axes[n] = std::tolower(static_cast<unsigned char>(ch)) - 'x';
  }
  if (seq.axes[0] == seq.axes[1] || seq.axes[1] == seq.axes[2]) {
    throw InvalidInput("Euler sequence '" + shown + "' repeats an axis in consecutive places");
  }
  return seq;
}

std::string EulerSequence::name() const {
  std::string s(3, ' ');
  for (int n = 0; n < 3; ++n) {
    s[n] = static_cast<char>((intrinsic ? 'X' : 'x') + axes[n]);
  }
  return s;
}

std::array<EulerSequence, 24> EulerSequence::all() {
  static const char* const kNames[12] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX",
                                         "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"};
  std::array<EulerSequence, 24> out;
  for (int n = 0; n < 12; ++n) {
    out[2 * n] = parse(kNames[n]);
    out[2 * n + 1] = out[2 * n];
    out[2 * n + 1].intrinsic = false;
  }
  return out;
}

}  // namespace rotkit
