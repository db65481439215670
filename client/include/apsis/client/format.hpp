#pragma once

// Rendering of apsis.v1 responses as the `apsis` command prints them: table (for people), json
// (protobuf's JSON mapping, proto field names) and csv (a header and rows).

#include <google/protobuf/message.h>

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "apsis/v1/transfer_planner.pb.h"

namespace apsis::client {

enum class OutputFormat { kTable, kJson, kCsv };

// "table", "json" or "csv"; throws std::invalid_argument otherwise.
OutputFormat parse_output_format(std::string_view name);

// One line of protobuf JSON (proto field names, default values printed) ending in '\n'.
std::string to_json_line(const google::protobuf::Message& message);

// A plan: the arcs, then the delta-v per phase beside the impulsive reference, the transfer
// time, the final orbit and who computed it.
std::string plan_table(const apsis::v1::PlanTransferResponse& plan);

// `apsis plan --plot`: an SVG of the history in five panels on one time axis (hours, or days
// past two days): a, e, i, mass ratio, the thrust direction in RTN as two angles (in-plane from
// T toward R, out of the plane toward N); every arc shaded by its kind (rect class "arc KIND").
std::string plan_svg(const apsis::v1::PlanTransferResponse& plan);

// A plan's arcs, one row each.
std::string plan_arcs_csv(const apsis::v1::PlanTransferResponse& plan);

// A plan's element history, one row per sample.
std::string plan_history_csv(const apsis::v1::PlanTransferResponse& plan);

struct SweepTableOptions {
  bool compare_paper = false;  // add the paper's Table 1 values and our difference from them
};

// A sweep as the paper's Table 1: one row per level (sorted by level_index), then the
// "3 Impulse Approx." row, then which servers computed which levels.
std::string sweep_table(const std::vector<apsis::v1::SweepThrustLevelsResponse>& levels,
                        const SweepTableOptions& options);

// A sweep as CSV, row by row as the levels arrive.
std::string sweep_csv_header(const SweepTableOptions& options);
std::string sweep_csv_row(const apsis::v1::SweepThrustLevelsResponse& level,
                          const SweepTableOptions& options);

// "1e+05" style is avoided: thrust levels print as the paper writes them (100000, 0.01).
std::string format_thrust_level(double thrust_to_mass_n_per_kg);

}  // namespace apsis::client
