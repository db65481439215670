// Issue 9 in the osculating fidelity: the Earth's J2 on every arc of the phase engine, and the
// Earth's shadow as stop/start triggers of a phase that fires throughout
// (engine::fire_outside_shadow), each against an independent computation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "apsis/averaged_dynamics.hpp"
#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"
#include "apsis/equinoctial.hpp"
#include "apsis/phase_engine.hpp"
#include "apsis/sun.hpp"

namespace apsis {
namespace {

// The textbook form of the J2 acceleration in inertial Cartesian coordinates (Vallado, eq.
// 8-30), against the engine's f, g, w form rotated back: the same physics, written apart.
Vector3 j2_acceleration_inertial(const Vector3& r_km) {
  const double r = r_km.norm();
  const double z2 = r_km.z() * r_km.z() / (r * r);
  const double scale = -1.5 * kJ2Earth * kMuEarthKm3PerS2 * kEarthEquatorialRadiusKm *
                       kEarthEquatorialRadiusKm / std::pow(r, 5);
  return scale * Vector3(r_km.x() * (1.0 - 5.0 * z2), r_km.y() * (1.0 - 5.0 * z2),
                         r_km.z() * (3.0 - 5.0 * z2));
}

Equinoctial orbit(double a_km, double e, double inclination_deg, double raan_deg,
                  double argument_of_perigee_deg, double mean_longitude_rad) {
  const double raan = raan_deg * kRadPerDeg;
  const double varpi = raan + argument_of_perigee_deg * kRadPerDeg;
  const double rho = std::tan(0.5 * inclination_deg * kRadPerDeg);
  return {a_km,           e * std::sin(varpi), e * std::cos(varpi), rho * std::sin(raan),
          rho * std::cos(raan), mean_longitude_rad};
}

// Both are sums of a few products of O(1) terms: agreement to rounding, relative.
constexpr double kSameFormulaRel = 1e-13;

TEST(J2Acceleration, IsTheCartesianFormulaInTheEquinoctialFrame) {
  for (const Equinoctial& el : {orbit(7000.0, 0.001, 28.5, 0.0, 0.0, 0.3),
                                orbit(24400.0, 0.73, 6.0, 40.0, 180.0, 2.0),
                                orbit(8000.0, 0.1, 98.0, 250.0, 75.0, -1.0)}) {
    const double f_ecc = eccentric_longitude_rad(el);
    const Vector3 a_fgw = j2_acceleration_fgw(el, f_ecc, kJ2Earth);
    const EquinoctialFrame frame = equinoctial_frame(el.p, el.q);
    const Vector3 a_inertial = a_fgw.x() * frame.f + a_fgw.y() * frame.g + a_fgw.z() * frame.w;
    const Vector3 expected = j2_acceleration_inertial(to_cartesian(el).r_km);
    EXPECT_LT((a_inertial - expected).norm(), kSameFormulaRel * expected.norm());
  }
}

engine::PhaseSpec coast_for(double duration_s) {
  engine::PhaseSpec coast;
  coast.fire_at_start = false;
  coast.end = engine::EventDetector{[duration_s](const engine::OrbitPoint& pt) { return pt.t_s - duration_s; },
                                    engine::Crossing::kRising,
                                    {}};
  return coast;
}

double raan_rad(const engine::StateVector& x) { return std::atan2(x[3], x[4]); }

// The closed form is the secular rate at first order in J2 of the mean elements; the flight
// starts from osculating ones, which differ from the mean ones by O(J2 (R/a)²), so the two
// differ by c·J2 + O(J2²), relative, over whole revolutions (where the short-period terms of Ω
// return to their start). Two checks:
// - the order: c is the same with J2 scaled by kJ2Scale, to kFirstOrderCoefficientAgreement,
//   the relative size of the O(J2²) term for a coefficient ratio up to ~10 (measured ≤ 0.3 %).
//   A wrong J2 acceleration (a factor, a sign) gives c of order 1/J2 instead.
// - its size: Kozai's short-period terms at e = 0 put it within (7/2)(3/2)(R/a)² sin² i (a at
//   the node, the rate ∝ a^(−7/2)) plus (3/2)(R/a)² |1 − (3/2) sin² i| (the mean motion),
//   together at most 5.6 at 7000 km: kFirstOrderCoefficientBound. Measured c = 2.79, 1.95,
//   1.69 at 28.5°, 63.4°, 98°.
constexpr double kJ2Scale = 0.1;
constexpr double kFirstOrderCoefficientAgreement = 0.01;
constexpr double kFirstOrderCoefficientBound = 5.6;
constexpr int kRevolutions = 10;

// Whole revolutions of the argument of latitude, λ − Ω on a circular orbit (the mean longitude
// is unwrapped in the state): its short-period terms end where they began.
engine::PhaseSpec coast_revolutions(const Equinoctial& el, int revolutions) {
  const double u_end = el.lambda_rad - std::atan2(el.p, el.q) + kTwoPi * revolutions;
  engine::PhaseSpec coast;
  coast.fire_at_start = false;
  coast.end = engine::EventDetector{
      [u_end](const engine::OrbitPoint& pt) { return pt.el.lambda_rad - std::atan2(pt.el.p, pt.el.q) - u_end; },
      engine::Crossing::kRising,
      {}};
  return coast;
}

double nodal_rate_rad_per_s(const Equinoctial& el, double j2) {
  engine::IntegratorSettings settings;
  settings.forces.j2 = j2;
  auto run = engine::run_phase(coast_revolutions(el, kRevolutions), engine::make_state(el, 1.0), 0.0, {}, settings,
                               {}, nullptr);
  EXPECT_TRUE(run.ok()) << run.error().message;
  if (!run.ok()) return 0.0;
  return std::remainder(raan_rad(run->x) - raan_rad(engine::make_state(el, 1.0)), kTwoPi) / run->t_s;
}

TEST(J2Osculating, NodalRegressionOfACoastingOrbitIsTheClosedForm) {
  for (const double inclination_deg : {28.5, 63.4, 98.0}) {
    const Equinoctial el = orbit(7000.0, 0.0, inclination_deg, 30.0, 0.0, 0.0);
    auto coefficient = [&](double j2) {
      const double closed = -1.5 * mean_motion_rad_per_s(el.a_km) * j2 *
                            std::pow(kEarthEquatorialRadiusKm / el.a_km, 2) * std::cos(inclination_deg * kRadPerDeg);
      return (nodal_rate_rad_per_s(el, j2) / closed - 1.0) / j2;
    };
    const double c = coefficient(kJ2Earth);
    const double c_scaled = coefficient(kJ2Scale * kJ2Earth);
    std::printf("i %5.1f deg: dΩ/dt = closed form × (1 + c J2), c = %.4f (%.4f with J2 × %.1f)\n", inclination_deg, c,
                c_scaled, kJ2Scale);
    EXPECT_NEAR(c_scaled, c, kFirstOrderCoefficientAgreement * std::abs(c));
    EXPECT_LT(std::abs(c), kFirstOrderCoefficientBound);
  }
}

TEST(J2Osculating, TwoBodyWithoutIt) {
  const Equinoctial el = orbit(7000.0, 0.0, 28.5, 30.0, 0.0, 0.0);
  auto run = engine::run_phase(coast_for(kRevolutions * orbital_period_s(el.a_km)), engine::make_state(el, 1.0),
                               0.0, {}, {}, {}, nullptr);
  ASSERT_TRUE(run.ok()) << run.error().message;
  EXPECT_EQ(raan_rad(run->x), raan_rad(engine::make_state(el, 1.0)));
}

// A phase that fires throughout at a thrust too small to move the orbit in a few revolutions
// (1e-12 km/s²), with the shadow: its eclipse arcs against the averaged model's shadow
// geometry (shadow_arcs: the roots of a quadratic in cos F, sin F), the Sun held at the
// eclipse's middle, converted to time by Kepler's equation.
//
// The Sun is taken at each boundary's own time, as the engine had it there (it moves 0.04° an
// hour, seconds of a GTO boundary). What is left: the engine's event location (1e-14 of t) and
// the orbit's motion under 1e-12 km/s² in an arc (mm), far below kEclipseAgreementS.
constexpr double kEclipseAgreementS = 1e-3;
constexpr double kGtoPerigeeKm = kEarthEquatorialRadiusKm + 250.0;
constexpr double kGtoApogeeKm = kEarthEquatorialRadiusKm + 35786.0;

TEST(ShadowOsculating, EclipseArcsAreTheGeometricShadow) {
  const double a = 0.5 * (kGtoPerigeeKm + kGtoApogeeKm);
  const double e = (kGtoApogeeKm - kGtoPerigeeKm) / (kGtoApogeeKm + kGtoPerigeeKm);
  const Equinoctial el = orbit(a, e, 6.0, 0.0, 180.0, 0.0);
  const engine::EarthShadow shadow{days_since_j2000(2017, 6, 8, 0, 0, 0.0)};
  const double duration_s = 3.0 * orbital_period_s(a);

  engine::PhaseSpec spec;
  spec.phase = Phase::kSpiral;
  spec.burn_kind = ArcKind::kSpiral;
  spec.steering = [](const engine::OrbitPoint&) { return Vector3::UnitY(); };
  spec.end = coast_for(duration_s).end;
  const engine::StateVector x0 = engine::make_state(el, 1.0);
  spec = engine::fire_outside_shadow(spec, shadow, engine::orbit_point(x0, 0.0));
  const engine::Propulsion propulsion{1e-12, 30.0};
  auto run = engine::run_phase(spec, x0, 0.0, propulsion, {}, {}, nullptr);
  ASSERT_TRUE(run.ok()) << run.error().message;

  int eclipses = 0;
  for (const Arc& arc : run->arcs) {
    if (arc.kind != ArcKind::kEclipse) continue;
    if (arc.start_time_s == 0.0 || arc.start_time_s + arc.duration_s >= run->t_s) continue;  // cut by the span
    ++eclipses;
    // Each boundary from the geometry with the Sun where the engine had it at that boundary,
    // as the time from the arc's start state along the two-body orbit.
    const double n = mean_motion_rad_per_s(a);
    const Equinoctial& at = arc.start.elements;
    auto boundary_s = [&](double sun_time_s, bool entry) {
      const Vector3 sun = sun_direction_eme2000(shadow.epoch_days_since_j2000_tt + sun_time_s / kSecondsPerDay);
      const std::vector<LongitudeArc> geometric = shadow_arcs(at, sun, kEarthEquatorialRadiusKm);
      EXPECT_EQ(geometric.size(), 1u);
      const double f = entry ? geometric.front().begin_rad : geometric.front().end_rad;
      const double m = mean_longitude_from_eccentric_rad(at.h, at.k, f);
      return arc.start_time_s + std::remainder(m - at.lambda_rad, kTwoPi) / n;
    };
    const double end_s = arc.start_time_s + arc.duration_s;
    const double entry_s = boundary_s(arc.start_time_s, true);
    const double exit_s = boundary_s(end_s, false);
    std::printf("eclipse at %.1f s for %.3f s: geometric entry %+.2e s, exit %+.2e s\n", arc.start_time_s,
                arc.duration_s, entry_s - arc.start_time_s, exit_s - end_s);
    EXPECT_NEAR(entry_s, arc.start_time_s, kEclipseAgreementS);
    EXPECT_NEAR(exit_s, end_s, kEclipseAgreementS);
  }
  EXPECT_GE(eclipses, 2);
}

TEST(ShadowOsculating, APhaseThatBeginsInTheShadowBeginsCoasting) {
  const Vector3 sun = sun_direction_eme2000(0.0);
  // On the anti-Sun axis at 7000 km: deep in the shadow.
  const Equinoctial el = to_equinoctial({-7000.0 * sun, std::sqrt(kMuEarthKm3PerS2 / 7000.0) * sun.unitOrthogonal()});
  engine::PhaseSpec spec;
  spec.steering = [](const engine::OrbitPoint&) { return Vector3::UnitY(); };
  const engine::PhaseSpec shadowed =
      engine::fire_outside_shadow(spec, engine::EarthShadow{0.0}, engine::orbit_point(engine::make_state(el, 1.0), 0.0));
  EXPECT_FALSE(shadowed.fire_at_start);
  EXPECT_EQ(shadowed.coast_kind, ArcKind::kEclipse);
}

}  // namespace
}  // namespace apsis
