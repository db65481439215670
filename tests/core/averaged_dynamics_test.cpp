// The orbit-averaged Gauss equations against independent computations: the project's fgw Gauss
// matrix averaged by a fine sum in time, a Cartesian cylinder test for the shadow, the closed
// form of the nodal regression, and published Sun positions.
#include "apsis/averaged_dynamics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"
#include "apsis/sun.hpp"

namespace apsis {
namespace {

// Elements from radii and angles (degrees).
Equinoctial orbit(double rp_km, double ra_km, double i_deg, double raan_deg, double argp_deg) {
  const double a = 0.5 * (rp_km + ra_km);
  const double e = (ra_km - rp_km) / (ra_km + rp_km);
  const double raan = raan_deg * kRadPerDeg;
  const double varpi = raan + argp_deg * kRadPerDeg;
  const double rho = std::tan(0.5 * i_deg * kRadPerDeg);
  return {a, e * std::sin(varpi), e * std::cos(varpi), rho * std::sin(raan), rho * std::cos(raan), 0.0};
}

const Equinoctial kGto = orbit(6628.137, 42164.137, 27.0, 30.0, 180.0);
const Equinoctial kSuperSync = orbit(6788.137, 69378.137, 28.0, 100.0, 210.0);

// A fixed steering law, smooth and with all three components.
Vector3 test_law(const Equinoctial& /*el*/, const OrbitNode& node) {
  const double l = node.true_longitude_rad;
  return Vector3(0.3 * std::sin(l), 1.0, 0.5 * std::cos(l - 0.4)).normalized();
}

// Element rates at mean longitude λ from the project's Gauss matrix (f, g, w frame).
Eigen::Matrix<double, 6, 1> osculating_rates(Equinoctial el, double lambda, double f_kmps2) {
  el.lambda_rad = lambda;
  const double f_ecc = eccentric_longitude_rad(el);
  const double l = true_longitude_rad(el, f_ecc);
  OrbitNode node{f_ecc, l, radius_km(el, f_ecc)};
  const Vector3 u = test_law(el, node);
  const LocalFrame frame = local_frame_fgw(l);
  const Vector3 u_fgw = u.x() * frame.radial + u.y() * frame.transverse + u.z() * frame.normal;
  return element_rates(el, u_fgw, f_kmps2);
}

TEST(AveragedDynamics, RtnGaussMatrixMatchesTheFgwOne) {
  for (const Equinoctial& el : {kGto, kSuperSync}) {
    for (double f_ecc = 0.1; f_ecc < 2.0 * kPi; f_ecc += 0.7) {
      const double l = true_longitude_rad(el, f_ecc);
      const RtnGaussMatrix b = rtn_gauss_matrix(el, f_ecc);
      const GaussMatrix m = gauss_matrix(el, f_ecc);
      for (int c = 0; c < 3; ++c) {
        const Vector3 u = Vector3::Unit(c);
        const Eigen::Matrix<double, 6, 1> fgw = m * rtn_to_fgw(u, l);
        const SlowVector rtn = b * u;
        for (int i = 0; i < 5; ++i) {
          const double scale = m.row(i).norm();
          EXPECT_NEAR(rtn(i), fgw(i), 1e-12 * scale) << "row " << i << " column " << c;
        }
      }
    }
  }
}

// A uniform sum in mean anomaly is a uniform sum in time; the integrand is periodic and smooth,
// so 20000 points give the average to rounding.
TEST(AveragedDynamics, AveragedRatesMatchAFineSumInTime) {
  constexpr int kTimeSamples = 20000;
  constexpr double kF = 1e-7;  // km/s²
  for (const Equinoctial& el : {kGto, kSuperSync}) {
    Eigen::Matrix<double, 6, 1> sum = Eigen::Matrix<double, 6, 1>::Zero();
    for (int j = 0; j < kTimeSamples; ++j) sum += osculating_rates(el, 2.0 * kPi * j / kTimeSamples, kF);
    sum /= kTimeSamples;
    AveragingOptions options;
    const AveragedRates avg = averaged_rates(el, kF, test_law, options);
    const double a_scale = 2.0 * kF * std::pow(el.a_km, 1.5) / std::sqrt(kMuEarthKm3PerS2);
    const double angle_scale = kF / std::sqrt(kMuEarthKm3PerS2 / el.a_km);
    EXPECT_NEAR(avg.elements_per_s(0), sum(0), 1e-9 * a_scale);
    for (int i = 1; i < 5; ++i) EXPECT_NEAR(avg.elements_per_s(i), sum(i), 1e-9 * angle_scale) << i;
    EXPECT_NEAR(avg.mean_longitude_rad_per_s, sum(5), 1e-9 * angle_scale + 1e-15);
    EXPECT_NEAR(avg.lit_fraction, 1.0, 1e-13);
    std::printf("averaged vs time sum: da/dt %.12g vs %.12g km/s, dh/dt %.9g vs %.9g 1/s\n",
                avg.elements_per_s(0), sum(0), avg.elements_per_s(1), sum(1));
  }
}

// A firing window (its ends are panel ends) against a fine midpoint sum of the osculating
// rates over the same arc of eccentric longitude, weighted by dt ∝ (r/a) dF (the sum's error
// goes as its step squared: ~1e-11 of the rates), and its lit fraction against the closed form
// Δλ/2π (λ = F + h cos F − k sin F, so dλ = (r/a) dF). The second window straddles F = 0.
TEST(AveragedDynamics, FiringWindowMatchesAFineSumOverItsArc) {
  constexpr int kSamples = 200000;
  constexpr double kF = 1e-7;  // km/s²
  for (const Equinoctial& el : {kGto, kSuperSync}) {
    for (const LongitudeArc& window : {LongitudeArc{1.0, 2.5}, LongitudeArc{-0.7, 0.9}}) {
      const double width = window.end_rad - window.begin_rad;
      Eigen::Matrix<double, 6, 1> sum = Eigen::Matrix<double, 6, 1>::Zero();
      for (int j = 0; j < kSamples; ++j) {
        const double f_ecc = window.begin_rad + (j + 0.5) * width / kSamples;
        const double lambda = mean_longitude_from_eccentric_rad(el.h, el.k, f_ecc);
        sum += osculating_rates(el, lambda, kF) * (radius_km(el, f_ecc) / el.a_km);
      }
      sum *= width / kSamples / kTwoPi;
      AveragingOptions options;
      options.firing_window = window;
      const AveragedRates avg = averaged_rates(el, kF, test_law, options);
      const double a_scale = 2.0 * kF * std::pow(el.a_km, 1.5) / std::sqrt(kMuEarthKm3PerS2);
      const double angle_scale = kF / std::sqrt(kMuEarthKm3PerS2 / el.a_km);
      EXPECT_NEAR(avg.elements_per_s(0), sum(0), 1e-9 * a_scale);
      for (int i = 1; i < 5; ++i) EXPECT_NEAR(avg.elements_per_s(i), sum(i), 1e-9 * angle_scale) << i;
      const double lit = (mean_longitude_from_eccentric_rad(el.h, el.k, window.end_rad) -
                          mean_longitude_from_eccentric_rad(el.h, el.k, window.begin_rad)) /
                         kTwoPi;
      EXPECT_NEAR(avg.lit_fraction, lit, 1e-13);
    }
  }
}

// Normal thrust in a window of half-width w about the descending node of a circular orbit (the
// paper's averaged plane change): Gauss's di/dt = f r cos u / h with dt = du / n gives
// Δi = −2 f sin w / (n² a) a revolution, a mean rate of −f sin w / (π n a).
TEST(AveragedDynamics, NodeWindowChangesTheInclinationAtTheClosedFormRate) {
  constexpr double kF = 1e-7;  // km/s²
  const Equinoctial el = orbit(42241.0, 42241.0, 28.5, 40.0, 0.0);
  const double node_rad = 40.0 * kRadPerDeg + kPi;  // the descending node's true longitude
  const double n = mean_motion_rad_per_s(el.a_km);
  for (const double w : {0.3, 1.0, 1.5}) {
    AveragingOptions options;
    options.firing_window = LongitudeArc{node_rad - w, node_rad + w};
    const AveragedRates avg = averaged_rates(
        el, kF, [](const Equinoctial&, const OrbitNode&) { return Vector3(0.0, 0.0, 1.0); }, options);
    const double rho = std::hypot(el.p, el.q);
    const double di_dt = 2.0 / (1.0 + rho * rho) *
                         (el.p * avg.elements_per_s(3) + el.q * avg.elements_per_s(4)) / rho;
    const double expected = -kF * std::sin(w) / (kPi * n * el.a_km);
    EXPECT_NEAR(di_dt, expected, 1e-12 * std::abs(expected)) << w;
    EXPECT_NEAR(avg.lit_fraction, w / kPi, 1e-14) << w;
  }
}

// Quadrature convergence under the costate-optimal steering (the law the solver uses), for a
// costate near the GTO → GEO optimum (the solver's initial costate for the 6° GTO, unscaled;
// for the super-synchronous orbit it is just another costate) and an arbitrary one.
TEST(AveragedDynamics, QuadratureConvergesForEccentricOrbits) {
  SlowVector near_optimal;
  near_optimal << 0.671775 / 42164.0, 0.0, 0.695742, 0.0, -0.254287;
  SlowVector arbitrary;
  arbitrary << 1.0 / 42164.0, -0.4, 0.3, 0.2, -0.8;
  for (const Equinoctial& el : {kGto, kSuperSync}) {
    for (const SlowVector* costates : {&near_optimal, &arbitrary}) {
      AveragingOptions reference_options;
      reference_options.quadrature_nodes = 128;
      const OptimalAveragedRates reference = optimal_averaged_rates(el, *costates, 1e-7, reference_options);
      for (int nodes : {8, 12, 16, 24, 32, 48}) {
        AveragingOptions options;
        options.quadrature_nodes = nodes;
        const OptimalAveragedRates r = optimal_averaged_rates(el, *costates, 1e-7, options);
        auto relative = [](const SlowVector& x, const SlowVector& ref) {
          return ((x - ref).array().abs() / ref.array().abs().max(1e-300)).maxCoeff();
        };
        const double rate_error = relative(r.elements_per_s, reference.elements_per_s);
        const double gradient_error = relative(r.hamiltonian_gradient, reference.hamiltonian_gradient);
        std::printf("e = %.3f, %s costate, %2d nodes: max relative error rates %.2e, gradient %.2e\n",
                    eccentricity(el), costates == &near_optimal ? "near-optimal" : "arbitrary", nodes, rate_error,
                    gradient_error);
        if (nodes == kDefaultQuadratureNodes) {
          // The solver's default: its Δv does not move in the fourth decimal (m/s) up to 32.
          EXPECT_LT(rate_error, 1e-3);
          EXPECT_LT(gradient_error, 1e-3);
        }
        if (nodes == 32) {
          EXPECT_LT(rate_error, 1e-7);
          EXPECT_LT(gradient_error, 1e-7);
        }
      }
    }
  }
}

// ∂H/∂λ must be the state rates (envelope theorem: u* is optimal), and ∂H/∂x the AD gradient:
// the costate equation is consistent with the state equation, with and without shadow.
TEST(AveragedDynamics, HamiltonianDerivativesAreConsistent) {
  SlowVector costates;
  costates << 2.0 / 42164.0, -0.4, 0.3, 0.2, -0.8;
  constexpr double kF = 1e-7;
  for (bool shadow : {false, true}) {
    AveragingOptions options;
    // Enough nodes that the quadrature error, which finite differences see move with the panel
    // cuts (held fixed in the exact derivative), is below the differences' own error.
    options.quadrature_nodes = 48;
    options.earth_shadow = shadow;
    options.sun_direction = Vector3(-0.9, 0.3, 0.2).normalized();
    options.j2 = true;
    const Equinoctial el = kGto;
    // H = λᵀ⟨ẋ⟩ = f·primer + λᵀẋ_J2.
    auto hamiltonian = [&](const Equinoctial& x, const SlowVector& l) {
      return l.dot(optimal_averaged_rates(x, l, kF, options).elements_per_s);
    };
    const OptimalAveragedRates r = optimal_averaged_rates(el, costates, kF, options);
    if (shadow) {
      EXPECT_LT(r.lit_fraction, 0.99);
    }
    for (int i = 0; i < 5; ++i) {
      const double step = i == 0 ? 1e-3 : 1e-6;
      Equinoctial plus = el;
      Equinoctial minus = el;
      double* fields_plus[5] = {&plus.a_km, &plus.h, &plus.k, &plus.p, &plus.q};
      double* fields_minus[5] = {&minus.a_km, &minus.h, &minus.k, &minus.p, &minus.q};
      *fields_plus[i] += step;
      *fields_minus[i] -= step;
      const double fd = (hamiltonian(plus, costates) - hamiltonian(minus, costates)) / (2.0 * step);
      const double x_scale = i == 0 ? el.a_km : 1.0;
      const double h_scale = std::abs(hamiltonian(el, costates));
      EXPECT_NEAR(r.hamiltonian_gradient(i), fd, 1e-6 * std::abs(fd) + 1e-9 * h_scale / x_scale)
          << "x" << i << " shadow " << shadow;
      const double lit_fd = (optimal_averaged_rates(plus, costates, kF, options).lit_fraction -
                             optimal_averaged_rates(minus, costates, kF, options).lit_fraction) / (2.0 * step);
      EXPECT_NEAR(r.lit_fraction_gradient(i), lit_fd, 1e-6 * std::abs(lit_fd) + 1e-9 / x_scale);

      SlowVector lp = costates;
      SlowVector lm = costates;
      const double lstep = 1e-5 * std::abs(costates(i));
      lp(i) += lstep;
      lm(i) -= lstep;
      const double dh_dl = (hamiltonian(el, lp) - hamiltonian(el, lm)) / (2.0 * lstep);
      EXPECT_NEAR(r.elements_per_s(i), dh_dl, 1e-6 * std::abs(r.elements_per_s(i)) + 1e-16) << "λ" << i;
    }
  }
}

// Ω̇ = (q ṗ − p q̇)/(p² + q²) of a coasting orbit vs the closed form, and the ISS's familiar
// −5.0°/day as a check on the closed form's constants.
TEST(AveragedDynamics, J2NodalRegressionOfACoastingOrbit) {
  AveragingOptions options;
  options.j2 = true;
  auto coast = [](const Equinoctial&, const OrbitNode&) { return Vector3::UnitY(); };
  for (const Equinoctial& el : {orbit(7000.0, 7000.0, 28.5, 40.0, 0.0), kGto, orbit(6778.0, 6778.0, 51.6, 10.0, 0.0)}) {
    const AveragedRates r = averaged_rates(el, 0.0, coast, options);
    const double raan_rate = (el.q * r.elements_per_s(3) - el.p * r.elements_per_s(4)) / (el.p * el.p + el.q * el.q);
    const double n = mean_motion_rad_per_s(el.a_km);
    const double semi_latus = el.a_km * (1.0 - el.h * el.h - el.k * el.k);
    const double closed = -1.5 * n * kJ2Earth * std::pow(kEarthEquatorialRadiusKm / semi_latus, 2) * std::cos(inclination_rad(el));
    EXPECT_NEAR(raan_rate, closed, 1e-12 * std::abs(closed));
    EXPECT_DOUBLE_EQ(r.elements_per_s(0), 0.0);
    std::printf("a = %.0f km, i = %.1f deg: dRAAN/dt = %.6f deg/day (closed form %.6f)\n", el.a_km,
                inclination_rad(el) * kDegPerRad, raan_rate * kDegPerRad * 86400.0, closed * kDegPerRad * 86400.0);
  }
  const AveragedRates iss = averaged_rates(orbit(6778.0, 6778.0, 51.6, 10.0, 0.0), 0.0, coast, options);
  const Equinoctial el = orbit(6778.0, 6778.0, 51.6, 10.0, 0.0);
  const double iss_rate = (el.q * iss.elements_per_s(3) - el.p * iss.elements_per_s(4)) / (el.p * el.p + el.q * el.q);
  EXPECT_NEAR(iss_rate * kDegPerRad * 86400.0, -5.0, 0.1);
}

// Fraction of the Sun's disk seen from r: the apparent disks of the Sun (1 AU away along `sun`,
// radius 695,700 km, IAU 2015 nominal) and the Earth overlapping (Montenbruck & Gill 2000,
// §3.4.2, eqs. 3.85–3.87): an independent geometry from the cone-and-straight-limb one of
// averaged_dynamics.cpp.
double visible_sun_fraction(const Vector3& r, const Vector3& sun) {
  constexpr double kAuKm = 149597870.7;
  constexpr double kSunRadiusKm = 695700.0;
  const Vector3 to_sun = kAuKm * sun - r;
  const double a = std::asin(kSunRadiusKm / to_sun.norm());
  const double b = std::asin(kEarthEquatorialRadiusKm / r.norm());
  const double c = std::acos(std::clamp(-r.dot(to_sun) / (r.norm() * to_sun.norm()), -1.0, 1.0));
  if (c >= a + b) return 1.0;
  if (c <= b - a) return 0.0;
  const double x = (c * c + a * a - b * b) / (2.0 * c);
  const double y = std::sqrt(a * a - x * x);
  const double hidden = a * a * std::acos(x / a) + b * b * std::acos((c - x) / b) - c * y;
  return 1.0 - hidden / (kPi * a * a);
}

bool in_cylinder_shadow(const Vector3& r, const Vector3& sun, double radius) {
  const double along = r.dot(sun);
  return along < 0.0 && (r - along * sun).norm() < radius;
}

// Eclipse fraction per revolution of a GTO (the time-weighted fraction of thrust lost, 1 − ν
// averaged) vs a fine sample in time of the Cartesian position through the overlapping disks.
// The two geometries differ in the Earth's limb, straight in the model and curved with the
// Earth's apparent radius θ⊕ (17 times the Sun's α at GEO, more nearer the Earth), which moves
// ν by ~α/θ⊕ of the penumbra's share of the eclipse; that share is ~2α/θ⊕ for a central
// eclipse and grows as the chord grazes: a few 1e-4 of the fraction at most. The cylinder the
// osculating flight switches at lies within 1e-3 of it (the middle of the penumbra is |D|·R⊕/AU
// outside the cylinder, shadow_cones).
TEST(AveragedDynamics, EclipseFractionMatchesAGeometricSample) {
  constexpr int kTimeSamples = 400000;  // midpoint rule on a continuous ν: error ≪ 1/N
  constexpr double kGeometryTolerance = 2e-4;  // relative, from the limb's curvature above
  constexpr double kCylinderTolerance = 1e-3;  // relative
  const double epoch = days_since_j2000(2017, 6, 8, 0, 0, 0.0);
  const Vector3 sun = sun_direction_eme2000(epoch);
  for (double raan_deg : {0.0, 60.0, 180.0, 250.0}) {
    const Equinoctial el = orbit(6628.137, 42164.137, 6.0, raan_deg, 180.0);
    double lost = 0.0;
    int dark = 0;
    Equinoctial x = el;
    for (int j = 0; j < kTimeSamples; ++j) {
      x.lambda_rad = 2.0 * kPi * (j + 0.5) / kTimeSamples;
      const Vector3 r = to_cartesian(x).r_km;
      lost += 1.0 - visible_sun_fraction(r, sun);
      if (in_cylinder_shadow(r, sun, kEarthEquatorialRadiusKm)) ++dark;
    }
    const double sampled = lost / kTimeSamples;
    const double cylinder = static_cast<double>(dark) / kTimeSamples;
    const double fraction = eclipse_fraction(el, sun, kEarthEquatorialRadiusKm);
    std::printf("GTO RAAN %5.1f deg at 2017-06-08: eclipse fraction %.7f (overlapping disks %.7f, "
                "cylinder %.7f), %zu arc(s)\n",
                raan_deg, fraction, sampled, cylinder, shadow_arcs(el, sun, kEarthEquatorialRadiusKm).size());
    EXPECT_NEAR(fraction, sampled, kGeometryTolerance * sampled + 1e-9);
    EXPECT_NEAR(fraction, cylinder, kCylinderTolerance * cylinder + 4.0 / kTimeSamples);
    // At every arc boundary of the cylinder the position is on its surface.
    for (const LongitudeArc& arc : shadow_arcs(el, sun, kEarthEquatorialRadiusKm)) {
      for (double f_ecc : {arc.begin_rad, arc.end_rad}) {
        Equinoctial b = el;
        b.lambda_rad = mean_longitude_from_eccentric_rad(el.h, el.k, f_ecc);
        const Vector3 r = to_cartesian(b).r_km;
        EXPECT_NEAR((r - r.dot(sun) * sun).norm(), kEarthEquatorialRadiusKm, 1e-6);
        EXPECT_LT(r.dot(sun), 0.0);
      }
    }
  }
}

// A circular orbit of radius r with the Sun at β from its plane is in a cylinder of radius R
// over the arc |L − L_antisun| < θ, cos θ = √(r² − R²)/(r cos β), while √(r² − R²) < r cos β
// (Vallado §5.3). The boundaries are roots of a degree-2 trigonometric polynomial whose cos 2F
// and sin 2F terms vanish with cos β: the Sun normal to the orbit, and β just inside and just
// outside the critical angle, where the two roots merge.
TEST(AveragedDynamics, CylinderShadowOfACircularOrbitMatchesTheClosedForm) {
  constexpr double kArcTolerance = 1e-10;  // rad: the roots are polished by Newton on S itself
  for (const double radius_km : {7000.0, 42164.0}) {
    const Equinoctial el = orbit(radius_km, radius_km, 0.0, 0.0, 0.0);
    const double critical = std::acos(std::sqrt(radius_km * radius_km - kEarthEquatorialRadiusKm * kEarthEquatorialRadiusKm) / radius_km);
    for (const double beta : {0.0, 0.3 * critical, critical - 1e-4, critical + 1e-4, 0.5 * kPi}) {
      const Vector3 sun(std::cos(beta), 0.0, std::sin(beta));
      const std::vector<LongitudeArc> arcs = shadow_arcs(el, sun, kEarthEquatorialRadiusKm);
      double length = 0.0;
      for (const LongitudeArc& arc : arcs) length += arc.end_rad - arc.begin_rad;
      const double cos_theta =
          std::sqrt(radius_km * radius_km - kEarthEquatorialRadiusKm * kEarthEquatorialRadiusKm) / (radius_km * std::cos(beta));
      const double expected = cos_theta < 1.0 ? 2.0 * std::acos(cos_theta) : 0.0;
      EXPECT_NEAR(length, expected, kArcTolerance) << radius_km << " km, beta " << beta * kDegPerRad << " deg";
      EXPECT_LE(arcs.size(), 1U);
      for (const LongitudeArc& arc : arcs) {
        EXPECT_NEAR(std::remainder(0.5 * (arc.begin_rad + arc.end_rad) - kPi, kTwoPi), 0.0, kArcTolerance);
      }
    }
  }
}

// The shadow's onset at an eclipse season's edge: a GEO orbit, the Sun's declination φ lowered
// through the angle φ0 where the orbit first grazes the penumbra, dips into it by
// δ ≈ r cos φ0 (φ0 − φ). The thrust lost grows as δ² (the chord through the penumbra as √δ,
// the depth across it as δ, the Sun's disk hidden at depth x as x^1.5), where a sharp shadow's
// would grow as √δ, the onset at which the integrator's steps collapsed: doubling δ multiplies
// it by 4, within O(δ/w), w = 2 r tan α ≈ 390 km the penumbra's width (here δ ≤ 8 km: 10 %).
TEST(AveragedDynamics, ShadowOnsetAtASeasonEdgeIsQuadratic) {
  constexpr double kRatioTolerance = 0.1;
  const Equinoctial geo = orbit(42164.0, 42164.0, 0.0, 0.0, 0.0);
  auto sun_at = [](double declination_rad) { return Vector3(std::cos(declination_rad), 0.0, std::sin(declination_rad)); };
  auto lost = [&](double declination_rad) { return eclipse_fraction(geo, sun_at(declination_rad), kEarthEquatorialRadiusKm); };
  double outside = 0.2;  // rad: the orbit misses the penumbra
  double inside = 0.1;
  constexpr double kRounding = 1e-15;  // 1 − Σ weights on a fully lit revolution
  ASSERT_LT(std::abs(lost(outside)), kRounding);
  ASSERT_GT(lost(inside), kRounding);
  for (int i = 0; i < 200 && outside - inside > 1e-15; ++i) {
    const double mid = 0.5 * (outside + inside);
    (lost(mid) > kRounding ? inside : outside) = mid;
  }
  const double grazing = outside;
  const double per_km = 1.0 / (42164.0 * std::cos(grazing));  // dφ per km of depth
  for (double depth_km : {1.0, 2.0, 4.0}) {
    const double ratio = lost(grazing - 2.0 * depth_km * per_km) / lost(grazing - depth_km * per_km);
    std::printf("penumbra grazed at declination %.6f deg: thrust lost at %.0f km deep %.3e, at %.0f km %.3e times that\n",
                grazing * kDegPerRad, depth_km, lost(grazing - depth_km * per_km), 2.0 * depth_km, ratio);
    EXPECT_NEAR(ratio, 4.0, 4.0 * kRatioTolerance);
  }
}

// A trial orbit of the shooting (LEO → GEO at 3e-5 N/kg with shadow and J2 from 2021-04-15)
// whose perigee grazes the Earth's surface (a(1 − e) 0.05 km above it): near the Earth's limb
// the umbra's and the penumbra's cones, both tangent to it, are closer than the penumbra's ends
// are found, and the umbra's polynomial came out non-negative at an end of a penumbral arc. The
// root finder was then given no bracket and threw, out of the solve. The rates must be finite
// and the lit fraction within (0, 1).
TEST(AveragedDynamics, ShadowOfAnOrbitGrazingTheEarthIsFinite) {
  const Equinoctial el{10877.032723242675, 0.27709244349862239, -0.30707058764305861,
                       -0.13595662874877074, 0.038590710862809061, 0.0};
  const Vector3 sun(0.61684134904173071, 0.72213867276360988, 0.31308543149049545);
  AveragingOptions options;
  options.earth_shadow = true;
  options.sun_direction = sun;
  SlowVector costates;
  costates << 1.0 / 42164.0, 0.3, -0.2, 0.1, 0.4;
  OptimalAveragedRates rates;
  ASSERT_NO_THROW(rates = optimal_averaged_rates(el, costates, 1e-7, options));
  EXPECT_TRUE(rates.elements_per_s.allFinite());
  EXPECT_TRUE(rates.hamiltonian_gradient.allFinite());
  EXPECT_GT(rates.lit_fraction, 0.0);
  EXPECT_LT(rates.lit_fraction, 1.0);
  double lost = 0.0;
  ASSERT_NO_THROW(lost = eclipse_fraction(el, sun, kEarthEquatorialRadiusKm));
  EXPECT_NEAR(lost, 1.0 - rates.lit_fraction, 1e-12);
}

// Astronomical Almanac / Meeus example 25.a: 1992 October 13.0 TT, apparent α = 13h13m31.4s,
// δ = −7°47′06″ (from the full theory; the low-precision formula is within 0.01°).
TEST(Sun, AlmanacExample1992) {
  const double n = days_since_j2000(1992, 10, 13, 0, 0, 0.0);
  EXPECT_DOUBLE_EQ(n, 2448908.5 - 2451545.0);
  const double ra = (13.0 + 13.0 / 60.0 + 31.4 / 3600.0) * 15.0 * kRadPerDeg;
  const double dec = -(7.0 + 47.0 / 60.0 + 6.0 / 3600.0) * kRadPerDeg;
  const Vector3 expected(std::cos(dec) * std::cos(ra), std::cos(dec) * std::sin(ra), std::sin(dec));
  const double separation_deg = std::acos(std::min(1.0, sun_direction_of_date(n).dot(expected))) * kDegPerRad;
  std::printf("1992-10-13.0 TT: separation from the almanac's apparent position %.5f deg\n", separation_deg);
  EXPECT_LT(separation_deg, kSunDirectionAccuracyDeg);
}

// Equinox 2020-03-20 03:50 UTC and solstice 2020-06-20 21:44 UTC (USNO), UTC → TT + 69.184 s.
TEST(Sun, EquinoxAndSolstice2020) {
  const double tt = 69.184;
  const Vector3 equinox = sun_direction_of_date(days_since_j2000(2020, 3, 20, 3, 50, tt));
  const Vector3 solstice = sun_direction_of_date(days_since_j2000(2020, 6, 20, 21, 44, tt));
  const double obliquity_2020_deg = 23.4363;  // ε of date, 2020.5
  std::printf("2020 equinox dec %.5f deg, solstice dec %.5f deg\n", std::asin(equinox.z()) * kDegPerRad,
              std::asin(solstice.z()) * kDegPerRad);
  EXPECT_NEAR(std::asin(equinox.z()) * kDegPerRad, 0.0, kSunDirectionAccuracyDeg);
  EXPECT_GT(equinox.x(), 0.99);
  EXPECT_NEAR(std::asin(solstice.z()) * kDegPerRad, obliquity_2020_deg, kSunDirectionAccuracyDeg);
}

// EME2000 vs of date: the IAU 1976 precession matrix (Lieske angles ζ, z, θ) takes the J2000
// direction to the of-date one within the stated neglect (ecliptic motion, ≤ 0.008°).
TEST(Sun, Eme2000IsTheOfDateDirectionPrecessedBack) {
  constexpr double kEclipticMotionNeglectDeg = 0.008;
  for (int year : {1960, 2000, 2017, 2026, 2045}) {
    const double n = days_since_j2000(year, 6, 8, 0, 0, 0.0);
    const double t = n / 36525.0;
    const double as = kRadPerDeg / 3600.0;
    const double zeta = (2306.2181 * t + 0.30188 * t * t) * as;
    const double z = (2306.2181 * t + 1.09468 * t * t) * as;
    const double theta = (2004.3109 * t - 0.42665 * t * t) * as;
    const Eigen::Matrix3d p = (Eigen::AngleAxisd(z, Vector3::UnitZ()) * Eigen::AngleAxisd(-theta, Vector3::UnitY()) *
                               Eigen::AngleAxisd(zeta, Vector3::UnitZ())).toRotationMatrix();
    const Vector3 of_date = p * sun_direction_eme2000(n);
    const double separation_deg = std::acos(std::min(1.0, of_date.dot(sun_direction_of_date(n)))) * kDegPerRad;
    const double unprecessed_deg = std::acos(std::min(1.0, sun_direction_eme2000(n).dot(sun_direction_of_date(n)))) * kDegPerRad;
    std::printf("%d: EME2000 precessed to date vs of date %.5f deg (the two frames differ by %.4f deg)\n", year,
                separation_deg, unprecessed_deg);
    EXPECT_LT(separation_deg, kEclipticMotionNeglectDeg);
  }
}

}  // namespace
}  // namespace apsis
