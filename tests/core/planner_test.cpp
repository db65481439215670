// Behaviour of the transfer planner beyond Table 1: invariants, event placement, convergence,
// erratum claims, other orbits, tighter eccentricity, bad input, budgets and cancellation.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"
#include "apsis/steering.hpp"
#include "apsis/transfer.hpp"
#include "apsis/phase_engine.hpp"
#include "spencer_culp.hpp"

namespace apsis {
namespace {

using engine::EventDetector;
using engine::OrbitPoint;
using engine::PhaseSpec;

TransferPlan plan_or_die(const TransferRequest& request) {
  auto plan = plan_transfer(request);
  EXPECT_TRUE(plan.ok()) << plan.error().message;
  return plan.ok() ? std::move(plan).value() : TransferPlan{};
}

TransferRequest paper_request(double thrust_to_mass_n_per_kg) {
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = thrust_to_mass_n_per_kg;
  return request;
}

double specific_energy(const CartesianState& s) {
  return 0.5 * s.v_kmps.squaredNorm() - kMuEarthKm3PerS2 / s.r_km.norm();
}

// ---------------------------------------------------------------- invariants (thrust off)

TEST(CoastInvariants, ElementsEnergyAndAngularMomentumHoldOverManyRevolutions) {
  const Equinoctial el{24000.0, 0.3, 0.5, 0.1, -0.2, 0.3};
  const double revolutions = 200.0;
  PhaseSpec coast;
  coast.fire_at_start = false;
  coast.end = EventDetector{[&](const OrbitPoint& pt) {
                              return pt.el.lambda_rad - el.lambda_rad - 2 * kPi * revolutions;
                            },
                            engine::Crossing::kRising,
                            {}};
  const engine::Propulsion propulsion{1e-3, 9.8};
  auto run =
      engine::run_phase(coast, engine::make_state(el, 1.0), 0.0, propulsion, {}, {}, nullptr);
  ASSERT_TRUE(run.ok());
  const Equinoctial end = engine::elements_of(run->x);
  EXPECT_EQ(end.a_km, el.a_km);
  EXPECT_EQ(end.h, el.h);
  EXPECT_EQ(end.k, el.k);
  EXPECT_EQ(end.p, el.p);
  EXPECT_EQ(end.q, el.q);
  const CartesianState s0 = to_cartesian(el);
  const CartesianState s1 = to_cartesian(end);
  // Only λ moves; its error after 200 revolutions is the event time error times n.
  EXPECT_NEAR(specific_energy(s1), specific_energy(s0), 1e-12 * std::abs(specific_energy(s0)));
  EXPECT_NEAR((s1.r_km.cross(s1.v_kmps) - s0.r_km.cross(s0.v_kmps)).norm(), 0.0,
              1e-10 * s0.r_km.cross(s0.v_kmps).norm());
  EXPECT_NEAR(run->t_s, revolutions * orbital_period_s(el.a_km), 1e-9 * run->t_s);
}

// ---------------------------------------------------------------- convergence

TEST(Convergence, FirstBurnEndTimeConvergesAsToleranceShrinks) {
  // Dormand–Prince 5(4) with local error control: the global error of the event time falls in
  // proportion to the tolerance. Reference: tolerance 1e-13.
  auto end_time = [](double tol) {
    TransferRequest request = paper_request(1.0);
    request.options.integrator_abs_tol = tol;
    request.options.integrator_rel_tol = tol;
    const PhaseSpec spec = engine::first_burn_phase(request.target_orbit.radius_km);
    Equinoctial el;
    el.a_km = 7000.0;
    el.q = std::tan(28.5 * kRadPerDeg / 2);
    const engine::Propulsion propulsion{1e-3,
                                        kDefaultSpecificImpulseS * kStandardGravityMps2 / 1e3};
    auto run = engine::run_phase(spec, engine::make_state(el, 1.0), 0.0, propulsion,
                                 {tol, tol, 100, 1e4, nullptr, {}}, {}, nullptr);
    return run->t_s;
  };
  const double reference = end_time(1e-13);
  double previous_error = std::numeric_limits<double>::infinity();
  for (double tol : {1e-6, 1e-8, 1e-10}) {
    const double error = std::abs(end_time(tol) - reference);
    // 100× smaller tolerance: at least 20× smaller error (proportional would be 100×).
    EXPECT_LT(error, previous_error / 20.0) << "tol " << tol;
    previous_error = error;
  }
  EXPECT_LT(previous_error, 1e-4);  // seconds, at the default-like 1e-10
}

// ---------------------------------------------------------------- events

// A flight whose apogee passes twice the highest orbit a request may name (2e6 km, beyond the
// Earth's sphere of influence) is reported as leaving the elliptic domain. Before, only e ≥ 1
// was: a minimum-propellant trial flight at 0.05 N/kg integrated on for minutes toward an orbit
// of ~1e18 km with e just under 1. Here flight-direction thrust at 1 N/kg toward an apogee of
// 1e8 km from 7000 km: 3 km/s, in the first revolution, brings the orbit near escape.
TEST(Events, AFlightTowardEscapeEndsAsAnError) {
  Equinoctial el;
  el.a_km = 7000.0;
  const engine::Propulsion propulsion{1e-3, kDefaultSpecificImpulseS * kStandardGravityMps2 / 1e3};
  auto run = engine::run_phase(engine::first_burn_phase(1e8), engine::make_state(el, 1.0), 0.0,
                               propulsion, {}, {}, nullptr);
  ASSERT_FALSE(run.ok());
  EXPECT_EQ(run.error().code, ErrorCode::kNotConverged) << run.error().message;
  EXPECT_NE(run.error().message.find("apogee above"), std::string::npos) << run.error().message;
}

TEST(Events, FirstBurnEndsWhereApogeeReachesTheTarget) {
  for (double level : {1e5, 1.0, 0.01}) {
    const TransferPlan plan = plan_or_die(paper_request(level));
    const Arc& first = plan.arcs.front();
    EXPECT_EQ(first.kind, ArcKind::kRaiseApogee);
    EXPECT_NEAR(apogee_radius_km(first.end.elements), 42241.0, 1e-6) << level;
    // Bracketed: the apogee is below the target until the end (monotone under flight-direction
    // thrust), and the next arc is a coast that starts where this one ends.
    EXPECT_LT(apogee_radius_km(first.start.elements), 42241.0);
    EXPECT_EQ(plan.arcs[1].kind, ArcKind::kCoast);
    EXPECT_EQ(plan.arcs[1].start_time_s, first.start_time_s + first.duration_s);
  }
}

TEST(Events, TransferOrbitApogeeLiesOnTheLineOfNodes) {
  // ERRATA 7 placement: perigee at the ascending node (Ω = 0, so ϖ = 0 and h = 0).
  for (double level : {1e4, 1.0, 0.1}) {
    const TransferPlan plan = plan_or_die(paper_request(level));
    const Equinoctial& el = plan.arcs.front().end.elements;
    EXPECT_NEAR(el.h, 0.0, 1e-14);
    EXPECT_GT(el.k, 0.0);
  }
}

TEST(Events, PlaneChangeWindowsAreCentredOnApogee) {
  for (double level : {1e5, 1.0, 0.01}) {
    const TransferPlan plan = plan_or_die(paper_request(level));
    const double half = plan.plane_change.half_window_deg * kRadPerDeg;
    const double centre = plan.plane_change.centre_offset_deg * kRadPerDeg;
    int windows = 0;
    for (const Arc& arc : plan.arcs) {
      if (arc.kind != ArcKind::kPlaneChange) continue;
      ++windows;
      const Equinoctial& s = arc.start.elements;
      const Equinoctial& e = arc.end.elements;
      const double start = anomaly_from_apogee_rad(s, eccentric_longitude_rad(s));
      const double end = anomaly_from_apogee_rad(e, eccentric_longitude_rad(e));
      // Event times are located to ~1e-14 relative; in anomaly that is ≤ 1e-9 rad.
      EXPECT_NEAR(start, centre - half, 1e-9) << level;
      EXPECT_NEAR(end, centre + half, 1e-9) << level;
      // The common shift is a small correction, not a move away from apogee (ERRATA 9).
      EXPECT_LT(std::abs(centre), 0.05 * half + 1e-12);
    }
    EXPECT_EQ(windows, plan.plane_change.windows);
  }
}

TEST(Events, RecircularizationCoastsStartAtTheRadiusRatioOrThePerigeeGuard) {
  const TransferPlan plan = plan_or_die(paper_request(0.01));
  int ratio_coasts = 0;
  for (std::size_t i = 1; i < plan.arcs.size(); ++i) {
    const Arc& arc = plan.arcs[i];
    if (arc.kind != ArcKind::kCoast || arc.phase != Phase::kRecircularization) continue;
    const Equinoctial& el = arc.start.elements;
    const double f = eccentric_longitude_rad(el);
    const double ratio = radius_km(el, f) / perigee_radius_km(el);
    const bool inbound = radial_motion(el, f) < 0.0;
    if (inbound) {
      EXPECT_NEAR(ratio, kPaperCoastRadiusRatio, 1e-9);
      ++ratio_coasts;
    } else {
      // Outbound stop: the perigee came within the 2° guard of the spacecraft.
      EXPECT_LT(ratio, kPaperCoastRadiusRatio);
      EXPECT_NEAR(radial_motion(el, f) / eccentricity(el), std::sin(2.0 * kRadPerDeg), 1e-9);
    }
  }
  EXPECT_GE(ratio_coasts, 1);
}

// ---------------------------------------------------------------- steering laws vs erratum claims

TEST(SteeringLaws, ApogeeHoldingLawHoldsApogeeAndRaisesPerigee) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 500; ++trial) {
    const double e = 0.01 + 0.7 * unit(rng);
    const double w = 2 * kPi * unit(rng);
    Equinoctial el{20000.0 + 20000.0 * unit(rng),
                   e * std::sin(w),
                   e * std::cos(w),
                   0.1,
                   0.2,
                   2 * kPi * unit(rng)};
    const double f = eccentric_longitude_rad(el);
    const double anomaly = std::abs(anomaly_from_apogee_rad(el, f));
    if (anomaly > kPi - 0.05) continue;  // at perigee the law is radial and da/dt → 0
    const Vector3 u = apogee_holding_direction(el, f);
    const auto rates = element_rates(el, u, 1e-5);
    const double de = (el.h * rates(1) + el.k * rates(2)) / e;
    const double dra = (1 + e) * rates(0) + el.a_km * de;
    const double drp = (1 - e) * rates(0) - el.a_km * de;
    EXPECT_NEAR(dra, 0.0, 1e-12 * std::abs(rates(0)) * el.a_km) << trial;
    EXPECT_GT(rates(0), 0.0);
    EXPECT_GT(drp, 0.0);
  }
}

