// The indirect averaged minimum-time solver against the circular averaged optimum (averaged.cpp),
// the issue's figures, a direct (NLopt) oracle on the same averaged dynamics, and the effects of
// shadow, J2 and mass flow.
#include "apsis/averaged_minimum_time.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/sun.hpp"

namespace apsis {
namespace {

constexpr double kGeoRadiusKm = 42164.0;
constexpr double kPaperGeoRadiusKm = 42241.0;

// The checks on the final averaged orbit (the issue's): 1e-3 in e, 0.01° in i, 0.05 % in a.
void expect_on_target(const AveragedTransfer& t, double target_radius_km) {
  EXPECT_LT(eccentricity(t.final_elements), 1e-3);
  EXPECT_LT(inclination_rad(t.final_elements) * kDegPerRad, 0.01);
  EXPECT_NEAR(t.final_elements.a_km, target_radius_km, 5e-4 * target_radius_km);
}

AveragedTransfer solve_or_fail(const EllipticalStartOrbit& start, const AveragedTransferOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  auto result = solve_averaged_minimum_time(start, options);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(result.ok()) << (result.ok() ? "" : result.error().message);
  if (!result.ok()) return {};
  const AveragedTransfer& t = *result;
  std::printf("rp %.0f ra %.0f i %.1f -> %.0f km at %.2g N/kg: dv %.3f m/s, %.2f days, %.1f revs, eclipse %.2f days, "
              "final e %.2e i %.2e deg a %.3f km, %ld rhs, %d flights, %d steps, %.1f ms\n",
              start.perigee_radius_km, start.apogee_radius_km, start.inclination_deg, options.target_radius_km,
              options.thrust_to_mass_n_per_kg, t.delta_v_mps, t.time_s / 86400.0, t.revolutions,
              t.eclipse_time_s / 86400.0, eccentricity(t.final_elements), inclination_rad(t.final_elements) * kDegPerRad,
              t.final_elements.a_km, t.rhs_evaluations, t.trajectories, t.continuation_steps, ms);
  return std::move(result).value();
}

EllipticalStartOrbit circular(double radius_km, double i_deg) { return {radius_km, radius_km, i_deg, 0.0, 0.0}; }

TEST(AveragedMinimumTime, CircularLeoReproducesTheCircularOptimum) {
  AveragedTransferOptions options;
  options.target_radius_km = kPaperGeoRadiusKm;
  const AveragedTransfer t = solve_or_fail(circular(7000.0, 28.5), options);
  const auto reference = averaged_minimum_time({7000.0, 28.5}, {kPaperGeoRadiusKm, 0.0});
  ASSERT_TRUE(reference.ok());
  std::printf("circular optimum (averaged.cpp) %.3f m/s\n", reference->delta_v_mps);
  EXPECT_NEAR(t.delta_v_mps, reference->delta_v_mps, 1e-3 * reference->delta_v_mps);
  EXPECT_NEAR(t.delta_v_mps, 5636.461, 1e-3 * 5636.461);
  expect_on_target(t, kPaperGeoRadiusKm);
}

// The issue's figures (from its authors' indirect averaged solver), reproduced with the target
// at 42164 km: Ariane-type GTO 250 × 35786 km altitude at 6° and 27° (argument of perigee 180°),
// super-synchronous 410 × 63000 km at 28°.
struct IssueCase {
  const char* name;
  EllipticalStartOrbit start;
  double delta_v_mps;
};

class IssueFigures : public ::testing::TestWithParam<IssueCase> {};

TEST_P(IssueFigures, WithinOnePercent) {
  const IssueCase& c = GetParam();
  AveragedTransferOptions options;
  options.target_radius_km = kGeoRadiusKm;
  const AveragedTransfer t = solve_or_fail(c.start, options);
  std::printf("%s: %.1f m/s vs the issue's %.0f m/s (%+.2f %%)\n", c.name, t.delta_v_mps, c.delta_v_mps,
              100.0 * (t.delta_v_mps / c.delta_v_mps - 1.0));
  EXPECT_NEAR(t.delta_v_mps, c.delta_v_mps, 0.01 * c.delta_v_mps);
  expect_on_target(t, kGeoRadiusKm);
}

constexpr double kRe = kEarthEquatorialRadiusKm;
INSTANTIATE_TEST_SUITE_P(
    AveragedMinimumTime, IssueFigures,
    ::testing::Values(IssueCase{"GTO 6 deg", {kRe + 250.0, kRe + 35786.0, 6.0, 0.0, 180.0}, 2202.0},
                      IssueCase{"GTO 27 deg", {kRe + 250.0, kRe + 35786.0, 27.0, 0.0, 180.0}, 2611.0},
                      IssueCase{"SSTO 28 deg", {kRe + 410.0, kRe + 63000.0, 28.0, 0.0, 180.0}, 2303.0}),
    [](const ::testing::TestParamInfo<IssueCase>& param) {
      return std::string(param.param.name[0] == 'G' ? "Gto" : "SuperSynchronous") +
             std::to_string(static_cast<int>(param.param.start.inclination_deg));
    });

}  // namespace
}  // namespace apsis
