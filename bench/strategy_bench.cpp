// Time per plan for each strategy at 1e5, 10, 1, 0.1, 0.01, 1e-3 and 1e-4 N/kg (the paper's
// orbits), on one core, with the plan's Δv and transfer time as counters (README, "Which
// strategy"). At 1e-4 N/kg the paper's strategy and minimum propellant fly every one of
// ~13,000 revolutions; minimum time is the averaged model.
// Goals (issue 8): minimum time under 50 ms, minimum propellant under 1 s at every level.
// Run: build/bench/apsis_strategy_bench
#include <benchmark/benchmark.h>

#include <string>

#include "apsis/transfer.hpp"

namespace {

constexpr double kLevelsNPerKg[] = {1e5, 10.0, 1.0, 0.1, 0.01, 1e-3, 1e-4};
constexpr apsis::Strategy kStrategies[] = {apsis::Strategy::kSpencerCulp,
                                           apsis::Strategy::kMinimumTime,
                                           apsis::Strategy::kMinimumPropellant};

void BM_Plan(benchmark::State& state) {
  apsis::TransferRequest request;
  request.strategy = kStrategies[state.range(0)];
  request.thrust_to_mass_n_per_kg = kLevelsNPerKg[state.range(1)];
  state.SetLabel(std::string(apsis::to_string(request.strategy)) +
                 " T/m0=" + std::to_string(request.thrust_to_mass_n_per_kg) + " N/kg");
  double delta_v_mps = 0.0;
  double transfer_time_h = 0.0;
  for (auto _ : state) {
    auto plan = apsis::plan_transfer(request);
    if (!plan) {
      // Not every strategy applies at every level (minimum time at impulsive thrust): say so.
      state.SkipWithError(plan.error().message.c_str());
      break;
    }
    delta_v_mps = plan->effective_delta_v.total_mps;
    transfer_time_h = plan->transfer_time_s / 3600.0;
    benchmark::DoNotOptimize(plan);
  }
  state.counters["delta_v_mps"] = delta_v_mps;
  state.counters["transfer_time_h"] = transfer_time_h;
}
BENCHMARK(BM_Plan)
    ->ArgsProduct({{0, 1, 2}, {0, 1, 2, 3, 4, 5, 6}})
    ->ArgNames({"strategy", "level"})
    ->Unit(benchmark::kMillisecond);

}  // namespace
