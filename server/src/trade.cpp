#include "apsis/server/trade.hpp"

#include <algorithm>
#include <cmath>

namespace apsis::server {

std::vector<double> default_trade_limits(double shortest_transfer_time_s,
                                         std::optional<double> unlimited_transfer_time_s) {
  std::vector<double> limits;
  for (const double factor : kTradeLimitFactors)
    limits.push_back(factor * shortest_transfer_time_s);
  if (unlimited_transfer_time_s && *unlimited_transfer_time_s > limits.back()) {
    const double ratio = std::pow(*unlimited_transfer_time_s / limits.back(),
                                  1.0 / (kTradeLimitsToUnlimited + 1));
    for (int i = 0; i < kTradeLimitsToUnlimited; ++i) limits.push_back(limits.back() * ratio);
    limits.push_back(*unlimited_transfer_time_s);
  }
  return limits;
}

std::vector<double> requested_trade_limits(const v1::TradePropellantAgainstTimeRequest& request) {
  std::vector<double> limits(request.max_transfer_time_s().begin(),
                             request.max_transfer_time_s().end());
  std::sort(limits.begin(), limits.end());
  return limits;
}

std::optional<double> shortest_transfer_time_s(const TransferPlan* minimum_time,
                                               const std::vector<const TransferPlan*>& others) {
  if (minimum_time != nullptr) return minimum_time->transfer_time_s;
  std::optional<double> shortest;
  for (const TransferPlan* plan : others) {
    if (plan != nullptr && (!shortest || plan->transfer_time_s < *shortest)) {
      shortest = plan->transfer_time_s;
    }
  }
  return shortest;
}

std::optional<TransferBounds> trade_bounds(const TransferPlan* reference,
                                           const std::vector<const TransferPlan*>& others) {
  if (reference != nullptr) return reference->bounds;
  for (const TransferPlan* plan : others) {
    if (plan == nullptr) continue;
    if (!plan->bounds) continue;
    TransferBounds bounds = *plan->bounds;
    bounds.gap_to_impulsive_optimum_percent = 0.0;
    return bounds;
  }
  return std::nullopt;
}

bool is_point_failure(const Error& error) { return precondition_report(error).has_value(); }

void to_proto(const Error& error, v1::PlanFailure* out) {
  const std::optional<PreconditionReport> report = precondition_report(error);
  if (!report) return;
  out->set_message(report->message);
  if (report->failure.violations_size() > 0) {
    out->set_type(report->failure.violations(0).type());
    out->set_subject(report->failure.violations(0).subject());
  }
}

}  // namespace apsis::server
