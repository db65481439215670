#pragma once

// The apsis.v1.TransferPlannerService handlers (synchronous gRPC API).
//
// Every call: validate every field (INVALID_ARGUMENT + BadRequest), take one of a bounded
// number of computation permits (RESOURCE_EXHAUSTED when none is free), run core on worker
// threads while the handler thread watches the call's cancellation and deadline, and stop the
// workers as soon as the call is over. One log line per call. The machinery they share is in
// server/src/call.hpp.

#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include "apsis/server/concurrency.hpp"
#include "apsis/server/logging.hpp"
#include "apsis/transfer.hpp"
#include "apsis/v1/transfer_planner.grpc.pb.h"

namespace apsis::server {

// The computation behind every method; core's plan_transfer, or a fake in tests.
using Planner = std::function<Expected<TransferPlan>(const TransferRequest&, const CancelCheck&)>;

struct ServiceOptions {
  // Calls computing at the same time (a sweep or a trade counts once); further calls get
  // RESOURCE_EXHAUSTED.
  int max_concurrent = 4;
  // Worker threads of one sweep or trade.
  int sweep_threads = 2;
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

  // Computations in flight now (for tests and diagnostics).
  int computations_in_flight() const { return limiter_.in_use(); }

 private:
  ServiceOptions options_;
  ConcurrencyLimiter limiter_;
};

}  // namespace apsis::server
