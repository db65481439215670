#pragma once

// What every TransferPlannerService call shares, in one place: the jobs run on worker threads
// under one stop signal (Computation), the handler thread watching the call's cancellation and
// deadline (await_job), the busy status of the concurrency limit, the status of a failed job,
// and the per-call log line with its catch-all (run_logged). Private to server/src.

#include <grpcpp/server_context.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <variant>
#include <vector>

#include "apsis/error.hpp"
#include "apsis/server/logging.hpp"
#include "apsis/server/service.hpp"
#include "apsis/server/status.hpp"
#include "apsis/transfer.hpp"

namespace apsis::server::call {

using Clock = std::chrono::steady_clock;

// One unit of work of a call: it polls `cancelled` and returns kCancelled when asked to stop.
template <typename Result>
using Job = std::function<Expected<Result>(const CancelCheck& cancelled)>;

// What one job produced.
template <typename Result>
struct Outcome {
  std::optional<Expected<Result>> result;
  std::string internal_error;  // the job threw (non-empty = failed that way)

  [[nodiscard]] bool ok() const { return internal_error.empty() && result && result->ok(); }
  // The job's error, when it returned one (not when it threw).
  [[nodiscard]] const Error* error() const {
    return internal_error.empty() && result && !result->ok() ? &result->error() : nullptr;
  }
};

// Which failures of a job end the whole call (the other jobs are then stopped at once). A
// job stopped by the stop signal (kCancelled) never counts; a job that threw always does.
using EndsCall = bool (*)(const Error& error);
inline bool every_failure_ends_call(const Error& /*error*/) { return true; }

// A job that runs `planner` on `request`.
inline Job<TransferPlan> plan_job(const Planner& planner, TransferRequest request) {
  return [&planner, request = std::move(request)](const CancelCheck& cancelled) {
    return planner(request, cancelled);
  };
}

// The stop signal of one call, shared by its workers: a flag set by stop() (client cancel,
// shutdown, a failed sibling) and the call's deadline, which the workers check themselves at
// every poll, so a computation notices its deadline at its next poll, not at the handler's.
class StopSignal {
 public:
  explicit StopSignal(WorkCounters* work = nullptr) : work_(work) {}

  // Sets the flag; the first cause is kept.
  void stop(StopCause cause) {
    {
      std::lock_guard lock(mutex_);
      if (cause_ == StopCause::kNone) cause_ = cause;
    }
    stopped_.store(true, std::memory_order_relaxed);
  }
  void stop_at(std::optional<Clock::time_point> deadline) {
    if (deadline) deadline_ticks_.store(deadline->time_since_epoch().count());
  }
  // Whether the call should stop (no side effect): the flag or the deadline.
  [[nodiscard]] bool signalled() const {
    if (stopped_.load(std::memory_order_relaxed)) return true;
    const Clock::rep deadline = deadline_ticks_.load(std::memory_order_relaxed);
    return deadline != kNoDeadline && Clock::now().time_since_epoch().count() >= deadline;
  }
  // signalled(), and a passed deadline becomes the stop cause.
  [[nodiscard]] bool notice() {
    const bool stop_now = signalled();
    if (stop_now && !stopped_.load(std::memory_order_relaxed)) stop(StopCause::kDeadline);
    return stop_now;
  }
  // What a computation's CancelCheck does: counts the poll, notices the deadline.
  [[nodiscard]] bool poll() {
    const bool stop_now = notice();
    if (work_ != nullptr) {
      work_->cancel_polls.fetch_add(1, std::memory_order_relaxed);
      if (stop_now) work_->cancel_polls_after_stop.fetch_add(1, std::memory_order_relaxed);
    }
    return stop_now;
  }
  [[nodiscard]] StopCause cause() const {
    std::lock_guard lock(mutex_);
    return cause_;
  }
  [[nodiscard]] CancelCheck check() {
    return [this] { return poll(); };
  }

