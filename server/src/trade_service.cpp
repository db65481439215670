// TransferPlannerServiceImpl::TradePropellantAgainstTime: the paper's strategy for reference,
// the shortest transfer to start the limits from, then minimum propellant under each limit,
// streamed in order.

#include <cstdio>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "apsis/server/conversion.hpp"
#include "apsis/server/service.hpp"
#include "apsis/server/status.hpp"
#include "apsis/server/trade.hpp"
#include "apsis/server/validation.hpp"
#include "call.hpp"

namespace apsis::server {
namespace {

using call::Computation;
using call::Outcome;

// A point that cannot be planned is reported in its response; anything else ends the call.
bool ends_trade(const Error& error) { return !is_point_failure(error); }

TransferRequest with_strategy(TransferRequest request, Strategy strategy,
                              std::optional<double> max_transfer_time_s = std::nullopt) {
  request.strategy = strategy;
  request.max_transfer_time_s = max_transfer_time_s;
  return request;
}

std::string point_name(std::size_t index, double limit_s) {
  char buffer[128];
  std::snprintf(buffer, sizeof buffer, "max_transfer_time_s[%zu] = %g s", index, limit_s);
  return buffer;
}

const TransferPlan* plan_of(const Outcome<TransferPlan>& outcome) {
  return outcome.ok() ? &outcome.result->value() : nullptr;
}

// Whether a finished job's outcome ends the call (threw, stopped, or failed otherwise than a
// point may).
bool ends_call(const Outcome<TransferPlan>& outcome) {
  if (outcome.ok()) return false;
  const Error* error = outcome.error();
  return error == nullptr || error->code == ErrorCode::kCancelled || ends_trade(*error);
}

std::string failure_text(const Outcome<TransferPlan>& outcome) {
  const Error* error = outcome.error();
  return error != nullptr ? error->message : outcome.internal_error;
}

}  // namespace

grpc::Status TransferPlannerServiceImpl::TradePropellantAgainstTime(
    grpc::ServerContext* context, const v1::TradePropellantAgainstTimeRequest* request,
    grpc::ServerWriter<v1::TradePropellantAgainstTimeResponse>* writer) {
  LogLine line("request");
  line.add("method", "TradePropellantAgainstTime")
      .add("thrust_to_mass_n_per_kg", request->thrust_to_mass_n_per_kg())
      .add("limit_count", request->max_transfer_time_s_size());
  call::add_transfer_inputs(*request, &line);
  return call::run_logged(options_, context, std::move(line), [&]() -> grpc::Status {
    if (auto violations = validate_trade(*request); !violations.empty()) {
      return invalid_argument_status(std::move(violations));
    }
    const auto permit = limiter_.try_acquire();
    if (!permit) return call::busy_status(limiter_.limit());
    const TransferRequest base = to_core_base(*request);
    std::vector<double> limits = requested_trade_limits(*request);

    // The reference (the paper's strategy) and, for the default limits, minimum time and
    // minimum propellant without a limit (where the limits start and end).
    const bool default_limits = limits.empty();
    std::vector<call::Job<TransferPlan>> first_jobs;
    first_jobs.push_back(
        call::plan_job(options_.planner, with_strategy(base, Strategy::kSpencerCulp)));
    if (default_limits) {
      first_jobs.push_back(
          call::plan_job(options_.planner, with_strategy(base, Strategy::kMinimumTime)));
      first_jobs.push_back(
          call::plan_job(options_.planner, with_strategy(base, Strategy::kMinimumPropellant)));
    }
    Computation<TransferPlan> first(std::move(first_jobs), options_.sweep_threads, ends_trade);
    Outcome<TransferPlan> reference =
        call::await_job(context, first, 0, options_.cancel_poll_interval);
    if (ends_call(reference)) {
      return call::failure_status(reference, first.cause(), "the paper's strategy");
    }
    Outcome<TransferPlan> minimum_time;
    Outcome<TransferPlan> unlimited;  // minimum propellant without a time limit
    const TransferPlan* unlimited_plan = nullptr;
    if (default_limits) {
      minimum_time = call::await_job(context, first, 1, options_.cancel_poll_interval);
      if (ends_call(minimum_time)) {
        return call::failure_status(minimum_time, first.cause(), "minimum time");
      }
      unlimited = call::await_job(context, first, 2, options_.cancel_poll_interval);
      if (ends_call(unlimited)) {
        return call::failure_status(unlimited, first.cause(),
                                    "minimum propellant without a time limit");
      }
      unlimited_plan = plan_of(unlimited);
      const std::optional<double> shortest =
          shortest_transfer_time_s(plan_of(minimum_time), {plan_of(reference), unlimited_plan});
      if (!shortest) {
        return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                            "no plan to start the default time limits from: minimum time: " +
                                failure_text(minimum_time) + "; the paper's strategy: " +
                                failure_text(reference) + "; minimum propellant: " +
                                failure_text(unlimited) + " (give max_transfer_time_s)");
      }
      limits = default_trade_limits(
          *shortest, unlimited_plan ? std::optional(unlimited_plan->transfer_time_s) : std::nullopt);
    }
    // A limit the plan without one already meets needs no solve of its own when it is the
    // last default one, appended for that plan.
    const bool last_is_unlimited =
        unlimited_plan != nullptr && limits.back() == unlimited_plan->transfer_time_s;
    const std::size_t solved = limits.size() - (last_is_unlimited ? 1 : 0);

    // Minimum propellant under each limit.
    std::vector<call::Job<TransferPlan>> point_jobs;
    for (std::size_t i = 0; i < solved; ++i) {
      point_jobs.push_back(call::plan_job(
          options_.planner, with_strategy(base, Strategy::kMinimumPropellant, limits[i])));
    }
    Computation<TransferPlan> points(std::move(point_jobs), options_.sweep_threads, ends_trade);
    // The limits ascend, so a plan that met a tighter limit meets every looser one: each point
    // is the cheapest plan found at or below its limit (the optimizer, started afresh per limit,
    // can miss a solution a tighter limit found, and the curve must not rise with time); the
    // plan without a limit counts from its own transfer time on.
    std::optional<TransferPlan> cheapest;
    auto consider = [&cheapest](const TransferPlan* found) {
      if (found != nullptr && (!cheapest || found->effective_delta_v.total_mps <
                                                cheapest->effective_delta_v.total_mps)) {
        cheapest = *found;
      }
    };
    for (std::size_t i = 0; i < limits.size(); ++i) {
      Outcome<TransferPlan> outcome;
      if (i < solved) {
        outcome = call::await_job(context, points, i, options_.cancel_poll_interval);
        if (ends_call(outcome)) {
          if (const auto failed = points.first_failure()) {
            return call::failure_status(points.failure_outcome(), points.cause(),
                                        point_name(*failed, limits[*failed]));
          }
          return call::failure_status(outcome, points.cause(), point_name(i, limits[i]));
        }
      }
      v1::TradePropellantAgainstTimeResponse response;
      response.set_point_index(static_cast<int>(i));
      response.set_max_transfer_time_s(limits[i]);
      consider(plan_of(outcome));
      if (unlimited_plan != nullptr && unlimited_plan->transfer_time_s <= limits[i]) {
        consider(unlimited_plan);
      }
      if (cheapest) {
        to_proto(*cheapest, options_.served_by, response.mutable_plan());
      } else {
        to_proto(*outcome.error(), response.mutable_failure());
      }
      if (i == 0) {
        if (const TransferPlan* plan = plan_of(reference)) {
          to_proto(*plan, options_.served_by, response.mutable_reference());
        } else {
          to_proto(*reference.error(), response.mutable_reference_failure());
        }
        if (const auto bounds = trade_bounds(
                plan_of(reference), {plan_of(minimum_time), unlimited_plan, plan_of(outcome)})) {
          to_proto(*bounds, response.mutable_bounds());
        }
      }
      outcome = Outcome<TransferPlan>{};  // release the plan before the (possibly slow) write
      if (!writer->Write(response)) {
        points.stop(StopCause::kClientCancelled);
        return grpc::Status(grpc::StatusCode::CANCELLED, "client went away during the trade");
      }
    }
    return grpc::Status::OK;
  });
}

}  // namespace apsis::server
