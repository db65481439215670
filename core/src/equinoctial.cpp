#include "apsis/equinoctial.hpp"

#include <cmath>

#include "apsis/constants.hpp"

namespace apsis {

double eccentricity(const Equinoctial& el) { return std::hypot(el.h, el.k); }

double inclination_rad(const Equinoctial& el) { return 2.0 * std::atan(std::hypot(el.p, el.q)); }

double apogee_radius_km(const Equinoctial& el) { return el.a_km * (1.0 + eccentricity(el)); }

double perigee_radius_km(const Equinoctial& el) { return el.a_km * (1.0 - eccentricity(el)); }

double mean_motion_rad_per_s(double a_km) {
  return std::sqrt(kMuEarthKm3PerS2 / (a_km * a_km * a_km));
}

double orbital_period_s(double a_km) { return 2.0 * kPi / mean_motion_rad_per_s(a_km); }

double longitude_of_perigee_rad(const Equinoctial& el) { return std::atan2(el.h, el.k); }

double mean_longitude_from_eccentric_rad(double h, double k, double eccentric_longitude_rad) {
  const double f = eccentric_longitude_rad;
  return f + h * std::cos(f) - k * std::sin(f);
}

double eccentric_longitude_rad(const Equinoctial& el) {
  // Newton on g(F) = F + h cos F − k sin F − λ; g' = 1 − h sin F − k cos F ≥ 1 − e > 0, and
  // g'' is bounded by e, so iteration from F = λ converges for e < 1. Near e → 1 Newton can
  // overshoot; the step is limited to keep it monotone.
  const double lambda = el.lambda_rad;
  double f = lambda;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const double sin_f = std::sin(f);
    const double cos_f = std::cos(f);
    const double residual = f + el.h * cos_f - el.k * sin_f - lambda;
    const double slope = 1.0 - el.h * sin_f - el.k * cos_f;
    double step = residual / slope;
    if (std::abs(step) > 1.0) step = std::copysign(1.0, step);
    f -= step;
    if (std::abs(step) <= 1e-15 * std::max(1.0, std::abs(f))) break;
  }
  return f;
}

double radius_km(const Equinoctial& el, double eccentric_longitude_rad) {
  return el.a_km * (1.0 - el.k * std::cos(eccentric_longitude_rad) -
                    el.h * std::sin(eccentric_longitude_rad));
}

double true_longitude_rad(const Equinoctial& el, double eccentric_longitude_rad) {
  const double e2 = el.h * el.h + el.k * el.k;
  const double beta = 1.0 / (1.0 + std::sqrt(1.0 - e2));
  const double cf = std::cos(eccentric_longitude_rad);
  const double sf = std::sin(eccentric_longitude_rad);
  const double x = (1.0 - el.h * el.h * beta) * cf + el.h * el.k * beta * sf - el.k;
  const double y = el.h * el.k * beta * cf + (1.0 - el.k * el.k * beta) * sf - el.h;
  return std::atan2(y, x);
}

double speed_kmps(double a_km, double r_km) {
  return std::sqrt(kMuEarthKm3PerS2 * (2.0 / r_km - 1.0 / a_km));
}

Equinoctial rotated_in_plane(const Equinoctial& el, double angle_rad) {
  const double c = std::cos(angle_rad);
  const double s = std::sin(angle_rad);
  Equinoctial out = el;
  out.k = c * el.k - s * el.h;
  out.h = s * el.k + c * el.h;
  out.lambda_rad = el.lambda_rad + angle_rad;
  return out;
}

double wrap_pi(double angle_rad) {
  double wrapped = std::remainder(angle_rad, 2.0 * kPi);
  if (wrapped <= -kPi) wrapped += 2.0 * kPi;
  return wrapped;
}

}  // namespace apsis
