// How many shadowed averaged minimum-time solves converge, and their work, over a grid of
// start orbits, epochs and thrust levels: GTO 250 × 35786 km at 6° (RAAN 0) and 27° (RAAN 30°),
// super-synchronous 410 × 63000 km at 28° (RAAN 100°), LEO 7000 km at 28.5°, all to GEO; epochs
// the 15th of January, April, August and November 2021 (J2 on in April and August); 3e-5, 1e-4
// and 5e-4 N/kg at Isp 1800 s. 48 solves, each case's outcome printed to stderr; counters:
// solved, failed, right-hand sides and the largest final a error and e.
// Run: build/bench/apsis_shadow_sweep_bench (about a minute on one core).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "apsis/averaged_minimum_time.hpp"
#include "apsis/constants.hpp"
#include "apsis/sun.hpp"

namespace {

constexpr double kRe = apsis::kEarthEquatorialRadiusKm;
constexpr double kGeoRadiusKm = 42164.0;

struct Start {
  const char* label;
  apsis::EllipticalStartOrbit orbit;
};

const Start kStarts[] = {
    {"GTO 6 deg", {kRe + 250.0, kRe + 35786.0, 6.0, 0.0, 180.0}},
    {"GTO 27 deg", {kRe + 250.0, kRe + 35786.0, 27.0, 30.0, 180.0}},
    {"SSTO 28 deg", {kRe + 410.0, kRe + 63000.0, 28.0, 100.0, 180.0}},
    {"LEO 28.5 deg", {7000.0, 7000.0, 28.5, 0.0, 0.0}},
};
constexpr int kMonths[] = {1, 4, 8, 11};
constexpr double kThrustToMassNPerKg[] = {3e-5, 1e-4, 5e-4};

void BM_ShadowedSolves(benchmark::State& state) {
  int solved = 0;
  int failed = 0;
  double rhs = 0.0;
  double worst_a_error_km = 0.0;
  double worst_e = 0.0;
  for (auto _ : state) {
    solved = failed = 0;
    rhs = worst_a_error_km = worst_e = 0.0;
    for (const Start& start : kStarts) {
      for (const int month : kMonths) {
        for (const double level : kThrustToMassNPerKg) {
          apsis::AveragedTransferOptions options;
          options.target_radius_km = kGeoRadiusKm;
          options.thrust_to_mass_n_per_kg = level;
          options.specific_impulse_s = 1800.0;
          options.earth_shadow = true;
          options.j2 = month == 4 || month == 8;
          options.epoch_days_since_j2000_tt = apsis::days_since_j2000(2021, month, 15, 0, 0, 0.0);
          const auto result = apsis::solve_averaged_minimum_time(start.orbit, options);
          if (!result) {
            ++failed;
            std::fprintf(stderr, "%-12s 2021-%02d-15 %.0e N/kg: %s\n", start.label, month, level,
                         result.error().message.c_str());
            continue;
          }
          ++solved;
          rhs += static_cast<double>(result->rhs_evaluations);
          const apsis::Equinoctial& end = result->final_elements;
          worst_a_error_km = std::max(worst_a_error_km, std::abs(end.a_km - kGeoRadiusKm));
          worst_e = std::max(worst_e, std::hypot(end.h, end.k));
          std::fprintf(stderr, "%-12s 2021-%02d-15 %.0e N/kg: %.3f m/s, eclipses %.1f h, %ld right-hand sides\n",
                       start.label, month, level, result->delta_v_mps, result->eclipse_time_s / 3600.0,
                       result->rhs_evaluations);
        }
      }
    }
  }
  state.counters["solved"] = solved;
  state.counters["failed"] = failed;
  state.counters["rhs_evaluations"] = rhs;
  state.counters["worst_a_error_km"] = worst_a_error_km;
  state.counters["worst_e"] = worst_e;
}
BENCHMARK(BM_ShadowedSolves)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
