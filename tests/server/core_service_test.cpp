// The service with the real planner (apsis::plan_transfer): the sweep's plans are exactly the
// single plans, history comes through, and real computations stop at the deadline.

#include <gtest/gtest.h>

#include <mutex>

#include "apsis/server/validation.hpp"
#include "test_support.hpp"

namespace apsis::server::testing {
namespace {

using std::chrono::milliseconds;

// See service_test.cpp: the bound on how long a stopped computation may run on. Core polls
// its cancel check every few hundred integration steps (well under a millisecond each).
constexpr milliseconds kPromptStop{500};

v1::PlanTransferResponse plan(TestServer& t, v1::PlanTransferRequest request) {
  grpc::ClientContext context;
  v1::PlanTransferResponse response;
  const grpc::Status status = t.stub->PlanTransfer(&context, request, &response);
  EXPECT_TRUE(status.ok()) << status.error_message();
  return response;
}

TEST(RealPlanner, SweepLevelsEqualTheSinglePlansAtTheSameLevels) {
  TestServer t(ServiceOptions{});
  v1::SweepThrustLevelsRequest request;
  for (const double level : {1e5, 10.0}) request.add_thrust_to_mass_n_per_kg(level);
  grpc::ClientContext context;
  auto reader = t.stub->SweepThrustLevels(&context, request);
  std::vector<v1::SweepThrustLevelsResponse> responses;
  v1::SweepThrustLevelsResponse response;
  while (reader->Read(&response)) responses.push_back(response);
  const grpc::Status status = reader->Finish();
  ASSERT_TRUE(status.ok()) << status.error_message();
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
  // The slowest valid input, 1e-3 N/kg (thousands of revolutions), at the most levels a sweep
  // may have: seconds of work for the 2 workers; the deadline is 300 ms.
  std::mutex mutex;
  int finished = 0;
  int cancelled_count = 0;
  Clock::time_point last_return{};
  ServiceOptions options;
  options.sweep_threads = 2;
  options.planner = [&](const TransferRequest& r, const CancelCheck& cancelled) {
    auto result = plan_transfer(r, cancelled);
    std::lock_guard lock(mutex);
    ++finished;
    if (!result.ok() && result.error().code == ErrorCode::kCancelled) ++cancelled_count;
    last_return = Clock::now();
    return result;
  };
  TestServer t(std::move(options));
  v1::SweepThrustLevelsRequest request;
  for (int i = 0; i < kMaxThrustLevelsPerSweep; ++i) {
    request.add_thrust_to_mass_n_per_kg(kMinThrustToMassNPerKg);
  }
  grpc::ClientContext context;
  const auto steady_deadline = Clock::now() + milliseconds(300);
  context.set_deadline(std::chrono::system_clock::now() + milliseconds(300));
  auto reader = t.stub->SweepThrustLevels(&context, request);
  v1::SweepThrustLevelsResponse response;
  int received = 0;
  while (reader->Read(&response)) ++received;
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  // The handler joins its workers before the call ends on the server, so once the server has
  // shut down every computation has returned.
  t.server->shutdown(milliseconds(0));
  std::lock_guard lock(mutex);
  EXPECT_LT(finished, kMaxThrustLevelsPerSweep);  // the later levels were never started
  EXPECT_GE(cancelled_count, 1);                  // the running ones were stopped, not finished
  EXPECT_LT(last_return - steady_deadline, kPromptStop);
}

}  // namespace
}  // namespace apsis::server::testing
