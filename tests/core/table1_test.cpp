// The paper's Table 1 (Spencer & Culp, "An analytical approach for continuous-thrust LEO-GEO
// transfers", Table 1: effective Δv in m/s for 7000 km / 28.5° → 42241 km / 0°). Provenance of
// every value and the interpretation behind each tolerance: tests/data/README.md.
#include <gtest/gtest.h>

#include <cmath>

#include "apsis/constants.hpp"
#include "apsis/transfer.hpp"

namespace apsis {
namespace {

struct PaperRow {
  double thrust_to_mass_n_per_kg;
  double first_burn_mps;
  double plane_change_mps;
  double recircularization_mps;
  double total_mps;
  double total_rel_tol;  // the acceptance tolerance on the total for this level (issue 2)
};

// Table 1, transcribed. Total tolerances: 0.5 % at T/m0 ≥ 10, 1 % at 1, 3 % at 0.1 N/kg.
constexpr PaperRow kTable1[] = {
    {1e5, 2338, 810, 1420, 4568, 0.005}, {1e4, 2339, 811, 1419, 4569, 0.005},
    {1e3, 2339, 814, 1419, 4572, 0.005}, {100, 2339, 817, 1419, 4575, 0.005},
    {10, 2341, 819, 1418, 4578, 0.005},  {1, 2543, 853, 1352, 4748, 0.01},
    {0.1, 3785, 1237, 856, 5878, 0.03},
};
constexpr double kFirstBurnRelTol = 0.005;

class Table1 : public ::testing::TestWithParam<PaperRow> {};

TEST_P(Table1, FirstBurnAndTotalMatchThePaper) {
  const PaperRow row = GetParam();
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = row.thrust_to_mass_n_per_kg;
  const auto plan = plan_transfer(request);
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  const PhaseDeltaV& dv = plan->effective_delta_v;
  EXPECT_NEAR(dv.first_burn_mps, row.first_burn_mps, kFirstBurnRelTol * row.first_burn_mps);
  EXPECT_NEAR(dv.total_mps, row.total_mps, row.total_rel_tol * row.total_mps);
  RecordProperty("first_burn_mps", std::to_string(dv.first_burn_mps));
  RecordProperty("plane_change_mps", std::to_string(dv.plane_change_mps));
  RecordProperty("recircularization_mps", std::to_string(dv.recircularization_mps));
  RecordProperty("total_mps", std::to_string(dv.total_mps));
  // Every plan ends on the target: apogee held at the target radius, e at the stop value,
  // inclination at the target within the plane-change tolerance.
  EXPECT_NEAR(plan->final_orbit.apogee_radius_km, request.target_orbit.radius_km, 1e-3);
  EXPECT_NEAR(plan->final_orbit.eccentricity, request.final_eccentricity_tolerance, 1e-9);
  EXPECT_LT(plan->final_orbit.inclination_deg, request.options.inclination_tolerance_deg);
}

INSTANTIATE_TEST_SUITE_P(PaperLevels, Table1, ::testing::ValuesIn(kTable1),
                         [](const auto& param_info) {
                           std::string name =
                               "Tm0_" + std::to_string(param_info.param.thrust_to_mass_n_per_kg);
                           for (char& c : name) {
                             if (c == '.') c = 'p';
                           }
                           return name;
                         });

TEST(Table1LowestLevel, FaithfulReadingAt0p01IsAboutAQuarterBelowThePaper) {
  // ERRATA 13: the paper's 0.01 N/kg row (4307, 4549, 153, 9009) does not follow from an
  // apogee-on-node, pure-normal plane change. The first burn still matches; the total comes out
  // 0.72 of the paper's (6460 m/s): the plane change runs over 5 apogee windows at ≈1.5 v_a·Δi
  // instead of the paper's ≈3.1 v_a·Δi. tests/data/README.md discusses it.
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = 0.01;
  const auto plan = plan_transfer(request);
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  EXPECT_NEAR(plan->effective_delta_v.first_burn_mps, 4307.0, kFirstBurnRelTol * 4307.0);
  const double ratio = plan->effective_delta_v.total_mps / 9009.0;
  EXPECT_GT(ratio, 0.65);
  EXPECT_LT(ratio, 0.80);
  EXPECT_GT(plan->plane_change.windows, 1);
}

TEST(ImpulsiveReference, HohmannFormulasGiveErrataValuesNotThePapersRow) {
  // ERRATA 12: eqs. 31, 34, 32 give 2338.1, 806.4, 1433.9 (4578.4) m/s for these radii; the
  // paper prints 2338, 805, 1425 (4568). 1425 is not the eq. 32 value for any reading tried.
  const PhaseDeltaV dv = impulsive_reference({7000.0, 28.5}, {42241.0, 0.0});
  EXPECT_NEAR(dv.first_burn_mps, 2338.1, 0.05);
  EXPECT_NEAR(dv.plane_change_mps, 806.4, 0.05);
  EXPECT_NEAR(dv.recircularization_mps, 1433.9, 0.05);
  EXPECT_NEAR(dv.total_mps, 4578.4, 0.1);
  EXPECT_GT(std::abs(dv.recircularization_mps - 1425.0), 5.0);
}

TEST(PlaneChangeCost, HighThrustLimitIsApogeeSpeedTimesInclinationNotEq34) {
  // ERRATA 8: thrust kept normal to the current plane costs v_a·Δi (≈815 m/s), not
  // 2 v_a sin(Δi/2) (806 m/s, eq. 34): the normal direction turns with the plane.
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = 1e5;
  const auto plan = plan_transfer(request);
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  const double ra = 42241.0;
  const double rp = 7000.0;
  const double v_apogee_mps = 1000.0 * std::sqrt(kMuEarthKm3PerS2 * 2.0 * rp / (ra * (ra + rp)));
  const double di = 28.5 * kRadPerDeg;
  // At 1e5 N/kg the finite-burn effects are O(burn time / period) ~ 1e-6.
  EXPECT_NEAR(plan->effective_delta_v.plane_change_mps, v_apogee_mps * di, 0.5);
  EXPECT_GT(plan->effective_delta_v.plane_change_mps - 2.0 * v_apogee_mps * std::sin(di / 2), 8.0);
}

TEST(PlaneChangeCost, OneNewtonPerKgMatchesApogeeSpeedOfTheActualTransferOrbit) {
  // ERRATA 7: the paper's 853 m/s at 1 N/kg equals v_a·Δi of the transfer orbit left by the
  // first burn (whose perigee has risen), which requires the apogee on the line of nodes.
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = 1.0;
  const auto plan = plan_transfer(request);
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  const Equinoctial& el = plan->arcs.front().end.elements;
  const double ra = apogee_radius_km(el);
  const double v_apogee_mps = 1000.0 * std::sqrt(kMuEarthKm3PerS2 * (2.0 / ra - 1.0 / el.a_km));
  const double ideal = v_apogee_mps * 28.5 * kRadPerDeg;
  // A single window of ±1.7° about apogee loses (1 − cos)≈ 3e-4 of its effect.
  EXPECT_NEAR(plan->effective_delta_v.plane_change_mps, ideal, 0.005 * ideal);
  EXPECT_NEAR(plan->effective_delta_v.plane_change_mps, 853.0, 0.005 * 853.0);
}

}  // namespace
}  // namespace apsis
