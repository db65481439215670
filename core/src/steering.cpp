#include "apsis/steering.hpp"

#include <cmath>

#include "apsis/constants.hpp"

namespace apsis {

Vector3 max_semi_major_axis_rate_direction(const Equinoctial& el, double eccentric_longitude_rad) {
  const GaussMatrix m = gauss_matrix(el, eccentric_longitude_rad);
  const double alpha = std::atan2(m(0, 1), m(0, 0));
  return {std::cos(alpha), std::sin(alpha), 0.0};
}

Vector3 apogee_holding_direction(const Equinoctial& el, double eccentric_longitude_rad) {
  const double e = eccentricity(el);
  const double true_lon = true_longitude_rad(el, eccentric_longitude_rad);
  const double nu = true_lon - longitude_of_perigee_rad(el);
  const double cos_nu = std::cos(nu);
  // Gradient of r_a over (a_r, a_t), divided by 2 cos(ν/2) > 0 or < 0: only its line matters.
  const double grad_r = std::sin(nu / 2.0);
  const double grad_t = std::cos(nu / 2.0) * (2.0 - e + e * cos_nu) / (1.0 + e * cos_nu);
  double u_r = -grad_t;
  double u_t = grad_r;
  // Of the two directions along the level line take the one with da/dt > 0
  // (da/dt ∝ e sin ν·a_r + (1 + e cos ν)·a_t).
  if (e * std::sin(nu) * u_r + (1.0 + e * cos_nu) * u_t < 0.0) {
    u_r = -u_r;
    u_t = -u_t;
  }
  const double norm = std::hypot(u_r, u_t);
  u_r /= norm;
  u_t /= norm;
  const LocalFrame frame = local_frame_fgw(true_lon);
  return u_r * frame.radial + u_t * frame.transverse;
}

double anomaly_from_apogee_rad(const Equinoctial& el, double eccentric_longitude_rad) {
  return wrap_pi(eccentric_longitude_rad - longitude_of_perigee_rad(el) - kPi);
}

double radial_motion(const Equinoctial& el, double eccentric_longitude_rad) {
  return el.k * std::sin(eccentric_longitude_rad) - el.h * std::cos(eccentric_longitude_rad);
}

}  // namespace apsis