TEST(SteeringLaws, Eq30PicksThePerigeeRaisingRootOnlyAMinorityOfTheTime) {
  // ERRATA 6: the two roots of eq. 29 are α and α + π; eq. 30 ((hM21 + kM31)/cos α > 0) is
  // compared with the root that has da/dt > 0 (the one that raises perigee while holding
  // apogee).
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int agree = 0;
  int total = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const double e = 0.05 + 0.7 * unit(rng);
    const double w = 2 * kPi * unit(rng);
    Equinoctial el{25000.0, e * std::sin(w), e * std::cos(w), 0.0, 0.1, 2 * kPi * unit(rng)};
    const double f = eccentric_longitude_rad(el);
    const GaussMatrix m = gauss_matrix(el, f);
    const double num = el.h * m(1, 0) + el.k * m(2, 0) + (e + e * e) / el.a_km * m(0, 0);
    const double den = el.h * m(1, 1) + el.k * m(2, 1) + (e + e * e) / el.a_km * m(0, 1);
    const double alpha = std::atan2(-num, den);
    const double eq30 = (el.h * m(1, 0) + el.k * m(2, 0)) / std::cos(alpha);
    const double alpha_eq30 = eq30 > 0 ? alpha : alpha + kPi;
    const double da = m(0, 0) * std::cos(alpha) + m(0, 1) * std::sin(alpha);
    const double alpha_raise = da > 0 ? alpha : alpha + kPi;
    ++total;
    if (std::abs(std::remainder(alpha_eq30 - alpha_raise, 2 * kPi)) < 1e-9) ++agree;
    // Our law is the same root.
    const Vector3 u = apogee_holding_direction(el, f);
    EXPECT_NEAR(std::abs(std::remainder(std::atan2(u.y(), u.x()) - alpha_raise, 2 * kPi)), 0.0,
                1e-7);
  }
  EXPECT_LT(agree, total / 2);
}

