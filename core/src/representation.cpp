#include "rotkit/core/representation.h"

#include <cmath>

#include "rotkit/core/convert.h"
#include "rotkit/core/error.h"
#include "rotkit/core/projection.h"

namespace rotkit {

Representation Representation::parse(std::string_view name) {
  Representation rep;
  if (name == "quat") {
    rep.kind = Kind::quat;
  } else if (name == "matrix") {
    rep.kind = Kind::matrix;
  } else if (name == "rotvec") {
    rep.kind = Kind::rotvec;
  } else if (name == "axis-angle") {
    rep.kind = Kind::axis_angle;
  } else if (name == "mrp") {
    rep.kind = Kind::mrp;
  } else if (name.substr(0, 6) == "euler:") {
    rep.kind = Kind::euler;
    rep.euler = EulerSequence::parse(name.substr(6));
  } else {
    throw InvalidInput("unknown representation '" + std::string(name) +
                       "' (expected quat, matrix, rotvec, axis-angle, mrp or euler:SEQ such as euler:ZYX)");
  }
  return rep;
}

std::string Representation::name() const {
  switch (kind) {
    case Kind::quat: return "quat";
    case Kind::matrix: return "matrix";
    case Kind::rotvec: return "rotvec";
    case Kind::axis_angle: return "axis-angle";
    case Kind::mrp: return "mrp";
    case Kind::euler: return "euler:" + euler.name();
  }
  return "?";
}

int Representation::size() const {
  switch (kind) {
    case Kind::quat: return 4;
    case Kind::matrix: return 9;
    case Kind::axis_angle: return 4;
    case Kind::rotvec:
    case Kind::mrp:
    case Kind::euler: return 3;
  }
  return 0;
}

namespace {
double from_radians(double a, AngleUnit unit) {
  return unit == AngleUnit::degrees ? a * (180.0 / pi<double>()) : a;
}
}  // namespace

Eigen::Quaterniond rotation_from_values(const double* v, const Representation& rep,
                                        const RepresentationOptions& options) {
  for (int k = 0; k < rep.size(); ++k) {
    if (!std::isfinite(v[k])) {
      throw InvalidInput(rep.name() + " value " + std::to_string(k + 1) + " is not finite");
    }
  }
  switch (rep.kind) {
    case Representation::Kind::quat: {
      const Eigen::Quaterniond q = quat_from_buffer(v, options.order);
      return canonical(checked_unit_quaternion(q, options.tolerance, "quaternion"));
    }
    case Representation::Kind::matrix: {
      Eigen::Matrix3d m;
      m << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
      return quat_from_matrix(checked_rotation(m, options.tolerance, "matrix"));
    }
    case Representation::Kind::rotvec: {
      const Eigen::Vector3d w(v[0], v[1], v[2]);
      if (options.unit == AngleUnit::radians) return quat_from_rotvec(w);
      // Degrees: the angle is |w|, reduced modulo 360 exactly before the
      // conversion (w * pi / 180 component by component would make the
      // angle of a huge vector rounding noise).
      const AxisAngle<double> aa = axis_angle_from_rotvec(w);
      return quat_from_axis_angle(aa.axis, angle_to_radians(aa.angle, AngleUnit::degrees));
    }
    case Representation::Kind::axis_angle: {
      check_unit_tolerance(options.tolerance, "axis-angle unit-axis check");
      const Eigen::Vector3d axis(v[0], v[1], v[2]);
      const double axis_norm = norm_scale_free(axis);
      if (!(axis_norm > 0)) throw InvalidInput("axis-angle has a zero axis");
      if (!(std::abs(axis_norm - 1.0) <= options.tolerance)) {
        throw InvalidInput("axis-angle axis has norm " + format_number(axis_norm) + ", not 1 (tolerance " +
                           format_number(options.tolerance) + ")");
      }
      return quat_from_axis_angle(axis, angle_to_radians(v[3], options.unit));
    }
    case Representation::Kind::mrp:
      return quat_from_mrp(Eigen::Vector3d(v[0], v[1], v[2]));
    case Representation::Kind::euler:
      return quat_from_euler(Eigen::Vector3d(v[0], v[1], v[2]), rep.euler, options.unit);
  }
  throw InvalidInput("unknown representation");
}

void values_from_rotation(const Eigen::Quaterniond& q_in, const Representation& rep,
                          const RepresentationOptions& options, double* out) {
  const Eigen::Quaterniond q = canonical(q_in);
  switch (rep.kind) {
    case Representation::Kind::quat:
      quat_to_buffer(q, out, options.order);
      return;
    case Representation::Kind::matrix: {
      const Eigen::Matrix3d m = matrix_from_quat(q);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) out[3 * r + c] = m(r, c);
      return;
    }
    case Representation::Kind::rotvec: {
      const Eigen::Vector3d w = rotvec_from_quat(q);
      for (int k = 0; k < 3; ++k) out[k] = from_radians(w[k], options.unit);
      return;
    }
    case Representation::Kind::axis_angle: {
      const AxisAngle<double> aa = axis_angle_from_quat(q);
      for (int k = 0; k < 3; ++k) out[k] = aa.axis[k];
      out[3] = from_radians(aa.angle, options.unit);
      return;
    }
    case Representation::Kind::mrp: {
      const Eigen::Vector3d p = mrp_from_quat(q);
      for (int k = 0; k < 3; ++k) out[k] = p[k];
      return;
    }
    case Representation::Kind::euler: {
      const EulerAngles<double> e = euler_from_quat(q, rep.euler, options.unit);
      for (int k = 0; k < 3; ++k) out[k] = e.angles[k];
      return;
    }
  }
}

}  // namespace rotkit
