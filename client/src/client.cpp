#include "apsis/client/client.hpp"

#include <grpcpp/client_context.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "apsis/client/format.hpp"
#include "apsis/client/request.hpp"

namespace apsis::client {
namespace {
// How long a fan-out without --timeout waits for a first backend to connect before calling
// anyway. It returns as soon as every backend has failed to connect.
constexpr std::chrono::seconds kConnectWaitWithoutDeadline{20};
}  // namespace

Client::Client(std::shared_ptr<grpc::Channel> channel, const CallOptions& options)
    : channel_(std::move(channel)), planner_(apsis::v1::TransferPlannerService::NewStub(channel_)) {
  if (options.timeout) deadline_ = std::chrono::system_clock::now() + *options.timeout;
}

void Client::prepare(grpc::ClientContext* context) const {
  if (deadline_) context->set_deadline(*deadline_);
}

grpc::Status Client::plan(const apsis::v1::PlanTransferRequest& request,
                          apsis::v1::PlanTransferResponse* response) {
  grpc::ClientContext context;
  prepare(&context);
  return planner_->PlanTransfer(&context, request, response);
}

grpc::Status Client::fit(const apsis::v1::FitControlHistoryRequest& request,
                         apsis::v1::FitControlHistoryResponse* response) {
  grpc::ClientContext context;
  prepare(&context);
  return planner_->FitControlHistory(&context, request, response);
}

grpc::Status Client::export_trajectory(const apsis::v1::ExportTrajectoryRequest& request,
                                       apsis::v1::ExportTrajectoryResponse* response) {
  grpc::ClientContext context;
  prepare(&context);
  return planner_->ExportTrajectory(&context, request, response);
}

grpc::Status Client::sweep(const apsis::v1::SweepThrustLevelsRequest& request,
                           const LevelSink& sink) {
  grpc::ClientContext context;
  prepare(&context);
  auto reader = planner_->SweepThrustLevels(&context, request);
  apsis::v1::SweepThrustLevelsResponse level;
  while (reader->Read(&level)) sink(level);
  return reader->Finish();
}

grpc::Status Client::trade(const apsis::v1::TradePropellantAgainstTimeRequest& request,
                           const TradePointSink& sink) {
  grpc::ClientContext context;
  prepare(&context);
  auto reader = planner_->TradePropellantAgainstTime(&context, request);
  apsis::v1::TradePropellantAgainstTimeResponse point;
  while (reader->Read(&point)) sink(point);
  return reader->Finish();
}

grpc::Status Client::sweep_fan_out(const apsis::v1::SweepThrustLevelsRequest& request,
                                   int concurrent_calls, const LevelSink& sink) {
  const std::vector<double> levels = sweep_levels(request);
  // Round-robin places calls only on connected backends: start connecting to all of them and
  // wait for the first, so that the calls do not fail or queue while nothing is connected. (A
  // backend still connecting joins the rotation as soon as it is ready.)
  wait_until_connected_or_failed();
  std::atomic<std::size_t> next_level{0};
  std::mutex mutex;  // guards everything below and serializes `sink`
  grpc::Status first_failure;
  bool failed = false;
  std::set<grpc::ClientContext*> running;

  const auto worker = [&] {
    for (;;) {
      const std::size_t index = next_level.fetch_add(1);
      if (index >= levels.size()) return;
      grpc::ClientContext context;
      prepare(&context);
      {
        std::lock_guard lock(mutex);
        if (failed) return;
        running.insert(&context);
      }
      apsis::v1::PlanTransferResponse plan;
      const grpc::Status status =
          planner_->PlanTransfer(&context, plan_request_for_level(request, levels[index]), &plan);
      std::lock_guard lock(mutex);
      running.erase(&context);
      if (failed) return;
      if (!status.ok()) {
        failed = true;
        first_failure = grpc::Status(status.error_code(),
                                     "level " + std::to_string(index) +
                                         " (T/m0 = " + format_thrust_level(levels[index]) +
                                         " N/kg): " + status.error_message(),
                                     status.error_details());
        for (auto* other : running) other->TryCancel();
        return;
      }
      apsis::v1::SweepThrustLevelsResponse level;
      level.set_thrust_to_mass_n_per_kg(levels[index]);
      level.set_level_index(static_cast<int>(index));
      *level.mutable_plan() = std::move(plan);
      sink(level);
    }
  };

  const auto thread_count =
      std::clamp<std::size_t>(static_cast<std::size_t>(std::max(concurrent_calls, 1)), 1,
                              std::max<std::size_t>(levels.size(), 1));
  std::vector<std::thread> threads;
  threads.reserve(thread_count);
  for (std::size_t i = 0; i < thread_count; ++i) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  return failed ? first_failure : grpc::Status::OK;
}

void Client::wait_until_connected_or_failed() const {
  const auto deadline =
      deadline_.value_or(std::chrono::system_clock::now() + kConnectWaitWithoutDeadline);
  auto state = channel_->GetState(/*try_to_connect=*/true);
  while (state == GRPC_CHANNEL_IDLE || state == GRPC_CHANNEL_CONNECTING) {
    if (!channel_->WaitForStateChange(state, deadline)) return;
    state = channel_->GetState(/*try_to_connect=*/true);
  }
}

grpc::Status Client::health(const std::string& service,
                            grpc::health::v1::HealthCheckResponse* response) {
  auto stub = grpc::health::v1::Health::NewStub(channel_);
  grpc::ClientContext context;
  prepare(&context);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  return stub->Check(&context, request, response);
}

}  // namespace apsis::client