TEST(SteeringLaws, Eq29IsZeroOverZeroAtApogeeButTheRegularFormIsAlongTrack) {
  // ERRATA 5: at apogee both the numerator and denominator of eq. 29 vanish.
  Equinoctial el{25000.0, 0.0, 0.6, 0.0, 0.1, 0.0};
  el.lambda_rad = mean_longitude_from_eccentric_rad(el.h, el.k, kPi);  // apogee: F − ϖ = π
  const double f = eccentric_longitude_rad(el);
  const GaussMatrix m = gauss_matrix(el, f);
  const double e = 0.6;
  const double num = el.h * m(1, 0) + el.k * m(2, 0) + (e + e * e) / el.a_km * m(0, 0);
  const double den = el.h * m(1, 1) + el.k * m(2, 1) + (e + e * e) / el.a_km * m(0, 1);
  EXPECT_NEAR(num, 0.0, 1e-12 * std::abs(m(0, 1)) / el.a_km);
  EXPECT_NEAR(den, 0.0, 1e-12 * std::abs(m(0, 1)) / el.a_km);
  const Vector3 u = apogee_holding_direction(el, f);
  const Vector3 along = max_semi_major_axis_rate_direction(el, f);
  EXPECT_NEAR(u.dot(along), 1.0, 1e-12);
}