 private:
  static constexpr Clock::rep kNoDeadline = std::numeric_limits<Clock::rep>::max();
  WorkCounters* const work_;
  std::atomic<bool> stopped_{false};
  std::atomic<Clock::rep> deadline_ticks_{kNoDeadline};
  mutable std::mutex mutex_;
  StopCause cause_ = StopCause::kNone;
};

// The call's deadline on the steady clock; none when it has none.
std::optional<Clock::time_point> steady_deadline(const grpc::ServerContext* context);

struct ComputationSettings {
  int threads = 1;
  EndsCall ends_call = every_failure_ends_call;
  // Flow control (a sweep, whose handler takes the outcomes in order): job i starts only while
  // i < taken + max_unsent, so at most max_unsent jobs are computed or computing and not yet
  // taken by the handler. Empty: no limit.
  std::optional<int> max_unsent;
  // The stop signal, when the caller needs it too (to attribute work); made here otherwise.
  std::shared_ptr<StopSignal> signal;
  // Where polls and held levels are counted (may be null).
  WorkCounters* work = nullptr;
  // The call's deadline (steady_deadline()).
  std::optional<Clock::time_point> deadline;
};

// Runs jobs on a few worker threads. The workers only ever look at the stop signal (set by
// stop() or by the deadline); the call's handler thread watches the gRPC context and calls
// stop(). The destructor stops and joins every worker, so no computation outlives the call.
template <typename Result>
class Computation {
 public:
  Computation(std::vector<Job<Result>> jobs, int threads,
              EndsCall failure_ends_call = every_failure_ends_call)
      : Computation(std::move(jobs),
                    ComputationSettings{threads, failure_ends_call, {}, {}, {}, {}}) {}
  Computation(std::vector<Job<Result>> jobs, ComputationSettings settings)
      : jobs_(std::move(jobs)),
        outcomes_(jobs_.size()),
        ends_call_(settings.ends_call),
        max_unsent_(settings.max_unsent),
        work_(settings.work),
        signal_(settings.signal ? std::move(settings.signal)
                                : std::make_shared<StopSignal>(settings.work)) {
    signal_->stop_at(settings.deadline);
    const int workers = std::min(std::max(settings.threads, 1), static_cast<int>(jobs_.size()));
    workers_.reserve(static_cast<std::size_t>(std::max(workers, 0)));
    for (int i = 0; i < workers; ++i) workers_.emplace_back([this] { work(); });
  }
  ~Computation() {
    stop(StopCause::kClientCancelled);
    for (std::thread& t : workers_) t.join();
    if (max_unsent_ && work_ != nullptr && held_ > 0) {
      work_->update_sweep([held = held_](WorkCounters::SweepState& s) { s.levels_held -= held; });
    }
  }
  Computation(const Computation&) = delete;
  Computation& operator=(const Computation&) = delete;

  // Asks every worker to stop; the first cause is kept.
  void stop(StopCause cause) {
    signal_->stop(cause);
    {
      std::lock_guard lock(mutex_);  // no worker misses the wake-up between check and wait
    }
    room_.notify_all();
  }
  // The call's deadline: the workers stop at their next poll once it has passed.
  void stop_at(std::optional<Clock::time_point> deadline) { signal_->stop_at(deadline); }
  StopCause cause() const { return signal_->cause(); }
  // The first job whose failure ended the call.
  std::optional<std::size_t> first_failure() const {
    std::lock_guard lock(mutex_);
    return first_failure_;
  }
  // That job's outcome, kept for reporting after the others were stopped.
  const Outcome<Result>& failure_outcome() const { return failure_; }

  // Waits up to `timeout` for job `index`; moves its outcome out when it is ready.
  std::optional<Outcome<Result>> wait_for(std::size_t index, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    if (!ready(index) && !done_.wait_for(lock, timeout, [&] { return ready(index); })) {
      return std::nullopt;
    }
    Outcome<Result> out = std::exchange(outcomes_[index], Outcome<Result>{});
    taken_ = std::max(taken_, index + 1);
    const bool held = out.ok();
    held_ -= held ? 1 : 0;
    if (held && max_unsent_ && work_ != nullptr) {
      work_->update_sweep([](WorkCounters::SweepState& s) { --s.levels_held; });
    }
    lock.unlock();
    room_.notify_all();
    return out;
  }

 private:
  bool ready(std::size_t index) const {
    return outcomes_[index].result.has_value() || !outcomes_[index].internal_error.empty();
  }

