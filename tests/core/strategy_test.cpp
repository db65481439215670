// The strategy interface and what every strategy's plan must satisfy: the registry, the driver's
// checks (target orbit, time limit), the coplanar defect of issue 8, and every plan flown again
// from its own steering history in Cartesian coordinates.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <string>
#include <utility>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/strategy.hpp"
#include "apsis/transfer.hpp"
#include "history_replay.hpp"

namespace apsis {
namespace {

constexpr double kPaperLevelsNPerKg[] = {1e5, 1e4, 1e3, 100.0, 10.0, 1.0, 0.1, 0.01};

TEST(Strategies, EveryStrategyHasOneRowWithAUniqueName) {
  std::set<std::string> names;
  for (Strategy s : {Strategy::kSpencerCulp, Strategy::kMinimumTime, Strategy::kMinimumPropellant}) {
    int rows = 0;
    for (const StrategyDefinition& d : strategies()) rows += d.id == s ? 1 : 0;
    EXPECT_EQ(rows, 1) << to_string(s);
    names.insert(to_string(s));
  }
  EXPECT_EQ(names.size(), strategies().size());
  EXPECT_EQ(std::string(to_string(Strategy::kSpencerCulp)), "spencer-culp");
}

TEST(Strategies, UnknownStrategyIsInvalidArgumentNamingTheField) {
  TransferRequest request;
  request.strategy = static_cast<Strategy>(42);
  const auto plan = plan_transfer(request);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kInvalidArgument);
  ASSERT_EQ(plan.error().violations.size(), 1u);
  EXPECT_EQ(plan.error().violations[0].field, "strategy");
}

TEST(Strategies, NonPositiveOrNonFiniteTimeLimitIsInvalidArgument) {
  for (double limit : {0.0, -1.0, std::nan(""), HUGE_VAL}) {
    TransferRequest request;
    request.max_transfer_time_s = limit;
    const auto plan = plan_transfer(request);
    ASSERT_FALSE(plan.ok()) << limit;
    EXPECT_EQ(plan.error().code, ErrorCode::kInvalidArgument) << limit;
    ASSERT_FALSE(plan.error().violations.empty());
    EXPECT_EQ(plan.error().violations[0].field, "max_transfer_time_s");
  }
}

TEST(Strategies, APlanLongerThanTheTimeLimitIsInfeasibleNamingTheLimit) {
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = 1.0;
  const auto free_plan = plan_transfer(request);
  ASSERT_TRUE(free_plan.ok()) << free_plan.error().message;
  request.max_transfer_time_s = 0.5 * free_plan->transfer_time_s;
  const auto limited = plan_transfer(request);
  ASSERT_FALSE(limited.ok());
  EXPECT_EQ(limited.error().code, ErrorCode::kInfeasible);
  ASSERT_EQ(limited.error().violations.size(), 1u);
  EXPECT_EQ(limited.error().violations[0].field, "max_transfer_time_s");
  request.max_transfer_time_s = 1.01 * free_plan->transfer_time_s;
  EXPECT_TRUE(plan_transfer(request).ok());
}

// Issue 8's defect: with Δi = 0 recircularization started at the end of the first burn, near
// perigee, and cost 5-13 times too much. Removing the plane change can only make a transfer
// cheaper; 1 m/s covers the 0.001° plane change's own cost (about V·Δi ≈ 0.05 m/s at GEO) and
// the integration noise.
TEST(Strategies, CoplanarTransferCostsNoMoreThanOneWithATinyPlaneChange) {
  constexpr double kTinyPlaneChangeDeg = 1e-3;
  constexpr double kAllowanceMps = 1.0;
  for (double level : kPaperLevelsNPerKg) {
    TransferRequest coplanar;
    coplanar.thrust_to_mass_n_per_kg = level;
    coplanar.target_orbit.inclination_deg = coplanar.initial_orbit.inclination_deg;
    TransferRequest tiny = coplanar;
    tiny.target_orbit.inclination_deg -= kTinyPlaneChangeDeg;
    const auto a = plan_transfer(coplanar);
    const auto b = plan_transfer(tiny);
    ASSERT_TRUE(a.ok()) << level << ": " << a.error().message;
    ASSERT_TRUE(b.ok()) << level << ": " << b.error().message;
    EXPECT_LE(a->effective_delta_v.total_mps, b->effective_delta_v.total_mps + kAllowanceMps)
        << level << " N/kg";
    std::printf("T/m0 %-6g coplanar %.1f m/s, with %.3g deg %.1f m/s\n", level,
                a->effective_delta_v.total_mps, kTinyPlaneChangeDeg,
                b->effective_delta_v.total_mps);
  }
}

// Hohmann between 7178 km and 20000 km, both at 98°, against the paper's strategy at 10 N/kg.
// The plan stops recircularizing at e = 0.01 (about e·V₂/2 ≈ 22 m/s below Hohmann's second
// burn) and pays finite-burn losses: the first burn lasts ~130 s of a 6050 s orbit, so the
// thrust direction turns by Δθ ≈ 8° and the loss is of order Δθ²/24 of the burn, well under
// 1 %. So the plan lies within [Hohmann − e·V₂, Hohmann + 1 %].
TEST(Strategies, PolarCoplanarCostsHohmannWithinItsFiniteBurnLoss) {
  TransferRequest request;
  request.initial_orbit = {7178.0, 98.0};
  request.target_orbit = {20000.0, 98.0};
  request.thrust_to_mass_n_per_kg = 10.0;
  const auto plan = plan_transfer(request);
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  const double r1 = request.initial_orbit.radius_km;
  const double r2 = request.target_orbit.radius_km;
  const double at = 0.5 * (r1 + r2);
  const double v1 = std::sqrt(kMuEarthKm3PerS2 / r1);
  const double v2 = std::sqrt(kMuEarthKm3PerS2 / r2);
  const double hohmann_mps = 1000.0 * ((std::sqrt(kMuEarthKm3PerS2 * (2 / r1 - 1 / at)) - v1) +
                                       (v2 - std::sqrt(kMuEarthKm3PerS2 * (2 / r2 - 1 / at))));
  const double dv = plan->effective_delta_v.total_mps;
  std::printf("polar coplanar: plan %.1f m/s, Hohmann %.1f m/s\n", dv, hohmann_mps);
  EXPECT_GT(dv, hohmann_mps - request.final_eccentricity_tolerance * 1000.0 * v2);
  EXPECT_LT(dv, 1.01 * hohmann_mps);
}

// The oracle itself, on the paper's strategy (whose laws cartesian_crosscheck_test also flies
// directly): a history every 5 s keeps the direction's interpolation error below
// (ωΔt)²/8 ≈ 4e-6 rad in LEO, far below what moves the final orbit by 0.01° or 0.05 % in a.
TEST(Strategies, ThePapersPlanFlownFromItsHistoryReachesItsFinalOrbit) {
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = 1.0;
  request.history_step_s = 5.0;
  const auto plan = plan_transfer(request);
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  const testing::CartesianReplay replay = testing::fly_history_cartesian(request, *plan);
  const OrbitSummary flown = summarize(replay.final_elements);
  EXPECT_LT(std::abs(flown.inclination_deg - plan->final_orbit.inclination_deg), 0.01);
  EXPECT_LT(std::abs(flown.semi_major_axis_km / plan->final_orbit.semi_major_axis_km - 1.0), 5e-4);
  std::printf("replay: Δi %.2e deg, Δa %.3f km\n",
              flown.inclination_deg - plan->final_orbit.inclination_deg,
              flown.semi_major_axis_km - plan->final_orbit.semi_major_axis_km);
}

// Issue 8: every optimized plan flown again from its own history in Cartesian coordinates reaches
// its final orbit within 0.01° and 0.05 % in a. Minimum propellant at 10 N/kg (no time limit:
// 4-minute burns, history every 0.5 s) and at 1 N/kg within the paper's transfer time (history
// every 1 s); minimum time has its own in minimum_time_test.cpp.
TEST(Strategies, MinimumPropellantPlansFlownFromTheirHistoriesReachTheirFinalOrbits) {
  struct Case {
    double level;
    double step_s;
    bool within_papers_time;
  };
  for (const Case c : {Case{10.0, 0.5, false}, Case{1.0, 1.0, true}, Case{0.1, 10.0, false}}) {
    TransferRequest request;
    request.thrust_to_mass_n_per_kg = c.level;
    if (c.within_papers_time) {
      const auto paper = plan_transfer(request);
      ASSERT_TRUE(paper.ok()) << paper.error().message;
      request.max_transfer_time_s = paper->transfer_time_s;
    }
    request.strategy = Strategy::kMinimumPropellant;
    request.history_step_s = c.step_s;
    const auto plan = plan_transfer(request);
    ASSERT_TRUE(plan.ok()) << c.level << ": " << plan.error().message;
    const testing::CartesianReplay replay = testing::fly_history_cartesian(request, *plan);
    const OrbitSummary flown = summarize(replay.final_elements);
    std::printf("minimum propellant %g N/kg: %.1f m/s; replay Δi %.2e deg, Δa %.3f km\n", c.level,
                plan->effective_delta_v.total_mps,
                flown.inclination_deg - plan->final_orbit.inclination_deg,
                flown.semi_major_axis_km - plan->final_orbit.semi_major_axis_km);
    EXPECT_LT(std::abs(flown.inclination_deg - plan->final_orbit.inclination_deg), 0.01) << c.level;
    EXPECT_LT(std::abs(flown.semi_major_axis_km / plan->final_orbit.semi_major_axis_km - 1.0),
              5e-4)
        << c.level;
  }
}


// Issue 9: the paper's strategy and minimum propellant below 1e-3 N/kg, down to
// kMinPaperThrustToMassNPerKg, flown osculating (plan_transfer checks the orbit reached). As the
// thrust falls the paper's strategy tends to its many-revolution limit: its Δv rises (longer
// burns away from the apsides) by less at each step down. Measured: 6206.3, 6228.4, 6233.8 m/s
// at 1e-3, 2e-4, 1e-4 N/kg; the planner's work 13,309 revolutions at 1e-4. Minimum propellant
// there is the many-revolution spiral, cheaper than the paper's strategy.
TEST(Strategies, ThePaperStrategyFliesDownTo1e4NPerKg) {
  double previous_dv = 0.0;
  double previous_rise = std::numeric_limits<double>::infinity();
  for (const double level : {1e-3, 2e-4, 1e-4}) {
    TransferRequest r;
    r.thrust_to_mass_n_per_kg = level;
    auto plan = plan_transfer(r);
    ASSERT_TRUE(plan.ok()) << level << ": " << plan.error().message;
    const double dv = plan->effective_delta_v.total_mps;
    std::printf("%g N/kg: %.1f m/s, %.1f d, %.0f revolutions\n", level, dv, plan->transfer_time_s / 86400.0,
                plan->work.revolutions);
    if (previous_dv > 0.0) {
      EXPECT_GT(dv, previous_dv);
      EXPECT_LT(dv - previous_dv, previous_rise);
      previous_rise = dv - previous_dv;
    }
    if (level == 1e-4) {
      TransferRequest m = r;
      m.strategy = Strategy::kMinimumPropellant;
      auto cheapest = plan_transfer(m);
      ASSERT_TRUE(cheapest.ok()) << cheapest.error().message;
      // The many-revolution spiral (the averaged optimum, 5636.5 m/s), not the paper's schedule.
      std::printf("minimum propellant: %.1f m/s, %s\n", cheapest->effective_delta_v.total_mps,
                  to_string(cheapest->fidelity));
      EXPECT_LT(cheapest->effective_delta_v.total_mps, dv);
      EXPECT_EQ(cheapest->strategy, Strategy::kMinimumPropellant);
    }
    previous_dv = dv;
  }
}

// Issue 9: below kMinPaperThrustToMassNPerKg (down to 1e-5 N/kg), minimum propellant to an
// equatorial target is the averaged many-revolution spiral (the averaged optimum, whose Δv does
// not depend on the thrust level), no dearer and no slower than the paper's strategy there (its
// averaged phases); minimum propellant to an inclined target is refused naming the thrust (no
// averaged family there).
TEST(Strategies, MinimumPropellantBelow1e4NPerKgIsTheAveragedSpiral) {
  TransferRequest r;
  r.thrust_to_mass_n_per_kg = 1e-5;
  r.strategy = Strategy::kMinimumPropellant;
  const auto plan = plan_transfer(r);
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  EXPECT_EQ(plan->fidelity, Fidelity::kAveraged);
  EXPECT_EQ(plan->strategy, Strategy::kMinimumPropellant);
  const auto averaged = averaged_minimum_time(r.initial_orbit, r.target_orbit);
  ASSERT_TRUE(averaged.ok());
  std::printf("1e-5 N/kg minimum propellant: %.1f m/s over %.0f d (averaged optimum %.1f m/s)\n",
              plan->effective_delta_v.total_mps, plan->transfer_time_s / 86400.0, averaged->delta_v_mps);
  // The averaged solver's own shooting tolerance (1e-8 of V_T) and the Isp's mass loss leave
  // the optimum's Δv unchanged to well under 1 m/s.
  EXPECT_NEAR(plan->effective_delta_v.total_mps, averaged->delta_v_mps, 1.0);

  TransferRequest paper_request = r;
  paper_request.strategy = Strategy::kSpencerCulp;
  const auto paper = plan_transfer(paper_request);
  ASSERT_TRUE(paper.ok()) << paper.error().message;
  EXPECT_EQ(paper->fidelity, Fidelity::kAveraged);
  EXPECT_LE(plan->effective_delta_v.total_mps, paper->effective_delta_v.total_mps);
  EXPECT_LE(plan->transfer_time_s, paper->transfer_time_s);

  TransferRequest refused = r;
  refused.target_orbit.inclination_deg = 5.0;
  const auto error = plan_transfer(refused);
  ASSERT_FALSE(error.ok());
  EXPECT_EQ(error.error().code, ErrorCode::kInvalidArgument);
  ASSERT_FALSE(error.error().violations.empty());
  EXPECT_EQ(error.error().violations[0].field, "thrust_to_mass_n_per_kg") << error.error().message;
}

}  // namespace
}  // namespace apsis