// ---------------------------------------------------------------- the plane-change iteration

TEST(PlaneChange, CentredWindowsAloneLeaveAResidualInclination) {
  // ERRATA 9: with the window centres exactly on apogee (no common shift) the best window
  // leaves the pole off the target by more than the 1e-3° acceptance tolerance at 1 N/kg.
  TransferRequest request = paper_request(1.0);
  const TransferPlan plan = plan_or_die(request);
  const Arc& coast = plan.arcs[1];
  engine::PlaneChangeWindows windows;
  windows.count = plan.plane_change.windows;
  windows.half_width_rad = plan.plane_change.half_window_deg * kRadPerDeg;
  windows.centre_offset_rad = 0.0;
  windows.normal_sign = plan.plane_change.normal_thrust_sign;
  const engine::Propulsion propulsion{1e-3, kDefaultSpecificImpulseS * kStandardGravityMps2 / 1e3};
  auto run = engine::run_phase(engine::plane_change_phase(windows),
                               engine::make_state(coast.start.elements, coast.start.mass_ratio),
                               coast.start_time_s, propulsion, {}, {}, nullptr);
  ASSERT_TRUE(run.ok());
  // The node-line component p is what the shift fixes; q is nearly unchanged by it.
  const double residual_deg = 2 * std::abs(run->x[3]) * kDegPerRad;
  EXPECT_GT(residual_deg, 1e-3);
  EXPECT_LT(plan.final_orbit.inclination_deg, 1e-4);
}

TEST(PlaneChange, InclinationTargetIsMetAtEveryLevel) {
  for (double level : {1e5, 10.0, 1.0, 0.1, 0.01, 0.001}) {
    const TransferPlan plan = plan_or_die(paper_request(level));
    EXPECT_LT(plan.final_orbit.inclination_deg, 1e-3) << level;
    EXPECT_GE(plan.plane_change.windows, 1);
  }
}

// ---------------------------------------------------------------- specific impulse

TEST(SpecificImpulse, HighThrustIsInsensitiveLowThrustIsNot) {
  // ERRATA 2 and 3: the effective Δv depends on Isp through T/m = (T/m0)/η. Infinite Isp
  // (here 1e5 s, η ≈ const) gives ≈2590 m/s for the first burn at 1 N/kg instead of 2543.
  auto first_burn = [](double level, double isp) {
    TransferRequest request = paper_request(level);
    request.specific_impulse_s = isp;
    return plan_or_die(request).effective_delta_v;
  };
  const PhaseDeltaV high_300 = first_burn(1e4, 300);
  const PhaseDeltaV high_3000 = first_burn(1e4, 3000);
  EXPECT_NEAR(high_300.total_mps, high_3000.total_mps, 0.5);
  const PhaseDeltaV low_500 = first_burn(1.0, 500);
  const PhaseDeltaV low_1000 = first_burn(1.0, 1000);
  const PhaseDeltaV low_inf = first_burn(1.0, 1e5);
  EXPECT_LT(low_500.first_burn_mps, low_1000.first_burn_mps - 20.0);
  EXPECT_NEAR(low_inf.first_burn_mps, 2590.0, 5.0);
  EXPECT_NEAR(first_burn(0.1, 1e5).first_burn_mps, 3907.0, 10.0);
  RecordProperty("first_burn_1Nkg_isp500", std::to_string(low_500.first_burn_mps));
  RecordProperty("first_burn_1Nkg_isp1000", std::to_string(low_1000.first_burn_mps));
  RecordProperty("first_burn_1Nkg_isp1e5", std::to_string(low_inf.first_burn_mps));
}

