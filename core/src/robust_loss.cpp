// The robust losses of robust_loss.h: rho, rho', rho'' in Ceres' convention,
// and the one NAME[:SCALE] parser.
#include "rotkit/core/robust_loss.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>

#include "rotkit/core/error.h"

namespace rotkit {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Ceres clamps rho' of Huber, Cauchy and soft L1 away from 0 by this (its
// loss_function.cc), so that the Gauss-Newton step stays defined; the same
// here keeps rotkit's losses identical to Ceres' inside a solve.
constexpr double kMinWeight = std::numeric_limits<double>::min();

std::string normalized_name(std::string_view name) {
  std::string out(name);
  for (char& ch : out) {
    if (ch == '-') ch = '_';
  }
  return out;
}

}  // namespace

void RobustLoss::evaluate(double s, double out[3]) const {
  const double c2 = scale * scale;
  switch (kind) {
    case LossKind::none:
      out[0] = s;
      out[1] = 1.0;
      out[2] = 0.0;
      return;
    case LossKind::huber:
      if (s > c2) {
        const double r = std::sqrt(s);
        out[0] = 2.0 * scale * r - c2;
        out[1] = std::max(kMinWeight, scale / r);
        out[2] = -out[1] / (2.0 * s);
      } else {
        out[0] = s;
        out[1] = 1.0;
        out[2] = 0.0;
      }
      return;
    case LossKind::soft_l1: {
      // rho = 2 c^2 (sqrt(1 + s/c^2) - 1), as 2 s / (sqrt(1 + s/c^2) + 1):
      // no cancellation for s << c^2.
      const double sum = 1.0 + s / c2;
      const double root = std::sqrt(sum);
      out[0] = s == kInf ? kInf : 2.0 * s / (root + 1.0);
      out[1] = std::max(kMinWeight, 1.0 / root);
      out[2] = s == kInf ? 0.0 : -(out[1] / c2) / (2.0 * sum);
      return;
    }
    case LossKind::cauchy: {
      const double sum = 1.0 + s / c2;
      const double inv = 1.0 / sum;
      out[0] = c2 * std::log1p(s / c2);
      out[1] = std::max(kMinWeight, inv);
      out[2] = -(inv / c2) * inv;
      return;
    }
    case LossKind::arctan: {
      // rho = c^2 atan(s / c^2) (Ceres' ArctanLoss(c^2)).
      const double x = s / c2;
      const double inv = x == kInf ? 0.0 : 1.0 / (1.0 + x * x);
      out[0] = c2 * std::atan(x);
      out[1] = inv;
      out[2] = x == kInf ? 0.0 : -2.0 * x * inv * inv / c2;
      return;
    }
    case LossKind::geman_mcclure: {
      // rho = s c^2 / (c^2 + s); written so that s = inf gives c^2, not inf/inf.
      const double d = c2 + s;
      const double ratio = c2 / d;  // in (0, 1]
      out[0] = s == kInf ? c2 : s * ratio;
      out[1] = ratio * ratio;
      out[2] = -2.0 * ratio * ratio / d;
      return;
    }
    case LossKind::tukey:
      if (s <= c2) {
        // c^2/3 (1 - v^3) with v = 1 - s/c^2, as (s/3)(1 + v + v^2): no
        // cancellation for s << c^2, where 1 - v^3 would keep few digits.
        const double v = 1.0 - s / c2;
        out[0] = s / 3.0 * (1.0 + v + v * v);
        out[1] = v * v;
        out[2] = -2.0 / c2 * v;
      } else {
        out[0] = c2 / 3.0;
        out[1] = 0.0;
        out[2] = 0.0;
      }
      return;
    case LossKind::truncated_least_squares:
      out[0] = s <= c2 ? s : c2;
      out[1] = s <= c2 ? 1.0 : 0.0;
      out[2] = 0.0;
      return;
  }
  throw InvalidInput("robust loss: unknown kind " + std::to_string(static_cast<int>(kind)));
}

double RobustLoss::rho(double s) const {
  double out[3];
  evaluate(s, out);
  return out[0];
}