  // Flow control: waits until job `index` may start; false when stopped meanwhile.
  bool wait_for_room(std::size_t index) {
    if (!max_unsent_) return true;
    const auto window = static_cast<std::size_t>(std::max(*max_unsent_, 1));
    std::unique_lock lock(mutex_);
    auto has_room = [&] { return signal_->signalled() || index < taken_ + window; };
    if (has_room()) return !signal_->notice();
    if (work_ != nullptr) {
      work_->update_sweep([](WorkCounters::SweepState& s) { ++s.workers_waiting_for_reader; });
    }
    room_.wait(lock, has_room);
    if (work_ != nullptr) {
      work_->update_sweep([](WorkCounters::SweepState& s) { --s.workers_waiting_for_reader; });
    }
    return !signal_->notice();
  }

  void work() {
    const CancelCheck cancelled = signal_->check();
    for (;;) {
      const std::size_t index = next_.fetch_add(1);
      if (index >= jobs_.size() || signal_->notice() || !wait_for_room(index)) {
        // Jobs never started count as stopped.
        for (std::size_t i = index; i < jobs_.size(); i = next_.fetch_add(1)) {
          store(i, Outcome<Result>{Error{ErrorCode::kCancelled, "not started", {}}, {}});
        }
        return;
      }
      Outcome<Result> outcome;
      try {
        outcome.result = jobs_[index](cancelled);
      } catch (const std::exception& e) {
        outcome.internal_error = std::string("computation failed: ") + e.what();
      } catch (...) {
        outcome.internal_error = "computation failed";
      }
      store(index, std::move(outcome));
    }
  }

  bool ends_call(const Outcome<Result>& outcome) const {
    if (!outcome.internal_error.empty()) return true;
    const Error* error = outcome.error();
    return error != nullptr && error->code != ErrorCode::kCancelled && ends_call_(*error);
  }

  void store(std::size_t index, Outcome<Result> outcome) {
    const bool failed = ends_call(outcome);
    const bool holds = outcome.ok();  // a finished level (stopped ones hold no plan)
    int max_held = 0;
    {
      std::lock_guard lock(mutex_);
      if (failed && !first_failure_) {
        first_failure_ = index;
        failure_ = outcome;
      }
      outcomes_[index] = std::move(outcome);
      held_ += holds ? 1 : 0;
      max_held = held_;
    }
    if (holds && max_unsent_ && work_ != nullptr) {
      work_->update_sweep([max_held](WorkCounters::SweepState& s) {
        ++s.levels_held;
        s.max_levels_held = std::max(s.max_levels_held, max_held);
      });
    }
    if (failed) stop(StopCause::kSiblingFailed);
    done_.notify_all();
  }

