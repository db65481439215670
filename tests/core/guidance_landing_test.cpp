// Issue 12: the tracked Fourier guidance (guidance_flight.hpp) lands at every Table 1 level, at
// the paper's coefficient counts and in tolerance mode, nominal and with engine and navigation
// errors.

#include "guidance_landing.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "apsis/client/paper.hpp"  // kPaperTable1: the eight levels (header only)
#include "apsis/constants.hpp"
#include "apsis/guidance_flight.hpp"
#include "apsis/steering.hpp"

namespace apsis {
namespace {

constexpr double kLandInclinationDeg = landing::kInclinationDeg;
constexpr double kLandEccentricity = landing::kEccentricity;
constexpr double kLandSemiMajorAxisRelative = landing::kSemiMajorAxisRelative;
constexpr int kSamplesPerArc = landing::kSamplesPerArc;
// Tolerance mode of `apsis fit --max-residual 1e-4`.
constexpr double kToleranceModeMaxResidual = 1e-4;
// The lowest level: its first burn is a 4-day spiral (see LowestLevel).
constexpr double kLowestLevelNPerKg = 0.01;
// In tolerance mode that spiral needs more samples than kSamplesPerArc: at 1126 the best Fourier
// fit reaches 2.3e-4 in e (1025 coefficients), at 4000 the search meets 1e-4 with 1409.
constexpr int kLowestLevelToleranceSamplesPerArc = 4000;
// Where an event on the anomaly is located: the engine brackets the crossing time to 1e-14
// relative (about 1e-9 s at t ~ 1e5 s, i.e. 1e-13° of a 15-hour orbit); this bound, 1e-6°, is
// that with the room of the elements' rounding (1e-16 relative of a, λ) to spare.
constexpr double kEventAnomalyDeg = 1e-6;

TransferRequest request_at(double thrust_to_mass) {
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = thrust_to_mass;
  return request;
}

const TransferPlan& plan_at(double thrust_to_mass) {
  static std::vector<std::pair<double, TransferPlan>> cache;
  for (const auto& [t, plan] : cache) {
    if (t == thrust_to_mass) return plan;
  }
  auto plan = plan_transfer(request_at(thrust_to_mass));
  EXPECT_TRUE(plan.ok()) << plan.error().message;
  cache.emplace_back(thrust_to_mass, *plan);
  return cache.back().second;
}

TransferFitOptions paper_counts() {
  TransferFitOptions o = paper_fit_options();
  o.samples_per_arc = kSamplesPerArc;
  return o;
}

TransferFitOptions tolerance_mode(double level) {
  FitOptions f;
  f.basis = FitBasis::kFourier;
  f.max_residual = kToleranceModeMaxResidual;
  TransferFitOptions o;
  o.first_burn = f;
  o.plane_change = f;
  o.recircularization = f;
  o.samples_per_arc =
      level == kLowestLevelNPerKg ? kLowestLevelToleranceSamplesPerArc : kSamplesPerArc;
  return o;
}

Perturbation issue_perturbation() {
  Perturbation p;
  p.thrust_error_percent = -2.0;
  p.isp_error_percent = 2.0;
  p.position_error_km = 1.0;
  p.velocity_error_mps = 1.0;
  return p;
}

void expect_lands(double level, const TransferFitOptions& fits, const Perturbation& p,
                  const char* label) {
  const TransferRequest request = request_at(level);
  const auto r = tracked_replay(request, plan_at(level), fits, p);
  ASSERT_TRUE(r.ok()) << level << " N/kg " << label << ": " << r.error().message;
  const Landing& l = r->landing;
  std::printf(
      "%-10g %-26s da %+.4g km (%+.2e) de %+.2e di %+.2e deg dv %+.4g m/s dt %+.0f s "
      "burns %d+%d saturated %lld\n",
      level, label, l.semi_major_axis_error_km, l.semi_major_axis_relative_error,
      l.eccentricity_error, l.inclination_error_deg, l.delta_v_error_mps,
      l.transfer_time_error_s, r->flight.fitted_burns,
      r->flight.unfitted_burns, static_cast<long long>(r->flight.saturated_evaluations));
  EXPECT_LT(std::abs(l.inclination_error_deg), kLandInclinationDeg) << level << " " << label;
  EXPECT_LT(std::abs(l.eccentricity_error), kLandEccentricity) << level << " " << label;
  EXPECT_LT(std::abs(l.semi_major_axis_relative_error), kLandSemiMajorAxisRelative)
      << level << " " << label;
}

class TrackedLanding : public ::testing::TestWithParam<double> {};

TEST_P(TrackedLanding, PaperCountsLand) { expect_lands(GetParam(), paper_counts(), {}, "paper"); }

TEST_P(TrackedLanding, ToleranceModeLands) {
  expect_lands(GetParam(), tolerance_mode(GetParam()), {}, "max-residual 1e-4");
}

// With the errors of issue 12. At 0.1 N/kg the first burn (~10 revolutions, flown on the fitted
// rate without the correction, see guidance_set_from_fits) ends at e 0.381 instead of 0.369 and
// the plane change needs an extra window; the recircularization then starts where the plan's
// did and holds the apogee (kEccentricityYawHoldingApogee). Before both, that level missed a by
// −212 km (−0.50 %). At 0.01 N/kg the spiral ends with its line of apsides turned ~140° off the
// node, the windows fall near perigee and the plane change needs 8 windows for the planned 5
// (plane_change_window_budget).
class PerturbedLanding : public ::testing::TestWithParam<double> {};

TEST_P(PerturbedLanding, PaperCountsLandWithEngineAndNavigationErrors) {
  expect_lands(GetParam(), paper_counts(), issue_perturbation(), "thrust-2 isp+2 1km 1m/s");
}

INSTANTIATE_TEST_SUITE_P(Table1, PerturbedLanding,
                         ::testing::Values(1e5, 1e4, 1e3, 1e2, 1e1, 1.0, 0.1, 0.01));

TEST(LowestLevel, PaperCountFitsTheSpiralPoorlySoItsLawLeansOnTheReference) {
  // The lowest level's first burn is a 4-day spiral (348514 s, tens of revolutions, e oscillating
  // every revolution); the paper's 317 terms fit it only to ~7.7e-4 in e. Flown on eq. 13 with
  // κ = 0.25 that fit turned the yaw back and forth against the real e (the integrator's steps
  // collapsed: > 320000 steps for part of the first burn). The set raises that arc's κ
  // from the fit's own rate error (regularization_for), and only that arc's: every better fit
  // keeps kGuidanceRegularization.
  const TransferRequest request = request_at(kLowestLevelNPerKg);
  const auto fits = fit_transfer(request, plan_at(kLowestLevelNPerKg), paper_counts());
  ASSERT_TRUE(fits.ok()) << fits.error().message;
  ASSERT_GT(fits->size(), 1u);
  EXPECT_GT(fits->front().fit.max_residual, kToleranceModeMaxResidual);
  const auto set = guidance_set_from_fits(request, plan_at(kLowestLevelNPerKg), *fits);
  ASSERT_TRUE(set.ok()) << set.error().message;
  ASSERT_EQ(set->arcs.front().phase, Phase::kFirstBurn);
  std::printf("0.01 N/kg first burn: max residual %.3g, kappa %.3g\n",
              fits->front().fit.max_residual, set->arcs.front().regularization);
  EXPECT_GT(set->arcs.front().regularization, kGuidanceRegularization);
  for (std::size_t j = 1; j < set->arcs.size(); ++j) {
    EXPECT_EQ(set->arcs[j].regularization, kGuidanceRegularization) << j;
  }
  for (double level : {1e5, 1.0, 0.1}) {
    const TransferRequest r = request_at(level);
    const auto f = fit_transfer(r, plan_at(level), paper_counts());
    ASSERT_TRUE(f.ok()) << f.error().message;
    const auto g = guidance_set_from_fits(r, plan_at(level), *f);
    ASSERT_TRUE(g.ok()) << g.error().message;
    for (const GuidanceArc& a : g->arcs) EXPECT_EQ(a.regularization, kGuidanceRegularization);
  }
}

// The open-loop replay (guidance_replay.cpp: the plan's schedule in time, eqs. 13/17 without
// feedback) with the same errors, beside the tracked flight, at the levels it can fly: its
// schedule is the plan's history, which at 1e5 and 1e4 N/kg has no sample in the milliseconds of
// the plane-change burn at any step the history cap allows; at 0.01 N/kg the replay of its
// history takes too long for the test suite.
constexpr double kOpenLoopHistorySamples = 100000;  // half the history cap

class OpenLoop : public ::testing::TestWithParam<double> {};

TEST_P(OpenLoop, ReplayWithTheSameErrorsMissesWhereTheTrackedGuidanceLands) {
  const double level = GetParam();
  TransferRequest request = request_at(level);
  request.history_step_s =
      std::max(1.0, plan_at(level).transfer_time_s / kOpenLoopHistorySamples);
  auto plan = plan_transfer(request);
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  ReplayOptions open;
  open.fits = paper_counts();  // fitted as the tracked flight's, the schedule from the history
  open.perturbation = issue_perturbation();
  const auto r = replay_transfer(request, *plan, open);
  ASSERT_TRUE(r.ok()) << r.error().message;
  std::printf("%-10g open loop with errors      da %+.4g km (%+.2e) de %+.2e di %+.2e deg dv %+.4g\n",
              level, r->final_semi_major_axis_error_km, r->final_semi_major_axis_relative_error,
              r->final_eccentricity_error, r->final_inclination_error_deg, r->delta_v_error_mps);
  // A 2 % thrust deficit over fixed-time windows leaves ~2 % or more of the 28.5° plane change
  // undone.
  EXPECT_GT(std::abs(r->final_inclination_error_deg), kLandInclinationDeg);
  expect_lands(level, paper_counts(), issue_perturbation(), "tracked, same errors");
}

INSTANTIATE_TEST_SUITE_P(Table1, OpenLoop, ::testing::Values(1e3, 1e2, 1e1, 1.0, 0.1));

TEST(HoldingApogee, RecircularizationOnEq13AloneMissesAWhereHoldingTheApogeeLands) {
  // The mechanism of the 0.1 N/kg perturbed landing: the same set and errors, the
  // recircularization and trim arcs flown once on eq. 13 alone (the e correction as on the other
  // arcs) and once holding the apogee (the set as built).
  constexpr double kLevel = 0.1;
  const TransferRequest request = request_at(kLevel);
  const TransferPlan& plan = plan_at(kLevel);
  const auto fits = fit_transfer(request, plan, paper_counts());
  ASSERT_TRUE(fits.ok()) << fits.error().message;
  const auto set = guidance_set_from_fits(request, plan, *fits);
  ASSERT_TRUE(set.ok()) << set.error().message;
  GuidanceSet eq13_only = *set;
  int switched = 0;
  for (GuidanceArc& a : eq13_only.arcs) {
    if (a.law == SteeringLawKind::kEccentricityYawHoldingApogee) {
      a.law = SteeringLawKind::kEccentricityYaw;
      ++switched;
    }
  }
  ASSERT_GT(switched, 0);
  const Perturbation p = issue_perturbation();
  const ArcState start = perturbed_start(plan.arcs.front().start, p);
  const auto held = fly_guidance_set(*set, start, plan.arcs.front().start_time_s, p);
  const auto plain = fly_guidance_set(eq13_only, start, plan.arcs.front().start_time_s, p);
  ASSERT_TRUE(held.ok()) << held.error().message;
  ASSERT_TRUE(plain.ok()) << plain.error().message;
  const Landing h = landing_of(plan, *held);
  const Landing q = landing_of(plan, *plain);
  std::printf("0.1 N/kg with errors: da holding %+.4g km, eq. 13 alone %+.4g km\n",
              h.semi_major_axis_error_km, q.semi_major_axis_error_km);
  EXPECT_GT(std::abs(q.semi_major_axis_relative_error), kLandSemiMajorAxisRelative);
  EXPECT_LT(std::abs(h.semi_major_axis_relative_error), kLandSemiMajorAxisRelative);
  // This flight's plane change needed an extra window away from apogee; its recircularization
  // still starts where the plan's did, where the last planned window ended.
  ASSERT_GT(held->fitted_burns + held->unfitted_burns, 6);
  const auto first_recircularization =
      std::find_if(held->arcs.begin(), held->arcs.end(),
                   [](const Arc& a) { return a.kind == ArcKind::kRecircularize; });
  ASSERT_NE(first_recircularization, held->arcs.end());
  const Equinoctial& el = first_recircularization->start.elements;
  const double planned_start_deg =
      plan.plane_change.centre_offset_deg + plan.plane_change.half_window_deg;
  EXPECT_NEAR(anomaly_from_apogee_rad(el, eccentric_longitude_rad(el)) * kDegPerRad,
              planned_start_deg, kEventAnomalyDeg);
}

TEST(Perturbation, OutOfRangeIsRejectedNamingTheField) {
  Perturbation p;
  p.thrust_error_percent = 25.0;
  p.velocity_error_mps = std::nan("");
  const auto v = validate(p);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].field, "thrust_error_percent");
  EXPECT_EQ(v[1].field, "velocity_error_mps");
  const auto r = tracked_replay(request_at(1e5), plan_at(1e5), paper_counts(), p);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(r.error().violations.front().field, "thrust_error_percent");
}

