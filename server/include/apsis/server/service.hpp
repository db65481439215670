#pragma once

// The apsis.v1.TransferPlannerService handlers (synchronous gRPC API).
//
// Every call: validate every field (INVALID_ARGUMENT + BadRequest), take one of a bounded
// number of computation permits (RESOURCE_EXHAUSTED when none is free), run core on worker
// threads while the handler thread watches the call's cancellation and deadline, and stop the
// workers as soon as the call is over. One log line per call. The machinery they share is in
// server/src/call.hpp.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "apsis/server/concurrency.hpp"
#include "apsis/fit.hpp"
#include "apsis/server/logging.hpp"
#include "apsis/transfer.hpp"
#include "apsis/v1/transfer_planner.grpc.pb.h"

namespace apsis::server {

// The computation behind every method; core's plan_transfer, or a fake in tests.
using Planner = std::function<Expected<TransferPlan>(const TransferRequest&, const CancelCheck&)>;
// A planner that hands the history to a sink as it computes it (StreamTrajectory).
using StreamingPlanner =
    std::function<Expected<TransferPlan>(const TransferRequest&, const CancelCheck&, HistorySink&)>;

// Work the service's computations did, counted as it is done, service-wide (for diagnostics,
// metrics and tests). "after_stop": counted once the call's stop signal was set (its deadline
// passed, the client cancelled, the server shut down, or a sibling level failed): the measure of
// how promptly a computation stops, in work instead of wall time.
//
// Units: a cancel poll is one call of a computation's CancelCheck (core's phase engine polls
// every 16 integrator steps, so a plan that polls once after its stop signal integrated at most
// 16 steps after it); fit work is samples × coefficients² per least-squares solve (FitBudget);
// replay steps are integrator steps tried.
class WorkCounters {
 public:
  std::atomic<std::int64_t> cancel_polls{0};
  std::atomic<std::int64_t> cancel_polls_after_stop{0};
  std::atomic<std::int64_t> fit_solves{0};
  std::atomic<std::int64_t> fit_solves_after_stop{0};
  std::atomic<std::int64_t> fit_work{0};
  std::atomic<std::int64_t> fit_work_after_stop{0};
  std::atomic<std::int64_t> replay_steps{0};
  std::atomic<std::int64_t> replay_steps_after_stop{0};
  // Every plan a computation finished (PlanningWork of core's TransferPlan).
  std::atomic<std::int64_t> planner_plans{0};
  std::atomic<std::int64_t> planner_integrator_steps{0};
  std::atomic<double> planner_revolutions{0.0};
  void add_plan(const PlanningWork& plan) {
    planner_plans.fetch_add(1, std::memory_order_relaxed);
    planner_integrator_steps.fetch_add(plan.integrator_steps, std::memory_order_relaxed);
    planner_revolutions.fetch_add(plan.revolutions, std::memory_order_relaxed);
  }

  // Sweeps: finished levels held by the server (computed, not yet handed to gRPC) now, the most
  // ever held by one sweep, levels written, and workers waiting for the reader.
  struct SweepState {
    int levels_held = 0;
    int max_levels_held = 0;
    std::int64_t levels_written = 0;
    int workers_waiting_for_reader = 0;
  };
  void update_sweep(const std::function<void(SweepState&)>& change) {
    {
      std::lock_guard lock(mutex_);
      change(sweep_);
    }
    changed_.notify_all();
  }
  SweepState sweep() const {
    std::lock_guard lock(mutex_);
    return sweep_;
  }
  // Waits until `condition(sweep())` holds; false on timeout.
  template <typename Rep, typename Period>
  bool wait_for_sweep(const std::function<bool(const SweepState&)>& condition,
                      std::chrono::duration<Rep, Period> timeout) const {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return condition(sweep_); });
  }

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  SweepState sweep_;
};

