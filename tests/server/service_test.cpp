// The service's behaviour through real gRPC calls to an in-process port-0 server, with fake
// planners: defaults, streaming, deadlines, cancellation, overload and shutdown.

#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <memory>
#include <thread>

#include "apsis/server/conversion.hpp"
#include "apsis/server/validation.hpp"
#include "grpc/health/v1/health.grpc.pb.h"
#include "test_support.hpp"

namespace apsis::server::testing {
namespace {

using std::chrono::milliseconds;

// "Well under a second": the longest a computation may run on after its call's deadline
// passed or it was cancelled. The handler polls every cancel_poll_interval (10 ms) and the
// fake planner every 1 ms; the rest is margin for a loaded 2-core machine.
constexpr milliseconds kPromptStop{500};

ServiceOptions with_planner(Planner planner) {
  ServiceOptions options;
  options.planner = std::move(planner);
  options.served_by = "test-instance";
  return options;
}

TEST(PlanTransferDefaults, AbsentInputsBecomeThePapersTransferAndCoreDefaults) {
  RecordingPlanner planner;
  TestServer t(with_planner(planner.planner()));
  grpc::ClientContext context;
  v1::PlanTransferResponse response;
  ASSERT_TRUE(t.stub->PlanTransfer(&context, paper_plan_request(10.0), &response).ok());

  const std::vector<TransferRequest> requests = planner.requests();
  ASSERT_EQ(requests.size(), 1u);
  const TransferRequest& core = requests[0];
  EXPECT_EQ(core.initial_orbit.radius_km, 7000.0);
  EXPECT_EQ(core.initial_orbit.inclination_deg, 28.5);
  EXPECT_EQ(core.target_orbit.radius_km, 42241.0);
  EXPECT_EQ(core.target_orbit.inclination_deg, 0.0);
  EXPECT_EQ(core.thrust_to_mass_n_per_kg, 10.0);
  EXPECT_EQ(core.specific_impulse_s, kDefaultSpecificImpulseS);
  EXPECT_EQ(core.final_eccentricity_tolerance, kPaperFinalEccentricity);
  EXPECT_FALSE(core.history_step_s.has_value());
  EXPECT_EQ(core.options.first_burn_placement, FirstBurnPlacement::kApsidesOnNodes);
}

TEST(PlanTransferDefaults, GivenInputsReachTheCoreUnchanged) {
  RecordingPlanner planner;
  TestServer t(with_planner(planner.planner()));
  v1::PlanTransferRequest request = paper_plan_request(0.5);
  request.mutable_initial_orbit()->set_radius_km(6800.0);
  request.mutable_initial_orbit()->set_inclination_deg(51.6);
  request.mutable_target_orbit()->set_radius_km(26560.0);
  request.mutable_target_orbit()->set_inclination_deg(55.0);
  request.set_specific_impulse_s(3000.0);
  request.set_final_eccentricity_tolerance(0.001);
  request.set_history_step_s(600.0);
  request.set_first_burn_placement(v1::FIRST_BURN_PLACEMENT_END_AT_NODE_CROSSING);
  grpc::ClientContext context;
  v1::PlanTransferResponse response;
  ASSERT_TRUE(t.stub->PlanTransfer(&context, request, &response).ok());

  const std::vector<TransferRequest> requests = planner.requests();
  ASSERT_EQ(requests.size(), 1u);
  const TransferRequest& core = requests[0];
  EXPECT_EQ(core.initial_orbit.radius_km, 6800.0);
  EXPECT_EQ(core.initial_orbit.inclination_deg, 51.6);
  EXPECT_EQ(core.target_orbit.radius_km, 26560.0);
  EXPECT_EQ(core.target_orbit.inclination_deg, 55.0);
  EXPECT_EQ(core.specific_impulse_s, 3000.0);
  EXPECT_EQ(core.final_eccentricity_tolerance, 0.001);
  EXPECT_EQ(core.history_step_s, 600.0);
  EXPECT_EQ(core.options.first_burn_placement, FirstBurnPlacement::kEndAtNodeCrossing);
}

TEST(PlanTransferResponse, CarriesThePlanAndNamesTheServerInstance) {
  RecordingPlanner planner;
  TestServer t(with_planner(planner.planner()));
  grpc::ClientContext context;
  v1::PlanTransferResponse response;
  ASSERT_TRUE(t.stub->PlanTransfer(&context, paper_plan_request(4.0), &response).ok());
  EXPECT_EQ(response.transfer_time_s(), 250.0);
  EXPECT_EQ(response.effective_delta_v().total_mps(), 4.0);
  ASSERT_EQ(response.arcs_size(), 1);
  EXPECT_EQ(response.arcs(0).kind(), v1::ARC_KIND_RAISE_APOGEE);
  EXPECT_EQ(response.arcs(0).phase(), v1::PHASE_FIRST_BURN);
  EXPECT_EQ(response.served_by(), "test-instance");
}

TEST(PlanTransferErrors, PlannerFailuresMapToTheirStatusCodes) {
  const std::vector<std::pair<ErrorCode, grpc::StatusCode>> cases = {
      {ErrorCode::kNotConverged, grpc::StatusCode::FAILED_PRECONDITION},
      {ErrorCode::kBudgetExceeded, grpc::StatusCode::OUT_OF_RANGE}};
  for (const auto& [code, expected] : cases) {
    TestServer t(with_planner([code = code](const TransferRequest&, const CancelCheck&) {
      return Expected<TransferPlan>(Error{code, "the reason", {}});
    }));
    grpc::ClientContext context;
    v1::PlanTransferResponse response;
    const grpc::Status status = t.stub->PlanTransfer(&context, paper_plan_request(1.0), &response);
    EXPECT_EQ(status.error_code(), expected);
    EXPECT_NE(status.error_message().find("the reason"), std::string::npos);
  }
}

TEST(PlanTransferErrors, AnExceptionInThePlannerBecomesInternalNotACrash) {
  TestServer t(
      with_planner([](const TransferRequest&, const CancelCheck&) -> Expected<TransferPlan> {
        throw std::runtime_error("boom");
      }));
  grpc::ClientContext context;
  v1::PlanTransferResponse response;
  const grpc::Status status = t.stub->PlanTransfer(&context, paper_plan_request(1.0), &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INTERNAL);
  EXPECT_NE(status.error_message().find("boom"), std::string::npos);
}

std::vector<v1::SweepThrustLevelsResponse> read_all(
    grpc::ClientReader<v1::SweepThrustLevelsResponse>& reader) {
  std::vector<v1::SweepThrustLevelsResponse> out;
  v1::SweepThrustLevelsResponse response;
  while (reader.Read(&response)) out.push_back(response);
  return out;
}

TEST(SweepStreaming, EmptyLevelListSweepsThePapersEightLevelsInOrder) {
  RecordingPlanner planner;
  TestServer t(with_planner(planner.planner()));
  grpc::ClientContext context;
  auto reader = t.stub->SweepThrustLevels(&context, v1::SweepThrustLevelsRequest());
  const auto responses = read_all(*reader);
  ASSERT_TRUE(reader->Finish().ok());

  ASSERT_EQ(responses.size(), std::size(kPaperThrustLevelsNPerKg));
  for (std::size_t i = 0; i < responses.size(); ++i) {
    EXPECT_EQ(responses[i].level_index(), static_cast<int>(i));
    EXPECT_EQ(responses[i].thrust_to_mass_n_per_kg(), kPaperThrustLevelsNPerKg[i]);
    // The plan is the one computed for that level.
    EXPECT_EQ(responses[i].plan().transfer_time_s(), 1000.0 / kPaperThrustLevelsNPerKg[i]);
    EXPECT_EQ(responses[i].plan().served_by(), "test-instance");
  }
}

TEST(SweepStreaming, LevelsComeInRequestOrderAndCarryTheSharedInputs) {
  RecordingPlanner planner;
  TestServer t(with_planner(planner.planner()));
  v1::SweepThrustLevelsRequest request;
  for (const double level : {0.3, 30.0, 3.0, 3000.0, 0.03})
    request.add_thrust_to_mass_n_per_kg(level);
  request.mutable_target_orbit()->set_radius_km(26560.0);
  request.set_specific_impulse_s(450.0);
  grpc::ClientContext context;
  auto reader = t.stub->SweepThrustLevels(&context, request);
  const auto responses = read_all(*reader);
  ASSERT_TRUE(reader->Finish().ok());

  ASSERT_EQ(responses.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(responses[i].thrust_to_mass_n_per_kg(), request.thrust_to_mass_n_per_kg(i));
    EXPECT_EQ(responses[i].level_index(), i);
    EXPECT_EQ(responses[i].plan().transfer_time_s(), 1000.0 / request.thrust_to_mass_n_per_kg(i));
  }
  for (const TransferRequest& core : planner.requests()) {
    EXPECT_EQ(core.target_orbit.radius_km, 26560.0);
    EXPECT_EQ(core.specific_impulse_s, 450.0);
  }
}

TEST(SweepStreaming, EachLevelIsSentBeforeLaterLevelsFinish) {
  // Level 1 is held until the client has received level 0: the stream shows progress.
  HoldingPlanner planner([](const TransferRequest& r) { return r.thrust_to_mass_n_per_kg == 2.0; });
  TestServer t(with_planner(planner.planner()));
  v1::SweepThrustLevelsRequest request;
  request.add_thrust_to_mass_n_per_kg(1.0);
  request.add_thrust_to_mass_n_per_kg(2.0);
  grpc::ClientContext context;
  auto reader = t.stub->SweepThrustLevels(&context, request);
  v1::SweepThrustLevelsResponse response;
  ASSERT_TRUE(reader->Read(&response));
  EXPECT_EQ(response.level_index(), 0);
  // Level 1 may not have reached the planner yet when level 0 arrives (its worker starts it
  // when it can): wait for it, then it is still computing, held until the release.
  ASSERT_TRUE(planner.wait_entered(2));
  EXPECT_EQ(planner.running(), 1);
  planner.release();
  ASSERT_TRUE(reader->Read(&response));
  EXPECT_EQ(response.level_index(), 1);
  EXPECT_FALSE(reader->Read(&response));
  EXPECT_TRUE(reader->Finish().ok());
}

TEST(SweepStreaming, UsesSweepThreadsWorkersAtOnce) {
  HoldingPlanner planner;
  ServiceOptions options = with_planner(planner.planner());
  options.sweep_threads = 2;
  TestServer t(std::move(options));
  v1::SweepThrustLevelsRequest request;
  for (int i = 0; i < 4; ++i) request.add_thrust_to_mass_n_per_kg(1.0 + i);
  grpc::ClientContext context;
  auto reader = t.stub->SweepThrustLevels(&context, request);
  ASSERT_TRUE(planner.wait_entered(2));
  EXPECT_EQ(planner.running(), 2);
  planner.release();
  EXPECT_EQ(read_all(*reader).size(), 4u);
  EXPECT_TRUE(reader->Finish().ok());
}

TEST(SweepErrors, AFailingLevelEndsTheStreamWithItsStatusAndNamesIt) {
  TestServer t(with_planner([](const TransferRequest& r, const CancelCheck&) {
    if (r.thrust_to_mass_n_per_kg == 0.5) {
      return Expected<TransferPlan>(Error{ErrorCode::kNotConverged, "no root", {}});
    }
    return Expected<TransferPlan>(fake_plan(r));
  }));
  v1::SweepThrustLevelsRequest request;
  for (const double level : {5.0, 0.5, 50.0}) request.add_thrust_to_mass_n_per_kg(level);
  grpc::ClientContext context;
  auto reader = t.stub->SweepThrustLevels(&context, request);
  const auto responses = read_all(*reader);
  const grpc::Status status = reader->Finish();
  EXPECT_LE(responses.size(), 1u);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(status.error_message().find("thrust_to_mass_n_per_kg[1]"), std::string::npos);
  EXPECT_NE(status.error_message().find("no root"), std::string::npos);
}

// Every one of `count` computations noticed it should stop and returned within kPromptStop
// of `since` (the deadline or the cancel).
void expect_stopped_promptly(const HoldingPlanner& planner, int count, Clock::time_point since) {
  EXPECT_EQ(planner.stopped_by_cancel(), count);
  EXPECT_LT(planner.last_exit() - since, kPromptStop);
}

TEST(Deadline, PlanStopsComputingPromptlyAfterTheDeadline) {
  HoldingPlanner planner;
  TestServer t(with_planner(planner.planner()));
  grpc::ClientContext context;
  const auto steady_deadline = Clock::now() + milliseconds(200);
  context.set_deadline(std::chrono::system_clock::now() + milliseconds(200));
  v1::PlanTransferResponse response;
  const grpc::Status status = t.stub->PlanTransfer(&context, paper_plan_request(1.0), &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  ASSERT_TRUE(planner.wait_all_exited(1));
  expect_stopped_promptly(planner, 1, steady_deadline);
}

TEST(Deadline, SweepStopsEveryWorkerPromptlyAfterTheDeadline) {
  HoldingPlanner planner;
  ServiceOptions options = with_planner(planner.planner());
  options.sweep_threads = 2;
  TestServer t(std::move(options));
  grpc::ClientContext context;
  const auto steady_deadline = Clock::now() + milliseconds(200);
  context.set_deadline(std::chrono::system_clock::now() + milliseconds(200));
  auto reader = t.stub->SweepThrustLevels(&context, v1::SweepThrustLevelsRequest());
  EXPECT_TRUE(read_all(*reader).empty());
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  ASSERT_TRUE(planner.wait_all_exited(2));
  EXPECT_EQ(planner.entered(), 2);  // the levels not yet started were never started
  expect_stopped_promptly(planner, 2, steady_deadline);
}

TEST(Cancellation, ClientCancelStopsThePlanPromptly) {
  HoldingPlanner planner;
  TestServer t(with_planner(planner.planner()));
  grpc::ClientContext context;
  auto call = std::async(std::launch::async, [&] {
    v1::PlanTransferResponse response;
    return t.stub->PlanTransfer(&context, paper_plan_request(1.0), &response);
  });
  ASSERT_TRUE(planner.wait_entered(1));
  const auto cancelled_at = Clock::now();
  context.TryCancel();
  EXPECT_EQ(call.get().error_code(), grpc::StatusCode::CANCELLED);
  ASSERT_TRUE(planner.wait_all_exited(1));
  expect_stopped_promptly(planner, 1, cancelled_at);
}

TEST(Cancellation, ClientCancelStopsEverySweepWorker) {
  HoldingPlanner planner;
  ServiceOptions options = with_planner(planner.planner());
  options.sweep_threads = 2;
  TestServer t(std::move(options));
  grpc::ClientContext context;
  auto reader = t.stub->SweepThrustLevels(&context, v1::SweepThrustLevelsRequest());
  ASSERT_TRUE(planner.wait_entered(2));
  const auto cancelled_at = Clock::now();
  context.TryCancel();
  read_all(*reader);
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  ASSERT_TRUE(planner.wait_all_exited(2));
  expect_stopped_promptly(planner, 2, cancelled_at);
}

TEST(Overload, CallsBeyondMaxConcurrentGetResourceExhaustedAndTheOthersFinish) {
  HoldingPlanner planner;
  ServiceOptions options = with_planner(planner.planner());
  options.max_concurrent = 2;
  TestServer t(std::move(options));
  auto plan = [&] {
    grpc::ClientContext context;
    v1::PlanTransferResponse response;
    return t.stub->PlanTransfer(&context, paper_plan_request(1.0), &response);
  };
  auto first = std::async(std::launch::async, plan);
  auto second = std::async(std::launch::async, plan);
  ASSERT_TRUE(planner.wait_entered(2));

  const grpc::Status third = plan();
  EXPECT_EQ(third.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  grpc::ClientContext sweep_context;
  auto sweep = t.stub->SweepThrustLevels(&sweep_context, v1::SweepThrustLevelsRequest());
  EXPECT_TRUE(read_all(*sweep).empty());
  EXPECT_EQ(sweep->Finish().error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(planner.entered(), 2);

  planner.release();
  EXPECT_TRUE(first.get().ok());
  EXPECT_TRUE(second.get().ok());
  EXPECT_TRUE(plan().ok());  // capacity is back
}

grpc::health::v1::HealthCheckResponse::ServingStatus health_of(grpc::Channel& channel,
                                                               const std::string& service) {
  auto stub = grpc::health::v1::Health::NewStub(
      std::shared_ptr<grpc::Channel>(&channel, [](grpc::Channel*) {}));
  grpc::ClientContext context;
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status = stub->Check(&context, request, &response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return response.status();
}

TEST(Health, ServerAndPlannerServiceReportServing) {
  RecordingPlanner planner;
  TestServer t(with_planner(planner.planner()));
  EXPECT_EQ(health_of(*t.channel, ""), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(health_of(*t.channel, "apsis.v1.TransferPlannerService"),
            grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST(Shutdown, CallInFlightFinishesWithinTheGraceWhileNewCallsAreRefused) {
  HoldingPlanner planner;
  TestServer t(with_planner(planner.planner()));
  auto health = grpc::health::v1::Health::NewStub(t.channel);
  grpc::ClientContext watch_context;
  auto watch = health->Watch(&watch_context, grpc::health::v1::HealthCheckRequest());
  grpc::health::v1::HealthCheckResponse health_update;
  ASSERT_TRUE(watch->Read(&health_update));
  EXPECT_EQ(health_update.status(), grpc::health::v1::HealthCheckResponse::SERVING);

  grpc::ClientContext context;
  auto in_flight = std::async(std::launch::async, [&] {
    v1::PlanTransferResponse response;
    return t.stub->PlanTransfer(&context, paper_plan_request(1.0), &response);
  });
  ASSERT_TRUE(planner.wait_entered(1));
  auto shutdown =
      std::async(std::launch::async, [&] { t.server->shutdown(std::chrono::seconds(30)); });

  // Health goes NOT_SERVING for watchers...
  ASSERT_TRUE(watch->Read(&health_update));
  EXPECT_EQ(health_update.status(), grpc::health::v1::HealthCheckResponse::NOT_SERVING);
  watch_context.TryCancel();
  // ... and, once shutdown has begun, a new connection is refused.
  const std::string address = t.server->address();
  grpc::StatusCode new_call = grpc::StatusCode::OK;
  const auto give_up = Clock::now() + kEventTimeout;
  while (new_call != grpc::StatusCode::UNAVAILABLE && Clock::now() < give_up) {
    auto fresh = grpc::CreateChannel(address, grpc::InsecureChannelCredentials());
    auto stub = grpc::health::v1::Health::NewStub(fresh);
    grpc::ClientContext check_context;
    check_context.set_deadline(std::chrono::system_clock::now() + milliseconds(500));
    grpc::health::v1::HealthCheckResponse response;
    new_call =
        stub->Check(&check_context, grpc::health::v1::HealthCheckRequest(), &response).error_code();
  }
  EXPECT_EQ(new_call, grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(planner.running(), 1);  // the call in flight is still being computed

  planner.release();
  EXPECT_TRUE(in_flight.get().ok());
  shutdown.get();
  EXPECT_EQ(planner.stopped_by_cancel(), 0);
}

TEST(Shutdown, CallStillRunningAtTheEndOfTheGraceIsCancelledAndStops) {
  HoldingPlanner planner;
  TestServer t(with_planner(planner.planner()));
  grpc::ClientContext context;
  auto in_flight = std::async(std::launch::async, [&] {
    v1::PlanTransferResponse response;
    return t.stub->PlanTransfer(&context, paper_plan_request(1.0), &response);
  });
  ASSERT_TRUE(planner.wait_entered(1));
  const auto grace = milliseconds(200);
  const auto grace_end = Clock::now() + grace;
  t.server->shutdown(grace);
  EXPECT_FALSE(in_flight.get().ok());
  ASSERT_TRUE(planner.wait_all_exited(1));
  expect_stopped_promptly(planner, 1, grace_end);
}

// ---- Flow control -----------------------------------------------------------------------------

// A planner whose plans carry `samples` history samples (a ~100-byte message each): a few levels
// fill the stream's flow-control window.
Planner dense_planner(std::atomic<int>* entered, int samples) {
  return [entered, samples](const TransferRequest& request, const CancelCheck&) {
    entered->fetch_add(1);
    TransferPlan plan = fake_plan(request);
    plan.history.resize(static_cast<std::size_t>(samples));
    for (int i = 0; i < samples; ++i) plan.history[static_cast<std::size_t>(i)].t_s = i;
    return Expected<TransferPlan>(std::move(plan));
  };
}

TEST(SweepFlowControl, AClientThatDoesNotReadHoldsAtMostTheBoundOfFinishedLevels) {
  constexpr int kHeldLevels = 3;
  std::atomic<int> entered{0};
  ServiceOptions options = with_planner(dense_planner(&entered, 20000));  // ~2 MB per level
  options.sweep_threads = 2;
  options.sweep_max_held_levels = kHeldLevels;
  const std::shared_ptr<WorkCounters> work = options.work;
  TestServer t(std::move(options));
  v1::SweepThrustLevelsRequest request;
  for (int i = 0; i < kMaxThrustLevelsPerSweep; ++i) request.add_thrust_to_mass_n_per_kg(1.0 + i);
  grpc::ClientContext context;
  auto reader = t.stub->SweepThrustLevels(&context, request);  // and never read
  // The workers run into the bound: the window of finished, unsent levels is full.
  ASSERT_TRUE(work->wait_for_sweep(
      [](const WorkCounters::SweepState& s) { return s.workers_waiting_for_reader > 0; },
      kEventTimeout));
  const int computed = entered.load();
  const WorkCounters::SweepState state = work->sweep();
  // Levels started <= levels written + the one being written + the bound; far from all 64.
  EXPECT_LE(computed, state.levels_written + 1 + kHeldLevels);
  EXPECT_LT(computed, kMaxThrustLevelsPerSweep / 2);
  EXPECT_LE(state.max_levels_held, kHeldLevels);
  context.TryCancel();
  v1::SweepThrustLevelsResponse response;
  while (reader->Read(&response)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_LE(work->sweep().max_levels_held, kHeldLevels);
}

TEST(SweepFlowControl, AReadingClientGetsEveryLevelInOrderThroughTheBound) {
  std::atomic<int> entered{0};
  ServiceOptions options = with_planner(dense_planner(&entered, 2000));
  options.sweep_threads = 2;
  options.sweep_max_held_levels = 1;  // tighter than the workers: still no deadlock
  const std::shared_ptr<WorkCounters> work = options.work;
  TestServer t(std::move(options));
  v1::SweepThrustLevelsRequest request;
  for (int i = 0; i < 16; ++i) request.add_thrust_to_mass_n_per_kg(1.0 + i);
  grpc::ClientContext context;
  auto reader = t.stub->SweepThrustLevels(&context, request);
  const auto responses = read_all(*reader);
  ASSERT_TRUE(reader->Finish().ok());
  ASSERT_EQ(responses.size(), 16u);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(responses[static_cast<std::size_t>(i)].level_index(), i);
  EXPECT_LE(work->sweep().max_levels_held, 1);
  EXPECT_EQ(work->sweep().levels_held, 0);
}

TEST(Deadline, SweepWorkersPollOnceAfterTheDeadlineAndStop) {
  // Work after the deadline, not wall time: each running level sees the deadline at its next
  // poll (the workers check it themselves) and returns; no poll after that, no level started.
  HoldingPlanner planner;
  ServiceOptions options = with_planner(planner.planner());
  options.sweep_threads = 2;
  const std::shared_ptr<WorkCounters> work = options.work;
  TestServer t(std::move(options));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + milliseconds(200));
  auto reader = t.stub->SweepThrustLevels(&context, v1::SweepThrustLevelsRequest());
  EXPECT_TRUE(read_all(*reader).empty());
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  ASSERT_TRUE(planner.wait_all_exited(2));
  EXPECT_EQ(planner.entered(), 2);
  EXPECT_EQ(planner.stopped_by_cancel(), 2);
  EXPECT_EQ(work->cancel_polls_after_stop.load(), 2);
}

}  // namespace
}  // namespace apsis::server::testing
