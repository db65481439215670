// From command-line inputs to apsis.v1 requests.

#include "apsis/client/request.hpp"

#include <gtest/gtest.h>

#include "apsis/client/channel.hpp"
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
  EXPECT_FALSE(request.has_initial_argument_of_latitude_deg());  // the planner chooses
}

TEST(RequestTest, TheStartOnTheInitialOrbitReachesPlanSweepAndEachLevel) {
  TransferInputs in;
  in.initial_argument_of_latitude_deg = 0.0;  // set, even to zero: the node itself
  const auto request = make_plan_request(in, 1.0);
  ASSERT_TRUE(request.has_initial_argument_of_latitude_deg());
  EXPECT_EQ(request.initial_argument_of_latitude_deg(), 0.0);
  in.initial_argument_of_latitude_deg = 250.0;
  const auto sweep = make_sweep_request(in, {1.0});
  ASSERT_TRUE(sweep.has_initial_argument_of_latitude_deg());
  EXPECT_EQ(plan_request_for_level(sweep, 1.0).initial_argument_of_latitude_deg(), 250.0);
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

TEST(RequestTest, StrategyNamesAreTheCliValuesBothWays) {
  EXPECT_EQ(parse_strategy("spencer-culp"), apsis::v1::STRATEGY_SPENCER_CULP);
  EXPECT_EQ(parse_strategy("minimum-time"), apsis::v1::STRATEGY_MINIMUM_TIME);
  EXPECT_EQ(parse_strategy("minimum-propellant"), apsis::v1::STRATEGY_MINIMUM_PROPELLANT);
  EXPECT_THROW(parse_strategy("fastest"), UsageError);
  for (const auto s : {apsis::v1::STRATEGY_SPENCER_CULP, apsis::v1::STRATEGY_MINIMUM_TIME,
                       apsis::v1::STRATEGY_MINIMUM_PROPELLANT}) {
    EXPECT_EQ(parse_strategy(strategy_name(s)), s);
  }
  EXPECT_EQ(strategy_name(apsis::v1::STRATEGY_UNSPECIFIED), "spencer-culp");
}

TEST(RequestTest, StrategyAndTimeLimitReachPlanSweepAndEachFannedOutLevel) {
  TransferInputs in;
  in.strategy = apsis::v1::STRATEGY_MINIMUM_PROPELLANT;
  in.max_transfer_time_s = 86400.0;
  const auto plan = make_plan_request(in, 1.0);
  EXPECT_EQ(plan.strategy(), apsis::v1::STRATEGY_MINIMUM_PROPELLANT);
  EXPECT_EQ(plan.max_transfer_time_s(), 86400.0);
  const auto sweep = make_sweep_request(in, {1.0, 0.1});
  EXPECT_EQ(sweep.strategy(), apsis::v1::STRATEGY_MINIMUM_PROPELLANT);
  EXPECT_EQ(sweep.max_transfer_time_s(), 86400.0);
  const auto level = plan_request_for_level(sweep, 0.1);
  EXPECT_EQ(level.strategy(), apsis::v1::STRATEGY_MINIMUM_PROPELLANT);
  EXPECT_EQ(level.max_transfer_time_s(), 86400.0);
  EXPECT_EQ(make_plan_request({}, 1.0).strategy(), apsis::v1::STRATEGY_UNSPECIFIED);
}

TEST(RequestTest, TradeRequestHasTheOrbitsLevelAndLimits) {
  TransferInputs in;
  in.target_radius_km = 26560.0;
  in.specific_impulse_s = 3000.0;
  const auto request = make_trade_request(in, 0.5, {1e5, 2e5});
  EXPECT_EQ(request.thrust_to_mass_n_per_kg(), 0.5);
  EXPECT_EQ(request.target_orbit().radius_km(), 26560.0);
  EXPECT_EQ(request.specific_impulse_s(), 3000.0);
  ASSERT_EQ(request.max_transfer_time_s_size(), 2);
  EXPECT_EQ(request.max_transfer_time_s(1), 2e5);
  EXPECT_EQ(make_trade_request({}, 1.0, {}).max_transfer_time_s_size(), 0);
}

}  // namespace
}  // namespace apsis::client
