// TransferRequest::initial_argument_of_latitude_deg: a plan starts where the request says. An
// osculating strategy that starts best elsewhere first coasts there, under a revolution of the
// circular initial orbit, and then flies the plan it would have flown (same arcs, same Δv, same
// final orbit, later by the coast); the averaged model starts anywhere; the field is validated.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "apsis/constants.hpp"
#include "apsis/equinoctial.hpp"
#include "apsis/transfer.hpp"

namespace apsis {
namespace {

// The coast ends on an event located to ~1e-12 rad, and the plan after it flies from that
// state, not bit for bit from the solver's: the arcs that follow agree to the integrator's
// tolerance (1e-11 relative per step over ~1e4 steps, so 1e-7 relative leaves a wide margin).
constexpr double kSamePlanRel = 1e-7;

// Argument of latitude of an arc's start in the planner's frame (Ω = 0 on a circle: λ).
double start_latitude_deg(const TransferPlan& plan) {
  const double deg = wrap_pi(plan.arcs.front().start.elements.lambda_rad) * kDegPerRad;
  return deg < 0.0 ? deg + 360.0 : deg;
}

double circular_period_s(double radius_km) {
  return 2.0 * kPi * std::sqrt(radius_km * radius_km * radius_km / kMuEarthKm3PerS2);
}

TransferRequest paper_request(double thrust_to_mass) {
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = thrust_to_mass;
  return request;
}

TEST(StartLatitude, ThePapersPlanCoastsToWhereItStartsBest) {
  const TransferRequest chosen = paper_request(1.0);
  const auto free_start = plan_transfer(chosen);
  ASSERT_TRUE(free_start.ok()) << free_start.error().message;
  const double best_deg = start_latitude_deg(*free_start);

  TransferRequest request = chosen;
  constexpr double kBehindDeg = 90.0;  // a quarter revolution before the best start
  request.initial_argument_of_latitude_deg = best_deg - kBehindDeg;
  const auto plan = plan_transfer(request);
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  ASSERT_EQ(plan->arcs.size(), free_start->arcs.size() + 1);
  const Arc& coast = plan->arcs.front();
  EXPECT_EQ(coast.kind, ArcKind::kCoast);
  EXPECT_EQ(coast.phase, free_start->arcs.front().phase);
  EXPECT_NEAR(start_latitude_deg(*plan), best_deg - kBehindDeg + (best_deg < kBehindDeg ? 360 : 0),
              1e-9);
  const double quarter_s = circular_period_s(chosen.initial_orbit.radius_km) * kBehindDeg / 360.0;
  EXPECT_NEAR(coast.duration_s, quarter_s, 1e-6);
  EXPECT_EQ(coast.delta_v_mps, 0.0);
  // Then the plan it would have flown.
  EXPECT_NEAR(plan->effective_delta_v.total_mps, free_start->effective_delta_v.total_mps,
              kSamePlanRel * free_start->effective_delta_v.total_mps);
  EXPECT_NEAR(plan->transfer_time_s, free_start->transfer_time_s + quarter_s,
              kSamePlanRel * free_start->transfer_time_s);
  EXPECT_NEAR(plan->final_orbit.semi_major_axis_km, free_start->final_orbit.semi_major_axis_km,
              kSamePlanRel * free_start->final_orbit.semi_major_axis_km);
  EXPECT_NEAR(plan->final_orbit.inclination_deg, free_start->final_orbit.inclination_deg, 1e-7);
  std::printf("start %.3f deg instead of %.3f: coast %.1f s, then %.6f m/s (free start %.6f)\n",
              start_latitude_deg(*plan), best_deg, coast.duration_s,
              plan->effective_delta_v.total_mps, free_start->effective_delta_v.total_mps);

  // Asking for the best start is the free start: no coast.
  request.initial_argument_of_latitude_deg = best_deg;
  const auto same = plan_transfer(request);
  ASSERT_TRUE(same.ok()) << same.error().message;
  EXPECT_EQ(same->arcs.size(), free_start->arcs.size());
  EXPECT_NEAR(same->transfer_time_s, free_start->transfer_time_s,
              kSamePlanRel * free_start->transfer_time_s);
}

Expected<TransferPlan> minimum_time_from(double thrust_to_mass, double start_deg) {
  TransferRequest request = paper_request(thrust_to_mass);
  request.strategy = Strategy::kMinimumTime;
  request.initial_argument_of_latitude_deg = start_deg;
  return plan_transfer(request);
}

TEST(StartLatitude, MinimumTimeCoastsThenSpirals) {
  const auto plan = minimum_time_from(1e-3, 45.0);
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  EXPECT_EQ(plan->fidelity, Fidelity::kOsculating);
  EXPECT_EQ(plan->arcs.front().kind, ArcKind::kCoast);
  EXPECT_NEAR(start_latitude_deg(*plan), 45.0, 1e-9);
  for (std::size_t i = 1; i < plan->arcs.size(); ++i) EXPECT_EQ(plan->arcs[i].kind, ArcKind::kSpiral);
}

TEST(StartLatitude, TheAveragedModelStartsAnywhere) {
  const auto plan = minimum_time_from(1e-4, 123.0);
  ASSERT_TRUE(plan.ok()) << plan.error().message;
  EXPECT_EQ(plan->fidelity, Fidelity::kAveraged);
  ASSERT_EQ(plan->arcs.size(), 1u);
  EXPECT_EQ(plan->arcs.front().kind, ArcKind::kSpiral);
  EXPECT_NEAR(start_latitude_deg(*plan), 123.0, 1e-9);
}

bool names(const std::vector<FieldViolation>& violations, const std::string& field) {
  for (const FieldViolation& v : violations) {
    if (v.field == field) return true;
  }
  return false;
}

TEST(StartLatitude, IsValidated) {
  TransferRequest request = paper_request(1.0);
  for (const double bad : {std::nan(""), 361.0, -400.0, HUGE_VAL}) {
    request.initial_argument_of_latitude_deg = bad;
    EXPECT_TRUE(names(validate(request), "initial_argument_of_latitude_deg")) << bad;
  }
  request.initial_argument_of_latitude_deg = -360.0;
  EXPECT_TRUE(validate(request).empty());
  // An elliptical start is placed by its own true anomaly.
  request.strategy = Strategy::kMinimumTime;
  request.thrust_to_mass_n_per_kg = 1e-4;
  request.initial_elliptical_orbit =
      EllipticalStartOrbit{6628.137, 42164.137, 6.0, 0.0, 180.0, 0.0};
  request.initial_argument_of_latitude_deg = 10.0;
  EXPECT_TRUE(names(validate(request), "initial_argument_of_latitude_deg"));
}

}  // namespace
}  // namespace apsis
