#pragma once

// TradePropellantAgainstTime without gRPC's machinery: which transfer-time limits to plan
// minimum propellant under, which plan gives the shortest transfer to start them from, and how
// a point's failure is reported. No core calls: the plans come from the service's Planner.

#include <optional>
#include <vector>

#include "apsis/server/status.hpp"
#include "apsis/transfer.hpp"
#include "apsis/v1/transfer_planner.pb.h"

namespace apsis::server {

// The default limits as multiples of the shortest transfer time.
inline constexpr double kTradeLimitFactors[] = {1.0, 1.25, 1.5, 2.0, 3.0, 5.0};

// The default limits: kTradeLimitFactors times the shortest transfer time and, when the
// minimum-propellant plan without a time limit takes longer than the last of those, its
// transfer time, after kTradeLimitsToUnlimited limits spaced geometrically on the way to it:
// the curve runs on to the cheapest plan found at any transfer time (at 0.1 N/kg on the paper's
// orbits that plan takes 6.3 days, 12 times the minimum time: README, "Which strategy").
inline constexpr int kTradeLimitsToUnlimited = 2;
std::vector<double> default_trade_limits(double shortest_transfer_time_s,
                                         std::optional<double> unlimited_transfer_time_s = std::nullopt);

// The request's limits in ascending order (empty when it gives none: use the default).
std::vector<double> requested_trade_limits(const v1::TradePropellantAgainstTimeRequest& request);

// The time the default limits start from: the minimum-time plan's when there is one, else the
// shortest of the other plans (the paper's strategy's, ...); nullopt when there is no plan.
// Null pointers stand for plans that failed.
std::optional<double> shortest_transfer_time_s(const TransferPlan* minimum_time,
                                               const std::vector<const TransferPlan*>& others);

// The bounds the trade reports: the reference plan's when there is one, else those of the
// first other plan given, its gap zeroed (the gap is the reference's). nullopt when none.
std::optional<TransferBounds> trade_bounds(const TransferPlan* reference,
                                           const std::vector<const TransferPlan*>& others);

// Whether a point's failure is reported in its response (what PlanTransfer reports as
// FAILED_PRECONDITION: infeasible, target missed, not converged) rather than ending the trade.
bool is_point_failure(const Error& error);

// A point's failure as the response carries it; requires is_point_failure(error).
void to_proto(const Error& error, v1::PlanFailure* out);

}  // namespace apsis::server
