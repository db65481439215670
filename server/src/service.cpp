#include "apsis/server/service.hpp"

#include <absl/status/status.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "apsis/server/conversion.hpp"
#include "apsis/server/status.hpp"
#include "apsis/server/validation.hpp"

namespace apsis::server {
namespace {

using Clock = std::chrono::steady_clock;

// What one level's computation produced.
struct Outcome {
  std::optional<Expected<TransferPlan>> result;
  std::string internal_error;  // the planner threw (non-empty = failed that way)
};

// Runs the planner for a list of requests on a few worker threads. The workers only ever look
// at an atomic stop flag (set by stop()); the call's handler thread watches the gRPC context
// and calls stop(). The destructor stops and joins every worker, so no computation outlives
// the call.
class Computation {
 public:
  Computation(const Planner& planner, std::vector<TransferRequest> requests, int threads)
      : planner_(planner), requests_(std::move(requests)), outcomes_(requests_.size()) {
    const int workers = std::min(std::max(threads, 1), static_cast<int>(requests_.size()));
    workers_.reserve(static_cast<std::size_t>(workers));
    for (int i = 0; i < workers; ++i) workers_.emplace_back([this] { work(); });
  }
  ~Computation() {
    stop(StopCause::kClientCancelled);
    for (std::thread& t : workers_) t.join();
  }
  Computation(const Computation&) = delete;
  Computation& operator=(const Computation&) = delete;

  // Asks every worker to stop; the first cause is kept.
  void stop(StopCause cause) {
    {
      std::lock_guard lock(mutex_);
      if (cause_ == StopCause::kNone) cause_ = cause;
    }
    stopped_.store(true, std::memory_order_relaxed);
  }
  StopCause cause() const {
    std::lock_guard lock(mutex_);
    return cause_;
  }
  // The first level that failed other than by being stopped.
  std::optional<std::size_t> first_failure() const {
    std::lock_guard lock(mutex_);
    return first_failure_;
  }

  // Waits up to `timeout` for level `index`; moves its outcome out when it is ready.
  std::optional<Outcome> wait_for(std::size_t index, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    if (!ready(index) && !done_.wait_for(lock, timeout, [&] { return ready(index); })) {
      return std::nullopt;
    }
    return std::exchange(outcomes_[index], Outcome{});
  }

  // A failed level's outcome, kept for reporting after the others were stopped.
  const Outcome& failure_outcome() const { return failure_; }

 private:
  bool ready(std::size_t index) const {
    return outcomes_[index].result.has_value() || !outcomes_[index].internal_error.empty();
  }

  void work() {
    const CancelCheck cancelled = [this] { return stopped_.load(std::memory_order_relaxed); };
    for (;;) {
      const std::size_t index = next_.fetch_add(1);
      if (index >= requests_.size() || stopped_.load(std::memory_order_relaxed)) {
        // Levels never started count as stopped.
        for (std::size_t i = index; i < requests_.size(); i = next_.fetch_add(1)) {
          store(i, Outcome{Error{ErrorCode::kCancelled, "not started", {}}, {}});
        }
        return;
      }
      Outcome outcome;
      try {
        outcome.result = planner_(requests_[index], cancelled);
      } catch (const std::exception& e) {
        outcome.internal_error = std::string("planner failed: ") + e.what();
      } catch (...) {
        outcome.internal_error = "planner failed";
      }
      store(index, std::move(outcome));
    }
  }

  void store(std::size_t index, Outcome outcome) {
    const bool failed =
        !outcome.internal_error.empty() ||
        (!outcome.result->ok() && outcome.result->error().code != ErrorCode::kCancelled);
    {
      std::lock_guard lock(mutex_);
      if (failed && !first_failure_) {
        first_failure_ = index;
        failure_ = outcome;
      }
      outcomes_[index] = std::move(outcome);
    }
    if (failed) stop(StopCause::kSiblingFailed);
    done_.notify_all();
  }