TEST(DeltaV, ArcDeltaVIsTheRocketEquationAndEq38AsPrintedIsNegative) {
  // ERRATA 2: eq. 38 corrected, Δv = (T/m0)·τ·ln(η0/ηf)/(η0 − ηf) = c·ln(η0/ηf).
  TransferRequest request = paper_request(1.0);
  const TransferPlan plan = plan_or_die(request);
  const double c = request.specific_impulse_s * kStandardGravityMps2;
  for (const Arc& arc : plan.arcs) {
    if (arc.kind == ArcKind::kCoast) {
      EXPECT_EQ(arc.delta_v_mps, 0.0);
      continue;
    }
    const double eta0 = arc.start.mass_ratio;
    const double eta1 = arc.end.mass_ratio;
    const double eq38 =
        request.thrust_to_mass_n_per_kg * arc.duration_s * std::log(eta0 / eta1) / (eta0 - eta1);
    EXPECT_NEAR(arc.delta_v_mps, eq38, 1e-9 * eq38);
    EXPECT_NEAR(arc.delta_v_mps, c * std::log(eta0 / eta1), 1e-9 * eq38);
    // As printed, eq. 38's leading minus makes every burn's Δv negative (and its "ln(t_o)" is
    // a log of a time, not of a mass ratio).
    EXPECT_LT(-eq38, 0.0);
  }
}

// ---------------------------------------------------------------- other orbits

struct OtherCase {
  CircularOrbit initial;
  CircularOrbit target;
  double thrust_to_mass_n_per_kg;
};

class OtherOrbits : public ::testing::TestWithParam<OtherCase> {};

TEST_P(OtherOrbits, EndCircularAtTheTargetWithSaneCosts) {
  const OtherCase c = GetParam();
  TransferRequest request;
  request.initial_orbit = c.initial;
  request.target_orbit = c.target;
  request.thrust_to_mass_n_per_kg = c.thrust_to_mass_n_per_kg;
  const TransferPlan plan = plan_or_die(request);
  EXPECT_NEAR(plan.final_orbit.apogee_radius_km, c.target.radius_km, 1e-3);
  EXPECT_NEAR(plan.final_orbit.eccentricity, request.final_eccentricity_tolerance, 1e-9);
  EXPECT_NEAR(plan.final_orbit.inclination_deg, c.target.inclination_deg, 1e-3);
  const PhaseDeltaV& imp = plan.impulsive_delta_v.value();
  const PhaseDeltaV& eff = plan.effective_delta_v;
  // Finite burns never beat the impulsive bound by more than what stopping at e = 0.01 saves
  // (< 1 % of the last burn), and at ≥ 10 N/kg they stay within 1 % above it in total.
  EXPECT_GT(eff.first_burn_mps, imp.first_burn_mps - 0.5);
  EXPECT_GT(eff.total_mps, 0.97 * imp.total_mps);
  if (c.thrust_to_mass_n_per_kg >= 10) {
    EXPECT_LT(eff.total_mps, 1.01 * imp.total_mps);
  }
  EXPECT_LT(eff.total_mps, 2.5 * imp.total_mps);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, OtherOrbits,
    ::testing::Values(OtherCase{{6678.0, 51.6}, {42164.0, 0.0}, 10.0},  // ISS-like to GEO
                      OtherCase{{7000.0, 0.0}, {26560.0, 55.0}, 1.0},   // raise to GPS plane
                      OtherCase{{7178.0, 98.0}, {20000.0, 98.0}, 0.1},  // polar, no plane change
                      OtherCase{{6878.0, 5.2}, {42164.0, 0.0}, 1e3},    // Kourou-like
                      OtherCase{{8000.0, 120.0}, {12000.0, 100.0}, 0.5}));  // retrograde

// ---------------------------------------------------------------- tighter final eccentricity

