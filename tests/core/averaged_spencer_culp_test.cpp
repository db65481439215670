// The paper's strategy in the averaged model (apsis/averaged_spencer_culp.hpp) against its
// osculating flight at the lowest level that one is planned at, the averaged model's own
// invariants (its first burn is the same path in Δv at every level; secular J2 leaves a, e and
// i alone), and the plan's arcs.
#include "apsis/averaged_spencer_culp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "apsis/constants.hpp"
#include "apsis/transfer.hpp"

namespace apsis {
namespace {

TransferRequest paper_request(double thrust_to_mass_n_per_kg, Fidelity fidelity) {
  TransferRequest r;
  r.thrust_to_mass_n_per_kg = thrust_to_mass_n_per_kg;
  r.fidelity = fidelity;
  return r;
}

TransferPlan planned(const TransferRequest& r) {
  auto plan = plan_transfer(r);
  EXPECT_TRUE(plan.ok()) << plan.error().message;
  return plan.ok() ? std::move(plan).value() : TransferPlan{};
}

// The agreement between the averaged model and the osculating flight (issue 9).
constexpr double kAveragedAgreement = 5e-3;

// At 1e-4 N/kg (the osculating flight's floor, 13,309 revolutions with its trial flights) the
// two fly the same phases: measured 6237.446 against 6233.821 m/s (+0.06 %) over 71.09e6 against
// 70.95e6 s (+0.20 %), 407 windows each. What separates them: the osculating first burn stops
// when its osculating apogee, raised by the thrust's forced eccentricity (1.4e-3), reaches the
// target (a = 42182 km, 2 m/s early); the averaged plane change is 407 whole revolutions where
// the osculating one ends with its last window (half a revolution earlier). The second pair
// raises the inclination, 0° to 10° (measured +0.05 % and +0.19 %).
TEST(AveragedSpencerCulp, AgreesWithTheOsculatingFlightAtItsFloor) {
  struct Inclinations {
    double initial_deg;
    double target_deg;
  };
  for (const Inclinations inclinations : {Inclinations{28.5, 0.0}, Inclinations{0.0, 10.0}}) {
    TransferRequest averaged = paper_request(kMinPaperThrustToMassNPerKg, Fidelity::kAveraged);
    averaged.initial_orbit.inclination_deg = inclinations.initial_deg;
    averaged.target_orbit.inclination_deg = inclinations.target_deg;
    TransferRequest osculating = averaged;
    osculating.fidelity = Fidelity::kOsculating;
    const TransferPlan a = planned(averaged);
    const TransferPlan o = planned(osculating);
    EXPECT_EQ(a.fidelity, Fidelity::kAveraged);
    EXPECT_EQ(o.fidelity, Fidelity::kOsculating);
    std::printf("paper's strategy at 1e-4 N/kg, %g to %g deg: averaged %.3f m/s %.0f s %d "
                "windows, osculating %.3f m/s %.0f s %d windows\n",
                inclinations.initial_deg, inclinations.target_deg, a.effective_delta_v.total_mps, a.transfer_time_s,
                a.plane_change.windows, o.effective_delta_v.total_mps, o.transfer_time_s,
                o.plane_change.windows);
    EXPECT_NEAR(a.effective_delta_v.total_mps, o.effective_delta_v.total_mps,
                kAveragedAgreement * o.effective_delta_v.total_mps);
    EXPECT_NEAR(a.transfer_time_s, o.transfer_time_s, kAveragedAgreement * o.transfer_time_s);
    EXPECT_EQ(a.plane_change.windows, o.plane_change.windows);
    EXPECT_NEAR(a.final_orbit.inclination_deg, averaged.target_orbit.inclination_deg,
                kTargetInclinationToleranceDeg);
  }
}

// In the averaged two-body model the path in s = ∫ f dt does not depend on the thrust level
// (the rates are f times functions of the elements, with f = f0/η and dη/ds = −1/c), so the
// first burn ends at the same Δv, and in time t = ∫ η ds / f0 ten times later at a tenth of
// the thrust: to the integrator's tolerance (1e-10 per step, a few hundred steps). The plane
// change's only dependence on the level is its whole number of windows N: N sin w is what the
// count fixes, so one window more or less moves w by δw/w = tan w / (N w), and the plane
// change's Δv, which goes as w / sin w, by (1 − w cot w) δw/w of itself.
TEST(AveragedSpencerCulp, TheLevelChangesOnlyTheWindowCount) {
  constexpr double kIntegrationRelTol = 1e-8;
  const TransferPlan high = planned(paper_request(1e-4, Fidelity::kAveraged));
  const TransferPlan low = planned(paper_request(1e-5, Fidelity::kAutomatic));
  ASSERT_EQ(low.fidelity, Fidelity::kAveraged);
  ASSERT_FALSE(high.arcs.empty());
  ASSERT_FALSE(low.arcs.empty());
  EXPECT_NEAR(low.effective_delta_v.first_burn_mps, high.effective_delta_v.first_burn_mps,
              kIntegrationRelTol * high.effective_delta_v.first_burn_mps);
  EXPECT_NEAR(low.arcs.front().duration_s, 10.0 * high.arcs.front().duration_s,
              kIntegrationRelTol * low.arcs.front().duration_s);
  const double w = high.plane_change.half_window_deg * kRadPerDeg;
  const double n = high.plane_change.windows;
  const double rounding_mps = high.effective_delta_v.plane_change_mps * (1.0 - w / std::tan(w)) *
                              std::tan(w) / (n * w);
  std::printf("plane change: %.3f m/s (%d windows) at 1e-4, %.3f m/s (%d) at 1e-5 N/kg; one "
              "window's rounding %.3f m/s\n",
              high.effective_delta_v.plane_change_mps, high.plane_change.windows,
              low.effective_delta_v.plane_change_mps, low.plane_change.windows, rounding_mps);
  EXPECT_NEAR(low.effective_delta_v.plane_change_mps, high.effective_delta_v.plane_change_mps,
              rounding_mps);
  // The count is ceil(Δi/δi) with δi, one widest window's change, proportional to the
  // thrust at the first burn's end: ceil(10x) is within (10 ceil(x) − 10, 10 ceil(x)].
  EXPECT_LE(low.plane_change.windows, 10 * high.plane_change.windows);
  EXPECT_GT(low.plane_change.windows, 10 * high.plane_change.windows - 10);
}

// The arcs tile the transfer: the first burn, then per window a coast (the state held) and a
// burn of the window's share of its revolution (w/π on a circle), the Δv adding up to the
// plan's; the history's samples thrust on the burns and coast between them.
TEST(AveragedSpencerCulp, ArcsTileTheTransferAndCarryItsDeltaV) {
  TransferRequest r = paper_request(3e-5, Fidelity::kAutomatic);
  r.history_step_s = 20000.0;
  const TransferPlan plan = planned(r);
  ASSERT_EQ(plan.arcs.size(), 1u + 2u * static_cast<std::size_t>(plan.plane_change.windows));
  EXPECT_EQ(plan.arcs.front().kind, ArcKind::kRaiseApogee);
  const double window_fraction = plan.plane_change.half_window_deg * kRadPerDeg / kPi;
  double t_s = 0.0;
  double delta_v_mps = 0.0;
  for (std::size_t i = 0; i < plan.arcs.size(); ++i) {
    const Arc& arc = plan.arcs[i];
    EXPECT_NEAR(arc.start_time_s, t_s, 1e-9 * plan.transfer_time_s) << i;
    t_s = arc.start_time_s + arc.duration_s;
    delta_v_mps += arc.delta_v_mps;
    if (i == 0) continue;
    EXPECT_EQ(arc.kind, i % 2 == 1 ? ArcKind::kCoast : ArcKind::kPlaneChange) << i;
    if (arc.kind == ArcKind::kPlaneChange) {
      const double revolution_s = arc.duration_s + plan.arcs[i - 1].duration_s;
      EXPECT_NEAR(arc.duration_s, window_fraction * revolution_s, 1e-9 * revolution_s) << i;
      EXPECT_GT(arc.delta_v_mps, 0.0);
      EXPECT_EQ(arc.start.mass_ratio, plan.arcs[i - 1].end.mass_ratio) << i;
    } else {
      EXPECT_EQ(arc.delta_v_mps, 0.0);
      EXPECT_EQ(arc.end.elements.q, arc.start.elements.q) << i;
      EXPECT_EQ(arc.end.mass_ratio, arc.start.mass_ratio) << i;
    }
  }
  EXPECT_NEAR(t_s, plan.transfer_time_s, 1e-9 * plan.transfer_time_s);
  EXPECT_NEAR(delta_v_mps, plan.effective_delta_v.total_mps, 1e-9 * delta_v_mps);
  // The arcs' Δv is the rocket equation's, from the mass; the path integrates ∫ f dt on its own:
  // the averaged mass flow's consistency, to the integrator's tolerance.
  auto solved = solve_averaged_spencer_culp(r, {});
  ASSERT_TRUE(solved.ok()) << solved.error().message;
  EXPECT_NEAR(solved->path.delta_v_mps, delta_v_mps, 1e-8 * delta_v_mps);
  ASSERT_FALSE(plan.history.empty());
  for (const HistorySample& s : plan.history) {
    ASSERT_LT(static_cast<std::size_t>(s.arc_index), plan.arcs.size());
    EXPECT_EQ(s.thrusting, fires(plan.arcs[static_cast<std::size_t>(s.arc_index)].kind));
  }
  EXPECT_LE(plan.final_orbit.eccentricity, r.final_eccentricity_tolerance);
  EXPECT_NEAR(plan.final_orbit.semi_major_axis_km, r.target_orbit.radius_km,
              kTargetSemiMajorAxisMargin * r.target_orbit.radius_km);
}

// Secular J2 turns the node and the perigee but leaves a, e and i alone, and the windows follow
// the regressing node (a state of the averaged model): the same Δv and time as two-body, to the
// integrator's tolerance, and the plane change still ends on the target.
TEST(AveragedSpencerCulp, WithJ2TheWindowsFollowTheRegressingNode) {
  constexpr double kIntegrationRelTol = 1e-8;
  TransferRequest r = paper_request(5e-5, Fidelity::kAutomatic);
  const TransferPlan two_body = planned(r);
  r.j2 = true;
  const TransferPlan j2 = planned(r);
  EXPECT_NEAR(j2.effective_delta_v.total_mps, two_body.effective_delta_v.total_mps,
              kIntegrationRelTol * two_body.effective_delta_v.total_mps);
  EXPECT_NEAR(j2.transfer_time_s, two_body.transfer_time_s,
              kIntegrationRelTol * two_body.transfer_time_s);
  EXPECT_LT(j2.final_orbit.inclination_deg, kTargetInclinationToleranceDeg);
}

// The strategies issue's coplanar rule: no plane change costs no more than 0.001° of one, plus
// 1 m/s; the coplanar plan is its first burn alone.
TEST(AveragedSpencerCulp, CoplanarCostsNoMoreThanATinyPlaneChange) {
  TransferRequest r = paper_request(5e-5, Fidelity::kAutomatic);
  r.initial_orbit.inclination_deg = 0.0;
  const TransferPlan coplanar = planned(r);
  r.initial_orbit.inclination_deg = 0.001;
  const TransferPlan tiny = planned(r);
  EXPECT_EQ(coplanar.arcs.size(), 1u);
  EXPECT_EQ(tiny.plane_change.windows, 1);
  EXPECT_LE(coplanar.effective_delta_v.total_mps, tiny.effective_delta_v.total_mps + 1.0);
}

// The Earth's shadow (issue 9), LEO to GEO at 1e-4 N/kg from 2017-06-08. The first burn is cut
// at every eclipse and the windows lose their eclipsed share. The flight direction's thrust,
// off on the night side of every revolution, leaves an eccentricity (0.038 at the plane
// change's end), which the osculating strategy's recircularization and trim remove, here
// averaged. The eclipse arcs against the integrated eclipse time: the first burn's are placed
// by the mean longitude from the shadow's cylinder, the integrated time is the penumbra's lost
// thrust (averaged_transfer_test: within kEclipseTotalAgreementRel); the windows' are the
// integrated time's own share. The firing arcs' time, at the thrust they fire with, is the
// plan's Δv within the same disagreement.
TEST(AveragedSpencerCulp, WithTheShadowItTakesLongerAndEndsOnTheTarget) {
  constexpr double kEclipseTotalAgreementRel = 5e-3;
  TransferRequest r = paper_request(kMinPaperThrustToMassNPerKg, Fidelity::kAveraged);
  const TransferPlan lit = planned(r);
  r.earth_shadow = true;
  r.epoch_days_since_j2000_tt = 6368.5;  // 2017-06-08
  const TransferPlan plan = planned(r);
  EXPECT_EQ(plan.fidelity, Fidelity::kAveraged);
  EXPECT_GT(plan.transfer_time_s, lit.transfer_time_s);
  EXPECT_GT(plan.eclipse_time_s, 0.0);
  EXPECT_GT(plan.effective_delta_v.recircularization_mps, 0.0);
  EXPECT_LE(plan.final_orbit.eccentricity, r.final_eccentricity_tolerance);
  EXPECT_LT(plan.final_orbit.inclination_deg, kTargetInclinationToleranceDeg);
  EXPECT_NEAR(plan.final_orbit.apogee_radius_km, r.target_orbit.radius_km,
              kTargetSemiMajorAxisMargin * r.target_orbit.radius_km);
  double t_s = 0.0;
  double eclipses_s = 0.0;
  double thrust_time_delta_v_mps = 0.0;
  int first_burn_eclipses = 0;
  const double accel_mps2 = r.thrust_to_mass_n_per_kg;
  for (const Arc& arc : plan.arcs) {
    EXPECT_NEAR(arc.start_time_s, t_s, 1e-9 * plan.transfer_time_s);
    t_s = arc.start_time_s + arc.duration_s;
    if (arc.kind == ArcKind::kEclipse) {
      EXPECT_EQ(arc.delta_v_mps, 0.0);
      eclipses_s += arc.duration_s;
      if (arc.phase == Phase::kFirstBurn) ++first_burn_eclipses;
    } else if (fires(arc.kind)) {
      thrust_time_delta_v_mps +=
          accel_mps2 * arc.duration_s / std::sqrt(arc.start.mass_ratio * arc.end.mass_ratio);
    }
  }
  std::printf("with the shadow: %.3f m/s (%.3f without) over %.0f s (%.0f), eclipses %.0f s in "
              "the arcs against %.0f s integrated, %d in the first burn\n",
              plan.effective_delta_v.total_mps, lit.effective_delta_v.total_mps, plan.transfer_time_s,
              lit.transfer_time_s, eclipses_s, plan.eclipse_time_s, first_burn_eclipses);
  EXPECT_NEAR(t_s, plan.transfer_time_s, 1e-9 * plan.transfer_time_s);
  EXPECT_GT(first_burn_eclipses, 0);
  EXPECT_NEAR(eclipses_s, plan.eclipse_time_s, kEclipseTotalAgreementRel * plan.eclipse_time_s);
  EXPECT_NEAR(thrust_time_delta_v_mps, plan.effective_delta_v.total_mps,
              kEclipseTotalAgreementRel * plan.eclipse_time_s * accel_mps2 / plan.final_mass_ratio);
}

TEST(AveragedSpencerCulp, StopsWhenCancelled) {
  int polls = 0;
  auto plan = plan_transfer(paper_request(1e-5, Fidelity::kAutomatic), [&] { return ++polls > 3; });
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kCancelled);
  EXPECT_EQ(polls, 4);
}

// A specific impulse of 2 s (the fuzzer's find, tests/fuzz/corpus): the mass ratio falls to
// the floor the osculating engine stops at (kMinimumMassRatio) within the first burn. The
// averaged flight stops there too, with the same error, instead of integrating on towards
// η = 0, where its step collapsed and TOMS 748 threw out of plan_transfer.
TEST(AveragedSpencerCulp, ExhaustedPropellantIsAnErrorNotAThrow) {
  TransferRequest request = paper_request(3.05175801714689e-05, Fidelity::kAutomatic);
  request.specific_impulse_s = 2.03564453125;
  const auto plan = plan_transfer(request, {});
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kBudgetExceeded);
  EXPECT_NE(plan.error().message.find("propellant exhausted"), std::string::npos) << plan.error().message;
}

}  // namespace
}  // namespace apsis
