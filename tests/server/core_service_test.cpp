// The service with the real planner (apsis::plan_transfer): the sweep's plans are exactly the
// single plans, history comes through, and real computations stop at the deadline.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "apsis/constants.hpp"
#include "apsis/server/validation.hpp"
#include "test_support.hpp"

namespace apsis::server::testing {
namespace {

using std::chrono::milliseconds;

v1::PlanTransferResponse plan(TestServer& t, v1::PlanTransferRequest request) {
  grpc::ClientContext context;
  v1::PlanTransferResponse response;
  const grpc::Status status = t.stub->PlanTransfer(&context, request, &response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return response;
}

// Every level of a sweep that must succeed, in the order streamed.
std::vector<v1::SweepThrustLevelsResponse> sweep(TestServer& t,
                                                 const v1::SweepThrustLevelsRequest& request) {
  grpc::ClientContext context;
  auto reader = t.stub->SweepThrustLevels(&context, request);
  std::vector<v1::SweepThrustLevelsResponse> levels;
  v1::SweepThrustLevelsResponse response;
  while (reader->Read(&response)) levels.push_back(response);
  const grpc::Status status = reader->Finish();
  EXPECT_TRUE(status.ok()) << status.error_message();
  return levels;
}

TEST(RealPlanner, SweepLevelsEqualTheSinglePlansAtTheSameLevels) {
  TestServer t(ServiceOptions{});
  v1::SweepThrustLevelsRequest request;
  for (const double level : {1e5, 10.0}) request.add_thrust_to_mass_n_per_kg(level);
  const std::vector<v1::SweepThrustLevelsResponse> responses = sweep(t, request);
  ASSERT_EQ(responses.size(), 2u);
  for (const auto& level : responses) {
    const v1::PlanTransferResponse single =
        plan(t, paper_plan_request(level.thrust_to_mass_n_per_kg()));
    EXPECT_EQ(level.plan().SerializeAsString(), single.SerializeAsString());
    EXPECT_GT(single.arcs_size(), 0);
    EXPECT_GT(single.effective_delta_v().total_mps(),
              single.impulsive_delta_v().total_mps() * 0.99);
  }
}

TEST(RealPlanner, HistoryIsSampledAtTheRequestedStep) {
  TestServer t(ServiceOptions{});
  v1::PlanTransferRequest request = paper_plan_request(10.0);
  const double step_s = 600.0;
  request.set_history_step_s(step_s);
  const v1::PlanTransferResponse response = plan(t, request);
  ASSERT_GT(response.history_size(), 2);
  EXPECT_NEAR(response.history(1).time_s() - response.history(0).time_s(), step_s, 1e-6);
  EXPECT_LE(response.history(response.history_size() - 1).time_s(),
            response.transfer_time_s() + 1e-6);
}

TEST(RealPlanner, LowThrustSweepStopsEveryComputationPromptlyAtTheDeadline) {
  // The slowest valid input of the default strategy, 1e-4 N/kg (13,309 revolutions, 0.2 s a
  // level in Release), at the most levels a sweep may have: minutes of work for the 2 workers;
  // the deadline is 300 ms, inside every worker's first or second level. At 1e-3 N/kg (26 ms a
  // level) the deadline could fall, under ThreadSanitizer, between a level's last poll and the
  // next level, where nothing is cancelled (seen once in CI). Promptness is counted
  // in work, not wall time: the workers check the deadline at every poll of the stop signal,
  // which core's phase engine makes every 16 integrator steps (a few microseconds each: the
  // whole eight-level sweep is 13 ms), so a level that polls once after the deadline and
  // returns ran at most 16 steps past it, far under 100 ms on any machine.
  constexpr int kThreads = 2;
  std::mutex mutex;
  int finished = 0;
  int cancelled_count = 0;
  ServiceOptions options;
  options.sweep_threads = kThreads;
  const std::shared_ptr<WorkCounters> work = options.work;
  options.planner = [&](const TransferRequest& r, const CancelCheck& cancelled) {
    auto result = plan_transfer(r, cancelled);
    std::lock_guard lock(mutex);
    ++finished;
    if (!result.ok() && result.error().code == ErrorCode::kCancelled) ++cancelled_count;
    return result;
  };
  TestServer t(std::move(options));
  v1::SweepThrustLevelsRequest request;
  for (int i = 0; i < kMaxThrustLevelsPerSweep; ++i) {
    request.add_thrust_to_mass_n_per_kg(kMinPaperThrustToMassNPerKg);
  }
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + milliseconds(300));
  auto reader = t.stub->SweepThrustLevels(&context, request);
  v1::SweepThrustLevelsResponse response;
  while (reader->Read(&response)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  // The handler joins its workers before the call ends on the server, so once the server has
  // shut down every computation has returned and every count is final.
  t.server->shutdown(milliseconds(0));
  std::lock_guard lock(mutex);
  EXPECT_LT(finished, kMaxThrustLevelsPerSweep);  // the later levels were never started
  EXPECT_GE(cancelled_count, 1);                  // the running ones were stopped, not finished
  // At most one poll after the deadline per level running at it, then each returned.
  EXPECT_GE(work->cancel_polls_after_stop.load(), 1);
  EXPECT_LE(work->cancel_polls_after_stop.load(), kThreads);
}

// An Ariane GTO (250 x 35786 km altitude, 6 deg, perigee at the descending node) to GEO.
// Minimum time from an Ariane-type GTO (250 × 35786 km altitude at 6°) to GEO, landing within
// 1e-3 in e.
v1::PlanTransferRequest gto_to_geo_request() {
  v1::PlanTransferRequest request;
  v1::EllipticalOrbit* o = request.mutable_initial_elliptical_orbit();
  o->set_perigee_radius_km(6628.137);
  o->set_apogee_radius_km(42164.137);
  o->set_inclination_deg(6.0);
  o->set_argument_of_perigee_deg(180.0);
  request.mutable_target_orbit()->set_radius_km(42164.0);
  request.set_strategy(v1::STRATEGY_MINIMUM_TIME);
  request.set_final_eccentricity_tolerance(1e-3);
  return request;
}

TEST(RealPlanner, AnElectricSatelliteFromGtoIsPlannedAveragedWithItsPropellantInKilograms) {
  TestServer t(ServiceOptions{});
  v1::PlanTransferRequest request = gto_to_geo_request();
  request.set_initial_mass_kg(3550.0);
  request.set_thrust_n(0.5);
  request.set_specific_impulse_s(1800.0);
  const v1::PlanTransferResponse response = plan(t, request);
  EXPECT_EQ(response.fidelity(), v1::FIDELITY_AVERAGED);
  EXPECT_EQ(response.strategy(), v1::STRATEGY_MINIMUM_TIME);
  ASSERT_TRUE(response.has_propellant_mass_kg() && response.has_final_mass_kg());
  EXPECT_NEAR(response.propellant_mass_kg() + response.final_mass_kg(), 3550.0, 1e-9);
  EXPECT_NEAR(response.final_mass_kg(), 3550.0 * response.final_mass_ratio(), 1e-9);
  EXPECT_FALSE(response.has_bounds());  // the bounds are those of circular orbits
  // The reproducibility stamp: version, strategy and fidelity; model; integrator.
  ASSERT_EQ(response.reproducibility_stamp_size(), 3);
  EXPECT_NE(response.reproducibility_stamp(0).find("strategy minimum-time, fidelity averaged"), std::string::npos);
  EXPECT_NE(response.reproducibility_stamp(1).find("two-body"), std::string::npos);
  EXPECT_NE(response.reproducibility_stamp(2).find("Gauss-Legendre"), std::string::npos);
  EXPECT_LT(response.final_orbit().eccentricity(), 1e-3);
  EXPECT_LT(response.final_orbit().inclination_deg(), 0.01);
}

// Two-body, constant thrust: the averaged minimum-time path in s = ∫ f dt does not depend on
// T/m0, so every level of a sweep costs the same Δv and takes t = (c/f0)(1 − exp(−Δv/c)).
TEST(RealPlanner, AnElectricSweepCostsTheSameDeltaVAtEveryLevel) {
  TestServer t(ServiceOptions{});
  v1::SweepThrustLevelsRequest request;
  const v1::PlanTransferRequest gto = gto_to_geo_request();
  *request.mutable_initial_elliptical_orbit() = gto.initial_elliptical_orbit();
  *request.mutable_target_orbit() = gto.target_orbit();
  request.set_strategy(gto.strategy());
  request.set_final_eccentricity_tolerance(gto.final_eccentricity_tolerance());
  request.set_specific_impulse_s(1500.0);
  for (const double level : {5e-5, 1e-4, 2e-4, 4e-4}) request.add_thrust_to_mass_n_per_kg(level);
  const std::vector<v1::SweepThrustLevelsResponse> levels = sweep(t, request);
  ASSERT_EQ(levels.size(), 4u);
  const double dv_mps = levels.front().plan().effective_delta_v().total_mps();
  const double c_mps = 1500.0 * kStandardGravityMps2;
  for (const auto& level : levels) {
    EXPECT_EQ(level.plan().fidelity(), v1::FIDELITY_AVERAGED);
    // To the shooting's convergence (residual 1e-8).
    EXPECT_NEAR(level.plan().effective_delta_v().total_mps(), dv_mps, 1e-6 * dv_mps);
    const double expected_s =
        c_mps / level.thrust_to_mass_n_per_kg() * -std::expm1(-dv_mps / c_mps);
    EXPECT_NEAR(level.plan().transfer_time_s(), expected_s, 1e-6 * expected_s);
  }
}

// The deadline stops a real shadowed electric solve in the middle: the test holds the solver at
// its kHeldPoll-th poll of the stop signal (inside the averaged integration, whatever the
// machine's speed) until the deadline has passed, and the solver must then unwind as cancelled
// without polling again. Holding, not a slow input, makes this independent of how fast the
// solve is (a 2e-5 N/kg shadowed solve took longer than 200 ms until it got faster, then
// finished inside the deadline in CI).
TEST(RealPlanner, AShadowedElectricTransferStopsAtTheDeadline) {
  constexpr int kHeldPoll = 8;
  std::mutex mutex;
  std::optional<ErrorCode> outcome;
  int polls_after_release = 0;
  ServiceOptions options;
  const std::shared_ptr<WorkCounters> work = options.work;
  options.planner = [&](const TransferRequest& r, const CancelCheck& cancelled) {
    int polls = 0;
    bool released = false;
    const CancelCheck held = [&] {
      if (released) ++polls_after_release;
      if (++polls < kHeldPoll) return cancelled();
      while (!cancelled()) std::this_thread::yield();
      released = true;
      return true;
    };
    auto result = plan_transfer(r, held);
    std::lock_guard lock(mutex);
    if (!result.ok()) outcome = result.error().code;
    return result;
  };
  TestServer t(std::move(options));
  v1::PlanTransferRequest request = gto_to_geo_request();
  request.set_thrust_to_mass_n_per_kg(2e-5);
  request.set_earth_shadow(true);
  request.set_j2(true);
  request.set_epoch("2017-06-08T00:00:00Z");
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + milliseconds(200));
  v1::PlanTransferResponse response;
  EXPECT_EQ(t.stub->PlanTransfer(&context, request, &response).error_code(),
            grpc::StatusCode::DEADLINE_EXCEEDED);
  t.server->shutdown(milliseconds(0));  // joins the handler: the computation has returned
  std::lock_guard lock(mutex);
  EXPECT_EQ(outcome, ErrorCode::kCancelled);
  EXPECT_EQ(polls_after_release, 0);
  EXPECT_EQ(work->cancel_polls_after_stop.load(), 1);  // the held poll's last
}

// Issue 9: the engine-off arcs in the shadow reach the caller as ARC_KIND_ECLIPSE, adding up to
// eclipse_time_s within the core test's agreement (averaged_transfer_test.cpp, 0.5 %).
TEST(RealPlanner, EclipsesReachTheCallerAsArcsOfTheirOwnKind) {
  TestServer t(ServiceOptions{});
  v1::PlanTransferRequest request = gto_to_geo_request();
  request.set_thrust_to_mass_n_per_kg(1.5e-4);
  request.set_specific_impulse_s(1500.0);
  request.set_earth_shadow(true);
  request.set_epoch("2017-06-08T00:00:00Z");
  const v1::PlanTransferResponse response = plan(t, request);
  double eclipses_s = 0.0;
  int count = 0;
  for (const auto& arc : response.arcs()) {
    if (arc.kind() != v1::ARC_KIND_ECLIPSE) continue;
    ++count;
    eclipses_s += arc.duration_s();
    EXPECT_EQ(arc.delta_v_mps(), 0.0);
  }
  EXPECT_GT(count, 0);
  EXPECT_NEAR(eclipses_s, response.eclipse_time_s(), 5e-3 * response.eclipse_time_s());
}

TEST(RealPlanner, PapersStrategyPlanNamesItselfAndCarriesConsistentBounds) {
  TestServer t(ServiceOptions{});
  v1::PlanTransferRequest request = paper_plan_request(10.0);
  request.set_strategy(v1::STRATEGY_SPENCER_CULP);
  const v1::PlanTransferResponse response = plan(t, request);
  EXPECT_EQ(response.strategy(), v1::STRATEGY_SPENCER_CULP);
  const auto& b = response.bounds();
  EXPECT_GT(b.impulsive_optimum_mps(), 0.0);
  EXPECT_LT(b.impulsive_optimum_mps(), response.effective_delta_v().total_mps());
  EXPECT_LE(b.impulsive_optimum_mps(), response.impulsive_delta_v().total_mps());
  EXPECT_NEAR(b.gap_to_impulsive_optimum_percent(),
              (response.effective_delta_v().total_mps() / b.impulsive_optimum_mps() - 1.0) * 100.0,
              1e-6);
  // UNSPECIFIED is the same plan.
  EXPECT_EQ(plan(t, paper_plan_request(10.0)).SerializeAsString(), response.SerializeAsString());
}

// Issue 9: the paper's strategy below its osculating floor (1e-4 N/kg) is planned averaged, and
// a sweep across the floor says per level which model answered.
TEST(RealPlanner, PapersStrategyBelowItsOsculatingFloorIsPlannedAveraged) {
  TestServer t(ServiceOptions{});
  const v1::PlanTransferResponse low = plan(t, paper_plan_request(2e-5));
  EXPECT_EQ(low.fidelity(), v1::FIDELITY_AVERAGED);
  EXPECT_EQ(low.strategy(), v1::STRATEGY_SPENCER_CULP);
  ASSERT_GT(low.plane_change().window_count(), 0);
  EXPECT_EQ(low.arcs_size(), 1 + 2 * low.plane_change().window_count());
  EXPECT_EQ(low.arcs(0).kind(), v1::ARC_KIND_RAISE_APOGEE);
  EXPECT_EQ(low.arcs(2).kind(), v1::ARC_KIND_PLANE_CHANGE);
  EXPECT_LT(low.final_orbit().inclination_deg(), kTargetInclinationToleranceDeg);

  v1::SweepThrustLevelsRequest request;
  request.add_thrust_to_mass_n_per_kg(2e-5);
  request.add_thrust_to_mass_n_per_kg(1e-3);
  const std::vector<v1::SweepThrustLevelsResponse> levels = sweep(t, request);
  ASSERT_EQ(levels.size(), 2u);
  for (const auto& level : levels) {
    EXPECT_EQ(level.plan().fidelity(), level.thrust_to_mass_n_per_kg() < kMinPaperThrustToMassNPerKg
                                           ? v1::FIDELITY_AVERAGED
                                           : v1::FIDELITY_OSCULATING);
  }
  EXPECT_EQ(levels.front().plan().SerializeAsString(), low.SerializeAsString());
}

TEST(RealPlanner, TradeReferenceIsThePapersPlanAndEveryPointIsAPlanOrAReason) {
  TestServer t(ServiceOptions{});
  const v1::PlanTransferResponse paper = plan(t, paper_plan_request(1000.0));
  v1::TradePropellantAgainstTimeRequest request;
  request.set_thrust_to_mass_n_per_kg(1000.0);
  request.add_max_transfer_time_s(2.0 * paper.transfer_time_s());
  grpc::ClientContext context;
  auto reader = t.stub->TradePropellantAgainstTime(&context, request);
  std::vector<v1::TradePropellantAgainstTimeResponse> points;
  v1::TradePropellantAgainstTimeResponse point;
  while (reader->Read(&point)) points.push_back(point);
  const grpc::Status status = reader->Finish();
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(points.size(), 1u);
  EXPECT_EQ(points[0].reference().SerializeAsString(), paper.SerializeAsString());
  EXPECT_EQ(points[0].bounds().impulsive_optimum_mps(), paper.bounds().impulsive_optimum_mps());
  if (points[0].has_plan()) {
    EXPECT_EQ(points[0].plan().strategy(), v1::STRATEGY_MINIMUM_PROPELLANT);
    EXPECT_LE(points[0].plan().transfer_time_s(), points[0].max_transfer_time_s() * (1 + 1e-9));
  } else {
    EXPECT_FALSE(points[0].failure().type().empty());
  }
}

}  // namespace
}  // namespace apsis::server::testing
