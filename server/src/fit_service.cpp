// TransferPlannerServiceImpl::FitControlHistory: plan, fit the selected phases, replay.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "apsis/server/fit.hpp"
#include "apsis/server/service.hpp"
#include "apsis/server/status.hpp"
#include "call.hpp"

namespace apsis::server {
namespace {

// What the fit computation produced.
struct FitResult {
  TransferPlan plan;
  std::vector<ArcFit> fits;
  std::optional<ReplayResult> replay;
};

// Plans, fits and (optionally) replays; the planner and the replay see the stop signal through
// `cancelled`, the fit between stages.
Expected<FitResult> plan_and_fit(const Planner& planner, const TransferRequest& request,
                                 const TransferFitOptions& options, bool replay,
                                 const CancelCheck& cancelled) {
  const Error stopped{ErrorCode::kCancelled, "stopped", {}};
  auto plan = planner(request, cancelled);
  if (!plan.ok()) return plan.error();
  FitResult result;
  result.plan = std::move(*plan);
  if (cancelled()) return stopped;
  if (replay) {
    ReplayOptions replay_options;
    replay_options.fits = options;
    auto replayed = replay_transfer(request, result.plan, replay_options, cancelled);
    if (!replayed.ok()) return map_fit_error(replayed.error());
    result.fits = replayed->fits;
    result.replay = std::move(*replayed);
    return result;
  }
  auto fits = fit_transfer(result.plan, options);
  if (!fits.ok()) return map_fit_error(fits.error());
  result.fits = std::move(*fits);
  return result;
}

}  // namespace

grpc::Status TransferPlannerServiceImpl::FitControlHistory(
    grpc::ServerContext* context, const v1::FitControlHistoryRequest* request,
    v1::FitControlHistoryResponse* response) {
  LogLine line("request");
  line.add("method", "FitControlHistory")
      .add("thrust_to_mass_n_per_kg", request->transfer().thrust_to_mass_n_per_kg())
      .add("phase", v1::FitPhase_Name(request->phase()))
      .add("replay", request->replay() ? "true" : "false");
  return call::run_logged(options_, context, std::move(line), [&]() -> grpc::Status {
    if (auto violations = validate_fit_request(*request); !violations.empty()) {
      return invalid_argument_status(std::move(violations));
    }
    const auto permit = limiter_.try_acquire();
    if (!permit) return call::busy_status(limiter_.limit());
    const TransferRequest core = fit_transfer_request(*request);
    std::vector<call::Job<FitResult>> jobs;
    jobs.push_back([this, &core, options = fit_options(*request),
                    replay = request->replay()](const CancelCheck& cancelled) {
      return plan_and_fit(options_.planner, core, options, replay, cancelled);
    });
    call::Computation<FitResult> computation(std::move(jobs), 1);
    call::Outcome<FitResult> outcome =
        call::await_job(context, computation, 0, options_.cancel_poll_interval);
    if (!outcome.ok()) return call::failure_status(outcome, computation.cause(), "");
    const FitResult& result = outcome.result->value();
    to_proto(result.fits, result.plan, result.replay, request->include_samples(), response);
    response->set_history_step_s(core.history_step_s.value_or(0.0));
    response->set_served_by(options_.served_by);
    return grpc::Status::OK;
  });
}

}  // namespace apsis::server