  const std::vector<Job<Result>> jobs_;
  std::atomic<std::size_t> next_{0};
  mutable std::mutex mutex_;
  std::condition_variable done_;
  std::condition_variable room_;
  std::vector<Outcome<Result>> outcomes_;
  const EndsCall ends_call_;
  const std::optional<int> max_unsent_;
  WorkCounters* const work_;
  const std::shared_ptr<StopSignal> signal_;
  std::size_t taken_ = 0;  // outcomes [0, taken_) handed to the handler (a sweep takes in order)
  int held_ = 0;           // finished (ok) outcomes stored and not yet taken
  std::optional<std::size_t> first_failure_;
  Outcome<Result> failure_;
  std::vector<std::thread> workers_;  // last: started once everything above exists
};

// Why the call should stop now, if it should.
StopCause poll_context(grpc::ServerContext* context);

// Waits for job `index`, stopping the computation when the call is cancelled or its deadline
// passes (the job then comes back as kCancelled, promptly). Also hands the call's deadline to
// the computation's stop signal, which its workers check at every poll.
template <typename Result>
Outcome<Result> await_job(grpc::ServerContext* context, Computation<Result>& computation,
                          std::size_t index, std::chrono::milliseconds poll_interval) {
  computation.stop_at(steady_deadline(context));
  for (;;) {
    if (std::optional<Outcome<Result>> outcome = computation.wait_for(index, poll_interval)) {
      return std::move(*outcome);
    }
    if (const StopCause cause = poll_context(context); cause != StopCause::kNone) {
      computation.stop(cause);
    }
  }
}

// One plan for a unary call: `request` planned on a worker under the call's stop signal while
// the handler thread watches the call. The status when it failed, else the plan.
inline std::variant<grpc::Status, TransferPlan> plan_for_call(grpc::ServerContext* context,
                                                              const ServiceOptions& options,
                                                              TransferRequest request);

// The status of a failed job (threw: INTERNAL; else to_grpc_status); a non-empty `what`
// prefixes the message ("thrust_to_mass_n_per_kg[7] = 0.01 N/kg: ...").
grpc::Status failure_status(const std::string& internal_error, const Error* error, StopCause cause,
                            const std::string& what);
template <typename Result>
grpc::Status failure_status(const Outcome<Result>& outcome, StopCause cause,
                            const std::string& what) {
  return failure_status(outcome.internal_error, outcome.error(), cause, what);
}

// RESOURCE_EXHAUSTED: `limit` computations are already in flight.
grpc::Status busy_status(int limit);

// "INVALID_ARGUMENT" etc.
std::string status_code_name(grpc::StatusCode code);

// The inputs every request message shares (orbits, Isp), absent orbits as the paper's.
template <typename Message>
void add_transfer_inputs(const Message& request, LogLine* line) {
  const TransferRequest defaults;
  const CircularOrbit initial = request.has_initial_orbit()
                                    ? CircularOrbit{request.initial_orbit().radius_km(),
                                                    request.initial_orbit().inclination_deg()}
                                    : defaults.initial_orbit;
  const CircularOrbit target = request.has_target_orbit()
                                   ? CircularOrbit{request.target_orbit().radius_km(),
                                                   request.target_orbit().inclination_deg()}
                                   : defaults.target_orbit;
  line->add("initial_radius_km", initial.radius_km)
      .add("initial_inclination_deg", initial.inclination_deg)
      .add("target_radius_km", target.radius_km)
      .add("target_inclination_deg", target.inclination_deg)
      .add("specific_impulse_s", request.specific_impulse_s());
}

// The request id header. The call interceptor (server.cpp) makes sure every call's received
// metadata holds a usable one (the client's when it sent a usable one: 1 to kMaxRequestIdLength
// characters of [A-Za-z0-9._:-]; else a generated one) and returns it to the client.
inline constexpr const char* kRequestIdHeader = "x-request-id";
inline constexpr std::size_t kMaxRequestIdLength = 128;
bool usable_request_id(std::string_view id);
// 32 random hex digits.
std::string new_request_id();
// The usable x-request-id in `metadata`, if any.
std::optional<std::string> client_request_id(
    const std::multimap<grpc::string_ref, grpc::string_ref>& metadata);

// Runs `body` (which may throw: INTERNAL) and logs `line` with the request id, the peer, the
// duration and the status.
template <typename Body>
grpc::Status run_logged(const ServiceOptions& options, grpc::ServerContext* context, LogLine line,
                        Body&& body) {
  const auto start = Clock::now();
  const std::string request_id = client_request_id(context->client_metadata()).value_or("none");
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
  line.add("request_id", request_id)
      .add("peer", context->peer())
      .add("duration_ms", duration_ms)
      .add("status", status_code_name(status.error_code()))
      .add("status_message", status.error_message());
  log_event(options.logger.get(), options.log_format,
            status.ok() ? spdlog::level::info : spdlog::level::warn, line);
  return status;
}

inline std::variant<grpc::Status, TransferPlan> plan_for_call(grpc::ServerContext* context,
                                                              const ServiceOptions& options,
                                                              TransferRequest request) {
  std::vector<Job<TransferPlan>> jobs;
  jobs.push_back(plan_job(options.planner, std::move(request)));
  ComputationSettings settings;
  settings.work = options.work.get();
  settings.deadline = steady_deadline(context);
  Computation<TransferPlan> computation(std::move(jobs), std::move(settings));
  Outcome<TransferPlan> outcome = await_job(context, computation, 0, options.cancel_poll_interval);
  if (!outcome.ok()) return failure_status(outcome, computation.cause(), "");
  return std::move(*outcome.result).value();
}

}  // namespace apsis::server::call
