#pragma once

// An oracle independent of the planner's equations: a plan flown again in Cartesian
// coordinates (r, v, η; two-body gravity plus thrust) from its own steering history alone. The
// engine is on exactly during the plan's burn arcs; the thrust direction is the history's
// yaw/pitch (in the f, g, w frame of the replay's own osculating orbit) interpolated between
// samples of the same arc.

#include <functional>

#include "apsis/dynamics.hpp"
#include "apsis/equinoctial.hpp"
#include "apsis/transfer.hpp"

namespace apsis::testing {

struct CartesianReplay {
  Equinoctial final_elements;
  double final_mass_ratio = 1.0;
};

// The thrust direction on burn arc `arc_index` at time t for the osculating elements of the
// Cartesian state, as a unit vector in their f, g, w frame.
using CartesianSteering =
    std::function<Vector3(std::size_t arc_index, const Equinoctial& el, double t_s)>;

// Flies plan.arcs in Cartesian coordinates from the first arc's start: engine on during burn
// arcs, along `steering`. Dormand–Prince 5(4) at 1e-12.
CartesianReplay fly_arcs_cartesian(const TransferRequest& request, const TransferPlan& plan,
                                   const CartesianSteering& steering);

// The plan must carry a history (request.history_step_s) with samples on every burn arc.
CartesianReplay fly_history_cartesian(const TransferRequest& request, const TransferPlan& plan);

}  // namespace apsis::testing
