// Time per averaged indirect minimum-time solve (solve_averaged_minimum_time) on one core, with
// Δv, transfer time, averaged right-hand sides evaluated and trajectories flown as counters.
// Cases: LEO 7000 km / 28.5° → GEO at 1e-4 N/kg (two-body), GTO 250 × 35786 km / 6° → GEO at
// 1.5e-4 N/kg two-body, and with shadow (epoch 2017-06-08) and J2. Goal (issue 9): under 100 ms each.
// And a 64-level electric sweep through plan_transfer (BM_ElectricSweep64Levels). The other
// strategies at 1e-4 N/kg: strategy_bench. BM_OptimalAveragedRates: one averaged right-hand
// side (optimal_averaged_rates) of that GTO, lit and in an eclipse season: the cost per
// evaluation, which a solve's count of them (its Powell path) does not move.
// Run: build/bench/apsis_averaged_bench
#include <benchmark/benchmark.h>

#include <cmath>

#include "apsis/averaged_dynamics.hpp"
#include "apsis/averaged_minimum_time.hpp"
#include "apsis/constants.hpp"
#include "apsis/transfer.hpp"
#include "apsis/sun.hpp"

namespace {

struct Case {
  const char* label;
  apsis::EllipticalStartOrbit start;
  double thrust_to_mass_n_per_kg;
  bool shadow_and_j2;
};

constexpr double kRe = apsis::kEarthEquatorialRadiusKm;
const Case kCases[] = {
    {"LEO 7000 km 28.5 deg, 1e-4 N/kg", {7000.0, 7000.0, 28.5, 0.0, 0.0}, 1e-4, false},
    {"GTO 6 deg, 1.5e-4 N/kg", {kRe + 250.0, kRe + 35786.0, 6.0, 0.0, 180.0}, 1.5e-4, false},
    {"GTO 6 deg, 1.5e-4 N/kg, shadow + J2", {kRe + 250.0, kRe + 35786.0, 6.0, 0.0, 180.0}, 1.5e-4, true},
};

void BM_AveragedMinimumTime(benchmark::State& state) {
  const Case& c = kCases[state.range(0)];
  state.SetLabel(c.label);
  apsis::AveragedTransferOptions options;
  options.target_radius_km = 42164.0;
  options.thrust_to_mass_n_per_kg = c.thrust_to_mass_n_per_kg;
  options.earth_shadow = c.shadow_and_j2;
  options.j2 = c.shadow_and_j2;
  options.epoch_days_since_j2000_tt = apsis::days_since_j2000(2017, 6, 8, 0, 0, 0.0);
  double delta_v_mps = 0.0;
  double time_days = 0.0;
  double rhs = 0.0;
  double trajectories = 0.0;
  for (auto _ : state) {
    auto result = apsis::solve_averaged_minimum_time(c.start, options);
    if (!result) {
      state.SkipWithError(result.error().message.c_str());
      break;
    }
    delta_v_mps = result->delta_v_mps;
    time_days = result->time_s / 86400.0;
    rhs = static_cast<double>(result->rhs_evaluations);
    trajectories = result->trajectories;
    benchmark::DoNotOptimize(result);
  }
  state.counters["delta_v_mps"] = delta_v_mps;
  state.counters["transfer_time_d"] = time_days;
  state.counters["rhs_evaluations"] = rhs;
  state.counters["trajectories"] = trajectories;
}
BENCHMARK(BM_AveragedMinimumTime)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

// The GTO above (perigee 250 km, apogee 35,786 km altitude, 6°, ω = 180°, Ω = 0) under
// costates with in-plane and normal parts (raising a, turning the apse line, lowering i: every
// panel cut of the quadrature is used), two-body (range 0) or with shadow and J2 (range 1) at
// the Sun of 2017-03-20, the equinox, when the apse line lies across the shadow.
void BM_OptimalAveragedRates(benchmark::State& state) {
  const bool shadow = state.range(0) == 1;
  const double rp = kRe + 250.0;
  const double ra = kRe + 35786.0;
  const double e = (ra - rp) / (ra + rp);
  const double varpi = apsis::kPi;
  const double rho = std::tan(0.5 * 6.0 * apsis::kRadPerDeg);
  const apsis::Equinoctial el{0.5 * (rp + ra), e * std::sin(varpi), e * std::cos(varpi), 0.0, rho, 0.0};
  apsis::SlowVector costates;
  costates << 0.55 / 42164.0, 0.1, 0.6, 0.0, -0.55;
  apsis::AveragingOptions options;
  options.earth_shadow = shadow;
  options.j2 = shadow;
  options.sun_direction = apsis::sun_direction_eme2000(apsis::days_since_j2000(2017, 3, 20, 0, 0, 0.0));
  state.SetLabel(shadow ? "GTO in an eclipse season, shadow + J2" : "GTO, two-body");
  double lit = 0.0;
  for (auto _ : state) {
    const apsis::OptimalAveragedRates rates = apsis::optimal_averaged_rates(el, costates, 1.5e-7, options);
    lit = rates.lit_fraction;
    benchmark::DoNotOptimize(rates);
  }
  state.counters["lit_fraction"] = lit;
}
BENCHMARK(BM_OptimalAveragedRates)->DenseRange(0, 1)->Unit(benchmark::kMicrosecond);

// Issue 9's sweep: 64 thrust levels from 1e-4 N/kg up (1 % apart) from the GTO to GEO through
// plan_transfer on one core, as the service plans each level. The first level solves cold (each
// iteration uses its own Isp, 1500 s + n µs, so no earlier solve is reused); the other 63 start
// from its unknowns (the scaled two-body problem does not depend on T/m0).
void BM_ElectricSweep64Levels(benchmark::State& state) {
  apsis::TransferRequest request;
  request.strategy = apsis::Strategy::kMinimumTime;
  request.initial_elliptical_orbit = apsis::EllipticalStartOrbit{kRe + 250.0, kRe + 35786.0, 6.0, 0.0, 180.0, 0.0};
  request.target_orbit = {42164.0, 0.0};
  request.final_eccentricity_tolerance = 1e-3;
  int iteration = 0;
  double first_dv_mps = 0.0;
  for (auto _ : state) {
    request.specific_impulse_s = 1500.0 + 1e-6 * iteration++;
    for (int level = 0; level < 64; ++level) {
      request.thrust_to_mass_n_per_kg = 1e-4 * (1.0 + 0.01 * level);
      auto plan = apsis::plan_transfer(request);
      if (!plan) {
        state.SkipWithError(plan.error().message.c_str());
        return;
      }
      if (level == 0) first_dv_mps = plan->effective_delta_v.total_mps;
      benchmark::DoNotOptimize(plan);
    }
  }
  state.counters["delta_v_mps"] = first_dv_mps;
  state.counters["levels"] = 64;
}
BENCHMARK(BM_ElectricSweep64Levels)->Unit(benchmark::kMillisecond);

}  // namespace
