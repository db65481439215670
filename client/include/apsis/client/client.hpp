#pragma once

// The calls the `apsis` command makes, with one deadline for the whole command.

#include <grpcpp/channel.h>
#include <grpcpp/support/status.h>

#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "apsis/v1/transfer_planner.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace apsis::client {

struct CallOptions {
  // Time allowed for everything the command does, from the Client's construction.
  std::optional<std::chrono::milliseconds> timeout;
};

// Receives sweep levels one at a time (never concurrently), as they arrive.
using LevelSink = std::function<void(const apsis::v1::SweepThrustLevelsResponse&)>;
// Receives trade points one at a time, in order, as they arrive.
using TradePointSink = std::function<void(const apsis::v1::TradePropellantAgainstTimeResponse&)>;

class Client {
 public:
  Client(std::shared_ptr<grpc::Channel> channel, const CallOptions& options);

  grpc::Status plan(const apsis::v1::PlanTransferRequest& request,
                    apsis::v1::PlanTransferResponse* response);

  grpc::Status fit(const apsis::v1::FitControlHistoryRequest& request,
                   apsis::v1::FitControlHistoryResponse* response);
  // One ExportTrajectory call (the channel has no receive-size limit: exports can exceed 4 MB).
  grpc::Status export_trajectory(const apsis::v1::ExportTrajectoryRequest& request,
                                 apsis::v1::ExportTrajectoryResponse* response);
  // One TradePropellantAgainstTime call; the points stream in order.
  grpc::Status trade(const apsis::v1::TradePropellantAgainstTimeRequest& request,
                     const TradePointSink& sink);

  // One SweepThrustLevels call; the server computes the levels and streams them in order.
  grpc::Status sweep(const apsis::v1::SweepThrustLevelsRequest& request, const LevelSink& sink);

  // The sweep spread over the channel's backends: one PlanTransfer call per level, at most
  // `concurrent_calls` at a time, each placed by the channel's round-robin policy. Levels reach
  // `sink` in completion order, with level_index set. The first failure cancels the calls
  // still running and is returned, its message prefixed with the level.
  grpc::Status sweep_fan_out(const apsis::v1::SweepThrustLevelsRequest& request,
                             int concurrent_calls, const LevelSink& sink);

  // grpc.health.v1.Health/Check for `service` ("" = the whole server).
  grpc::Status health(const std::string& service, grpc::health::v1::HealthCheckResponse* response);

 private:
  void prepare(grpc::ClientContext* context) const;
  // Until a backend is connected, every backend has failed, or the deadline passes.
  void wait_until_connected_or_failed() const;

  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<apsis::v1::TransferPlannerService::Stub> planner_;
  std::optional<std::chrono::system_clock::time_point> deadline_;
};

}  // namespace apsis::client