  const Planner& planner_;
  const std::vector<TransferRequest> requests_;
  std::atomic<std::size_t> next_{0};
  std::atomic<bool> stopped_{false};
  mutable std::mutex mutex_;
  std::condition_variable done_;
  std::vector<Outcome> outcomes_;
  StopCause cause_ = StopCause::kNone;
  std::optional<std::size_t> first_failure_;
  Outcome failure_;
  std::vector<std::thread> workers_;
};

// Why the call should stop now, if it should.
StopCause poll_context(grpc::ServerContext* context) {
  if (std::chrono::system_clock::now() >= context->deadline()) return StopCause::kDeadline;
  if (context->IsCancelled()) return StopCause::kClientCancelled;
  return StopCause::kNone;
}

// Waits for level `index`, stopping the computation when the call is cancelled or its deadline
// passes (the level then comes back as kCancelled, promptly).
Outcome await_level(grpc::ServerContext* context, Computation& computation, std::size_t index,
                    std::chrono::milliseconds poll_interval) {
  for (;;) {
    if (std::optional<Outcome> outcome = computation.wait_for(index, poll_interval)) {
      return std::move(*outcome);
    }
    if (const StopCause cause = poll_context(context); cause != StopCause::kNone) {
      computation.stop(cause);
    }
  }
}

// The status of a failed outcome; `level` prefixes the message in a sweep.
grpc::Status failure_status(const Outcome& outcome, StopCause cause, const std::string& level) {
  const std::string prefix = level.empty() ? "" : level + ": ";
  if (!outcome.internal_error.empty()) {
    return grpc::Status(grpc::StatusCode::INTERNAL, prefix + outcome.internal_error);
  }
  Error error = outcome.result->error();
  error.message = prefix + error.message;
  return to_grpc_status(error, cause);
}

std::string level_name(std::size_t index, double thrust_to_mass_n_per_kg) {
  char buffer[128];
  std::snprintf(buffer, sizeof buffer, "thrust_to_mass_n_per_kg[%zu] = %g N/kg", index,
                thrust_to_mass_n_per_kg);
  return buffer;
}

grpc::Status busy_status(int limit) {
  return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                      "server busy: " + std::to_string(limit) +
                          " computations already in flight (--max-concurrent); retry later");
}

template <typename Message>
void add_orbit_inputs(const Message& request, LogLine* line) {
  const TransferRequest defaults;
  line->add("initial_radius_km", request.has_initial_orbit() ? request.initial_orbit().radius_km()
                                                             : defaults.initial_orbit.radius_km);
  line->add("initial_inclination_deg", request.has_initial_orbit()
                                           ? request.initial_orbit().inclination_deg()
                                           : defaults.initial_orbit.inclination_deg);
  line->add("target_radius_km", request.has_target_orbit() ? request.target_orbit().radius_km()
                                                           : defaults.target_orbit.radius_km);
  line->add("target_inclination_deg", request.has_target_orbit()
                                          ? request.target_orbit().inclination_deg()
                                          : defaults.target_orbit.inclination_deg);
  line->add("specific_impulse_s", request.specific_impulse_s());
  line->add("history_step_s", request.history_step_s());
}

// "INVALID_ARGUMENT" etc.: gRPC's codes are Abseil's status codes, value for value.
std::string status_code_name(grpc::StatusCode code) {
  return absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
}

// Runs `body` (which may throw) and logs one line with its status and duration.
template <typename Body>
grpc::Status run_logged(const ServiceOptions& options, grpc::ServerContext* context, LogLine line,
                        Body&& body) {
  const auto start = Clock::now();
  grpc::Status status;
  try {
    status = body();
  } catch (const std::exception& e) {
    status = grpc::Status(grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what());
  } catch (...) {
    status = grpc::Status(grpc::StatusCode::INTERNAL, "internal error");
  }
  const double duration_ms =
      std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  line.add("peer", context->peer())
      .add("duration_ms", duration_ms)
      .add("status", status_code_name(status.error_code()))
      .add("status_message", status.error_message());
  log_event(options.logger.get(), options.log_format,
            status.ok() ? spdlog::level::info : spdlog::level::warn, line);
  return status;
}

}  // namespace