// How many finished levels one sweep may hold while its reader is slow: workers start a level
// only while fewer than this many levels are computed or computing and not yet sent, so a client
// that stops reading holds at most this many plans in the server (plus the one being written).
inline constexpr int kDefaultSweepMaxHeldLevels = 4;

struct ServiceOptions {
  // Calls computing at the same time (a sweep or a trade counts once); further calls get
  // RESOURCE_EXHAUSTED.
  int max_concurrent = 4;
  // Worker threads of one sweep or trade.
  int sweep_threads = 2;
  // Flow control of a sweep (see kDefaultSweepMaxHeldLevels); at least 1.
  int sweep_max_held_levels = kDefaultSweepMaxHeldLevels;
  // Work budget of one FitControlHistory call (apsis/fit.hpp): over it, OUT_OF_RANGE before the
  // solve that would exceed it.
  FitBudget fit_budget = service_fit_budget();
  // Where the computations count their work; never null.
  std::shared_ptr<WorkCounters> work = std::make_shared<WorkCounters>();
  // Put into every PlanTransferResponse.served_by.
  std::string served_by;
  // Where the per-call lines go; null = nowhere.
  std::shared_ptr<spdlog::logger> logger;
  LogFormat log_format = LogFormat::kText;
  // How often the handler checks the call's cancellation and deadline while core computes:
  // the bound on how late a computation notices it should stop (plus core's own check period).
  std::chrono::milliseconds cancel_poll_interval{10};
  Planner planner = [](const TransferRequest& request, const CancelCheck& cancelled) {
    return plan_transfer(request, cancelled);
  };
  StreamingPlanner streaming_planner = [](const TransferRequest& request,
                                          const CancelCheck& cancelled, HistorySink& sink) {
    return plan_transfer(request, cancelled, sink);
  };
  // Chunks of a StreamTrajectory call converted and waiting for the writer: with the chunk
  // being filled and the one being written, what a stream holds however long its history.
  int stream_queued_chunks = 2;
};

// "host/pid", or $POD_NAME when set.
std::string default_served_by();

class TransferPlannerServiceImpl final : public v1::TransferPlannerService::Service {
 public:
  explicit TransferPlannerServiceImpl(ServiceOptions options);

  grpc::Status PlanTransfer(grpc::ServerContext* context, const v1::PlanTransferRequest* request,
                            v1::PlanTransferResponse* response) override;
  grpc::Status SweepThrustLevels(
      grpc::ServerContext* context, const v1::SweepThrustLevelsRequest* request,
      grpc::ServerWriter<v1::SweepThrustLevelsResponse>* writer) override;

  grpc::Status FitControlHistory(grpc::ServerContext* context,
                                 const v1::FitControlHistoryRequest* request,
                                 v1::FitControlHistoryResponse* response) override;

  // The minimum-propellant plan under several transfer-time limits (trade_service.cpp).
  grpc::Status TradePropellantAgainstTime(
      grpc::ServerContext* context, const v1::TradePropellantAgainstTimeRequest* request,
      grpc::ServerWriter<v1::TradePropellantAgainstTimeResponse>* writer) override;

  // A plan's history as EME2000 states and steering, in chunks (trajectory_service.cpp).
  grpc::Status StreamTrajectory(grpc::ServerContext* context,
                                const v1::StreamTrajectoryRequest* request,
                                grpc::ServerWriter<v1::StreamTrajectoryResponse>* writer) override;

  // A plan as a CCSDS OEM/OCM, a GMAT script or CSV (trajectory_service.cpp).
  grpc::Status ExportTrajectory(grpc::ServerContext* context,
                                const v1::ExportTrajectoryRequest* request,
                                v1::ExportTrajectoryResponse* response) override;

  // Computations in flight now (for tests and diagnostics).
  int computations_in_flight() const { return limiter_.in_use(); }
  int computation_limit() const { return limiter_.limit(); }
  const WorkCounters& work() const { return *options_.work; }

 private:
  ServiceOptions options_;
  ConcurrencyLimiter limiter_;
};

}  // namespace apsis::server
