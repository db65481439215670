// TransferPlannerServiceImpl::StreamTrajectory and ExportTrajectory: plan once, then hand the
// plan's history to the caller as EME2000 samples in bounded chunks, or as the text of a CCSDS
// OEM/OCM, a GMAT script or CSV (core's writers, apsis/ccsds.hpp).

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "apsis/ccsds.hpp"
#include "apsis/server/concurrency.hpp"
#include "apsis/server/conversion.hpp"
#include "apsis/server/service.hpp"
#include "apsis/server/status.hpp"
#include "apsis/server/validation.hpp"
#include "apsis/time_scales.hpp"
#include "bounded_queue.hpp"
#include "call.hpp"

namespace apsis::server {
namespace {

using call::Computation;
using call::ComputationSettings;
using call::Job;
using call::Outcome;

// The transfer's inputs for the log line, as PlanTransfer logs them.
void add_transfer_log(const v1::PlanTransferRequest& transfer, LogLine* line) {
  line->add("thrust_to_mass_n_per_kg", transfer.thrust_to_mass_n_per_kg());
  call::add_transfer_inputs(transfer, line);
  line->add("history_step_s", transfer.history_step_s())
      .add("strategy", v1::Strategy_Name(transfer.strategy()))
      .add("epoch", transfer.epoch())
      .add("time_system", v1::TimeSystem_Name(transfer.time_system()))
      .add("initial_raan_deg", transfer.initial_raan_deg());
}

// Now, as the instant core's exports write for CREATION_DATE (UTC): the system clock's seconds
// since 1970-01-01T00:00:00 UTC are POSIX seconds (no leap seconds), so they are labelled as
// a UTC calendar date and converted from it.
Epoch now_epoch() {
  using std::chrono::duration_cast;
  const auto since_1970 = std::chrono::system_clock::now().time_since_epoch();
  const auto whole = duration_cast<std::chrono::seconds>(since_1970);
  const std::chrono::sys_days day =
      std::chrono::floor<std::chrono::days>(std::chrono::sys_seconds(whole));
  const std::chrono::year_month_day date(day);
  const std::chrono::hh_mm_ss time(std::chrono::sys_seconds(whole) - day);
  CalendarTime label;
  label.year = static_cast<int>(date.year());
  label.month = static_cast<int>(static_cast<unsigned>(date.month()));
  label.day = static_cast<int>(static_cast<unsigned>(date.day()));
  label.hour = static_cast<int>(time.hours().count());
  label.minute = static_cast<int>(time.minutes().count());
  label.second = static_cast<int>(time.seconds().count());
  Expected<Epoch> epoch = to_epoch(label, TimeSystem::kUtc);
  // A valid clock always gives a valid label; a clock before 1972 (no UTC table) gives J2000.
  return epoch ? *epoch : default_plan_epoch();
}

// A validated trajectory call admitted: its computation permit (held while the trajectory is
// written, so a stream counts as a computation until it ends), the core request and where the
// plan is placed.
struct AdmittedTrajectory {
  std::optional<ConcurrencyLimiter::Permit> permit;
  TransferRequest request;
  PlanPlacement placement;
};

// Both trajectory calls after validation: placement and permit. On failure, the status that
// ends the call.
std::variant<grpc::Status, AdmittedTrajectory> admit_trajectory(
    ConcurrencyLimiter& limiter, const v1::PlanTransferRequest& transfer) {
  Expected<PlanPlacement> placement = to_core_placement(transfer);
  if (!placement) return to_grpc_status(placement.error());  // validated: never
  std::optional<ConcurrencyLimiter::Permit> permit = limiter.try_acquire();
  if (!permit) return call::busy_status(limiter.limit());
  return AdmittedTrajectory{std::move(permit), to_core(transfer), *placement};
}

// An admitted trajectory and its plan (with its history), computed on a worker thread while
// this thread watches the call, as PlanTransfer does (ExportTrajectory).
struct PlannedTrajectory {
  AdmittedTrajectory admitted;
  TransferPlan planned;
  [[nodiscard]] const TransferPlan& plan() const { return planned; }
};

std::variant<grpc::Status, PlannedTrajectory> plan_trajectory(
    grpc::ServerContext* context, const ServiceOptions& options, ConcurrencyLimiter& limiter,
    const v1::PlanTransferRequest& transfer) {
  auto admitted = admit_trajectory(limiter, transfer);
  if (auto* refused = std::get_if<grpc::Status>(&admitted)) return *refused;
  AdmittedTrajectory& admitted_call = std::get<AdmittedTrajectory>(admitted);
  auto planned = call::plan_for_call(context, options, admitted_call.request);
  if (const auto* failed = std::get_if<grpc::Status>(&planned)) return *failed;
  return PlannedTrajectory{std::move(admitted_call), std::get<TransferPlan>(std::move(planned))};
}

// The stream's side of the planner: the head response once the plan is known, then the
// history converted into chunks of `per_chunk` samples, each queued for the handler thread as
// soon as it is full. Runs on the planner's worker.
class ChunkingSink final : public HistorySink {
 public:
  ChunkingSink(const TransferRequest& request, const PlanPlacement& placement,
               const v1::StreamTrajectoryRequest& call, const std::string& served_by,
               BoundedQueue<v1::StreamTrajectoryResponse>& queue)
      : request_(request),
        placement_(placement),
        include_epochs_(call.include_epochs()),
        per_chunk_(call.max_samples_per_chunk() > 0 ? call.max_samples_per_chunk()
                                                    : kDefaultSamplesPerChunk),
        served_by_(served_by),
        queue_(queue) {}