TEST(FinalEccentricity, TighterToleranceAddsTrimArcsCostingAFewTensOfMetresPerSecond) {
  for (double level : {10.0, 0.1}) {
    TransferRequest loose = paper_request(level);
    TransferRequest tight = loose;
    tight.final_eccentricity_tolerance = 1e-4;
    const TransferPlan a = plan_or_die(loose);
    const TransferPlan b = plan_or_die(tight);
    EXPECT_NEAR(b.final_orbit.eccentricity, 1e-4, 1e-10);
    EXPECT_NEAR(b.final_orbit.apogee_radius_km, 42241.0, 1e-3);
    int trims = 0;
    for (const Arc& arc : b.arcs) trims += arc.phase == Phase::kTrim && arc.kind != ArcKind::kCoast;
    EXPECT_GE(trims, 1);
    const double extra = b.effective_delta_v.total_mps - a.effective_delta_v.total_mps;
    EXPECT_GT(extra, 5.0) << level;
    EXPECT_LT(extra, 60.0) << level;
  }
}

TEST(FinalEccentricity, CoastRuleAloneCannotFinishBelowHalfAPercent) {
  // ERRATA 10: with r/rp < 1.01 coasting, no burn can start once ra/rp ≤ 1.01 (e ≈ 0.005). A
  // burn already under way may carry e below that, but once it coasts there it never burns
  // again: asked to reach 0.001 on the coast rule alone, the phase runs out of revolutions.
  TransferRequest request = paper_request(0.1);
  request.final_eccentricity_tolerance = 0.001;
  request.options.recircularization_switch_eccentricity = 0.001;
  request.options.max_revolutions = 40;
  const auto plan = plan_transfer(request);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kBudgetExceeded);
}

// ---------------------------------------------------------------- low thrust and history

TEST(LowThrust, OneMilliNewtonPerKgPlansOverManyRevolutions) {
  const TransferPlan plan = plan_or_die(paper_request(1e-3));
  EXPECT_GT(plan.plane_change.windows, 20);
  EXPECT_GT(plan.transfer_time_s, 50 * 86400.0);
  EXPECT_LT(plan.final_orbit.inclination_deg, 1e-3);
}

TEST(History, SamplesCoverTheTransferOnTheRequestedGrid) {
  TransferRequest request = paper_request(1.0);
  request.history_step_s = 60.0;
  const TransferPlan plan = plan_or_die(request);
  const TransferPlan without = plan_or_die(paper_request(1.0));
  ASSERT_FALSE(plan.history.empty());
  EXPECT_EQ(plan.history.front().t_s, 0.0);
  EXPECT_EQ(plan.history.size(),
            static_cast<std::size_t>(std::floor(plan.transfer_time_s / 60.0)) + 1);
  for (std::size_t i = 1; i < plan.history.size(); ++i) {
    EXPECT_DOUBLE_EQ(plan.history[i].t_s - plan.history[i - 1].t_s, 60.0);
    EXPECT_GE(plan.history[i].arc_index, plan.history[i - 1].arc_index);
  }
  // The recording pass reproduces the plan it records.
  EXPECT_NEAR(plan.effective_delta_v.total_mps, without.effective_delta_v.total_mps, 1e-6);
  for (const HistorySample& s : plan.history) {
    const Arc& arc = plan.arcs[static_cast<std::size_t>(s.arc_index)];
    EXPECT_EQ(s.thrusting, arc.kind != ArcKind::kCoast);
    EXPECT_GE(s.t_s, arc.start_time_s - 1e-9);
    EXPECT_LE(s.t_s, arc.start_time_s + arc.duration_s + 1e-9);
  }
}

// ---------------------------------------------------------------- bad input, budgets, cancel

