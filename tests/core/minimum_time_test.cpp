// STRATEGY_MINIMUM_TIME (core/src/minimum_time.cpp) through plan_transfer, against the averaged
// optimum (averaged.cpp, itself checked against a direct NLopt oracle in averaged_test.cpp).
#include <gtest/gtest.h>

#include <cmath>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/transfer.hpp"
#include "history_replay.hpp"

namespace apsis {
namespace {

TransferRequest minimum_time_request(double thrust_to_mass_n_per_kg) {
  TransferRequest request;  // the paper's orbits: 7000 km/28.5° → 42241 km/0°, Isp 1000 s
  request.strategy = Strategy::kMinimumTime;
  request.thrust_to_mass_n_per_kg = thrust_to_mass_n_per_kg;
  return request;
}

// Issue 8: within 1 % of the averaged optimum. The osculating flight differs from the averaged
// model by the short-period terms, of order a_T/(μ/r²) ≤ 0.8 % at 1e-3 N/kg (at GEO, end mass);
// measured: −0.10 % at 1e-3 N/kg.
constexpr double kWithinAveragedOptimum = 0.01;
// The indirect extremal flown by the engine: the solver's own flight meets the target to its
// shooting tolerance (1e-9); the engine's flight of it differs by the two integrations' errors
// (the solver's at 1e-10) and the costates' cubic interpolation between the solver's steps.
// Measured: up to 2.1e-6° and 1.7e-7 in a/a_T and e (0.1 N/kg). These bounds are 5 times
// that, and far inside the planner's own acceptance (0.01°, e tolerance 0.01).
constexpr double kIndirectLandingDeg = 1e-5;
constexpr double kIndirectLandingRelative = 1e-5;
// Where minimum time aims a pitched cut-off's e, as a fraction of the tolerance
// (kEccentricityAim in minimum_time.cpp), plus the root's goal.
constexpr double kPitchedEccentricityFraction = 0.9 + 1e-4;

Expected<TransferPlan> expect_near_averaged_optimum(const TransferRequest& request) {
  auto plan = plan_transfer(request);
  if (!plan.ok()) {
    ADD_FAILURE() << plan.error().message;
    return plan;
  }
  const auto averaged = averaged_minimum_time(request.initial_orbit, request.target_orbit);
  EXPECT_TRUE(averaged.ok());
  EXPECT_NEAR(plan->effective_delta_v.total_mps, averaged->delta_v_mps,
              kWithinAveragedOptimum * averaged->delta_v_mps);
  EXPECT_DOUBLE_EQ(plan->bounds->low_thrust_limit_mps, averaged->delta_v_mps);
  // Thrust all the way: every arc a spiral, no coast.
  for (const Arc& arc : plan->arcs) EXPECT_EQ(arc.kind, ArcKind::kSpiral);
  EXPECT_NEAR(plan->final_orbit.inclination_deg, request.target_orbit.inclination_deg, 1e-3);
  EXPECT_NEAR(plan->final_orbit.semi_major_axis_km, request.target_orbit.radius_km, 1e-6);
  EXPECT_LE(plan->final_orbit.eccentricity, request.final_eccentricity_tolerance);
  std::printf("%g N/kg %g km/%g deg -> %g km/%g deg: %.1f m/s (averaged %.1f), %.2f days, e %.4f\n",
              request.thrust_to_mass_n_per_kg, request.initial_orbit.radius_km,
              request.initial_orbit.inclination_deg, request.target_orbit.radius_km,
              request.target_orbit.inclination_deg, plan->effective_delta_v.total_mps,
              averaged->delta_v_mps, plan->transfer_time_s / 86400.0,
              plan->final_orbit.eccentricity);
  return plan;
}

TEST(MinimumTime, WithinOnePercentOfTheAveragedOptimumAt1e3) {
  expect_near_averaged_optimum(minimum_time_request(1e-3));
}

// At 0.01 N/kg the spiral arrives at GEO with the eccentricity of its own radial drift,
// e ≈ 2 a_T⟨cos β⟩/(μ/r²) = 0.09: with the default tolerance (0.01) thrusting all the way cannot
// end on the target, and the answer says so with the figure. With a tolerance above it the
// spiral is within 1 % of the averaged optimum.
// At 0.01 N/kg the spiral reaches GEO with the eccentricity of its own radial drift,
// e ≈ 2 a_T⟨cos β⟩/(μ/r²) = 0.09, nine times the default tolerance (0.01). The last stretch's
// pitch brings it within the tolerance, still within 1 % of the averaged optimum.
TEST(MinimumTime, At1e2ThePitchBringsTheSpiralsEccentricityWithinTheTolerance) {
  const auto plan = expect_near_averaged_optimum(minimum_time_request(1e-2));
  ASSERT_TRUE(plan.ok());
  EXPECT_LE(plan->final_orbit.eccentricity, kPitchedEccentricityFraction * 0.01);
}

// The tail's four equations have several roots at one pitch exponent, minutes of cut-off time
// apart, and Brent's search over the exponent must not hang on which one Powell's method finds
// by chance. Before a trial that misses from the fastest root was tried again from the pole root,
// moving the start radius by 1e-11 to 1e-9 of itself (70 nm to 7 µm) gave 5668 and 5718 m/s
// (+1.45 % over the averaged optimum) instead of 5645. The same extremal differs only by what the
// tail solve leaves: the pole and e within 8.7e-7 rad of their goals, worth 2 × 3.1 km/s × 8.7e-7
// = 0.005 m/s at GEO, so this bound is 20 times that, and far below the 23 m/s between roots.
constexpr double kSameExtremalMps = 0.1;
TEST(MinimumTime, At1e2TheAnswerDoesNotHangOnRounding) {
  const auto reference = plan_transfer(minimum_time_request(1e-2));
  ASSERT_TRUE(reference.ok()) << reference.error().message;
  for (const double relative : {1e-11, 1e-10, 1e-9}) {
    SCOPED_TRACE(relative);
    TransferRequest moved = minimum_time_request(1e-2);
    moved.initial_orbit.radius_km *= 1.0 + relative;
    const auto plan = expect_near_averaged_optimum(moved);
    ASSERT_TRUE(plan.ok());
    EXPECT_NEAR(plan->effective_delta_v.total_mps, reference->effective_delta_v.total_mps, kSameExtremalMps);
  }
}

// Below 0.01 N/kg, where the pitch's root and profile change with the level: levels from 3e-3
// to 1e-2 N/kg within 1 % of the averaged optimum, with e within the tolerance. Measured on the
// yaw law (paper's orbits): 2e-3 −0.10 %, 3e-3 −0.01 %, 5e-3 +0.04 %, 7e-3 −0.13 %, 8.5e-3
// +0.46 %, 0.012 −0.47 %, 0.015 −0.01 %, 0.02 +1.06 %. Above 0.01 N/kg the indirect extremal
// joins (MidThrust below), and is faster than the many-revolution optimum allows.
TEST(MinimumTime, LevelsFrom3e3To1e2WithinOnePercent) {
  for (const double level : {3e-3, 7e-3}) {
    SCOPED_TRACE(level);
    expect_near_averaged_optimum(minimum_time_request(level));
  }
}

// Two more orbit pairs at 0.01 N/kg: coplanar (forced e 0.034 at 26000 km) and a 41° plane
// change.
TEST(MinimumTime, At1e2CoplanarAndLargePlaneChange) {
  TransferRequest coplanar = minimum_time_request(1e-2);
  coplanar.target_orbit = {26000.0, 28.5};
  expect_near_averaged_optimum(coplanar);
  TransferRequest large = minimum_time_request(1e-2);
  large.initial_orbit.inclination_deg = 41.0;
  expect_near_averaged_optimum(large);
}

// Above 0.01 N/kg (core/src/indirect_minimum_time.cpp): the best extremal of the indirect
// method's continuations, flown by the engine from its costates. It lands on the target (the
// shooting's residuals are 1e-9), thrusts all the way, is faster than the paper's strategy, and
// costs more than the impulsive optimum. Thrust over gravity at GEO: 0.13, 0.45 and 0.9.
Expected<TransferPlan> expect_indirect_extremal(const TransferRequest& request) {
  auto plan = plan_transfer(request);
  if (!plan.ok()) {
    ADD_FAILURE() << plan.error().message;
    return plan;
  }
  for (const Arc& arc : plan->arcs) EXPECT_EQ(arc.kind, ArcKind::kSpiral);
  EXPECT_NEAR(plan->final_orbit.inclination_deg, request.target_orbit.inclination_deg, kIndirectLandingDeg);
  EXPECT_NEAR(plan->final_orbit.semi_major_axis_km / request.target_orbit.radius_km, 1.0, kIndirectLandingRelative);
  EXPECT_LT(plan->final_orbit.eccentricity, kIndirectLandingRelative);
  EXPECT_GT(plan->effective_delta_v.total_mps, plan->bounds->impulsive_optimum_mps);
  TransferRequest paper_request = request;
  paper_request.strategy = Strategy::kSpencerCulp;
  const auto paper = plan_transfer(paper_request);
  if (paper.ok()) {
    EXPECT_LT(plan->transfer_time_s, paper->transfer_time_s);
  }
  std::printf("%g N/kg %g km/%g deg -> %g km/%g deg: %.1f m/s, %.2f h (paper's: %.2f h); landed "
              "di %.1e deg, da/a %.1e, e %.1e\n",
              request.thrust_to_mass_n_per_kg, request.initial_orbit.radius_km,
              request.initial_orbit.inclination_deg, request.target_orbit.radius_km,
              request.target_orbit.inclination_deg, plan->effective_delta_v.total_mps,
              plan->transfer_time_s / 3600.0, paper.ok() ? paper->transfer_time_s / 3600.0 : 0.0,
              plan->final_orbit.inclination_deg - request.target_orbit.inclination_deg,
              plan->final_orbit.semi_major_axis_km / request.target_orbit.radius_km - 1.0,
              plan->final_orbit.eccentricity);
  return plan;
}

TEST(MinimumTime, MidThrustTheIndirectExtremalLandsFasterThanThePapersStrategy) {
  for (const double level : {0.03, 0.1, 0.2}) {
    SCOPED_TRACE(level);
    expect_indirect_extremal(minimum_time_request(level));
  }
}

// Two more orbit pairs at 0.1 N/kg: coplanar, and a 50° plane change.
TEST(MinimumTime, MidThrustCoplanarAndLargePlaneChange) {
  TransferRequest coplanar = minimum_time_request(0.1);
  coplanar.initial_orbit.inclination_deg = 0.0;
  expect_indirect_extremal(coplanar);
  TransferRequest large = minimum_time_request(0.1);
  large.initial_orbit.inclination_deg = 50.0;
  expect_indirect_extremal(large);
}

// With J2 the extremal is solved with the same zonal term the engine flies (the solver's in
// modified equinoctial elements, Betts' form; the engine's its own), so it lands as well.
TEST(MinimumTime, MidThrustWithJ2Lands) {
  TransferRequest request = minimum_time_request(0.1);
  request.j2 = true;
  expect_indirect_extremal(request);
}

TEST(MinimumTime, CoplanarIsTheDifferenceOfCircularSpeeds) {
  TransferRequest request = minimum_time_request(1e-3);
  request.target_orbit = {26000.0, 28.5};
  const auto plan = expect_near_averaged_optimum(request);
  ASSERT_TRUE(plan.ok());
  const double v1 = std::sqrt(kMuEarthKm3PerS2 / request.initial_orbit.radius_km);
  const double v2 = std::sqrt(kMuEarthKm3PerS2 / request.target_orbit.radius_km);
  EXPECT_NEAR(plan->effective_delta_v.total_mps, 1000.0 * (v1 - v2),
              kWithinAveragedOptimum * 1000.0 * (v1 - v2));
}

TEST(MinimumTime, LargePlaneChangeOf41Degrees) {
  TransferRequest request = minimum_time_request(1e-3);
  request.initial_orbit.inclination_deg = 41.0;
  expect_near_averaged_optimum(request);
}

TEST(MinimumTime, HighThrustIsInfeasibleNamingTheThrust) {
  // At 1 N/kg the acceleration is 4.5 times gravity at GEO (the refusal is at 2): no spiral, no
  // thrust-all-the-way transfer ends on a circle.
  for (const double t : {1.0, 100.0}) {
    const auto plan = plan_transfer(minimum_time_request(t));
    ASSERT_FALSE(plan.ok());
    EXPECT_EQ(plan.error().code, ErrorCode::kInfeasible);
    ASSERT_EQ(plan.error().violations.size(), 1u);
    EXPECT_EQ(plan.error().violations[0].field, "thrust_to_mass_n_per_kg");
  }
}

TEST(MinimumTime, FasterAndCheaperThanThePapersStrategyAt1e3) {
  TransferRequest request = minimum_time_request(1e-3);
  const auto fastest = plan_transfer(request);
  request.strategy = Strategy::kSpencerCulp;
  const auto paper = plan_transfer(request);
  ASSERT_TRUE(fastest.ok() && paper.ok());
  EXPECT_LT(fastest->transfer_time_s, paper->transfer_time_s);
  EXPECT_LT(fastest->effective_delta_v.total_mps, paper->effective_delta_v.total_mps);
}

// Issue 8: the plan flown again from its own history in Cartesian coordinates reaches its final
// orbit within 0.01° and 0.05 % in a. A 30 s history over 50 days (143,000 samples), the
// direction interpolated by cubics (history_replay.cpp: a linear one leaves 0.03° in the plane).
// Measured: Δi 1.6e-5°, Δa 1 m at 1e-3 N/kg; Δi 1.5e-4°, Δa 13 m, Δe 7e-7 at 0.01 N/kg.
void expect_flown_again(TransferRequest request, double history_step_s) {
  request.history_step_s = history_step_s;
  const auto plan = plan_transfer(request);
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  const testing::CartesianReplay replay = testing::fly_history_cartesian(request, *plan);
  const OrbitSummary flown = summarize(replay.final_elements);
  std::printf("replay: Δi %.2e deg, Δa %.3f km, Δe %.2e\n",
              flown.inclination_deg - plan->final_orbit.inclination_deg,
              flown.semi_major_axis_km - plan->final_orbit.semi_major_axis_km,
              flown.eccentricity - plan->final_orbit.eccentricity);
  EXPECT_LT(std::abs(flown.inclination_deg - plan->final_orbit.inclination_deg), 0.01);
  EXPECT_LT(std::abs(flown.semi_major_axis_km / plan->final_orbit.semi_major_axis_km - 1.0), 5e-4);
  EXPECT_LE(flown.eccentricity, request.final_eccentricity_tolerance);
}

TEST(MinimumTime, FlownAgainFromItsHistoryInCartesianCoordinates) {
  expect_flown_again(minimum_time_request(1e-3), 30.0);
}

// The pitched tail at 0.01 N/kg (5 days, a 10 s history).
TEST(MinimumTime, PitchedSpiralFlownAgainFromItsHistoryInCartesianCoordinates) {
  expect_flown_again(minimum_time_request(1e-2), 10.0);
}

// The indirect extremal at 0.1 N/kg (13 h, a 5 s history).
TEST(MinimumTime, IndirectExtremalFlownAgainFromItsHistoryInCartesianCoordinates) {
  expect_flown_again(minimum_time_request(0.1), 5.0);
}

// The re-planned osculating flight from the GTO (FIDELITY_OSCULATING: one phase per segment,
// each steered by its own averaged solution) at 1e-4 N/kg: 237 days, a 120 s history (170,000
// samples; at the perigee the radius turns 0.18 rad in a step, which the cubic follows to ~1e-6).
TEST(MinimumTime, ReplannedFlightFromGtoFlownAgainFromItsHistoryInCartesianCoordinates) {
  TransferRequest request;
  request.strategy = Strategy::kMinimumTime;
  request.fidelity = Fidelity::kOsculating;
  request.initial_elliptical_orbit =
      EllipticalStartOrbit{kEarthEquatorialRadiusKm + 250.0, kEarthEquatorialRadiusKm + 35786.0, 6.0, 0.0, 180.0, 0.0};
  request.target_orbit = {42164.0, 0.0};
  request.thrust_to_mass_n_per_kg = 1e-4;
  request.specific_impulse_s = 1500.0;
  expect_flown_again(request, 120.0);
}

}  // namespace
}  // namespace apsis