TEST(Perturbation, InitialStateErrorMovesPositionAndVelocityByTheStatedAmounts) {
  const ArcState start = plan_at(1.0).arcs.front().start;
  Perturbation p;
  p.position_error_km = 1.0;
  p.velocity_error_mps = -1.0;
  const ArcState moved = perturbed_start(start, p);
  const CartesianState a = to_cartesian(start.elements);
  const CartesianState b = to_cartesian(moved.elements);
  EXPECT_NEAR((b.r_km - a.r_km).norm(), 1.0, 1e-9);
  EXPECT_NEAR((b.r_km - a.r_km).dot(a.r_km.normalized()), 1.0, 1e-9);
  EXPECT_NEAR((b.v_kmps - a.v_kmps).dot(a.v_kmps.normalized()) * 1000.0, -1.0, 1e-9);
  EXPECT_EQ(moved.mass_ratio, start.mass_ratio);
}

std::vector<double> paper_levels() {
  std::vector<double> out;
  for (const auto& row : client::kPaperTable1) out.push_back(row.thrust_to_mass_n_per_kg);
  return out;
}

INSTANTIATE_TEST_SUITE_P(Table1, TrackedLanding, ::testing::ValuesIn(paper_levels()),
                         [](const ::testing::TestParamInfo<double>& level_info) {
                           char name[32];
                           std::snprintf(name, sizeof name, "L%d",
                                         static_cast<int>(level_info.index));
                           return std::string(name);
                         });

}  // namespace
}  // namespace apsis
