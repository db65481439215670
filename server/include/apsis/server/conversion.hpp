#pragma once

// Conversion between the apsis.v1 messages and core's types. No validation here beyond what
// a conversion needs (unknown enum values); see validation.hpp.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "apsis/ccsds.hpp"
#include "apsis/error.hpp"
#include "apsis/time_scales.hpp"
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

// Fills `out` from a core plan; `served_by` names this server instance. `with_history` false
// leaves the history out (StreamTrajectory sends it as samples).
void to_proto(const TransferPlan& plan, const std::string& served_by, v1::PlanTransferResponse* out,
              bool with_history = true);

// Argument of latitude of the plan's start (from the ascending node, along the motion), degrees
// in [0, 360); 0 for a plan without arcs. With the initial inclination 0 the node is undefined
// and the angle is measured from +x.
double initial_argument_of_latitude_deg(const TransferPlan& plan);

// When and how a plan is placed in space, for its states and exports: the request's epoch (t = 0)
// and time system, and the rotation of the planner's frame (initial node on +x) to the initial
// RAAN.
struct PlanPlacement {
  Epoch epoch;
  TimeSystem time_system = TimeSystem::kUtc;
  double initial_raan_deg = 0.0;
};
// The epoch of a request that gives none: J2000.0.
Epoch default_plan_epoch();
// Fails (kInvalidArgument on "epoch" or "time_system") for an unknown time system or an epoch
// that does not parse in it.
Expected<PlanPlacement> to_core_placement(const v1::PlanTransferRequest& request);
Expected<PlanPlacement> to_core_placement(const v1::SweepThrustLevelsRequest& request);

// Core's export options for an ExportTrajectory request (empty names = core's defaults), with
// reproducibility_stamp(core, plan) as the export's comments.
ExportOptions to_core_export_options(const v1::ExportTrajectoryRequest& request,
                                     const TransferRequest& core, const TransferPlan& plan,
                                     const PlanPlacement& placement, const Epoch& creation_date);
// What reproduces a plan, one line each: the Apsis version and git revision, the strategy and
// fidelity, the force model and its constants, the integrator and its tolerances
// (PlanTransferResponse.reproducibility_stamp).
std::vector<std::string> reproducibility_stamp(const TransferPlan& plan);
// The same, and the inputs that are not in an export's own keywords (the export's comments).
std::vector<std::string> reproducibility_stamp(const TransferRequest& core, const TransferPlan& plan);
// The GMAT thrust history file name of a request (empty = "apsis_transfer.thf").
std::string thrust_history_file_name(const v1::ExportTrajectoryRequest& request);

// A plan's history samples as EME2000 trajectory samples (the planner's frame rotated by the
// initial RAAN). Holds references: `plan` (for its arcs) and `request` must outlive it.
class TrajectorySampler {
 public:
  TrajectorySampler(const TransferRequest& request, const TransferPlan& plan,
                    const PlanPlacement& placement, bool include_epochs);
  void sample(const HistorySample& sample, v1::TrajectorySample* out) const;

 private:
  const TransferPlan& plan_;
  PlanPlacement placement_;
  double raan_rad_ = 0.0;
  double thrust_to_mass_kmps2_ = 0.0;
  std::optional<double> initial_mass_kg_;
  bool include_epochs_ = false;
};

}  // namespace apsis::server
