// Time per plan at each of the paper's eight levels, and the whole eight-level sweep, on one
// core. Run: build/bench/apsis_planner_bench
#include <benchmark/benchmark.h>

#include "apsis/transfer.hpp"

namespace {

constexpr double kPaperLevels[] = {1e5, 1e4, 1e3, 100, 10, 1, 0.1, 0.01};

void BM_PlanAtLevel(benchmark::State& state) {
  apsis::TransferRequest request;
  request.thrust_to_mass_n_per_kg = kPaperLevels[state.range(0)];
  int arcs = 0;
  for (auto _ : state) {
    auto plan = apsis::plan_transfer(request);
    if (!plan) state.SkipWithError(plan.error().message.c_str());
    arcs = static_cast<int>(plan->arcs.size());
    benchmark::DoNotOptimize(plan);
  }
  state.SetLabel("T/m0=" + std::to_string(request.thrust_to_mass_n_per_kg) + " N/kg");
  state.counters["arcs"] = arcs;
}
BENCHMARK(BM_PlanAtLevel)->DenseRange(0, 7)->Unit(benchmark::kMillisecond);

void BM_PaperSweep(benchmark::State& state) {
  for (auto _ : state) {
    for (double level : kPaperLevels) {
      apsis::TransferRequest request;
      request.thrust_to_mass_n_per_kg = level;
      auto plan = apsis::plan_transfer(request);
      benchmark::DoNotOptimize(plan);
    }
  }
}
BENCHMARK(BM_PaperSweep)->Unit(benchmark::kMillisecond);

void BM_PlanWithHistory(benchmark::State& state) {
  apsis::TransferRequest request;
  request.thrust_to_mass_n_per_kg = 0.1;
  request.history_step_s = 60.0;
  std::size_t samples = 0;
  for (auto _ : state) {
    auto plan = apsis::plan_transfer(request);
    samples = plan->history.size();
    benchmark::DoNotOptimize(plan);
  }
  state.counters["samples"] = static_cast<double>(samples);
}
BENCHMARK(BM_PlanWithHistory)->Unit(benchmark::kMillisecond);

}  // namespace
