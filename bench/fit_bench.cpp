// Fit time per phase at the paper's coefficient counts on a realistic history (the planner's
// 1 and 0.1 N/kg transfers sampled every second), and the time of a Fourier-driven replay.

#include <benchmark/benchmark.h>

#include <map>
#include <stdexcept>

#include "apsis/guidance.hpp"

namespace {

struct Case {
  apsis::TransferRequest request;
  apsis::TransferPlan plan;
};

const Case& planned(double thrust_to_mass_n_per_kg) {
  static std::map<double, Case> cache;
  auto it = cache.find(thrust_to_mass_n_per_kg);
  if (it == cache.end()) {
    apsis::TransferRequest request;
    request.thrust_to_mass_n_per_kg = thrust_to_mass_n_per_kg;
    request.history_step_s = 1.0;
    auto plan = apsis::plan_transfer(request);
    if (!plan) throw std::runtime_error(plan.error().message);
    it = cache.emplace(thrust_to_mass_n_per_kg, Case{request, *std::move(plan)}).first;
  }
  return it->second;
}

// range(0): T/m0 in mN/kg; range(1): 0 first burn, 1 plane change, 2 recircularization.
void BM_FitPhaseAtPaperCount(benchmark::State& state) {
  const Case& c = planned(static_cast<double>(state.range(0)) / 1000.0);
  const apsis::TransferFitOptions paper = apsis::paper_fit_options();
  apsis::TransferFitOptions options;
  options.clamp_coefficients_to_samples = true;  // short recircularization arcs at 0.1 N/kg
  const auto kind = state.range(1) == 0   ? apsis::ArcKind::kRaiseApogee
                    : state.range(1) == 1 ? apsis::ArcKind::kPlaneChange
                                          : apsis::ArcKind::kRecircularize;
  if (state.range(1) == 0) options.first_burn = paper.first_burn;
  if (state.range(1) == 1) options.plane_change = paper.plane_change;
  if (state.range(1) == 2) options.recircularization = paper.recircularization;
  int arcs = 0;
  for (const auto& arc : c.plan.arcs) arcs += arc.kind == kind ? 1 : 0;
  for (auto _ : state) {
    auto fits = apsis::fit_transfer(c.plan, options);
    if (!fits) {
      state.SkipWithError(fits.error().message.c_str());
      break;
    }
    benchmark::DoNotOptimize(fits->data());
  }
  state.counters["arcs"] = arcs;
  state.counters["samples"] = static_cast<double>(c.plan.history.size());
}
BENCHMARK(BM_FitPhaseAtPaperCount)
    ->ArgsProduct({{1000, 100}, {0, 1, 2}})
    ->ArgNames({"mN_per_kg", "phase"})
    ->Unit(benchmark::kMillisecond);

void BM_ReplayAtPaperCounts(benchmark::State& state) {
  const Case& c = planned(static_cast<double>(state.range(0)) / 1000.0);
  apsis::ReplayOptions options;
  options.fits.clamp_coefficients_to_samples = true;
  if (state.range(1) == 0) options.fits = {};  // planned angles only: the integration alone
  for (auto _ : state) {
    auto replay = apsis::replay_transfer(c.request, c.plan, options);
    if (!replay) {
      state.SkipWithError(replay.error().message.c_str());
      break;
    }
    state.counters["steps"] = replay->steps;
    benchmark::DoNotOptimize(replay->final_eccentricity_error);
  }
}
BENCHMARK(BM_ReplayAtPaperCounts)
    ->ArgsProduct({{1000, 100}, {0, 1}})
    ->ArgNames({"mN_per_kg", "fourier"})
    ->Unit(benchmark::kMillisecond);

}  // namespace
