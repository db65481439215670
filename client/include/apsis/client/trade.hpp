#pragma once

// `apsis trade`: the minimum-propellant delta-v and transfer time under each transfer-time
// limit (TradePropellantAgainstTime), as a table, CSV, and an SVG curve with the paper's
// strategy's point and the bounds marked.

#include <string>
#include <vector>

#include "apsis/v1/transfer_planner.pb.h"

namespace apsis::client {

using TradePoints = std::vector<apsis::v1::TradePropellantAgainstTimeResponse>;

// One row per point (limit, delta-v, transfer time, gap; or why it is infeasible), then the
// paper's strategy's plan and the bounds.
std::string trade_table(const TradePoints& points);

// A header and one row per point; the reference and the bounds (sent once) repeat on every row.
std::string trade_csv(const TradePoints& points);

// An SVG document: delta-v against transfer time (hours, or days for long transfers) through
// the feasible points (class "trade-curve", markers "trade-point"), the paper's strategy's
// point ("reference-point"), the impulsive optimum and low-thrust limit as labelled
// horizontal lines ("bound impulsive-optimum", "bound low-thrust-limit"), a legend ("legend")
// and axis labels ("axis-label").
std::string trade_svg(const TradePoints& points);

}  // namespace apsis::client
