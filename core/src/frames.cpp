#include "apsis/frames.hpp"

#include <cmath>

namespace apsis {

RtnBasis rtn_basis(const CartesianState& state) {
  RtnBasis b;
  b.r = state.r_km.normalized();
  b.n = state.r_km.cross(state.v_kmps).normalized();
  b.t = b.n.cross(b.r);
  return b;
}

Matrix3 inertial_to_rtn_matrix(const RtnBasis& basis) {
  Matrix3 m;
  m.row(0) = basis.r.transpose();
  m.row(1) = basis.t.transpose();
  m.row(2) = basis.n.transpose();
  return m;
}

Vector3 inertial_to_rtn(const RtnBasis& basis, const Eigen::Ref<const Vector3>& inertial) {
  return {basis.r.dot(inertial), basis.t.dot(inertial), basis.n.dot(inertial)};
}

Vector3 rtn_to_inertial(const RtnBasis& basis, const Eigen::Ref<const Vector3>& rtn) {
  return rtn.x() * basis.r + rtn.y() * basis.t + rtn.z() * basis.n;
}

Vector3 thrust_direction_fgw(double yaw_rad, double pitch_rad) {
  const double cb = std::cos(pitch_rad);
  return {std::cos(yaw_rad) * cb, std::sin(yaw_rad) * cb, std::sin(pitch_rad)};
}

Vector3 fgw_to_inertial(const EquinoctialFrame& frame, const Eigen::Ref<const Vector3>& fgw) {
  return fgw.x() * frame.f + fgw.y() * frame.g + fgw.z() * frame.w;
}

Vector3 thrust_direction_inertial(const Equinoctial& el, double yaw_rad, double pitch_rad) {
  return fgw_to_inertial(equinoctial_frame(el.p, el.q), thrust_direction_fgw(yaw_rad, pitch_rad));
}

Matrix3 rotation_about_z(double angle_rad) {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  Matrix3 m;
  m << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return m;
}

CartesianState rotated_about_z(const CartesianState& state, double angle_rad) {
  const Matrix3 m = rotation_about_z(angle_rad);
  return {m * state.r_km, m * state.v_kmps};
}

Equinoctial rotated_about_z(const Equinoctial& el, double angle_rad) {
  // (q, p) = tan(i/2)(cos Ω, sin Ω) and (k, h) = e(cos ϖ, sin ϖ) turn by the angle; the mean
  // longitude M + ϖ advances by it. (The f, g axes do not simply rotate with the orbit: f is
  // tied to Ω, so yaw angles measured from f change under this rotation, vectors do not.)
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  Equinoctial out = el;
  out.q = c * el.q - s * el.p;
  out.p = s * el.q + c * el.p;
  out.k = c * el.k - s * el.h;
  out.h = s * el.k + c * el.h;
  out.lambda_rad = el.lambda_rad + angle_rad;
  return out;
}

}  // namespace apsis
