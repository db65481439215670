// Time per plan for each strategy at 1e5, 10, 1, 0.1, 0.01, 1e-3, 1e-4 and 1e-5 N/kg (the
// paper's orbits), on one core, with the plan's Δv and transfer time as counters (README, "Which
// strategy"). At 1e-4 N/kg the paper's strategy and minimum propellant fly every one of
// ~13,000 revolutions; minimum time is the averaged model, and at 1e-5 N/kg every strategy.
// BM_PapersStrategyAveraged: the paper's strategy averaged at 1e-3 and 1e-4 N/kg, against its
// osculating flights in BM_Plan. BM_ShadowAndJ2: each strategy at 1e-4 N/kg with the shadow and
// J2 (issue 9's goal: under 100 ms on one core).
// Goals (issue 8): minimum time under 50 ms, minimum propellant under 1 s at every level.
// BM_MinimumPropellantGrid: minimum propellant with no time limit at 30 levels from 100 down to
// 0.025 N/kg, the range of its apsidal burns (README, "Which strategy"), with the gap to the
// impulsive optimum as a counter.
// Run: build/bench/apsis_strategy_bench
#include <benchmark/benchmark.h>

#include <iterator>
#include <string>

#include "apsis/constants.hpp"
#include "apsis/transfer.hpp"

namespace {

constexpr double kLevelsNPerKg[] = {1e5, 10.0, 1.0, 0.1, 0.01, 1e-3, 1e-4, 1e-5};
constexpr apsis::Strategy kStrategies[] = {apsis::Strategy::kSpencerCulp,
                                           apsis::Strategy::kMinimumTime,
                                           apsis::Strategy::kMinimumPropellant};

// What each iteration plans: the same request (an averaged minimum-time solve then starts from
// the last one's unknowns, the planner's cache of recent solves of the same start), or one
// whose epoch is a microsecond later than the last's, which the cache does not know (a cold
// solve; the Sun moves by 1e-11 rad).
enum class Repeat { kSameRequest, kColdStart };
constexpr double kEpochNudgeDays = 1e-6 / 86400.0;

// Plans `request` once per iteration; the last plan's Δv, transfer time and gap to the impulsive
// optimum as counters. A strategy that does not apply at a level (minimum time at impulsive
// thrust) says so as the benchmark's error.
void plan_each_iteration(benchmark::State& state, apsis::TransferRequest request,
                         Repeat repeat = Repeat::kSameRequest) {
  state.SetLabel(std::string(apsis::to_string(request.strategy)) +
                 " T/m0=" + std::to_string(request.thrust_to_mass_n_per_kg) + " N/kg" +
                 (repeat == Repeat::kColdStart ? ", cold" : ""));
  double delta_v_mps = 0.0;
  double transfer_time_h = 0.0;
  double gap_percent = 0.0;
  // Past every epoch an earlier run of this process may have planned.
  static double nudges = 0.0;
  const double epoch_days = request.epoch_days_since_j2000_tt.value_or(0.0);
  for (auto _ : state) {
    if (repeat == Repeat::kColdStart) {
      nudges += 1.0;
      request.epoch_days_since_j2000_tt = epoch_days + nudges * kEpochNudgeDays;
    }
    auto plan = apsis::plan_transfer(request);
    if (!plan) {
      state.SkipWithError(plan.error().message.c_str());
      break;
    }
    delta_v_mps = plan->effective_delta_v.total_mps;
    transfer_time_h = plan->transfer_time_s / 3600.0;
    gap_percent = plan->bounds ? plan->bounds->gap_to_impulsive_optimum_percent : 0.0;
    benchmark::DoNotOptimize(plan);
  }
  state.counters["delta_v_mps"] = delta_v_mps;
  state.counters["transfer_time_h"] = transfer_time_h;
  state.counters["gap_percent"] = gap_percent;
}

void BM_Plan(benchmark::State& state) {
  apsis::TransferRequest request;
  request.strategy = kStrategies[state.range(0)];
  request.thrust_to_mass_n_per_kg = kLevelsNPerKg[state.range(1)];
  plan_each_iteration(state, request);
}
BENCHMARK(BM_Plan)
    ->ArgsProduct({{0, 1, 2}, {0, 1, 2, 3, 4, 5, 6, 7}})
    ->ArgNames({"strategy", "level"})
    ->Unit(benchmark::kMillisecond);

void BM_PapersStrategyAveraged(benchmark::State& state) {
  apsis::TransferRequest request;
  request.thrust_to_mass_n_per_kg = kLevelsNPerKg[state.range(0)];
  request.fidelity = apsis::Fidelity::kAveraged;
  plan_each_iteration(state, request);
}
BENCHMARK(BM_PapersStrategyAveraged)->Arg(5)->Arg(6)->ArgName("level")->Unit(benchmark::kMillisecond);

// Issue 9's cases per strategy, with the Earth's shadow from 2017-06-08 and J2: LEO 7000 km at
// 28.5° to GEO at 1e-4 N/kg (start 0), and the Ariane GTO, 250 × 35786 km altitude at 6°,
// argument of perigee 180°, at 1.5e-4 N/kg (start 1). The paper's strategy averaged (from LEO
// only: it starts from a circle), minimum time, and minimum propellant as the averaged spiral.
// Cold solves (Repeat::kColdStart): a new transfer's cost, not a repeated plan's.
void BM_ShadowAndJ2(benchmark::State& state) {
  apsis::TransferRequest request;
  request.strategy = kStrategies[state.range(0)];
  request.thrust_to_mass_n_per_kg = 1e-4;
  if (state.range(1) == 1) {
    constexpr double kRe = apsis::kEarthEquatorialRadiusKm;
    request.initial_elliptical_orbit =
        apsis::EllipticalStartOrbit{kRe + 250.0, kRe + 35786.0, 6.0, 0.0, 180.0, 0.0};
    request.target_orbit = {42164.0, 0.0};
    request.thrust_to_mass_n_per_kg = 1.5e-4;
  }
  request.earth_shadow = true;
  request.j2 = true;
  request.epoch_days_since_j2000_tt = 6368.5;
  plan_each_iteration(state, request, Repeat::kColdStart);
}
BENCHMARK(BM_ShadowAndJ2)
    ->ArgsProduct({{0, 1, 2}, {0, 1}})
    ->ArgNames({"strategy", "start"})
    ->Unit(benchmark::kMillisecond);

constexpr double kGridLevelsNPerKg[] = {100.0, 30.0, 10.0, 7.0,  5.0,  4.0,  3.0,  2.5,  2.0,
                                        1.5,   1.2,  1.0,  0.7,  0.5,  0.4,  0.3,  0.25, 0.2,
                                        0.15,  0.12, 0.1,  0.08, 0.07, 0.06, 0.05, 0.045,
                                        0.04,  0.035, 0.03, 0.025};

void BM_MinimumPropellantGrid(benchmark::State& state) {
  apsis::TransferRequest request;
  request.strategy = apsis::Strategy::kMinimumPropellant;
  request.thrust_to_mass_n_per_kg = kGridLevelsNPerKg[state.range(0)];
  plan_each_iteration(state, request);
}
BENCHMARK(BM_MinimumPropellantGrid)
    ->DenseRange(0, std::size(kGridLevelsNPerKg) - 1)
    ->ArgName("level")
    ->Unit(benchmark::kMillisecond);

}  // namespace