TEST(Validation, EveryBadInputNamesItsField) {
  struct Case {
    std::function<void(TransferRequest&)> mutate;
    const char* field;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<Case> cases = {
      {[](TransferRequest& r) { r.initial_orbit.radius_km = 6000.0; }, "initial_orbit.radius_km"},
      {[&](TransferRequest& r) { r.initial_orbit.radius_km = nan; }, "initial_orbit.radius_km"},
      {[](TransferRequest& r) { r.target_orbit.radius_km = 6900.0; }, "target_orbit.radius_km"},
      {[&](TransferRequest& r) { r.target_orbit.radius_km = inf; }, "target_orbit.radius_km"},
      {[](TransferRequest& r) { r.initial_orbit.inclination_deg = 180.0; },
       "initial_orbit.inclination_deg"},
      {[](TransferRequest& r) { r.target_orbit.inclination_deg = -1.0; },
       "target_orbit.inclination_deg"},
      {[](TransferRequest& r) { r.thrust_to_mass_n_per_kg = 0.0; }, "thrust_to_mass_n_per_kg"},
      {[](TransferRequest& r) { r.thrust_to_mass_n_per_kg = 1e7; }, "thrust_to_mass_n_per_kg"},
      {[&](TransferRequest& r) { r.thrust_to_mass_n_per_kg = nan; }, "thrust_to_mass_n_per_kg"},
      {[](TransferRequest& r) { r.specific_impulse_s = 0.0; }, "specific_impulse_s"},
      {[](TransferRequest& r) { r.final_eccentricity_tolerance = 0.0; },
       "final_eccentricity_tolerance"},
      {[](TransferRequest& r) { r.final_eccentricity_tolerance = 0.9; },
       "final_eccentricity_tolerance"},
      {[](TransferRequest& r) { r.history_step_s = -1.0; }, "history_step_s"},
      {[](TransferRequest& r) { r.options.coast_radius_ratio = 0.5; },
       "options.coast_radius_ratio"},
  };
  for (const Case& c : cases) {
    TransferRequest request;
    c.mutate(request);
    const auto plan = plan_transfer(request);
    ASSERT_FALSE(plan.ok()) << c.field;
    EXPECT_EQ(plan.error().code, ErrorCode::kInvalidArgument);
    ASSERT_EQ(plan.error().violations.size(), 1u) << c.field;
    EXPECT_EQ(plan.error().violations.front().field, c.field);
  }
}

// The proto's promise: a history that turns out too large while planning is OUT_OF_RANGE (a
// budget), not INVALID_ARGUMENT (the server rejects steps that must give too many up front).
TEST(Budgets, TooManyHistorySamplesIsABudgetNotAnAllocation) {
  TransferRequest request = paper_request(0.01);
  request.history_step_s = 1.0;  // ~780,000 samples
  const auto plan = plan_transfer(request);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kBudgetExceeded);
  EXPECT_NE(plan.error().message.find("history_step_s"), std::string::npos);
}

// Isp 10 s at 1 N/kg burns the whole mass in 98 s: the plan stops with a budget error, never a
// collapsed integrator step reported as an internal error.
TEST(Budgets, PropellantExhaustionIsABudgetError) {
  TransferRequest request = paper_request(1.0);
  request.specific_impulse_s = 10.0;
  const auto plan = plan_transfer(request);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kBudgetExceeded);
  EXPECT_NE(plan.error().message.find("propellant exhausted"), std::string::npos)
      << plan.error().message;
}

TEST(Budgets, PlaneChangeIterationBudgetGivesNotConverged) {
  TransferRequest request = paper_request(1.0);
  request.options.max_plane_change_iterations = 2;
  const auto plan = plan_transfer(request);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kNotConverged);
}

TEST(Budgets, RevolutionBudgetGivesBudgetExceeded) {
  TransferRequest request = paper_request(1e-3);
  request.options.max_revolutions = 10;
  const auto plan = plan_transfer(request);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kBudgetExceeded);
}

TEST(Cancellation, CancelHookStopsThePlanPromptly) {
  int polls = 0;
  const auto plan = plan_transfer(paper_request(1e-3), [&] { return ++polls > 3; });
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kCancelled);
  EXPECT_EQ(polls, 4);
}

}  // namespace
}  // namespace apsis

namespace apsis {
namespace {

TEST(FirstBurnPlacement, LiteralNodeCrossingReadingWorksOnlyNearTheImpulsiveLimit) {
  // ERRATA 7: "the first burn ends at an equatorial crossing" leaves the apogee on the node only
  // when the burn is impulsive. At 1e4 N/kg it gives the same plan; at 1 N/kg the apogee lies
  // far from the node and windows about apogee cannot take the pole to the target.
  TransferRequest high = paper_request(1e4);
  high.options.first_burn_placement = FirstBurnPlacement::kEndAtNodeCrossing;
  const TransferPlan literal = plan_or_die(high);
  const TransferPlan apsides = plan_or_die(paper_request(1e4));
  EXPECT_NEAR(literal.effective_delta_v.total_mps, apsides.effective_delta_v.total_mps, 0.1);

  TransferRequest low = paper_request(1.0);
  low.options.first_burn_placement = FirstBurnPlacement::kEndAtNodeCrossing;
  const auto plan = plan_transfer(low);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kNotConverged);
}

}  // namespace
}  // namespace apsis
