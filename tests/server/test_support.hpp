#pragma once

// Shared helpers for the service tests: a port-0 server in this process, and fake planners
// whose progress the tests can wait on (no sleeps as synchronisation).

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <vector>

#include "apsis/server/server.hpp"
#include "apsis/v1/transfer_planner.grpc.pb.h"

namespace apsis::server::testing {

using Clock = std::chrono::steady_clock;

// How long a test waits for something that should happen at once before it fails (generous:
// the machine is shared). Not a synchronisation delay: waits end as soon as the event occurs.
inline constexpr std::chrono::seconds kEventTimeout{20};

// A server on 127.0.0.1:0 with the given options, and a stub connected to it.
struct TestServer {
  explicit TestServer(ServiceOptions options);
  std::unique_ptr<ApsisServer> server;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::TransferPlannerService::Stub> stub;
};

// A plan whose content identifies its request: transfer_time_s = 1000 / T/m0 and one arc.
TransferPlan fake_plan(const TransferRequest& request);

// A plan of `arcs` recircularization burns of `samples_per_arc` one-second history samples each
// (a smooth e(t)): fits of any size, instantly, without the real planner.
TransferPlan fake_plan_with_history(int arcs, int samples_per_arc);

// A planner that records every request and returns fake_plan() at once.
class RecordingPlanner {
 public:
  Planner planner();
  std::vector<TransferRequest> requests() const;

 private:
  mutable std::mutex mutex_;
  std::vector<TransferRequest> requests_;
};

// A planner that, for the levels it is told to hold, computes "forever": it keeps polling the
// cancel check until core would be asked to stop, or until release(). Tests wait for it to be
// entered and to have exited, and see when it exited.
class HoldingPlanner {
 public:
  // `hold(request)` decides which requests are held; by default all are.
  explicit HoldingPlanner(std::function<bool(const TransferRequest&)> hold = {});
  Planner planner();

  // Lets every held computation (and every later one) finish normally.
  void release();
  // Waits until at least `count` computations have been entered; false on timeout.
  bool wait_entered(int count);
  // Waits until no computation is running and at least `count` have exited; false on timeout.
  bool wait_all_exited(int count);
  int entered() const;
  int running() const;
  // Computations that ended because the cancel check said so.
  int stopped_by_cancel() const;
  // When the last computation returned.
  Clock::time_point last_exit() const;

 private:
  std::function<bool(const TransferRequest&)> hold_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  bool released_ = false;
  int entered_ = 0;
  int exited_ = 0;
  int running_ = 0;
  int stopped_by_cancel_ = 0;
  Clock::time_point last_exit_{};
};

// grpc::Status -> the BadRequest field names in its details.
std::vector<std::string> bad_request_fields(const grpc::Status& status);

v1::PlanTransferRequest paper_plan_request(double thrust_to_mass_n_per_kg);

}  // namespace apsis::server::testing
