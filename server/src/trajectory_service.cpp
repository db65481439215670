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
#include "call.hpp"

namespace apsis::server {
namespace {

using call::Computation;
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

// A validated transfer planned for a trajectory call, with the call's computation permit (held
// while the trajectory is written, so a stream counts as a computation until it ends).
struct PlannedTrajectory {
  std::optional<ConcurrencyLimiter::Permit> permit;
  TransferRequest request;
  PlanPlacement placement;
  TransferPlan planned;
  [[nodiscard]] const TransferPlan& plan() const { return planned; }
};

// Both trajectory calls after validation: placement, permit, and the plan computed on a worker
// thread while this thread watches the call, as PlanTransfer does. On failure, the status that
// ends the call.
std::variant<grpc::Status, PlannedTrajectory> plan_trajectory(
    grpc::ServerContext* context, const ServiceOptions& options, ConcurrencyLimiter& limiter,
    const v1::PlanTransferRequest& transfer) {
  Expected<PlanPlacement> placement = to_core_placement(transfer);
  if (!placement) return to_grpc_status(placement.error());  // validated: never
  std::optional<ConcurrencyLimiter::Permit> permit = limiter.try_acquire();
  if (!permit) return call::busy_status(limiter.limit());
  TransferRequest request = to_core(transfer);
  auto planned = call::plan_for_call(context, options, request);
  if (const auto* failed = std::get_if<grpc::Status>(&planned)) return *failed;
  return PlannedTrajectory{std::move(permit), std::move(request), *placement,
                           std::get<TransferPlan>(std::move(planned))};
}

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
    auto planned = plan_trajectory(context, options_, limiter_, request->transfer());
    if (auto* failed = std::get_if<grpc::Status>(&planned)) return *failed;
    const PlannedTrajectory& trajectory = std::get<PlannedTrajectory>(planned);
    const TransferPlan& plan = trajectory.plan();

    const std::size_t total = plan.history.size();
    v1::StreamTrajectoryResponse head;
    head.set_chunk_index(0);
    head.set_total_sample_count(static_cast<std::int64_t>(total));
    to_proto(plan, options_.served_by, head.mutable_plan(), /*with_history=*/false);
    if (!writer->Write(head)) {
      return grpc::Status(grpc::StatusCode::CANCELLED, "client went away during the stream");
    }
    const std::size_t per_chunk = static_cast<std::size_t>(request->max_samples_per_chunk() > 0
                                                               ? request->max_samples_per_chunk()
                                                               : kDefaultSamplesPerChunk);
    const TrajectorySampler sampler(trajectory.request, plan, trajectory.placement,
                                    request->include_epochs());
    // One chunk is converted, written and dropped at a time: the server holds the plan and
    // one chunk, however long the history.
    int chunk_index = 1;
    for (std::size_t first = 0; first < total; first += per_chunk, ++chunk_index) {
      // Converting a long history takes a while: the deadline and a cancel end it too.
      if (const StopCause stop = call::poll_context(context); stop != StopCause::kNone) {
        const Error stopped{ErrorCode::kCancelled, "stopped while streaming the trajectory", {}};
        return call::failure_status("", &stopped, stop, "");
      }
      v1::StreamTrajectoryResponse chunk;
      chunk.set_chunk_index(chunk_index);
      chunk.set_first_sample_index(static_cast<std::int64_t>(first));
      chunk.set_total_sample_count(static_cast<std::int64_t>(total));
      const std::size_t end = std::min(total, first + per_chunk);
      chunk.mutable_samples()->Reserve(static_cast<int>(end - first));
      for (std::size_t i = first; i < end; ++i) sampler.sample(i, chunk.add_samples());
      if (!writer->Write(chunk)) {
        return grpc::Status(grpc::StatusCode::CANCELLED, "client went away during the stream");
      }
    }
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
        trajectory.request, plan,
        to_core_export_options(*request, trajectory.request, plan, trajectory.placement, now_epoch()));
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