std::string default_served_by() {
  if (const char* pod = std::getenv("POD_NAME"); pod != nullptr && *pod != '\0') return pod;
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  return std::string(host[0] != '\0' ? host : "unknown-host") + "/" + std::to_string(getpid());
}

TransferPlannerServiceImpl::TransferPlannerServiceImpl(ServiceOptions options)
    : options_(std::move(options)), limiter_(std::max(1, options_.max_concurrent)) {}

grpc::Status TransferPlannerServiceImpl::PlanTransfer(grpc::ServerContext* context,
                                                      const v1::PlanTransferRequest* request,
                                                      v1::PlanTransferResponse* response) {
  LogLine line("request");
  line.add("method", "PlanTransfer")
      .add("thrust_to_mass_n_per_kg", request->thrust_to_mass_n_per_kg());
  add_orbit_inputs(*request, &line);
  return run_logged(options_, context, std::move(line), [&]() -> grpc::Status {
    if (auto violations = validate_plan(*request); !violations.empty()) {
      return invalid_argument_status(std::move(violations));
    }
    const auto permit = limiter_.try_acquire();
    if (!permit) return busy_status(limiter_.limit());
    Computation computation(options_.planner, {to_core(*request)}, 1);
    Outcome outcome = await_level(context, computation, 0, options_.cancel_poll_interval);
    if (!outcome.internal_error.empty() || !outcome.result->ok()) {
      return failure_status(outcome, computation.cause(), "");
    }
    to_proto(outcome.result->value(), options_.served_by, response);
    return grpc::Status::OK;
  });
}

grpc::Status TransferPlannerServiceImpl::SweepThrustLevels(
    grpc::ServerContext* context, const v1::SweepThrustLevelsRequest* request,
    grpc::ServerWriter<v1::SweepThrustLevelsResponse>* writer) {
  const std::vector<double> levels = thrust_levels(*request);
  LogLine line("request");
  line.add("method", "SweepThrustLevels")
      .add("level_count", static_cast<std::int64_t>(levels.size()));
  add_orbit_inputs(*request, &line);
  return run_logged(options_, context, std::move(line), [&]() -> grpc::Status {
    if (auto violations = validate_sweep(*request); !violations.empty()) {
      return invalid_argument_status(std::move(violations));
    }
    const auto permit = limiter_.try_acquire();
    if (!permit) return busy_status(limiter_.limit());

    std::vector<TransferRequest> requests;
    const TransferRequest base = to_core_base(*request);
    for (const double level : levels) {
      requests.push_back(base);
      requests.back().thrust_to_mass_n_per_kg = level;
    }
    Computation computation(options_.planner, std::move(requests), options_.sweep_threads);
    for (std::size_t i = 0; i < levels.size(); ++i) {
      Outcome outcome = await_level(context, computation, i, options_.cancel_poll_interval);
      if (!outcome.internal_error.empty() || !outcome.result->ok()) {
        if (const auto failed = computation.first_failure()) {
          return failure_status(computation.failure_outcome(), computation.cause(),
                                level_name(*failed, levels[*failed]));
        }
        return failure_status(outcome, computation.cause(), level_name(i, levels[i]));
      }
      v1::SweepThrustLevelsResponse response;
      response.set_thrust_to_mass_n_per_kg(levels[i]);
      response.set_level_index(static_cast<int>(i));
      to_proto(outcome.result->value(), options_.served_by, response.mutable_plan());
      outcome = Outcome{};  // release the plan before the (possibly slow) write
      if (!writer->Write(response)) {
        computation.stop(StopCause::kClientCancelled);
        return grpc::Status(grpc::StatusCode::CANCELLED, "client went away during the sweep");
      }
    }
    return grpc::Status::OK;
  });
}

}  // namespace apsis::server
