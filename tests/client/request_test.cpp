// From command-line inputs to apsis.v1 requests.

#include "apsis/client/request.hpp"

#include <gtest/gtest.h>

#include "apsis/client/paper.hpp"

namespace apsis::client {
namespace {

TEST(RequestTest, InputsLeftOutAreLeftToTheServer) {
  const auto request = make_plan_request({}, 10.0);
  EXPECT_FALSE(request.has_initial_orbit());
  EXPECT_FALSE(request.has_target_orbit());
  EXPECT_EQ(request.thrust_to_mass_n_per_kg(), 10.0);
  EXPECT_EQ(request.specific_impulse_s(), 0.0);  // 0 = the server's default
  EXPECT_EQ(request.history_step_s(), 0.0);
  EXPECT_EQ(request.first_burn_placement(), apsis::v1::FIRST_BURN_PLACEMENT_UNSPECIFIED);
}

TEST(RequestTest, AnOrbitGivenByHalfGetsThePapersValueForTheOtherHalf) {
  TransferInputs in;
  in.initial_inclination_deg = 51.6;
  in.target_radius_km = 26560.0;
  const auto request = make_plan_request(in, 1.0);
  ASSERT_TRUE(request.has_initial_orbit());
  EXPECT_EQ(request.initial_orbit().radius_km(), kPaperInitialOrbit.radius_km);
  EXPECT_EQ(request.initial_orbit().inclination_deg(), 51.6);
  ASSERT_TRUE(request.has_target_orbit());
  EXPECT_EQ(request.target_orbit().radius_km(), 26560.0);
  EXPECT_EQ(request.target_orbit().inclination_deg(), kPaperTargetOrbit.inclination_deg);
}

TEST(RequestTest, SweepWithoutLevelsStandsForThePapersEightLevels) {
  const auto sweep = make_sweep_request({}, {});
  EXPECT_EQ(sweep.thrust_to_mass_n_per_kg_size(), 0);
  const auto levels = sweep_levels(sweep);
  ASSERT_EQ(levels.size(), 8u);
  EXPECT_EQ(levels.front(), 1e5);
  EXPECT_EQ(levels.back(), 1e-2);
}

TEST(RequestTest, FanOutRequestsCarryEverySharedSweepInput) {
  TransferInputs in;
  in.initial_radius_km = 6800.0;
  in.specific_impulse_s = 3000.0;
  in.final_eccentricity_tolerance = 0.005;
  in.history_step_s = 120.0;
  in.first_burn_placement = apsis::v1::FIRST_BURN_PLACEMENT_END_AT_NODE_CROSSING;
  const auto sweep = make_sweep_request(in, {100.0, 1.0});
  EXPECT_EQ(sweep_levels(sweep), (std::vector<double>{100.0, 1.0}));
  const auto plan = plan_request_for_level(sweep, 1.0);
  EXPECT_EQ(plan.thrust_to_mass_n_per_kg(), 1.0);
  EXPECT_EQ(plan.initial_orbit().radius_km(), 6800.0);
  EXPECT_FALSE(plan.has_target_orbit());
  EXPECT_EQ(plan.specific_impulse_s(), 3000.0);
  EXPECT_EQ(plan.final_eccentricity_tolerance(), 0.005);
  EXPECT_EQ(plan.history_step_s(), 120.0);
  EXPECT_EQ(plan.first_burn_placement(), apsis::v1::FIRST_BURN_PLACEMENT_END_AT_NODE_CROSSING);
}

TEST(RequestTest, PaperRowsMatchOnlyThePapersLevels) {
  ASSERT_TRUE(paper_row(1e3).has_value());
  EXPECT_EQ(paper_row(1e3)->total_mps, 4572.0);
  EXPECT_EQ(paper_row(0.1)->plane_change_mps, 1237.0);
  EXPECT_FALSE(paper_row(2.0).has_value());
}

}  // namespace
}  // namespace apsis::client
