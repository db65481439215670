#include "test_support.hpp"

#include <grpcpp/support/error_details.h>

#include <cmath>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace apsis::server::testing {

TestServer::TestServer(ServiceOptions options) {
  ServerConfig config;
  config.listen_address = "127.0.0.1:0";
  config.service = std::move(options);
  server = ApsisServer::start(std::move(config));
  channel = grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials());
  stub = v1::TransferPlannerService::NewStub(channel);
}

TransferPlan fake_plan(const TransferRequest& request) {
  TransferPlan plan;
  plan.transfer_time_s = 1000.0 / request.thrust_to_mass_n_per_kg;
  plan.effective_delta_v.total_mps = request.thrust_to_mass_n_per_kg;
  Arc arc;
  arc.kind = ArcKind::kRaiseApogee;
  arc.phase = Phase::kFirstBurn;
  arc.duration_s = plan.transfer_time_s;
  plan.arcs.push_back(arc);
  return plan;
}

TransferPlan fake_plan_with_history(int arcs, int samples_per_arc) {
  TransferPlan plan;
  const double duration_s = samples_per_arc - 1.0;
  for (int j = 0; j < arcs; ++j) {
    Arc arc;
    arc.kind = ArcKind::kRecircularize;
    arc.phase = Phase::kRecircularization;
    arc.start_time_s = j * duration_s;
    arc.duration_s = duration_s;
    arc.start.elements = Equinoctial{42000.0, 0.01, 0.0, 0.0, 0.0, 0.0};
    arc.end.elements = arc.start.elements;
    plan.arcs.push_back(arc);
    for (int i = 1; i + 1 < samples_per_arc; ++i) {
      HistorySample s;
      s.t_s = arc.start_time_s + i;
      s.arc_index = j;
      s.eccentricity = 0.01 + 1e-3 * std::sin(s.t_s / 50.0);
      s.thrusting = true;
      plan.history.push_back(s);
    }
  }
  plan.transfer_time_s = arcs * duration_s;
  return plan;
}

Planner RecordingPlanner::planner() {
  return [this](const TransferRequest& request, const CancelCheck&) -> Expected<TransferPlan> {
    std::lock_guard lock(mutex_);
    requests_.push_back(request);
    return fake_plan(request);
  };
}

std::vector<TransferRequest> RecordingPlanner::requests() const {
  std::lock_guard lock(mutex_);
  return requests_;
}

HoldingPlanner::HoldingPlanner(std::function<bool(const TransferRequest&)> hold)
    : hold_(std::move(hold)) {}

Planner HoldingPlanner::planner() {
  return [this](const TransferRequest& request,
                const CancelCheck& cancelled) -> Expected<TransferPlan> {
    std::unique_lock lock(mutex_);
    ++entered_;
    ++running_;
    changed_.notify_all();
    bool was_cancelled = false;
    if (!hold_ || hold_(request)) {
      // Poll the cancel check as core does while integrating; the wait ends early on release().
      while (!released_) {
        if (cancelled && cancelled()) {
          was_cancelled = true;
          break;
        }
        changed_.wait_for(lock, std::chrono::milliseconds(1));
      }
    }
    --running_;
    ++exited_;
    if (was_cancelled) ++stopped_by_cancel_;
    last_exit_ = Clock::now();
    changed_.notify_all();
    if (was_cancelled) return Error{ErrorCode::kCancelled, "cancelled", {}};
    return fake_plan(request);
  };
}

void HoldingPlanner::release() {
  std::lock_guard lock(mutex_);
  released_ = true;
  changed_.notify_all();
}

bool HoldingPlanner::wait_entered(int count) {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, kEventTimeout, [&] { return entered_ >= count; });
}

bool HoldingPlanner::wait_all_exited(int count) {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, kEventTimeout, [&] { return running_ == 0 && exited_ >= count; });
}

int HoldingPlanner::entered() const {
  std::lock_guard lock(mutex_);
  return entered_;
}
int HoldingPlanner::running() const {
  std::lock_guard lock(mutex_);
  return running_;
}
int HoldingPlanner::stopped_by_cancel() const {
  std::lock_guard lock(mutex_);
  return stopped_by_cancel_;
}
Clock::time_point HoldingPlanner::last_exit() const {
  std::lock_guard lock(mutex_);
  return last_exit_;
}

std::vector<std::string> bad_request_fields(const grpc::Status& status) {
  std::vector<std::string> fields;
  google::rpc::Status details;
  if (!grpc::ExtractErrorDetails(status, &details).ok()) return fields;
  for (const auto& any : details.details()) {
    google::rpc::BadRequest bad_request;
    if (!any.UnpackTo(&bad_request)) continue;
    for (const auto& v : bad_request.field_violations()) fields.push_back(v.field());
  }
  return fields;
}

v1::PlanTransferRequest paper_plan_request(double thrust_to_mass_n_per_kg) {
  v1::PlanTransferRequest request;
  request.set_thrust_to_mass_n_per_kg(thrust_to_mass_n_per_kg);
  return request;
}

}  // namespace apsis::server::testing
