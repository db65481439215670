#include "apsis/server/service.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <utility>
#include <vector>

#include "apsis/server/conversion.hpp"
#include "apsis/server/status.hpp"
#include "apsis/server/validation.hpp"
#include "call.hpp"

namespace apsis::server {
namespace {

using call::Computation;
using call::Outcome;

std::string level_name(std::size_t index, double thrust_to_mass_n_per_kg) {
  char buffer[128];
  std::snprintf(buffer, sizeof buffer, "thrust_to_mass_n_per_kg[%zu] = %g N/kg", index,
                thrust_to_mass_n_per_kg);
  return buffer;
}

// PlanTransfer's and SweepThrustLevels' inputs for the log line (besides the levels).
template <typename Message>
void add_plan_inputs(const Message& request, LogLine* line) {
  call::add_transfer_inputs(request, line);
  line->add("history_step_s", request.history_step_s())
      .add("strategy", v1::Strategy_Name(request.strategy()))
      .add("max_transfer_time_s", request.max_transfer_time_s());
}

}  // namespace

std::string default_served_by() {
  if (const char* pod = std::getenv("POD_NAME"); pod != nullptr && *pod != '\0') return pod;
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  return std::string(host[0] != '\0' ? host : "unknown-host") + "/" + std::to_string(getpid());
}

TransferPlannerServiceImpl::TransferPlannerServiceImpl(ServiceOptions options)
    : options_(std::move(options)), limiter_(std::max(1, options_.max_concurrent)) {
  if (!options_.work) options_.work = std::make_shared<WorkCounters>();
  // Every plan any handler computes is counted here, once.
  options_.planner = [planner = std::move(options_.planner), work = options_.work](
                         const TransferRequest& request, const CancelCheck& cancelled) {
    Expected<TransferPlan> plan = planner(request, cancelled);
    if (plan) work->add_plan(plan->work);
    return plan;
  };
  options_.streaming_planner = [planner = std::move(options_.streaming_planner),
                                work = options_.work](const TransferRequest& request,
                                                      const CancelCheck& cancelled,
                                                      HistorySink& sink) {
    Expected<TransferPlan> plan = planner(request, cancelled, sink);
    if (plan) work->add_plan(plan->work);
    return plan;
  };
}

grpc::Status TransferPlannerServiceImpl::PlanTransfer(grpc::ServerContext* context,
                                                      const v1::PlanTransferRequest* request,
                                                      v1::PlanTransferResponse* response) {
  LogLine line("request");
  line.add("method", "PlanTransfer")
      .add("thrust_to_mass_n_per_kg", request->thrust_to_mass_n_per_kg());
  add_plan_inputs(*request, &line);
  return call::run_logged(options_, context, std::move(line), [&]() -> grpc::Status {
    if (auto violations = validate_plan_transfer(*request); !violations.empty()) {
      return invalid_argument_status(std::move(violations));
    }
    const auto permit = limiter_.try_acquire();
    if (!permit) return call::busy_status(limiter_.limit());
    auto planned = call::plan_for_call(context, options_, to_core(*request));
    if (const auto* failed = std::get_if<grpc::Status>(&planned)) return *failed;
    to_proto(std::get<TransferPlan>(planned), options_.served_by, response);
    // The sample cap checked before planning rests on a lower bound of the transfer time: the
    // response as built is what must fit the client's default receive limit.
    if (const std::size_t bytes = response->ByteSizeLong();
        bytes > kMaxInlineResponseBytes && response->history_size() > 0) {
      const auto samples = static_cast<std::size_t>(response->history_size());
      response->Clear();
      return invalid_argument_status({inline_history_too_large(samples, bytes)});
    }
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
  add_plan_inputs(*request, &line);
  return call::run_logged(options_, context, std::move(line), [&]() -> grpc::Status {
    if (auto violations = validate_sweep(*request); !violations.empty()) {
      return invalid_argument_status(std::move(violations));
    }
    const auto permit = limiter_.try_acquire();
    if (!permit) return call::busy_status(limiter_.limit());

    std::vector<call::Job<TransferPlan>> jobs;
    const TransferRequest base = to_core_base(*request);
    for (const double level : levels) {
      TransferRequest at_level = base;
      at_level.thrust_to_mass_n_per_kg = level;
      jobs.push_back(call::plan_job(options_.planner, std::move(at_level)));
    }
    call::ComputationSettings settings;
    settings.threads = options_.sweep_threads;
    settings.max_unsent = std::max(1, options_.sweep_max_held_levels);
    settings.work = options_.work.get();
    settings.deadline = call::steady_deadline(context);
    Computation<TransferPlan> computation(std::move(jobs), std::move(settings));
    for (std::size_t i = 0; i < levels.size(); ++i) {
      Outcome<TransferPlan> outcome =
          call::await_job(context, computation, i, options_.cancel_poll_interval);
      if (!outcome.ok()) {
        if (const auto failed = computation.first_failure()) {
          return call::failure_status(computation.failure_outcome(), computation.cause(),
                                      level_name(*failed, levels[*failed]));
        }
        return call::failure_status(outcome, computation.cause(), level_name(i, levels[i]));
      }
      v1::SweepThrustLevelsResponse response;
      response.set_thrust_to_mass_n_per_kg(levels[i]);
      response.set_level_index(static_cast<int>(i));
      to_proto(outcome.result->value(), options_.served_by, response.mutable_plan());
      outcome = Outcome<TransferPlan>{};  // release the plan before the (possibly slow) write
      if (!writer->Write(response)) {
        computation.stop(StopCause::kClientCancelled);
        return grpc::Status(grpc::StatusCode::CANCELLED, "client went away during the sweep");
      }
      options_.work->update_sweep([](WorkCounters::SweepState& s) { ++s.levels_written; });
    }
    return grpc::Status::OK;
  });
}

}  // namespace apsis::server
