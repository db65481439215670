// FitControlHistory through an in-process port-0 server with the real planner: fits at the
// paper's counts, every validation rule, the replay's deviations, busy and deadline statuses.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <thread>

#include "apsis/guidance.hpp"
#include "apsis/guidance_set.hpp"
#include "test_support.hpp"

namespace apsis::server::testing {
namespace {

// Issue 4's targets for the replayed final orbit.
constexpr double kTargetInclinationDeg = 0.01;
constexpr double kTargetEccentricity = 1e-3;
constexpr double kTargetSemiMajorAxisRelative = 1e-3;
// The paper-count fits of the 1 N/kg plan: core measures ~1e-12 on e and on i (deg); the
// service must pass them through, so anything near the rounding of the samples will do.
constexpr double kSmallResidual = 1e-8;
// A history step coarse enough that the plane change's arcs have fewer than 81 samples.
constexpr double kCoarseHistoryStepS = 600.0;

v1::FitControlHistoryRequest fit_request(double thrust_to_mass_n_per_kg, v1::FitPhase phase,
                                         int coefficients) {
  v1::FitControlHistoryRequest request;
  request.mutable_transfer()->set_thrust_to_mass_n_per_kg(thrust_to_mass_n_per_kg);
  request.set_phase(phase);
  request.set_basis(v1::FIT_BASIS_FOURIER);
  request.set_coefficients(coefficients);
  return request;
}

grpc::Status call(TestServer& t, const v1::FitControlHistoryRequest& request,
                  v1::FitControlHistoryResponse* response) {
  grpc::ClientContext context;
  return t.stub->FitControlHistory(&context, request, response);
}

// The one field a request was rejected for.
std::vector<std::string> rejected_fields(TestServer& t,
                                         const v1::FitControlHistoryRequest& request) {
  v1::FitControlHistoryResponse response;
  const grpc::Status status = call(t, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
  return bad_request_fields(status);
}

TEST(FitControlHistory, PaperCountsAt1NPerKgFitEachPhaseWithSmallResiduals) {
  TestServer t(ServiceOptions{});
  const struct {
    v1::FitPhase phase;
    int count;
    v1::Phase arc_phase;
  } cases[] = {
      {v1::FIT_PHASE_FIRST_BURN, kPaperFirstBurnCoefficients, v1::PHASE_FIRST_BURN},
      {v1::FIT_PHASE_PLANE_CHANGE, kPaperPlaneChangeCoefficients, v1::PHASE_PLANE_CHANGE},
      {v1::FIT_PHASE_RECIRCULARIZATION, kPaperRecircularizationCoefficients,
       v1::PHASE_RECIRCULARIZATION},
  };
  for (const auto& c : cases) {
    v1::FitControlHistoryResponse response;
    const grpc::Status status = call(t, fit_request(1.0, c.phase, c.count), &response);
    ASSERT_TRUE(status.ok()) << status.error_message();
    ASSERT_GE(response.fits_size(), 1) << v1::FitPhase_Name(c.phase);
    EXPECT_FALSE(response.has_replay());
    for (const v1::ArcFit& f : response.fits()) {
      EXPECT_EQ(f.coefficients_size(), c.count);
      EXPECT_LT(f.max_residual(), kSmallResidual) << v1::FitPhase_Name(c.phase);
      EXPECT_LE(f.rms_residual(), f.max_residual());
      EXPECT_GT(f.condition_number(), 1.0);
      EXPECT_GT(f.rank(), 0);
      EXPECT_LT(f.arc_start_time_s(), f.arc_end_time_s());
      EXPECT_EQ(f.samples_size(), 0);
    }
    EXPECT_EQ(response.fits(0).phase(), c.arc_phase);
  }
}

TEST(FitControlHistory, SamplesComeBackWithTheFitWhenAsked) {
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request =
      fit_request(1.0, v1::FIT_PHASE_PLANE_CHANGE, kPaperPlaneChangeCoefficients);
  request.set_include_samples(true);
  v1::FitControlHistoryResponse response;
  ASSERT_TRUE(call(t, request, &response).ok());
  for (const v1::ArcFit& f : response.fits()) {
    ASSERT_EQ(f.samples_size(), f.sample_count());
    double max_difference = 0.0;
    for (const v1::FitSample& s : f.samples()) {
      max_difference = std::max(max_difference, std::abs(s.value() - s.fit()));
    }
    EXPECT_NEAR(max_difference, f.max_residual(), kSmallResidual);
  }
}

TEST(FitControlHistory, ToleranceModeFindsACountMeetingIt) {
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request = fit_request(1.0, v1::FIT_PHASE_PLANE_CHANGE, 1);
  const double tolerance_deg = 1e-6;
  request.set_max_residual(tolerance_deg);
  v1::FitControlHistoryResponse response;
  const grpc::Status status = call(t, request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  for (const v1::ArcFit& f : response.fits()) {
    EXPECT_LE(f.max_residual(), tolerance_deg);
    EXPECT_EQ(f.requested_coefficients(), 0);
    EXPECT_GT(f.trial_count(), 1);
  }
}

TEST(FitControlHistory, PlaneChangeReplayAt1NPerKgReturnsDeviationsWithinTheTargets) {
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request =
      fit_request(1.0, v1::FIT_PHASE_PLANE_CHANGE, kPaperPlaneChangeCoefficients);
  request.set_replay(true);
  v1::FitControlHistoryResponse response;
  const grpc::Status status = call(t, request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_TRUE(response.has_replay());
  const v1::ReplayDeviation& r = response.replay();
  EXPECT_LT(std::abs(r.final_inclination_error_deg()), kTargetInclinationDeg);
  EXPECT_LT(std::abs(r.final_eccentricity_error()), kTargetEccentricity);
  EXPECT_LT(std::abs(r.final_semi_major_axis_relative_error()), kTargetSemiMajorAxisRelative);
  EXPECT_GT(r.planned_delta_v_mps(), 0.0);
  EXPECT_GT(r.step_count(), 0);
  int fourier_driven = 0;
  for (const v1::ArcReplay& arc : r.arcs()) {
    fourier_driven += arc.fourier_driven() ? 1 : 0;
    if (arc.fourier_driven()) {
      EXPECT_EQ(arc.phase(), v1::PHASE_PLANE_CHANGE);
    }
  }
  EXPECT_EQ(fourier_driven, response.fits_size());
}

TEST(FitControlHistory, FullReplayAtThePaperCountsIsCoresReplayOfTheSamePlan) {
  // Fully Fourier-driven at 1 N/kg, core's replay misses the e and a targets (measured
  // de = 1.3e-3, da = 0.14 %; guidance_test.cpp says why): the service must report exactly that.
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request = fit_request(1.0, v1::FIT_PHASE_ALL, 1);
  request.set_paper_coefficients(true);
  request.set_replay(true);
  v1::FitControlHistoryResponse response;
  const grpc::Status status = call(t, request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.fits_size(), 3);
  ASSERT_TRUE(response.has_replay());

  TransferRequest core;
  core.thrust_to_mass_n_per_kg = 1.0;
  core.history_step_s = response.history_step_s();
  const auto plan = plan_transfer(core);
  ASSERT_TRUE(plan.ok());
  const auto replay = replay_transfer(core, *plan, ReplayOptions{});
  ASSERT_TRUE(replay.ok()) << replay.error().message;
  const v1::ReplayDeviation& r = response.replay();
  EXPECT_EQ(r.final_semi_major_axis_error_km(), replay->final_semi_major_axis_error_km);
  EXPECT_EQ(r.final_eccentricity_error(), replay->final_eccentricity_error);
  EXPECT_EQ(r.final_inclination_error_deg(), replay->final_inclination_error_deg);
  EXPECT_EQ(r.delta_v_error_mps(), replay->delta_v_error_mps);
  EXPECT_EQ(r.saturated_step_count(), replay->saturated_steps);
  EXPECT_LT(std::abs(r.final_inclination_error_deg()), kTargetInclinationDeg);
}

TEST(FitControlHistory, PerturbedReplayReportsOpenLoopAndTrackedLandingsAndTheGuidanceSet) {
  // Issue 12: thrust -2 %, Isp +2 %, 1 km, 1 m/s. The open loop misses (core measures di 5.5 deg);
  // the tracked replay lands within the targets; the set is core's JSON, parsed back.
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request = fit_request(1.0, v1::FIT_PHASE_ALL, 1);
  request.set_paper_coefficients(true);
  request.set_replay(true);
  request.set_include_guidance_set(true);
  v1::ReplayPerturbation* p = request.mutable_perturbation();
  p->set_thrust_error_percent(-2.0);
  p->set_isp_error_percent(2.0);
  p->set_position_error_km(1.0);
  p->set_velocity_error_mps(1.0);
  v1::FitControlHistoryResponse response;
  const grpc::Status status = call(t, request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_TRUE(response.has_replay());
  ASSERT_TRUE(response.has_tracked_replay());
  EXPECT_GT(std::abs(response.replay().final_inclination_error_deg()), kTargetInclinationDeg);
  const v1::TrackedReplay& r = response.tracked_replay();
  EXPECT_LT(std::abs(r.final_inclination_error_deg()), kTargetInclinationDeg);
  EXPECT_LT(std::abs(r.final_eccentricity_error()), kTargetEccentricity);
  EXPECT_LT(std::abs(r.final_semi_major_axis_relative_error()), kTargetSemiMajorAxisRelative);
  EXPECT_EQ(r.fitted_burns(), 3);
  const auto set = guidance_set_from_json(response.guidance_set_json());
  ASSERT_TRUE(set.ok()) << set.error().message;
  EXPECT_EQ(set->arcs.size(), 3u);
}

// The smallest-uplink search's upper count on every phase: the paper's plane-change count, small
// enough that the search's refits and flights at 1 N/kg take seconds (core's uplink test finds 1
// on every phase at the tolerance).
constexpr int kUplinkBaseCount = kPaperPlaneChangeCoefficients;

v1::FitControlHistoryRequest uplink_request() {
  v1::FitControlHistoryRequest request = fit_request(1.0, v1::FIT_PHASE_ALL, kUplinkBaseCount);
  request.set_find_smallest_uplink(true);
  return request;
}

TEST(FitControlHistory, SmallestUplinkReportsEveryArcWithACountThatLands) {
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryResponse response;
  const grpc::Status status = call(t, uplink_request(), &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  // One entry per fitted arc (every burn arc: the request fits all phases), in the fits' order.
  ASSERT_GT(response.fits_size(), 0);
  ASSERT_EQ(response.smallest_uplink_size(), response.fits_size());
  for (int j = 0; j < response.fits_size(); ++j) {
    const v1::ArcFit& f = response.fits(j);
    const v1::UplinkArc& u = response.smallest_uplink(j);
    SCOPED_TRACE("arc " + std::to_string(u.arc_index()));
    EXPECT_EQ(u.arc_index(), f.arc_index());
    EXPECT_EQ(u.phase(), f.phase());
    EXPECT_EQ(u.samples(), f.sample_count());
    ASSERT_TRUE(u.lands());
    EXPECT_GE(u.coefficients(), 1);
    EXPECT_LE(u.coefficients(), kUplinkBaseCount);
    EXPECT_EQ(u.coefficients() % 2, 1);  // a Fourier count
    EXPECT_DOUBLE_EQ(u.compression_ratio(), static_cast<double>(u.samples()) / u.coefficients());
    EXPECT_LT(std::abs(u.final_inclination_error_deg()), kTargetInclinationDeg);
    EXPECT_LT(std::abs(u.final_eccentricity_error()), kTargetEccentricity);
    EXPECT_LT(std::abs(u.final_semi_major_axis_relative_error()), kTargetSemiMajorAxisRelative);
    EXPECT_GE(u.guided_flights(), 1);
  }
}

TEST(FitControlHistory, SmallestUplinkIsOnlyComputedWhenAsked) {
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request =
      fit_request(1.0, v1::FIT_PHASE_PLANE_CHANGE, kPaperPlaneChangeCoefficients);
  v1::FitControlHistoryResponse response;
  ASSERT_TRUE(call(t, request, &response).ok());
  EXPECT_EQ(response.smallest_uplink_size(), 0);
}

TEST(FitControlHistory, ClientCancelStopsTheSmallestUplinkSearch) {
  // The search fits the arcs again (one solve each) and then refits and flies: cancel once a
  // refit has been counted, past both fits, so that the search itself is what is stopped.
  TestServer counting(ServiceOptions{});
  v1::FitControlHistoryRequest fit_only = uplink_request();
  fit_only.set_find_smallest_uplink(false);
  v1::FitControlHistoryResponse fitted;
  ASSERT_TRUE(call(counting, fit_only, &fitted).ok());
  const std::int64_t fit_solves = fitted.fits_size();

  ServiceOptions options;
  const std::shared_ptr<WorkCounters> work = options.work;
  TestServer t(std::move(options));
  grpc::ClientContext context;
  grpc::Status status;
  v1::FitControlHistoryResponse response;
  std::thread caller(
      [&] { status = t.stub->FitControlHistory(&context, uplink_request(), &response); });
  const auto give_up = Clock::now() + kEventTimeout;
  while (work->fit_solves.load() <= 2 * fit_solves && Clock::now() < give_up) {
    std::this_thread::yield();
  }
  context.TryCancel();
  caller.join();
  t.server->shutdown(std::chrono::milliseconds(0));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  EXPECT_EQ(response.smallest_uplink_size(), 0);
  // Refits after the cancel: at most the one under way when it came (the search polls the stop
  // signal before each refit and flight).
  EXPECT_LE(work->fit_solves_after_stop.load(), 1);
}

TEST(FitControlHistory, SmallestUplinkFlightsAreCountedAndItsRefitsShareTheRequestBudget) {
  // Counted: the fits alone fly nothing; the search's guided flights are integrator steps.
  ServiceOptions counting;
  const std::shared_ptr<WorkCounters> counted = counting.work;
  TestServer c(std::move(counting));
  v1::FitControlHistoryRequest fit_only = uplink_request();
  fit_only.set_find_smallest_uplink(false);
  v1::FitControlHistoryResponse fitted;
  ASSERT_TRUE(call(c, fit_only, &fitted).ok());
  EXPECT_EQ(counted->replay_steps.load(), 0);
  const std::int64_t fit_work = counted->fit_work.load();
  ASSERT_GT(fit_work, 0);
  v1::FitControlHistoryResponse searched;
  ASSERT_TRUE(call(c, uplink_request(), &searched).ok());
  std::int64_t flights = 0;
  for (const v1::UplinkArc& u : searched.smallest_uplink()) flights += u.guided_flights();
  EXPECT_GT(counted->replay_steps.load(), flights);  // every flight is many steps

  // Shared: a per-request budget the fits fit in, but not the search's own fits on top of them.
  ServiceOptions options;
  options.fit_budget.max_request_work = fit_work + 1;
  TestServer t(std::move(options));
  v1::FitControlHistoryResponse fits_within;
  ASSERT_TRUE(call(t, fit_only, &fits_within).ok());
  v1::FitControlHistoryResponse refused;
  const grpc::Status status = call(t, uplink_request(), &refused);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.error_message().find("per-request budget"), std::string::npos)
      << status.error_message();
}

TEST(FitControlHistory, RejectsAPerturbationOutOfRangeNamingTheField) {
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request = fit_request(1.0, v1::FIT_PHASE_ALL, 81);
  request.set_replay(true);
  request.mutable_perturbation()->set_isp_error_percent(30.0);
  EXPECT_EQ(rejected_fields(t, request),
            std::vector<std::string>{"perturbation.isp_error_percent"});
  request.mutable_perturbation()->set_isp_error_percent(0.0);
  request.mutable_perturbation()->set_position_error_km(-101.0);
  EXPECT_EQ(rejected_fields(t, request),
            std::vector<std::string>{"perturbation.position_error_km"});
}

TEST(FitControlHistory, ClampedCountsFitArcsShorterThanTheCount) {
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request =
      fit_request(1.0, v1::FIT_PHASE_PLANE_CHANGE, kPaperPlaneChangeCoefficients);
  request.mutable_transfer()->set_history_step_s(kCoarseHistoryStepS);
  request.set_clamp_coefficients_to_samples(true);
  v1::FitControlHistoryResponse response;
  const grpc::Status status = call(t, request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  for (const v1::ArcFit& f : response.fits()) {
    EXPECT_EQ(f.requested_coefficients(), kPaperPlaneChangeCoefficients);
    EXPECT_LT(f.coefficients_size(), kPaperPlaneChangeCoefficients);
  }
}

TEST(FitControlHistory, RejectsAnUnsetOrUnknownPhase) {
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request = fit_request(1.0, v1::FIT_PHASE_UNSPECIFIED, 81);
  EXPECT_EQ(rejected_fields(t, request), std::vector<std::string>{"phase"});
  request.set_phase(static_cast<v1::FitPhase>(42));
  EXPECT_EQ(rejected_fields(t, request), std::vector<std::string>{"phase"});
}

TEST(FitControlHistory, RejectsAnUnsetOrUnknownBasis) {
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request = fit_request(1.0, v1::FIT_PHASE_ALL, 81);
  request.set_basis(v1::FIT_BASIS_UNSPECIFIED);
  EXPECT_EQ(rejected_fields(t, request), std::vector<std::string>{"basis"});
  request.set_basis(static_cast<v1::FitBasis>(9));
  EXPECT_EQ(rejected_fields(t, request), std::vector<std::string>{"basis"});
}

TEST(FitControlHistory, RejectsCountsOutsideTheCapOrNotOfTheBasis) {
  TestServer t(ServiceOptions{});
  for (const int count : {0, -3, kMaxFitCoefficients + 2, 80 /* even: not a Fourier count */}) {
    EXPECT_EQ(rejected_fields(t, fit_request(1.0, v1::FIT_PHASE_ALL, count)),
              std::vector<std::string>{"coefficients"})
        << count;
  }
  v1::FitControlHistoryRequest line = fit_request(1.0, v1::FIT_PHASE_ALL, 3);
  line.set_basis(v1::FIT_BASIS_LINE);
  EXPECT_EQ(rejected_fields(t, line), std::vector<std::string>{"coefficients"});
}

TEST(FitControlHistory, RejectsACountBeyondWhatTheSamplesSupport) {
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request =
      fit_request(1.0, v1::FIT_PHASE_PLANE_CHANGE, kPaperPlaneChangeCoefficients);
  request.mutable_transfer()->set_history_step_s(kCoarseHistoryStepS);
  EXPECT_EQ(rejected_fields(t, request), std::vector<std::string>{"coefficients"});
}

TEST(FitControlHistory, RejectsANonPositiveOrNonFiniteTolerance) {
  TestServer t(ServiceOptions{});
  for (const double tolerance : {0.0, -1e-6, std::numeric_limits<double>::infinity(),
                                 std::numeric_limits<double>::quiet_NaN()}) {
    v1::FitControlHistoryRequest request = fit_request(1.0, v1::FIT_PHASE_ALL, 1);
    request.set_max_residual(tolerance);
    EXPECT_EQ(rejected_fields(t, request), std::vector<std::string>{"max_residual"}) << tolerance;
  }
}

TEST(FitControlHistory, RejectsARequestWithoutASize) {
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request = fit_request(1.0, v1::FIT_PHASE_ALL, 1);
  request.clear_size();
  EXPECT_EQ(rejected_fields(t, request), std::vector<std::string>{"coefficients"});
  request.set_paper_coefficients(false);
  EXPECT_EQ(rejected_fields(t, request), std::vector<std::string>{"paper_coefficients"});
}

TEST(FitControlHistory, NamesTheTransfersFieldsWithTheirDottedPath) {
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request = fit_request(0.0, v1::FIT_PHASE_ALL, 81);
  EXPECT_EQ(rejected_fields(t, request),
            std::vector<std::string>{"transfer.thrust_to_mass_n_per_kg"});
  request = fit_request(1.0, v1::FIT_PHASE_ALL, 81);
  request.mutable_transfer()->mutable_initial_orbit()->set_radius_km(100.0);
  request.mutable_transfer()->mutable_initial_orbit()->set_inclination_deg(28.5);
  EXPECT_EQ(rejected_fields(t, request),
            std::vector<std::string>{"transfer.initial_orbit.radius_km"});
}

TEST(FitControlHistory, RejectsAHistoryStepGivingTooManySamples) {
  TestServer t(ServiceOptions{});
  v1::FitControlHistoryRequest request = fit_request(0.01, v1::FIT_PHASE_ALL, 81);
  request.mutable_transfer()->set_history_step_s(1e-3);
  EXPECT_EQ(rejected_fields(t, request), std::vector<std::string>{"transfer.history_step_s"});
}

TEST(FitControlHistory, BusyServerAnswersResourceExhausted) {
  HoldingPlanner holding;
  ServiceOptions options;
  options.max_concurrent = 1;
  options.planner = holding.planner();
  TestServer t(std::move(options));
  grpc::ClientContext held_context;
  v1::PlanTransferResponse held_response;
  grpc::Status held_status;
  std::thread held([&] {
    held_status = t.stub->PlanTransfer(&held_context, paper_plan_request(1.0), &held_response);
  });
  ASSERT_TRUE(holding.wait_entered(1));
  v1::FitControlHistoryResponse response;
  EXPECT_EQ(call(t, fit_request(1.0, v1::FIT_PHASE_ALL, 81), &response).error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);
  holding.release();
  held.join();
  EXPECT_TRUE(held_status.ok());
}

TEST(FitControlHistory, DeadlineStopsTheComputation) {
  HoldingPlanner holding;
  ServiceOptions options;
  options.planner = holding.planner();
  TestServer t(std::move(options));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(200));
  v1::FitControlHistoryResponse response;
  const grpc::Status status =
      t.stub->FitControlHistory(&context, fit_request(1.0, v1::FIT_PHASE_ALL, 81), &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_TRUE(holding.wait_all_exited(1));
  EXPECT_EQ(holding.stopped_by_cancel(), 1);
}

// The fake plan of the fit-deadline tests: 100 arcs of 2000 samples; at 201 coefficients each
// solve is 2000 × 201² = 8.1e7 work units (under 100 ms of work at kMeasuredFitWorkUnitsPerS)
// and the 100 solves 8.1e9 units, seconds of work.
constexpr int kManyArcs = 100;
constexpr int kSamplesPerArc = 2000;
constexpr int kManyArcsCoefficients = 201;

Planner many_arcs_planner() {
  auto plan = std::make_shared<TransferPlan>(fake_plan_with_history(kManyArcs, kSamplesPerArc));
  return [plan](const TransferRequest&, const CancelCheck&) { return Expected<TransferPlan>(*plan); };
}

v1::FitControlHistoryRequest many_arcs_request() {
  v1::FitControlHistoryRequest request = fit_request(1.0, v1::FIT_PHASE_ALL, kManyArcsCoefficients);
  request.set_basis(v1::FIT_BASIS_POLYNOMIAL);
  return request;
}

TEST(FitControlHistory, FitStopsWithinOneSolveOfTheDeadlineCountedInWork) {
  // Seconds of fits, a 300 ms deadline: the work counted after the deadline is at most the one
  // solve it fell in (no solve starts after it), under 100 ms of work.
  ServiceOptions options;
  options.planner = many_arcs_planner();
  options.fit_budget.max_request_work.reset();  // the request budget would refuse it up front
  const std::shared_ptr<WorkCounters> work = options.work;
  TestServer t(std::move(options));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(300));
  v1::FitControlHistoryResponse response;
  const grpc::Status status = t.stub->FitControlHistory(&context, many_arcs_request(), &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << status.error_message();
  // The handler joins its computation before the call ends: every count is final.
  t.server->shutdown(std::chrono::milliseconds(0));
  EXPECT_LT(work->fit_solves.load(), kManyArcs);  // stopped, not finished
  EXPECT_LE(work->fit_solves_after_stop.load(), 1);
  EXPECT_LE(work->fit_work_after_stop.load(),
            fit_solve_work(kSamplesPerArc, kManyArcsCoefficients));
  EXPECT_LE(work->fit_work_after_stop.load(), kFitWorkPer100Ms);
}

TEST(FitControlHistory, ClientCancelStopsTheFitWithinOneSolve) {
  ServiceOptions options;
  options.planner = many_arcs_planner();
  options.fit_budget.max_request_work.reset();
  const std::shared_ptr<WorkCounters> work = options.work;
  TestServer t(std::move(options));
  grpc::ClientContext context;
  grpc::Status status;
  std::thread caller([&] {
    v1::FitControlHistoryResponse response;
    status = t.stub->FitControlHistory(&context, many_arcs_request(), &response);
  });
  // Cancel once the fits are under way (a solve has been counted).
  const auto give_up = Clock::now() + kEventTimeout;
  while (work->fit_solves.load() == 0 && Clock::now() < give_up) std::this_thread::yield();
  context.TryCancel();
  caller.join();
  t.server->shutdown(std::chrono::milliseconds(0));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_LT(work->fit_solves.load(), kManyArcs);
  EXPECT_LE(work->fit_solves_after_stop.load(), 1);
}

TEST(FitControlHistory, RequestOverTheWorkBudgetIsOutOfRangeBeforeAnySolveWithTheFigures) {
  ServiceOptions options;
  options.planner = many_arcs_planner();  // 8.1e9 units > the 5.5e9 request budget
  const std::shared_ptr<WorkCounters> work = options.work;
  TestServer t(std::move(options));
  v1::FitControlHistoryResponse response;
  const grpc::Status status = call(t, many_arcs_request(), &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::OUT_OF_RANGE);
  EXPECT_NE(status.error_message().find("8.0802e+09 work units"), std::string::npos)
      << status.error_message();
  EXPECT_NE(status.error_message().find("per-request budget of 5.5e+09"), std::string::npos)
      << status.error_message();
  EXPECT_EQ(work->fit_solves.load(), 0);
}

TEST(FitControlHistory, SolveOverThePerSolveBudgetIsOutOfRangeNamingIt) {
  ServiceOptions options;
  options.planner = [](const TransferRequest&, const CancelCheck&) {
    return Expected<TransferPlan>(fake_plan_with_history(1, 20000));
  };
  TestServer t(std::move(options));
  v1::FitControlHistoryRequest request = fit_request(1.0, v1::FIT_PHASE_ALL, 201);
  request.set_basis(v1::FIT_BASIS_POLYNOMIAL);
  v1::FitControlHistoryResponse response;
  const grpc::Status status = call(t, request, &response);  // 20000 × 201² = 8.1e8 > 3e8
  EXPECT_EQ(status.error_code(), grpc::StatusCode::OUT_OF_RANGE);
  EXPECT_NE(status.error_message().find("per-solve budget of 3e+08"), std::string::npos)
      << status.error_message();
}

}  // namespace
}  // namespace apsis::server::testing
