// The indirect minimum-time solver (core/src/indirect_minimum_time.cpp) on its own: its
// extremal against the independent averaged optimum at the many-revolution end, its boundary
// conditions, its work budget and cancellation. Through the planner (flown by the engine, and
// again in Cartesian coordinates): minimum_time_test.cpp.
#include "apsis/indirect_minimum_time.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"

namespace apsis {
namespace {

constexpr CircularOrbit kLeo{7000.0, 28.5};
constexpr CircularOrbit kGeo{42241.0, 0.0};

IndirectMinimumTimeOptions at(double thrust_to_mass_n_per_kg) {
  IndirectMinimumTimeOptions options;
  options.thrust_to_mass_n_per_kg = thrust_to_mass_n_per_kg;
  return options;
}

// At 3e-3 N/kg (about 100 revolutions) the osculating extremal is the averaged optimum plus
// short-period terms of order T/m0 over gravity at GEO (1.3 %, and its extremals spread by about
// as much); the averaged optimum comes from another solver (bounds.hpp, the circular averaged
// problem, itself checked against a direct NLopt oracle in averaged_test.cpp). Measured: −0.30 %.
constexpr double kManyRevolutionAgreement = 0.01;

TEST(IndirectMinimumTime, ManyRevolutionEndMeetsTheAveragedOptimum) {
  const auto extremal = solve_indirect_minimum_time(kLeo, kGeo, at(3e-3));
  ASSERT_TRUE(extremal.ok()) << extremal.error().message;
  const auto averaged = averaged_minimum_time(kLeo, kGeo);
  ASSERT_TRUE(averaged.ok());
  std::printf("3e-3 N/kg: %.1f m/s, averaged %.1f m/s (%+.2f %%), %d extremals, %d trajectories\n",
              extremal->delta_v_mps, averaged->delta_v_mps,
              100.0 * (extremal->delta_v_mps / averaged->delta_v_mps - 1.0), extremal->extremals,
              extremal->trajectories);
  EXPECT_NEAR(extremal->delta_v_mps, averaged->delta_v_mps, kManyRevolutionAgreement * averaged->delta_v_mps);
}

// The solver's own flight ends on the target to its shooting tolerance (1e-9 in a/a_T, e and
// the pole), and Δv is the rocket equation over the thrust time.
TEST(IndirectMinimumTime, EndsOnTheTargetAndCostsTheRocketEquation) {
  const IndirectMinimumTimeOptions options = at(0.05);
  const auto extremal = solve_indirect_minimum_time(kLeo, kGeo, options);
  ASSERT_TRUE(extremal.ok()) << extremal.error().message;
  EXPECT_NEAR(extremal->final_elements.a_km / kGeo.radius_km, 1.0, 1e-8);
  EXPECT_LT(eccentricity(extremal->final_elements), 1e-8);
  EXPECT_LT(inclination_rad(extremal->final_elements), 1e-8);
  const double c_mps = options.specific_impulse_s * kStandardGravityMps2;
  const double mass_ratio = 1.0 - options.thrust_to_mass_n_per_kg * extremal->time_s / c_mps;
  EXPECT_NEAR(extremal->delta_v_mps, -c_mps * std::log(mass_ratio), 1e-9 * extremal->delta_v_mps);
  EXPECT_GE(extremal->extremals, 1);
  EXPECT_DOUBLE_EQ(extremal->continuation_n_per_kg.back(), 0.05);
}

TEST(IndirectMinimumTime, StopsWhenCancelled) {
  int polls = 0;
  const auto extremal = solve_indirect_minimum_time(kLeo, kGeo, at(0.05), [&] { return ++polls > 3; });
  ASSERT_FALSE(extremal.ok());
  EXPECT_EQ(extremal.error().code, ErrorCode::kCancelled);
}

TEST(IndirectMinimumTime, StopsAtItsTrajectoryBudget) {
  IndirectMinimumTimeOptions options = at(0.05);
  options.max_trajectories = 20;
  const auto extremal = solve_indirect_minimum_time(kLeo, kGeo, options);
  ASSERT_FALSE(extremal.ok());
  EXPECT_EQ(extremal.error().code, ErrorCode::kBudgetExceeded);
}

}  // namespace
}  // namespace apsis
