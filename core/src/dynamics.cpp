#include "apsis/dynamics.hpp"

#include <algorithm>
#include <cmath>

#include "apsis/constants.hpp"

namespace apsis {

EquinoctialFrame equinoctial_frame(double p, double q) {
  const double scale = 1.0 / (1.0 + p * p + q * q);
  EquinoctialFrame frame;
  frame.f = scale * Vector3(1.0 - p * p + q * q, 2.0 * p * q, -2.0 * p);
  frame.g = scale * Vector3(2.0 * p * q, 1.0 + p * p - q * q, 2.0 * q);
  frame.w = scale * Vector3(2.0 * p, -2.0 * q, 1.0 - p * p - q * q);
  return frame;
}

namespace {

// The appendix's auxiliary quantities at one point of the orbit.
struct OrbitTerms {
  double a, h, k;
  double big_g;   // G = sqrt(1 − h² − k²)
  double beta;    // β = 1 / (1 + G)
  double n;       // mean motion
  double cf, sf;  // cos F, sin F
  double r;
};

OrbitTerms orbit_terms(const Equinoctial& el, double eccentric_longitude_rad) {
  OrbitTerms t{};
  t.a = el.a_km;
  t.h = el.h;
  t.k = el.k;
  t.big_g = std::sqrt(1.0 - t.h * t.h - t.k * t.k);
  t.beta = 1.0 / (1.0 + t.big_g);
  t.n = mean_motion_rad_per_s(t.a);
  t.cf = std::cos(eccentric_longitude_rad);
  t.sf = std::sin(eccentric_longitude_rad);
  t.r = t.a * (1.0 - t.k * t.cf - t.h * t.sf);
  return t;
}

InPlaneState in_plane_state_of(const OrbitTerms& terms) {
  const auto [a, h, k, big_g, beta, n, cf, sf, r] = terms;
  (void)big_g;
  InPlaneState s{};
  s.x_km = a * ((1.0 - h * h * beta) * cf + h * k * beta * sf - k);
  s.y_km = a * (h * k * beta * cf + (1.0 - k * k * beta) * sf - h);
  s.xdot_kmps = (a * a * n / r) * (h * k * beta * cf - (1.0 - h * h * beta) * sf);
  // ERRATA 1: the appendix omits β on the last term.
  s.ydot_kmps = (a * a * n / r) * ((1.0 - k * k * beta) * cf - h * k * beta * sf);
  return s;
}

}  // namespace

InPlaneState in_plane_state(const Equinoctial& el, double eccentric_longitude_rad) {
  return in_plane_state_of(orbit_terms(el, eccentric_longitude_rad));
}

CartesianState to_cartesian(const Equinoctial& el) {
  const double f_ecc = eccentric_longitude_rad(el);
  const InPlaneState s = in_plane_state(el, f_ecc);
  const EquinoctialFrame frame = equinoctial_frame(el.p, el.q);
  return {s.x_km * frame.f + s.y_km * frame.g, s.xdot_kmps * frame.f + s.ydot_kmps * frame.g};
}

Equinoctial to_equinoctial(const CartesianState& state) {
  const Vector3& r = state.r_km;
  const Vector3& v = state.v_kmps;
  const double mu = kMuEarthKm3PerS2;
  const Vector3 ang = r.cross(v);
  const Vector3 w = ang.normalized();
  Equinoctial el;
  el.p = w.x() / (1.0 + w.z());
  el.q = -w.y() / (1.0 + w.z());
  const double rn = r.norm();
  el.a_km = 1.0 / (2.0 / rn - v.squaredNorm() / mu);
  const EquinoctialFrame frame = equinoctial_frame(el.p, el.q);
  const Vector3 ecc = v.cross(ang) / mu - r / rn;
  el.k = ecc.dot(frame.f);
  el.h = ecc.dot(frame.g);
  const double x = r.dot(frame.f);
  const double y = r.dot(frame.g);
  const double big_g = std::sqrt(1.0 - el.h * el.h - el.k * el.k);
  const double beta = 1.0 / (1.0 + big_g);
  const double ag = el.a_km * big_g;
  const double cos_f = el.k + ((1.0 - el.k * el.k * beta) * x - el.h * el.k * beta * y) / ag;
  const double sin_f = el.h + ((1.0 - el.h * el.h * beta) * y - el.h * el.k * beta * x) / ag;
  const double f_ecc = std::atan2(sin_f, cos_f);
  el.lambda_rad = mean_longitude_from_eccentric_rad(el.h, el.k, f_ecc);
  return el;
}

GaussMatrix gauss_matrix(const Equinoctial& el, double eccentric_longitude_rad) {
  // One sine and cosine of F for the matrix and the in-plane state (the flight's inner loop:
  // minimum time at 1e-3 N/kg 44 ms instead of 53, bench/strategy_bench.cpp).
  const OrbitTerms terms = orbit_terms(el, eccentric_longitude_rad);
  const auto [a, h, k, big_g, beta, n, cf, sf, r] = terms;
  const double p = el.p;
  const double q = el.q;
  const double big_k = 1.0 + p * p + q * q;
  const InPlaneState s = in_plane_state_of(terms);
  const double x = s.x_km;
  const double y = s.y_km;

  // Partials of the in-plane position with respect to h and k at fixed λ (appendix).
  const double hk_term = h * cf - k * sf;
  const double b3 = beta * beta * beta / (1.0 - beta);
  const double ar = a / r;
  const double dx_dh = a * (-hk_term * (beta + h * h * b3) - ar * cf * (h * beta - sf));
  const double dx_dk = -a * (hk_term * h * k * b3 + 1.0 + ar * sf * (sf - h * beta));
  const double dy_dh = a * (hk_term * h * k * b3 - 1.0 + ar * cf * (k * beta - cf));
  const double dy_dk = a * (hk_term * (beta + k * k * b3) + ar * sf * (cf - k * beta));

  const double na2 = n * a * a;
  const double g_na2 = big_g / na2;
  const double out_of_plane = (q * y - p * x) / (big_g * na2);

  GaussMatrix m = GaussMatrix::Zero();
  m(0, 0) = 2.0 * s.xdot_kmps / (n * n * a);
  m(0, 1) = 2.0 * s.ydot_kmps / (n * n * a);
  m(1, 0) = g_na2 * (dx_dk - h * beta * s.xdot_kmps / n);
  m(1, 1) = g_na2 * (dy_dk - h * beta * s.ydot_kmps / n);
  m(1, 2) = k * out_of_plane;
  m(2, 0) = -g_na2 * (dx_dh + k * beta * s.xdot_kmps / n);
  m(2, 1) = -g_na2 * (dy_dh + k * beta * s.ydot_kmps / n);
  m(2, 2) = -h * out_of_plane;
  m(3, 2) = big_k * y / (2.0 * big_g * na2);
  m(4, 2) = big_k * x / (2.0 * big_g * na2);
  m(5, 0) = (-2.0 * x + big_g * (h * beta * dx_dh + k * beta * dx_dk)) / na2;
  m(5, 1) = (-2.0 * y + big_g * (h * beta * dy_dh + k * beta * dy_dk)) / na2;
  m(5, 2) = out_of_plane;
  return m;
}

Eigen::Matrix<double, 6, 1> element_rates(const Equinoctial& el,
                                          const Eigen::Ref<const Vector3>& u_fgw,
                                          double thrust_accel_kmps2) {
  const double f_ecc = eccentric_longitude_rad(el);
  Eigen::Matrix<double, 6, 1> rates = thrust_accel_kmps2 * (gauss_matrix(el, f_ecc) * u_fgw);
  rates(5) += mean_motion_rad_per_s(el.a_km);
  return rates;
}

LocalFrame local_frame_fgw(double true_longitude_rad) {
  const double c = std::cos(true_longitude_rad);
  const double s = std::sin(true_longitude_rad);
  return {Vector3(c, s, 0.0), Vector3(-s, c, 0.0), Vector3(0.0, 0.0, 1.0)};
}

Vector3 j2_acceleration_fgw(const Equinoctial& el, double eccentric_longitude_rad, double j2) {
  const InPlaneState s = in_plane_state(el, eccentric_longitude_rad);
  const EquinoctialFrame frame = equinoctial_frame(el.p, el.q);
  // The inertial z axis (the Earth's pole) in f, g, w components.
  const Vector3 pole_fgw(frame.f.z(), frame.g.z(), frame.w.z());
  const Vector3 r_fgw(s.x_km, s.y_km, 0.0);
  const double r = r_fgw.norm();
  const double z_over_r = r_fgw.dot(pole_fgw) / r;
  const double ratio = kEarthEquatorialRadiusKm / r;
  const double scale = -1.5 * j2 * kMuEarthKm3PerS2 / (r * r) * ratio * ratio;
  return scale * ((1.0 - 5.0 * z_over_r * z_over_r) / r * r_fgw + 2.0 * z_over_r * pole_fgw);
}

double shadow_depth_km(const Eigen::Ref<const Vector3>& r_km,
                       const Eigen::Ref<const Vector3>& sun_direction, double shadow_radius_km) {
  const double along_sun_km = r_km.dot(sun_direction);
  const double off_axis_km = (r_km - along_sun_km * sun_direction).norm();
  return std::min(shadow_radius_km - off_axis_km, -along_sun_km);
}

}  // namespace apsis
