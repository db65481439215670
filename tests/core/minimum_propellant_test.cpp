// STRATEGY_MINIMUM_PROPELLANT (core/src/minimum_propellant.cpp) through plan_transfer: against
// the impulsive optimum with no time limit, against the paper's strategy with the paper's own
// transfer time as the limit at every Table 1 level, for the paper's orbits and two others,
// and a time limit below the minimum.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <initializer_list>
#include <string>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/transfer.hpp"

namespace apsis {
namespace {

constexpr double kPaperLevelsNPerKg[] = {1e5, 1e4, 1e3, 100.0, 10.0, 1.0, 0.1, 0.01};

struct Timed {
  Expected<TransferPlan> plan;
  double cpu_s;
};

Timed plan_timed(const TransferRequest& request) {
  const std::clock_t c0 = std::clock();
  auto plan = plan_transfer(request);
  return {std::move(plan), static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC};
}

TransferRequest request_for(const CircularOrbit& from, const CircularOrbit& to, double t_over_m,
                            Strategy strategy) {
  TransferRequest request;
  request.initial_orbit = from;
  request.target_orbit = to;
  request.thrust_to_mass_n_per_kg = t_over_m;
  request.strategy = strategy;
  return request;
}

const CircularOrbit kPaperFrom{7000.0, 28.5};
const CircularOrbit kPaperTo{42241.0, 0.0};

// With no time limit the strategy may spread its burns over many apsis passes; the issue's
// targets: within 0.5 % of the impulsive optimum at T/m0 ≥ 10 N/kg, at most 4300 m/s at 1 N/kg.
constexpr double kImpulsiveGapLimit = 0.005;
constexpr double kOneNewtonPerKgLimitMps = 4300.0;

// With no time limit, the paper's orbits at each level: at most `gap` over the impulsive optimum,
// and no lower than it less what the eccentricity tolerance leaves undone (a lower bound at any
// thrust level: stopping at e instead of 0 saves at most e·V_target/2 at the last burn).
void expect_within_gap_of_the_impulsive_optimum(std::initializer_list<double> levels,
                                                double gap) {
  const double optimum = impulsive_optimum(kPaperFrom, kPaperTo).delta_v_mps;
  const double v2 = 1000.0 * std::sqrt(kMuEarthKm3PerS2 / kPaperTo.radius_km);
  for (double level : levels) {
    const Timed t = plan_timed(request_for(kPaperFrom, kPaperTo, level,
                                           Strategy::kMinimumPropellant));
    ASSERT_TRUE(t.plan.ok()) << level << ": " << t.plan.error().message;
    const double dv = t.plan->effective_delta_v.total_mps;
    std::printf("no limit, %g N/kg: %.1f m/s (impulsive optimum %.1f, gap %.3f %%), %.1f h, "
                "%zu arcs, cpu %.3f s\n",
                level, dv, optimum, t.plan->bounds->gap_to_impulsive_optimum_percent,
                t.plan->transfer_time_s / 3600.0, t.plan->arcs.size(), t.cpu_s);
    EXPECT_LE(dv, optimum * (1.0 + gap)) << level;
    EXPECT_GE(dv, optimum - 0.5 * kPaperFinalEccentricity * v2) << level;
  }
}

TEST(MinimumPropellant, NoTimeLimitHighThrustIsWithinHalfAPercentOfTheImpulsiveOptimum) {
  expect_within_gap_of_the_impulsive_optimum({1e5, 10.0}, kImpulsiveGapLimit);
}

TEST(MinimumPropellant, NoTimeLimitAtOneNewtonPerKgCostsAtMost4300) {
  const Timed t = plan_timed(request_for(kPaperFrom, kPaperTo, 1.0, Strategy::kMinimumPropellant));
  ASSERT_TRUE(t.plan.ok()) << t.plan.error().message;
  std::printf("no limit, 1 N/kg: %.1f m/s, %.0f s, %zu arcs, cpu %.3f s\n",
              t.plan->effective_delta_v.total_mps, t.plan->transfer_time_s, t.plan->arcs.size(),
              t.cpu_s);
  EXPECT_LE(t.plan->effective_delta_v.total_mps, kOneNewtonPerKgLimitMps);
}

// Below 1 N/kg with no time limit, the apsidal family's perigee passes (the first burn spread
// over tens of perigee windows, the apogee burns over several passes). The issue sets no figure
// here; the upper bound is the worst measured on the paper's orbits from 1 to 0.045 N/kg, 4.8 %
// over the impulsive optimum at 0.045 (finite arcs of tens of degrees, and the trim after the
// apogee burns; 6.5 % at 0.025 N/kg, the family's lowest level),
// a guard against losing the family: without it the plan is the paper's schedule at 0.1 N/kg
// (5956.5 m/s, 45 % over) and the minimum-time spiral at 0.05 (5665.1, 37 % over).
constexpr double kPerigeePassesGapLimit = 0.05;

TEST(MinimumPropellant, NoTimeLimitBelowOneNewtonPerKgIsWithinFivePercentOfTheImpulsiveOptimum) {
  expect_within_gap_of_the_impulsive_optimum({0.5, 0.1, 0.05}, kPerigeePassesGapLimit);
}

// Under a time limit between the paper's time (36.2 h at 0.1 N/kg) and the plan without a
// limit (6.27 days), the apsidal family's perigee passes as the limit allows: measured 4379.4
// m/s in 73.8 h within 280,000 s (77.8 h) and 4389.5 in 74.0 h within 320,000 s, 6.3 % and
// 6.5 % over the impulsive optimum (2.9 % without a limit); without the starts aimed at the
// limit (kTimedStartFractions) both were the paper's schedule, 5956.5 m/s, 44.5 % over. The
// bound is a guard against losing the family under a limit, as kPerigeePassesGapLimit without.
constexpr double kTimeLimitedPerigeePassesGapLimit = 0.07;

TEST(MinimumPropellant, UnderATimeLimitOfDaysAtATenthOfANewtonPerKgThePerigeePassesFitTheLimit) {
  const double optimum = impulsive_optimum(kPaperFrom, kPaperTo).delta_v_mps;
  for (const double limit_s : {280000.0, 320000.0}) {
    TransferRequest request = request_for(kPaperFrom, kPaperTo, 0.1, Strategy::kMinimumPropellant);
    request.max_transfer_time_s = limit_s;
    const Timed t = plan_timed(request);
    ASSERT_TRUE(t.plan.ok()) << limit_s << ": " << t.plan.error().message;
    const double dv = t.plan->effective_delta_v.total_mps;
    std::printf("limit %.0f s, 0.1 N/kg: %.1f m/s in %.1f h, %zu arcs, cpu %.3f s\n", limit_s, dv,
                t.plan->transfer_time_s / 3600.0, t.plan->arcs.size(), t.cpu_s);
    EXPECT_LE(t.plan->transfer_time_s, limit_s);
    EXPECT_LE(dv, optimum * (1.0 + kTimeLimitedPerigeePassesGapLimit)) << limit_s;
  }
}

struct OrbitPair {
  const char* name;
  CircularOrbit from;
  CircularOrbit to;
};

class AgainstThePaper : public ::testing::TestWithParam<OrbitPair> {};

// At each Table 1 level, with the paper's own transfer time as the limit, never dearer than the
// paper's strategy.
TEST_P(AgainstThePaper, NeverDearerWithinThePapersTransferTime) {
  const OrbitPair& pair = GetParam();
  const double optimum = impulsive_optimum(pair.from, pair.to).delta_v_mps;
  for (double level : kPaperLevelsNPerKg) {
    const Timed paper = plan_timed(request_for(pair.from, pair.to, level, Strategy::kSpencerCulp));
    ASSERT_TRUE(paper.plan.ok()) << level << ": " << paper.plan.error().message;
    TransferRequest request = request_for(pair.from, pair.to, level, Strategy::kMinimumPropellant);
    request.max_transfer_time_s = paper.plan->transfer_time_s;
    const Timed ours = plan_timed(request);
    ASSERT_TRUE(ours.plan.ok()) << level << ": " << ours.plan.error().message;
    const double dv = ours.plan->effective_delta_v.total_mps;
    const double dv_paper = paper.plan->effective_delta_v.total_mps;
    std::printf("%s %g N/kg: min-prop %.1f m/s in %.0f s (%zu arcs, cpu %.3f s); paper %.1f m/s "
                "in %.0f s; impulsive %.1f\n",
                pair.name, level, dv, ours.plan->transfer_time_s, ours.plan->arcs.size(),
                ours.cpu_s, dv_paper, paper.plan->transfer_time_s, optimum);
    EXPECT_LE(dv, dv_paper) << level;
    EXPECT_LE(ours.plan->transfer_time_s, paper.plan->transfer_time_s) << level;
    EXPECT_EQ(ours.plan->strategy, Strategy::kMinimumPropellant);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Orbits, AgainstThePaper,
    ::testing::Values(OrbitPair{"paper", kPaperFrom, kPaperTo},
                      OrbitPair{"large_plane_change", {7000.0, 50.0}, {42241.0, 0.0}},
                      OrbitPair{"coplanar_polar", {7178.0, 98.0}, {20000.0, 98.0}}),
    [](const ::testing::TestParamInfo<OrbitPair>& p) { return p.param.name; });

// Coplanar polar 7178 km → 20000 km at 10 N/kg, no time limit, against Hohmann. Two effects
// separate the plan from Hohmann's 2808 m/s: (1) it stops at e = e_tol with the apogee on the
// target radius (as the paper does), which saves the last e_tol·V2/2 of the circularization,
// 22.3 m/s; (2) a finite burn over an arc of half-width θ about its apsis loses about θ²/6 of
// its Δv (thrust off the flight direction at the arc's ends does no work on the apsis), with
// θ = π·τ/P for a burn of duration τ = Δv/(T/m0) on an orbit of period P: 1.6e-3 of the
// perigee burn and 3e-5 of the apogee burn at 10 N/kg — the plan may do better by splitting
// burns over passes, never worse.
TEST(MinimumPropellant, CoplanarPolarAgainstHohmannWithTheFiniteBurnLoss) {
  const CircularOrbit from{7178.0, 98.0};
  const CircularOrbit to{20000.0, 98.0};
  const double level = 10.0;
  const Timed t = plan_timed(request_for(from, to, level, Strategy::kMinimumPropellant));
  ASSERT_TRUE(t.plan.ok()) << t.plan.error().message;
  const PhaseDeltaV hohmann = impulsive_reference(from, to);
  const double v2 = 1000.0 * std::sqrt(kMuEarthKm3PerS2 / to.radius_km);
  const double eccentricity_saving = 0.5 * kPaperFinalEccentricity * v2;
  auto loss = [&](double dv_mps, double radius_km) {
    const double period = 2.0 * kPi * std::sqrt(std::pow(radius_km, 3) / kMuEarthKm3PerS2);
    const double theta = kPi * (dv_mps / level) / period;
    return dv_mps * theta * theta / 6.0;
  };
  const double finite_loss = loss(hohmann.first_burn_mps, from.radius_km) +
                             loss(hohmann.recircularization_mps, to.radius_km);
  const double dv = t.plan->effective_delta_v.total_mps;
  std::printf("coplanar polar, 10 N/kg, no limit: %.1f m/s; Hohmann %.1f, less e saving %.1f, plus "
              "finite-burn loss bound %.1f; cpu %.3f s\n",
              dv, hohmann.total_mps, eccentricity_saving, finite_loss, t.cpu_s);
  // 0.5 m/s: the saving is first order in e; its second-order term (e²·V2/8) is 0.06 m/s.
  constexpr double kSecondOrderMps = 0.5;
  EXPECT_GE(dv, hohmann.total_mps - eccentricity_saving - kSecondOrderMps);
  EXPECT_LE(dv, hohmann.total_mps - eccentricity_saving + finite_loss + kSecondOrderMps);
}

TEST(MinimumPropellant, TimeLimitBelowTheMinimumIsInfeasibleNamingTheField) {
  TransferRequest request = request_for(kPaperFrom, kPaperTo, 1.0, Strategy::kMinimumPropellant);
  request.max_transfer_time_s = 1000.0;
  const auto plan = plan_transfer(request);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kInfeasible);
  ASSERT_EQ(plan.error().violations.size(), 1u);
  EXPECT_EQ(plan.error().violations[0].field, "max_transfer_time_s");
  // The message gives the shortest transfer found, so the caller knows what limit would do.
  EXPECT_NE(plan.error().message.find("shortest transfer this strategy found"), std::string::npos);
  std::printf("%s\n", plan.error().message.c_str());
}

// Found by tests/fuzz/plan_request_fuzzer.cpp (UBSan: NaN converted to int in the phase engine):
// a limit of 5.8e-298 s overflowed COBYLA's time constraint to inf, its next trial point was
// NaN and the engine integrated a NaN state. Now: INFEASIBLE, like any limit below the shortest
// transfer, and no flight integrates on outside the elliptic domain.
TEST(MinimumPropellant, ATinyTimeLimitIsInfeasibleNotANaNFlight) {
  TransferRequest request =
      request_for(kPaperFrom, kPaperTo, 1.0188140869140625, Strategy::kMinimumPropellant);
  request.max_transfer_time_s = 5.7939848974267455e-298;
  const auto plan = plan_transfer(request);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.error().code, ErrorCode::kInfeasible) << plan.error().message;
}

}  // namespace
}  // namespace apsis