double RobustLoss::weight(double s) const {
  // rho' alone for the kinds whose rho costs a log1p or an atan: IRLS loops
  // call this once per residual per iteration (the same expressions as evaluate()).
  const double c2 = scale * scale;
  switch (kind) {
    case LossKind::cauchy: return std::max(kMinWeight, 1.0 / (1.0 + s / c2));
    case LossKind::arctan: {
      const double x = s / c2;
      return x == kInf ? 0.0 : 1.0 / (1.0 + x * x);
    }
    default: break;
  }
  double out[3];
  evaluate(s, out);
  return out[1];
}

bool RobustLoss::convex() const {
  return kind == LossKind::none || kind == LossKind::huber || kind == LossKind::soft_l1;
}

const char* to_string(LossKind kind) {
  switch (kind) {
    case LossKind::none: return "none";
    case LossKind::huber: return "huber";
    case LossKind::soft_l1: return "soft_l1";
    case LossKind::cauchy: return "cauchy";
    case LossKind::arctan: return "arctan";
    case LossKind::geman_mcclure: return "geman-mcclure";
    case LossKind::tukey: return "tukey";
    case LossKind::truncated_least_squares: return "tls";
  }
  return "?";
}

std::string to_string(const RobustLoss& loss) {
  if (loss.kind == LossKind::none) return "none";
  // The shortest decimal that reads back as the same double.
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, loss.scale);
  return std::string(to_string(loss.kind)) + ":" + (ec == std::errc() ? std::string(buf, end) : format_number(loss.scale));
}

const char* robust_loss_syntax() {
  return "none, huber[:S], soft_l1[:S], cauchy[:S], arctan[:S], geman-mcclure[:S], tukey[:S], tls[:S]";
}

LossKind parse_loss_kind(std::string_view name) {
  const std::string n = normalized_name(name);
  for (LossKind kind : kAllLossKinds) {
    if (n == normalized_name(to_string(kind))) return kind;
  }
  if (n == "gm") return LossKind::geman_mcclure;
  if (n == "truncated" || n == "truncated_least_squares") return LossKind::truncated_least_squares;
  throw InvalidInput("unknown robust loss " + quote_for_message(name) +
                     " (expected none, huber, soft_l1, cauchy, arctan, geman-mcclure, tukey or tls)");
}

void check_robust_loss(const RobustLoss& loss, const char* where) {
  if (loss.kind == LossKind::none) return;
  if (!(std::isfinite(loss.scale) && loss.scale > 0.0)) {
    throw InvalidInput(std::string(where) + ": the scale of the " + to_string(loss.kind) +
                       " loss must be finite and > 0, got " + format_number(loss.scale));
  }
}

namespace {

RobustLoss parse_loss(std::string_view text, const double* default_scale) {
  const std::size_t colon = text.find(':');
  const std::string_view name = text.substr(0, colon);
  RobustLoss loss;
  loss.kind = parse_loss_kind(name);
  if (colon == std::string_view::npos) {
    if (loss.kind == LossKind::none) return loss;
    if (default_scale == nullptr) {
      throw InvalidInput("robust loss " + quote_for_message(text) + " needs a scale: " + std::string(name) +
                         ":SCALE");
    }
    loss.scale = *default_scale;
    check_robust_loss(loss, "robust loss");
    return loss;
  }
  const std::string_view value = text.substr(colon + 1);
  if (loss.kind == LossKind::none) {
    throw InvalidInput("robust loss " + quote_for_message(text) + ": 'none' takes no scale");
  }
  double scale = 0.0;
  const char* first = value.data();
  const char* last = value.data() + value.size();
  // from_chars: no leading '+' or white space, no locale; the whole text must be the number.
  const auto [end, ec] = std::from_chars(first, last, scale);
  if (value.empty() || ec != std::errc() || end != last || !std::isfinite(scale) || !(scale > 0.0)) {
    throw InvalidInput("robust loss " + quote_for_message(text) + ": the scale " + quote_for_message(value) +
                       " must be a finite number > 0");
  }
  loss.scale = scale;
  return loss;
}

}  // namespace

RobustLoss parse_robust_loss(std::string_view text, double default_scale) {
  return parse_loss(text, &default_scale);
}

RobustLoss parse_robust_loss(std::string_view text) { return parse_loss(text, nullptr); }

}  // namespace rotkit
