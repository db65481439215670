// Checks of the equinoctial dynamics against Cartesian two-body motion with thrust.
#include "apsis/dynamics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "apsis/constants.hpp"

namespace apsis {
namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;

Vector6 as_vector(const Equinoctial& el) {
  Vector6 v;
  v << el.a_km, el.h, el.k, el.p, el.q, el.lambda_rad;
  return v;
}

// Random elliptic orbit: a in [7000, 45000] km, e < 0.8, i < 150°.
Equinoctial random_orbit(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double e = 0.8 * unit(rng);
  const double i = 150.0 * kRadPerDeg * unit(rng);
  const double raan = 2.0 * kPi * unit(rng);
  const double lon_perigee = 2.0 * kPi * unit(rng);
  Equinoctial el;
  el.a_km = 7000.0 + 38000.0 * unit(rng);
  el.h = e * std::sin(lon_perigee);
  el.k = e * std::cos(lon_perigee);
  el.p = std::tan(i / 2.0) * std::sin(raan);
  el.q = std::tan(i / 2.0) * std::cos(raan);
  el.lambda_rad = 2.0 * kPi * unit(rng) - kPi;
  return el;
}

Vector3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  return Vector3(normal(rng), normal(rng), normal(rng)).normalized();
}

// Element rates by finite differences of the Cartesian→equinoctial map along the Cartesian
// two-body-plus-thrust derivative (ṙ = v, v̇ = −μr/r³ + a_T·û): the directional derivative
// d/dε X(s + ε·ṡ) at ε = 0, by central differences with one Richardson step (error O(dt⁴)).
Vector6 finite_difference_rates(const Equinoctial& el, const Vector3& u_fgw, double accel) {
  const CartesianState s = to_cartesian(el);
  const EquinoctialFrame frame = equinoctial_frame(el.p, el.q);
  const Vector3 u = u_fgw.x() * frame.f + u_fgw.y() * frame.g + u_fgw.z() * frame.w;
  const double rn = s.r_km.norm();
  const Vector3 acc = -kMuEarthKm3PerS2 * s.r_km / (rn * rn * rn) + accel * u;
  auto central = [&](double dt) {
    const Equinoctial plus = to_equinoctial({s.r_km + dt * s.v_kmps, s.v_kmps + dt * acc});
    const Equinoctial minus = to_equinoctial({s.r_km - dt * s.v_kmps, s.v_kmps - dt * acc});
    Vector6 d = (as_vector(plus) - as_vector(minus)) / (2.0 * dt);
    d(5) = std::remainder(plus.lambda_rad - minus.lambda_rad, 2.0 * kPi) / (2.0 * dt);
    return d;
  };
  const double dt = 1e-3 * rn / s.v_kmps.norm();  // 1e-3 rad of local angular motion
  return (4.0 * central(dt / 2.0) - central(dt)) / 3.0;
}

TEST(EquinoctialConversion, CartesianRoundTripRecoversElements) {
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const Equinoctial el = random_orbit(rng);
    const Equinoctial back = to_equinoctial(to_cartesian(el));
    EXPECT_NEAR(back.a_km, el.a_km, 1e-12 * el.a_km * 1e3);
    EXPECT_NEAR(back.h, el.h, 1e-12);
    EXPECT_NEAR(back.k, el.k, 1e-12);
    EXPECT_NEAR(back.p, el.p, 1e-12);
    EXPECT_NEAR(back.q, el.q, 1e-12);
    EXPECT_NEAR(std::remainder(back.lambda_rad - el.lambda_rad, 2 * kPi), 0.0, 1e-12);
  }
}

TEST(EquinoctialConversion, KeplerSolutionSatisfiesKeplersEquation) {
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 1000; ++trial) {
    const Equinoctial el = random_orbit(rng);
    const double f = eccentric_longitude_rad(el);
    EXPECT_NEAR(mean_longitude_from_eccentric_rad(el.h, el.k, f), el.lambda_rad, 1e-14);
  }
}

// Against an independent solution: bisection in long double on g(F) = F + h cos F − k sin F − λ,
// increasing (g' ≥ 1 − e) with its root within e of λ. Eccentricities from 0 to 0.95 (the
// spirals' 1e-6 to the GTO's 0.73) and mean longitudes up to 2e4 rad (3,000 revolutions of a
// transfer): within 4 units of rounding of max(1, |F|) of the bisection's root. Measured once
// against a mutant whose Newton iteration stops on its quadratic error bound taken 1e4 times too
// loosely: 728 of the 2000 miss.
TEST(EquinoctialConversion, KeplerSolutionMatchesBisection) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const double e = trial % 4 == 0 ? 0.95 * unit(rng) : std::pow(10.0, -6.0 + 6.0 * unit(rng)) * 0.95;
    const double lon_perigee = 2.0 * kPi * unit(rng);
    Equinoctial el;
    el.a_km = 7000.0;
    el.h = e * std::sin(lon_perigee);
    el.k = e * std::cos(lon_perigee);
    el.lambda_rad = (unit(rng) - 0.5) * (trial % 2 == 0 ? 2.0 * kPi : 4e4);
    const long double h = el.h;
    const long double k = el.k;
    const long double lambda = el.lambda_rad;
    long double lo = lambda - 1.0L;
    long double hi = lambda + 1.0L;
    for (int i = 0; i < 200; ++i) {
      const long double mid = 0.5L * (lo + hi);
      (mid + h * std::cos(mid) - k * std::sin(mid) - lambda < 0.0L ? lo : hi) = mid;
    }
    const double f = eccentric_longitude_rad(el);
    const double ulp = std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(f));
    EXPECT_NEAR(f, static_cast<double>(0.5L * (lo + hi)), 4.0 * ulp) << "e " << e << " lambda " << el.lambda_rad;
  }
}

