// TransferPlannerServiceImpl::FitControlHistory: plan, fit the selected phases, replay, search for
// the smallest uplink.

#include <atomic>
#include <memory>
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
  std::optional<GuidedFlight> tracked;
  std::optional<std::string> guidance_set_json;
  std::vector<UplinkArc> smallest_uplink;
};

enum class Replay { kNo, kYes };
enum class Uplink { kNo, kYes };

// The fit's control: the call's stop signal, the service's budget, and the work counted into
// `work` (after the stop signal too: how promptly the fit stopped).
FitControl fit_control(const CancelCheck& cancelled, const FitBudget& budget,
                       const std::shared_ptr<call::StopSignal>& signal, WorkCounters& work) {
  FitControl control;
  control.cancelled = cancelled;
  control.budget = budget;
  control.on_work = [signal, &work](const WorkReport& report) {
    const bool after_stop = signal->signalled();
    auto add = [](std::atomic<std::int64_t>& counter, std::int64_t amount) {
      if (amount != 0) counter.fetch_add(amount, std::memory_order_relaxed);
    };
    add(work.fit_solves, report.solves);
    add(work.fit_work, report.solve_work);
    add(work.replay_steps, report.replay_steps);
    if (after_stop) {
      add(work.fit_solves_after_stop, report.solves);
      add(work.fit_work_after_stop, report.solve_work);
      add(work.replay_steps_after_stop, report.replay_steps);
    }
  };
  return control;
}

// The guidance set of the fits, its JSON when asked, and with a replay its tracked flight.
std::optional<Error> add_guidance(const TransferRequest& request, FitResult& result,
                                  const Perturbation& perturbation, bool tracked, bool json,
                                  const FitControl& control) {
  if (!tracked && !json) return std::nullopt;
  auto set = guidance_set_from_fits(request, result.plan, result.fits);
  if (!set.ok()) return set.error();
  if (json) result.guidance_set_json = to_json(*set);
  if (!tracked) return std::nullopt;
  const Arc& first = result.plan.arcs.front();
  auto flight = fly_guidance_set(*set, perturbed_start(first.start, perturbation),
                                 first.start_time_s, perturbation, control.cancelled,
                                 control.on_work);
  if (!flight.ok()) return flight.error();
  result.tracked = std::move(*flight);
  return std::nullopt;
}

// Plans, fits, (optionally) replays and searches for the smallest uplink; each stage sees the
// stop signal through `cancelled` (the fits and flights through control.cancelled, the same
// signal, polled between solves and inside flights). The stages are one request of `control`:
// every solve (the search's refits too) is held to the per-solve budgets and to what the stages
// before it left of the per-request budget, and every solve and integrator step (the replays',
// the tracked flight's, the search's flights') is counted.
Expected<FitResult> plan_and_fit(const Planner& planner, const TransferRequest& request,
                                 const TransferFitOptions& options, Replay replay,
                                 const Perturbation& perturbation, bool guidance_json,
                                 Uplink uplink, const CancelCheck& cancelled,
                                 const FitControl& control) {
  const Error stopped{ErrorCode::kCancelled, "stopped", {}};
  auto plan = planner(request, cancelled);
  if (!plan.ok()) return plan.error();
  FitResult result;
  result.plan = std::move(*plan);
  if (cancelled()) return stopped;
  RequestLedger ledger(control);
  if (replay == Replay::kYes) {
    ReplayOptions replay_options;
    replay_options.fits = options;
    replay_options.perturbation = perturbation;
    auto replayed = replay_transfer(request, result.plan, replay_options, ledger.remaining());
    if (!replayed.ok()) return map_fit_error(replayed.error());
    result.fits = replayed->fits;
    result.replay = std::move(*replayed);
  } else {
    auto fits = fit_transfer(result.plan, options, ledger.remaining());
    if (!fits.ok()) return map_fit_error(fits.error());
    result.fits = std::move(*fits);
  }
  if (auto e = add_guidance(request, result, perturbation, replay == Replay::kYes, guidance_json,
                            ledger.remaining())) {
    return map_fit_error(*e);
  }
  if (uplink == Uplink::kYes) {
    // Core refits the arcs at `options` itself (the upper end of each arc's search): its
    // smallest_uplink takes the fit options, not fits.
    auto arcs = smallest_uplink(request, result.plan, options, kSmallestUplinkLanding,
                                perturbation, ledger.remaining());
    if (!arcs.ok()) return map_fit_error(arcs.error());
    result.smallest_uplink = std::move(*arcs);
  }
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
      .add("replay", request->replay() ? "true" : "false")
      .add("smallest_uplink", request->find_smallest_uplink() ? "true" : "false");
  return call::run_logged(options_, context, std::move(line), [&]() -> grpc::Status {
    if (auto violations = validate_fit_request(*request); !violations.empty()) {
      return invalid_argument_status(std::move(violations));
    }
    const auto permit = limiter_.try_acquire();
    if (!permit) return call::busy_status(limiter_.limit());
    const TransferRequest core = fit_transfer_request(*request);
    auto signal = std::make_shared<call::StopSignal>(options_.work.get());
    signal->stop_at(call::steady_deadline(context));
    std::vector<call::Job<FitResult>> jobs;
    jobs.push_back([this, &core, signal, options = fit_options(*request),
                    replay = request->replay() ? Replay::kYes : Replay::kNo,
                    perturbation = perturbation_of(*request),
                    json = request->include_guidance_set(),
                    uplink = request->find_smallest_uplink() ? Uplink::kYes : Uplink::kNo](
                       const CancelCheck& cancelled) {
      return plan_and_fit(options_.planner, core, options, replay, perturbation, json, uplink,
                          cancelled,
                          fit_control(cancelled, options_.fit_budget, signal, *options_.work));
    });
    call::ComputationSettings settings;
    settings.signal = signal;
    settings.work = options_.work.get();
    call::Computation<FitResult> computation(std::move(jobs), std::move(settings));
    call::Outcome<FitResult> outcome =
        call::await_job(context, computation, 0, options_.cancel_poll_interval);
    if (!outcome.ok()) return call::failure_status(outcome, computation.cause(), "");
    const FitResult& result = outcome.result->value();
    to_proto(result.fits, result.plan, result.replay, request->include_samples(), response);
    if (result.tracked) {
      to_proto(*result.tracked, landing_of(result.plan, *result.tracked),
               response->mutable_tracked_replay());
    }
    if (result.guidance_set_json) response->set_guidance_set_json(*result.guidance_set_json);
    to_proto(result.smallest_uplink, response);
    response->set_history_step_s(core.history_step_s.value_or(0.0));
    response->set_served_by(options_.served_by);
    return grpc::Status::OK;
  });
}

}  // namespace apsis::server