  bool begin(const TransferPlan& plan, std::int64_t sample_count) override {
    plan_ = plan;
    total_ = sample_count;
    sampler_.emplace(request_, plan_, placement_, include_epochs_);
    v1::StreamTrajectoryResponse head;
    head.set_chunk_index(0);
    head.set_total_sample_count(total_);
    to_proto(plan_, served_by_, head.mutable_plan(), /*with_history=*/false);
    return queue_.push(std::move(head));
  }

  bool add(const HistorySample& sample) override {
    if (!sampler_) return false;  // a sample before begin(): refused, the plan stops
    if (chunk_.samples_size() == 0) {
      chunk_.set_chunk_index(++chunk_index_);
      chunk_.set_first_sample_index(next_sample_);
      chunk_.set_total_sample_count(total_);
      chunk_.mutable_samples()->Reserve(per_chunk_);
    }
    sampler_->sample(sample, chunk_.add_samples());
    ++next_sample_;
    return chunk_.samples_size() < per_chunk_ || flush();
  }

  // Queues the chunk being filled, if any.
  bool flush() {
    if (chunk_.samples_size() == 0) return true;
    const bool queued = queue_.push(std::move(chunk_));
    chunk_ = v1::StreamTrajectoryResponse();
    return queued;
  }

 private:
  const TransferRequest& request_;
  const PlanPlacement placement_;
  const bool include_epochs_;
  const int per_chunk_;
  const std::string& served_by_;
  BoundedQueue<v1::StreamTrajectoryResponse>& queue_;
  TransferPlan plan_;
  std::optional<TrajectorySampler> sampler_;
  std::int64_t total_ = 0;
  std::int64_t next_sample_ = 0;
  int chunk_index_ = 0;
  v1::StreamTrajectoryResponse chunk_;
};

// Closes the queue when the handler leaves, before the computation's destructor joins its
// worker (which may be waiting for room in the queue).
struct CloseOnExit {
  BoundedQueue<v1::StreamTrajectoryResponse>& queue;
  ~CloseOnExit() { queue.close(); }
};

// Marks the end of the chunks when the planner's job leaves.
struct FinishOnExit {
  BoundedQueue<v1::StreamTrajectoryResponse>& queue;
  ~FinishOnExit() { queue.finish(); }
};

}  // namespace

grpc::Status TransferPlannerServiceImpl::StreamTrajectory(
    grpc::ServerContext* context, const v1::StreamTrajectoryRequest* request,
    grpc::ServerWriter<v1::StreamTrajectoryResponse>* writer) {
  LogLine line("request");
  line.add("method", "StreamTrajectory")
      .add("max_samples_per_chunk", request->max_samples_per_chunk());
  add_transfer_log(request->transfer(), &line);
  return call::run_logged(options_, context, std::move(line), [&]() -> grpc::Status {
    if (auto violations = validate_stream(*request); !violations.empty()) {
      return invalid_argument_status(std::move(violations));
    }
    auto admission = admit_trajectory(limiter_, request->transfer());
    if (auto* refused = std::get_if<grpc::Status>(&admission)) return *refused;
    const AdmittedTrajectory& admitted = std::get<AdmittedTrajectory>(admission);
    const TransferRequest& core = admitted.request;

    // The plan is computed on a worker that converts its history into chunks as it flies; this
    // thread writes them and watches the call. Held at once: the queued chunks, the one being
    // filled and the one being written, however long the history.
    BoundedQueue<v1::StreamTrajectoryResponse> queue(
        static_cast<std::size_t>(std::max(1, options_.stream_queued_chunks)));
    ChunkingSink sink(core, admitted.placement, *request, options_.served_by, queue);
    std::vector<Job<TransferPlan>> jobs;
    jobs.push_back([&](const CancelCheck& cancelled) {
      // However the planner ends (an exception too: the computation reports it), the handler
      // sees the end of the chunks.
      const FinishOnExit finish_on_exit{queue};
      Expected<TransferPlan> plan = options_.streaming_planner(core, cancelled, sink);
      if (plan && !sink.flush()) {
        plan = Error{ErrorCode::kCancelled, "the stream ended before its last chunk", {}};
      }
      return plan;
    });
    ComputationSettings settings;
    settings.work = options_.work.get();
    settings.deadline = call::steady_deadline(context);
    Computation<TransferPlan> computation(std::move(jobs), std::move(settings));
    const CloseOnExit close_on_exit{queue};

    for (;;) {
      std::optional<v1::StreamTrajectoryResponse> chunk;
      const auto popped = queue.pop_for(options_.cancel_poll_interval, chunk);
      if (popped == BoundedQueue<v1::StreamTrajectoryResponse>::Pop::kEnd) break;
      if (popped == BoundedQueue<v1::StreamTrajectoryResponse>::Pop::kItem &&
          !writer->Write(*chunk)) {
        computation.stop(StopCause::kClientCancelled);
        return grpc::Status(grpc::StatusCode::CANCELLED, "client went away during the stream");
      }
      if (const StopCause stop = call::poll_context(context); stop != StopCause::kNone) {
        computation.stop(stop);
        queue.close();  // the worker stops at its next chunk, or at its next poll
      }
    }
    Outcome<TransferPlan> outcome =
        call::await_job(context, computation, 0, options_.cancel_poll_interval);
    if (!outcome.ok()) return call::failure_status(outcome, computation.cause(), "");
    return grpc::Status::OK;
  });
}

grpc::Status TransferPlannerServiceImpl::ExportTrajectory(
    grpc::ServerContext* context, const v1::ExportTrajectoryRequest* request,
    v1::ExportTrajectoryResponse* response) {
  LogLine line("request");
  line.add("method", "ExportTrajectory").add("format", v1::ExportFormat_Name(request->format()));
  add_transfer_log(request->transfer(), &line);
  return call::run_logged(options_, context, std::move(line), [&]() -> grpc::Status {
    if (auto violations = validate_export(*request); !violations.empty()) {
      return invalid_argument_status(std::move(violations));
    }
    auto planned = plan_trajectory(context, options_, limiter_, request->transfer());
    if (auto* failed = std::get_if<grpc::Status>(&planned)) return *failed;
    const PlannedTrajectory& trajectory = std::get<PlannedTrajectory>(planned);
    const TransferPlan& plan = trajectory.plan();

    const Expected<EphemerisExport> ephemeris = export_from_plan(
        trajectory.admitted.request, plan,
        to_core_export_options(*request, trajectory.admitted.request, plan,
                               trajectory.admitted.placement, now_epoch()));
    if (!ephemeris) return to_grpc_status(ephemeris.error());
    response->set_format(request->format());
    switch (request->format()) {
      case v1::EXPORT_FORMAT_OEM:
        response->set_text(write_oem(*ephemeris));
        break;
      case v1::EXPORT_FORMAT_OCM:
        response->set_text(write_ocm(*ephemeris));
        break;
      case v1::EXPORT_FORMAT_GMAT: {
        GmatExport gmat = write_gmat_script(*ephemeris, thrust_history_file_name(*request));
        response->set_text(std::move(gmat.script));
        response->set_thrust_history_text(std::move(gmat.thrust_history));
        response->set_thrust_history_file_name(std::move(gmat.thrust_history_file_name));
        break;
      }
      default:  // validated: EXPORT_FORMAT_CSV
        response->set_text(write_csv(*ephemeris));
        break;
    }
    const std::size_t bytes = response->text().size() + response->thrust_history_text().size();
    if (bytes > kMaxExportTextBytes) {
      response->Clear();
      return grpc::Status(grpc::StatusCode::OUT_OF_RANGE,
                          "the export is " + std::to_string(bytes) + " bytes; at most " +
                              std::to_string(kMaxExportTextBytes) +
                              " (64 MiB) are returned: use a larger transfer.history_step_s");
    }
    response->set_served_by(options_.served_by);
    return grpc::Status::OK;
  });
}

}  // namespace apsis::server
