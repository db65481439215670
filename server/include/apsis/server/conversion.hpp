#pragma once

// Conversion between the apsis.v1 messages and core's types. No validation here beyond what
// a conversion needs (unknown enum values); see validation.hpp.

#include <string>
#include <vector>

#include "apsis/transfer.hpp"
#include "apsis/v1/transfer_planner.pb.h"

namespace apsis::server {

// The thrust levels of Table 1, used when a sweep request lists none (N/kg).
inline constexpr double kPaperThrustLevelsNPerKg[] = {1e5, 1e4, 1e3, 100.0, 10.0, 1.0, 0.1, 0.01};

// The core request for a plan, with issue 3's defaults applied: an absent orbit is the paper's,
// specific_impulse_s 0 and final_eccentricity_tolerance 0 are core's defaults, history_step_s 0
// is no history. Values that are merely out of range are passed on for core's validate().
TransferRequest to_core(const v1::PlanTransferRequest& request);

// The core request shared by every level of a sweep; thrust_to_mass_n_per_kg is left at core's
// default and is set per level by the caller.
TransferRequest to_core_base(const v1::SweepThrustLevelsRequest& request);

// The core request shared by every point of a trade: its orbits, level, Isp and tolerance, the
// paper's strategy and no time limit; the caller sets the strategy and limit per point.
TransferRequest to_core_base(const v1::TradePropellantAgainstTimeRequest& request);

// The sweep's levels: the request's, or the paper's when it lists none.
std::vector<double> thrust_levels(const v1::SweepThrustLevelsRequest& request);

// The strategy both ways; UNSPECIFIED (and any unknown value, which validation rejects) is
// the paper's. A plan's strategy is never reported as UNSPECIFIED.
Strategy to_core(v1::Strategy strategy);
v1::Strategy to_proto(Strategy strategy);

// Core's enums, orbit summary and bounds as their apsis.v1 counterparts.
v1::ArcKind to_proto(ArcKind kind);
v1::Phase to_proto(Phase phase);
void to_proto(const OrbitSummary& orbit, v1::OrbitSummary* out);
void to_proto(const TransferBounds& bounds, v1::TransferBounds* out);

// Fills `out` from a core plan; `served_by` names this server instance.
void to_proto(const TransferPlan& plan, const std::string& served_by,
              v1::PlanTransferResponse* out);

}  // namespace apsis::server
