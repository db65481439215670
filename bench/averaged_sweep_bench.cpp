// How many averaged minimum-time solves converge, and their work, over grids of start orbits.
//
// BM_ShadowedSolves: with the Earth's shadow. GTO 250 × 35786 km at 6° (RAAN 0) and 27° (RAAN
// 30°), super-synchronous 410 × 63000 km at 28° (RAAN 100°), LEO 7000 km at 28.5°, all to GEO;
// epochs the 15th of January, April, August and November 2021 (J2 on in April and August);
// 3e-5, 1e-4 and 5e-4 N/kg at Isp 1800 s. 48 solves.
//
// BM_StartGrid: without it, at 1e-4 N/kg and Isp 1800 s from 2021-03-01: perigee altitudes
// 250, 1000 and 10,000 km; apogee altitudes 35,786, 60,000 and 100,000 km; inclinations 0,
// 7, 28.5, 51.6 and 63.4°; arguments of perigee 0, 90 and 178° (RAAN 40°); two-body and with
// J2. 270 solves.
//
// Each case's outcome goes to stderr; counters: solved, failed, and, over the solved only, the
// right-hand sides evaluated and the largest final a error and e.
// Run: build/bench/apsis_averaged_sweep_bench (about a minute each on one core).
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

struct Tally {
  int solved = 0;
  int failed = 0;
  double rhs = 0.0;
  double worst_a_error_km = 0.0;
  double worst_e = 0.0;

  void add(const char* label, const apsis::Expected<apsis::AveragedTransfer>& result) {
    if (!result) {
      ++failed;
      std::fprintf(stderr, "%s: %s\n", label, result.error().message.c_str());
      return;
    }
    ++solved;
    rhs += static_cast<double>(result->rhs_evaluations);
    const apsis::Equinoctial& end = result->final_elements;
    worst_a_error_km = std::max(worst_a_error_km, std::abs(end.a_km - kGeoRadiusKm));
    worst_e = std::max(worst_e, std::hypot(end.h, end.k));
    std::fprintf(stderr, "%s: %.3f m/s, eclipses %.1f h, %ld right-hand sides\n", label, result->delta_v_mps,
                 result->eclipse_time_s / 3600.0, result->rhs_evaluations);
  }
  void report(benchmark::State& state) const {
    state.counters["solved"] = solved;
    state.counters["failed"] = failed;
    state.counters["rhs_evaluations"] = rhs;
    state.counters["worst_a_error_km"] = worst_a_error_km;
    state.counters["worst_e"] = worst_e;
  }
};

void BM_ShadowedSolves(benchmark::State& state) {
  Tally tally;
  for (auto _ : state) {
    tally = {};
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
          char label[96];
          std::snprintf(label, sizeof label, "%-12s 2021-%02d-15 %.0e N/kg", start.label, month, level);
          tally.add(label, apsis::solve_averaged_minimum_time(start.orbit, options));
        }
      }
    }
  }
  tally.report(state);
}
BENCHMARK(BM_ShadowedSolves)->Iterations(1)->Unit(benchmark::kSecond);

void BM_StartGrid(benchmark::State& state) {
  Tally tally;
  for (auto _ : state) {
    tally = {};
    for (const double perigee_altitude_km : {250.0, 1000.0, 10000.0}) {
      for (const double apogee_altitude_km : {35786.0, 60000.0, 100000.0}) {
        for (const double inclination_deg : {0.0, 7.0, 28.5, 51.6, 63.4}) {
          for (const double argument_of_perigee_deg : {0.0, 90.0, 178.0}) {
            for (const bool j2 : {false, true}) {
              const apsis::EllipticalStartOrbit start{kRe + perigee_altitude_km, kRe + apogee_altitude_km,
                                                      inclination_deg, 40.0, argument_of_perigee_deg};
              apsis::AveragedTransferOptions options;
              options.target_radius_km = kGeoRadiusKm;
              options.thrust_to_mass_n_per_kg = 1e-4;
              options.specific_impulse_s = 1800.0;
              options.j2 = j2;
              options.epoch_days_since_j2000_tt = apsis::days_since_j2000(2021, 3, 1, 0, 0, 0.0);
              char label[96];
              std::snprintf(label, sizeof label, "%5.0f x %6.0f km, %4.1f deg, w %5.1f deg%s", perigee_altitude_km,
                            apogee_altitude_km, inclination_deg, argument_of_perigee_deg, j2 ? ", J2" : "");
              tally.add(label, apsis::solve_averaged_minimum_time(start, options));
            }
          }
        }
      }
    }
  }
  tally.report(state);
}
BENCHMARK(BM_StartGrid)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
