// TransferPlannerServiceImpl::FitControlHistory: plan, fit the selected phases, replay.

#include <absl/status/status.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>

#include "apsis/server/fit.hpp"
#include "apsis/server/service.hpp"
#include "apsis/server/status.hpp"

namespace apsis::server {
namespace {

using Clock = std::chrono::steady_clock;

// What the fit computation produced.
struct FitOutcome {
  std::optional<Error> error;
  std::string internal_error;  // something threw
  TransferPlan plan;
  std::vector<ArcFit> fits;
  std::optional<ReplayResult> replay;
};

// Plans, fits and (optionally) replays on one worker thread. The handler thread watches the
// call and calls stop(); the planner and the replay see it through their CancelCheck, the fit
// between stages. The destructor stops and joins, so nothing outlives the call.
class FitComputation {
 public:
  FitComputation(const Planner& planner, TransferRequest request, TransferFitOptions options,
                 bool replay)
      : worker_([this, &planner, request = std::move(request), options = std::move(options),
                 replay] { run(planner, request, options, replay); }) {}
  ~FitComputation() {
    stop(StopCause::kClientCancelled);
    worker_.join();
  }
  FitComputation(const FitComputation&) = delete;
  FitComputation& operator=(const FitComputation&) = delete;

  void stop(StopCause cause) {
    std::lock_guard lock(mutex_);
    if (cause_ == StopCause::kNone) cause_ = cause;
    stopped_.store(true, std::memory_order_relaxed);
  }
  StopCause cause() const {
    std::lock_guard lock(mutex_);
    return cause_;
  }
  // Waits up to `timeout` for the outcome.
  bool wait_for(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return done_cv_.wait_for(lock, timeout, [&] { return done_; });
  }
  FitOutcome& outcome() { return outcome_; }

 private:
  void run(const Planner& planner, const TransferRequest& request,
           const TransferFitOptions& options, bool replay) {
    FitOutcome outcome;
    try {
      compute(planner, request, options, replay, outcome);
    } catch (const std::exception& e) {
      outcome.internal_error = std::string("fit failed: ") + e.what();
    } catch (...) {
      outcome.internal_error = "fit failed";
    }
    std::lock_guard lock(mutex_);
    outcome_ = std::move(outcome);
    done_ = true;
    done_cv_.notify_all();
  }

  void compute(const Planner& planner, const TransferRequest& request,
               const TransferFitOptions& options, bool replay, FitOutcome& outcome) {
    const CancelCheck cancelled = [this] { return stopped_.load(std::memory_order_relaxed); };
    const Error stopped{ErrorCode::kCancelled, "stopped", {}};
    auto plan = planner(request, cancelled);
    if (!plan.ok()) {
      outcome.error = plan.error();
      return;
    }
    outcome.plan = std::move(*plan);
    if (cancelled()) {
      outcome.error = stopped;
      return;
    }
    if (replay) {
      ReplayOptions replay_options;
      replay_options.fits = options;
      auto result = replay_transfer(request, outcome.plan, replay_options, cancelled);
      if (!result.ok()) {
        outcome.error = map_fit_error(result.error());
        return;
      }
      outcome.fits = result->fits;
      outcome.replay = std::move(*result);
      return;
    }
    auto fits = fit_transfer(outcome.plan, options);
    if (!fits.ok()) {
      outcome.error = map_fit_error(fits.error());
      return;
    }
    outcome.fits = std::move(*fits);
  }

  mutable std::mutex mutex_;
  std::condition_variable done_cv_;
  bool done_ = false;
  std::atomic<bool> stopped_{false};
  StopCause cause_ = StopCause::kNone;
  FitOutcome outcome_;
  std::thread worker_;  // last: started once everything above exists
};

StopCause poll_fit_context(grpc::ServerContext* context) {
  if (std::chrono::system_clock::now() >= context->deadline()) return StopCause::kDeadline;
  if (context->IsCancelled()) return StopCause::kClientCancelled;
  return StopCause::kNone;
}

std::string phase_name(v1::FitPhase phase) { return v1::FitPhase_Name(phase); }

}  // namespace

grpc::Status TransferPlannerServiceImpl::FitControlHistory(
    grpc::ServerContext* context, const v1::FitControlHistoryRequest* request,
    v1::FitControlHistoryResponse* response) {
  const auto start = Clock::now();
  grpc::Status status;
  try {
    status = fit_control_history(context, *request, response);
  } catch (const std::exception& e) {
    status = grpc::Status(grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what());
  } catch (...) {
    status = grpc::Status(grpc::StatusCode::INTERNAL, "internal error");
  }
  LogLine line("request");
  line.add("method", "FitControlHistory")
      .add("thrust_to_mass_n_per_kg", request->transfer().thrust_to_mass_n_per_kg())
      .add("phase", phase_name(request->phase()))
      .add("replay", request->replay() ? "true" : "false")
      .add("peer", context->peer())
      .add("duration_ms", std::chrono::duration<double, std::milli>(Clock::now() - start).count())
      .add("status", absl::StatusCodeToString(static_cast<absl::StatusCode>(status.error_code())))
      .add("status_message", status.error_message());
  log_event(options_.logger.get(), options_.log_format,
            status.ok() ? spdlog::level::info : spdlog::level::warn, line);
  return status;
}

grpc::Status TransferPlannerServiceImpl::fit_control_history(
    grpc::ServerContext* context, const v1::FitControlHistoryRequest& request,
    v1::FitControlHistoryResponse* response) {
  if (auto violations = validate_fit_request(request); !violations.empty()) {
    return invalid_argument_status(std::move(violations));
  }
  const auto permit = limiter_.try_acquire();
  if (!permit) {
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        "server busy: " + std::to_string(limiter_.limit()) +
                            " computations already in flight (--max-concurrent); retry later");
  }
  const TransferRequest core = fit_transfer_request(request);
  FitComputation computation(options_.planner, core, fit_options(request), request.replay());
  while (!computation.wait_for(options_.cancel_poll_interval)) {
    if (const StopCause cause = poll_fit_context(context); cause != StopCause::kNone) {
      computation.stop(cause);
    }
  }
  FitOutcome& outcome = computation.outcome();
  if (!outcome.internal_error.empty()) {
    return grpc::Status(grpc::StatusCode::INTERNAL, outcome.internal_error);
  }
  if (outcome.error) return to_grpc_status(*outcome.error, computation.cause());
  to_proto(outcome.fits, outcome.plan, outcome.replay, request.include_samples(), response);
  response->set_history_step_s(core.history_step_s.value_or(0.0));
  response->set_served_by(options_.served_by);
  return grpc::Status::OK;
}

}  // namespace apsis::server