// With one Richardson step the difference quotient's truncation error is O(dt⁴) ~ 1e-12 of the
// gravitational rate (1e-9 of the thrust rate at 10 N/kg) and its round-off ε·|X|/dt ~ 1e-10; the
// worst case measured over 300 random states is 3e-9. The brief asks for agreement to ~1e-7; ERRATA
// 1 says the printed Ẏ is ~11 % off, so the tolerance separates the two readings by six orders.
constexpr double kFiniteDifferenceRelTol = 1e-7;

TEST(GaussMatrix, ThrustRatesMatchFiniteDifferencedCartesianDynamics) {
  std::mt19937_64 rng(3);
  const double accel = 1e-5;  // km/s² (10 N/kg): large enough to stand out of FD noise
  double worst = 0.0;
  for (int trial = 0; trial < 300; ++trial) {
    const Equinoctial el = random_orbit(rng);
    const Vector3 u = random_unit(rng);
    const Vector6 analytic = element_rates(el, u, accel);
    const Vector6 numeric = finite_difference_rates(el, u, accel);
    const Vector6 coast = element_rates(el, Vector3::Zero(), 0.0);
    // Compare the thrust-induced part of each rate, scaled by the largest such rate per element.
    const Vector6 thrust_part = analytic - coast;
    const Vector6 diff = analytic - numeric;
    const GaussMatrix m = gauss_matrix(el, eccentric_longitude_rad(el));
    for (int row = 0; row < 6; ++row) {
      const double scale = accel * m.row(row).norm();
      if (scale == 0.0) continue;
      const double rel = std::abs(diff(row)) / scale;
      worst = std::max(worst, rel);
      EXPECT_LT(rel, kFiniteDifferenceRelTol)
          << "row " << row << " trial " << trial << " analytic " << thrust_part(row);
    }
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
}

TEST(GaussMatrix, PrintedAppendixYdotIsMeasurablyWrong) {
  // ERRATA 1 claim: the printed Ẏ (β missing on the hkF sin F term) is ~11 % off. Rebuild the
  // da/dt row with the printed Ẏ and show it misses the finite-difference rate by far more than
  // kFiniteDifferenceRelTol for an eccentric orbit.
  Equinoctial el{24000.0, 0.5, 0.3, 0.1, 0.2, 1.0};
  const double f = eccentric_longitude_rad(el);
  const double big_g = std::sqrt(1 - el.h * el.h - el.k * el.k);
  const double beta = 1 / (1 + big_g);
  const double n = mean_motion_rad_per_s(el.a_km);
  const double r = radius_km(el, f);
  const double ydot_printed = (el.a_km * el.a_km * n / r) *
                              ((1 - el.k * el.k * beta) * std::cos(f) - el.h * el.k * std::sin(f));
  const double accel = 1e-5;
  const Vector3 u(0.0, 1.0, 0.0);
  const double printed_rate = accel * 2.0 * ydot_printed / (n * n * el.a_km);
  const double numeric = finite_difference_rates(el, u, accel)(0);
  const double corrected = element_rates(el, u, accel)(0);
  const double scale = std::abs(numeric);
  EXPECT_LT(std::abs(corrected - numeric) / scale, kFiniteDifferenceRelTol);
  EXPECT_GT(std::abs(printed_rate - numeric) / scale, 1e-2);
}

TEST(GaussMatrix, NormalThrustLeavesSemiMajorAxisAndEccentricityUnchanged) {
  std::mt19937_64 rng(4);
  for (int trial = 0; trial < 100; ++trial) {
    const Equinoctial el = random_orbit(rng);
    const GaussMatrix m = gauss_matrix(el, eccentric_longitude_rad(el));
    EXPECT_EQ(m(0, 2), 0.0);
    EXPECT_NEAR(el.h * m(1, 2) + el.k * m(2, 2), 0.0, 1e-18 * el.a_km);
  }
}

TEST(GaussMatrix, MaximumDaDtYawPointsAlongVelocity) {
  // Eq. 21 with atan2 (ERRATA 4): α = atan2(M12, M11) is the flight direction.
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 100; ++trial) {
    const Equinoctial el = random_orbit(rng);
    const double f = eccentric_longitude_rad(el);
    const GaussMatrix m = gauss_matrix(el, f);
    const double alpha = std::atan2(m(0, 1), m(0, 0));
    const InPlaneState s = in_plane_state(el, f);
    EXPECT_NEAR(std::remainder(alpha - std::atan2(s.ydot_kmps, s.xdot_kmps), 2 * kPi), 0.0, 1e-12);
    // The plain arctangent is off by π wherever M11 < 0.
    if (m(0, 0) < 0) {
      EXPECT_GT(std::abs(std::remainder(std::atan(m(0, 1) / m(0, 0)) - alpha, 2 * kPi)), 3.0);
    }
  }
}

}  // namespace
}  // namespace apsis
