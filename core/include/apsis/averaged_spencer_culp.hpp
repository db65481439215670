#pragma once

// Spencer & Culp's strategy in the orbit-averaged model (averaged_dynamics.hpp), for thrust
// levels whose osculating flight is over the revolution budget (below
// kMinPaperThrustToMassNPerKg: its planner integrates 13,309 revolutions LEO to GEO at 1e-4
// N/kg, trial flights included, and the count grows as 1/T). The same phases and
// steering laws as the osculating strategy (spencer_culp.hpp), each averaged over the
// revolution by quadrature with the law evaluated at the nodes:
//   1. first burn: the flight direction (eq. 21) on the whole revolution, until the apogee
//      radius of the mean orbit reaches the target radius;
//   2. plane change: thrust normal to the plane in one window of eccentric-longitude
//      half-width w per revolution, centred on the descending node (where the osculating
//      strategy places the apogee, kApsidesOnNodes), for `count` revolutions, w solved so that
//      the last one ends on the target inclination (the osculating strategy's count windows).
// Without the shadow recircularization has nothing to do: from a circular start the flight
// direction leaves the mean eccentricity at zero (the osculating e at the first burn's end,
// ~2f/(n²a), is that thrust's forced oscillation, 1.4e-3 at 1e-4 N/kg), so the plan ends on a
// circle.
//
// With the Earth's shadow (conical, its penumbra's visible fraction, as averaged_dynamics.hpp;
// the Sun at the epoch + t) the engine is off on the night side: the first burn's thrust is no
// longer symmetric about the orbit and raises a mean eccentricity (0.038 at the plane change's
// end LEO to GEO at 1e-4 N/kg), which the osculating strategy's last two phases remove:
//   3. recircularization: the apogee-holding direction, fired where r/rp is at least the coast
//      ratio, until e reaches max(tolerance, recircularization_switch_eccentricity);
//   4. trim: the same law in windows about apogee, until e reaches the tolerance.
// An eclipse also cuts a window asymmetrically about the node and turns the plane about
// another axis, so with the shadow the windows' node follows the orbit's own.
//
// The windows follow the node: it is carried as a state (its J2 regression integrated), so it
// is defined through i = 0 and the plane change's end is a sign change of the pole's component
// along it. Circular starts only.

#include <vector>

#include "apsis/averaged_minimum_time.hpp"
#include "apsis/transfer.hpp"

namespace apsis {

// The integrator's tolerance per component, absolute and relative (odeint's test: |err| ≤
// tol (1 + |y| + dt |ẏ|)): a to ~4e-6 km at GEO, the inclination to ~1e-8°, the revolution
// count to ~1e-6 of a window.
inline constexpr double kAveragedSpencerCulpTolerance = 1e-10;

// The schedule's firing time, ∫ (the share of the revolution the engine is asked to fire on)
// dt before the shadow, at the path's steps.
struct FiringTime {
  std::vector<double> t_s;
  std::vector<double> firing_s;
  std::vector<double> rates;  // d(firing_s)/dt
  // Interpolated as the path (cubic Hermite), `time_s` clamped to the recorded span.
  [[nodiscard]] double at(double time_s) const;
};

struct AveragedSpencerCulp {
  // The path (its costates zero), its Δv, time, revolutions, eclipse time and final orbit.
  AveragedTransfer path;
  double first_burn_end_s = 0.0;
  double plane_change_end_s = 0.0;
  double recircularization_end_s = 0.0;  // recircularization and trim (with the shadow only)
  PlaneChangeSolution plane_change;  // windows: the plane change's revolutions
  FiringTime firing;
};

// `cancelled` is polled every 16 integrator steps.
Expected<AveragedSpencerCulp> solve_averaged_spencer_culp(const TransferRequest& request,
                                                          const CancelCheck& cancelled);

// The plan: the first burn as one arc (with the shadow, cut by an eclipse arc wherever the orbit
// crosses it, eclipse_cut_arcs), then per revolution of the plane change (and of the
// recircularization) a coast and a burn window at its end: the averaged model carries no
// position along the orbit, so the windows are placed by the revolution count, each as long as
// the revolution's firing time. A coast holds its revolution's starting state and the window's
// arc takes it to the next revolution's, with the revolution's whole Δv (the averaged state
// moves through the whole revolution); with the shadow an eclipse arc, the revolution's share
// of the eclipse time, closes the window. Without its history; kBudgetExceeded when the arcs
// are more than options.max_arcs.
Expected<TransferPlan> averaged_spencer_culp_plan(const TransferRequest& request,
                                                  const AveragedSpencerCulp& solved);

}  // namespace apsis
