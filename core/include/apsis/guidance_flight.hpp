#pragma once

// Flying a guidance set (guidance_set.hpp): the tracked Fourier guidance of issue 12, and the
// engine and navigation errors it is flown against.
//
// The flight reuses the planner's phase engine (phase_engine.hpp) and the paper's phases
// (first burn, plane change, recircularization, trim) with their events: each burn of a phase is
// one run of the engine with the phase's stop events and end event, its steering replaced by
// evaluate_guidance on that burn's entry of the set. So burns end where the plan's phases end
// them (apogee radius reached, eccentricity reached), not at the fitted end time; plane-change
// windows stop when the plane has turned to its planned end-of-window pole (see GuidanceEvents).
// A phase that needs more burns than the set has flies the extra ones on the reference direction
// (counted in unfitted_burns). The recircularization starts where the plan's did, where the last
// planned window ended, coasting there when the plane change ended elsewhere (its fitted e(Δv)
// was flown from there).
//
// Where the law is inside a burn: the velocity gained since the burn started (see
// evaluate_guidance), what an accelerometer integrates. The engine's steering sees the state, not
// t, so the flight reads it off the mass ratio, Δv = c·ln(η0/η) with the flown engine's c: exact
// for constant thrust (the rocket equation), to rounding.
// The law's thrust acceleration is the nominal one (set.thrust_to_mass_n_per_kg over the mass
// ratio): a thrust error is not known to the guidance, only its effect on the state. The state
// the law sees is the flown one (navigation after the initial dispersion is perfect).

#include <optional>
#include <vector>

#include "apsis/error.hpp"
#include "apsis/guidance.hpp"
#include "apsis/guidance_set.hpp"
#include "apsis/transfer.hpp"

namespace apsis {

// The guidance set of a plan and its fits (fit_transfer): per fitted arc its coefficients and law,
// τ = kTrackingTimeFraction × the arc's planned duration, κ = kGuidanceRegularization or more
// where the fit's own rate error would turn the angle by more than kFitRateAngleErrorRad; the
// events from the request and plan.
// kInvalidArgument when the plan is not the paper's strategy (no such phases to fly).
// A plane-change window may run this much past its planned half-width before its guard stops it
// (a window is cut where normal thrust still turns the plane efficiently: past ~1.1 the lever
// cos(u) falls and further from apogee it changes sign); the plane change then flies more
// windows until the pole is reached, at most plane_change_window_budget in all.
inline constexpr double kWindowGuardFactor = 1.1;
inline constexpr int kMaxExtraPlaneChangeWindows = 2;
// The windows a plane change may fly: the planned n, each of which may fall as far off apogee as
// perigee (the flown first burn ends with the line of apsides turned away from the node: at
// 0.01 N/kg with issue 12's errors by ~140°, the 4-day spiral sets its apsides where e grew, late
// in the burn), where normal thrust turns the pole by r/h, (1 − e)/(1 + e) of what it does at
// apogee, so n·(1 + e)/(1 − e) windows, rounded up, plus kMaxExtraPlaneChangeWindows for a pole
// error left across the aimed direction. `e`: where the plane change begins.
int plane_change_window_budget(int planned_windows, double eccentricity);
// The plane change is done when the pole is within this of its final planned position (a tenth of
// the landing tolerance on i).
inline constexpr double kPoleReachedDeg = 1e-3;
// The angle error a fit's own rate error may cause on its arc (see regularization_for in
// guidance_flight.cpp, which raises κ to hold it): 0.01 rad costs 5e-5 of the thrust along the
// planned direction.
inline constexpr double kFitRateAngleErrorRad = 0.01;
Expected<GuidanceSet> guidance_set_from_fits(const TransferRequest& request,
                                             const TransferPlan& plan,
                                             const std::vector<ArcFit>& fits);

struct GuidedFlight {
  std::vector<Arc> arcs;
  Equinoctial final_elements;
  double final_mass_ratio = 1.0;
  double transfer_time_s = 0.0;
  double delta_v_mps = 0.0;  // c_true·ln(η0/η1) summed over the burns
  int fitted_burns = 0;
  int unfitted_burns = 0;
  std::int64_t integrator_steps = 0;  // Dormand-Prince steps of the whole flight
  // Law evaluations (every right-hand side and event evaluation on fitted burns) by status.
  std::int64_t solved_evaluations = 0;
  std::int64_t saturated_evaluations = 0;
  std::int64_t singular_evaluations = 0;
};

// Flies the set from `start` (plan time `start_time_s`) with the engine perturbed by `p` (its
// thrust and Isp errors; the initial-state error is the caller's, see perturbed_start). The stop
// signal is polled by the engine and between burns; `on_work` receives the integrator steps of
// every engine run as it ends (WorkReport::replay_steps), a stopped or failed flight's included.
Expected<GuidedFlight> fly_guidance_set(const GuidanceSet& set, const ArcState& start,
                                        double start_time_s, const Perturbation& p,
                                        const CancelCheck& cancelled = {},
                                        const WorkObserver& on_work = {});

// Landing errors (flown − planned) of a flight.
struct Landing {
  double semi_major_axis_error_km = 0.0;
  double semi_major_axis_relative_error = 0.0;
  double eccentricity_error = 0.0;
  double inclination_error_deg = 0.0;
  double delta_v_error_mps = 0.0;
  double transfer_time_error_s = 0.0;
  double delta_v_relative_error = 0.0;       // over the plan's Δv
  double transfer_time_relative_error = 0.0;  // over the plan's transfer time
};
Landing landing_of(const TransferPlan& plan, const GuidedFlight& flight);

// The tracked replay in one call: fit_transfer, guidance_set_from_fits, fly from the plan's
// start perturbed by `p`.
struct TrackedReplay {
  std::vector<ArcFit> fits;
  GuidanceSet set;
  GuidedFlight flight;
  Landing landing;
};
Expected<TrackedReplay> tracked_replay(const TransferRequest& request, const TransferPlan& plan,
                                       const TransferFitOptions& fits, const Perturbation& p,
                                       const FitControl& control = {});

}  // namespace apsis

namespace apsis {

// ---- The smallest uplink ------------------------------------------------------------------------

struct LandingTolerance {
  double inclination_deg = 0.01;
  double eccentricity = 1e-3;
  double semi_major_axis_relative = 1e-3;
  // Also bound what the flight cost, relative to the plan's Δv and transfer time (unset: not
  // checked; lands() compares with the plan, smallest_uplink with the fitted set's own flight).
  // A guided flight can reach the target orbit by a long detour (its feedback steers it there
  // however poor the fit), which lands but is not the plan.
  std::optional<double> delta_v_relative;
  std::optional<double> transfer_time_relative;
};
bool lands(const Landing& l, const LandingTolerance& tol);

struct UplinkArc {
  int arc_index = 0;
  Phase phase = Phase::kFirstBurn;
  int coefficients = 0;  // the fewest whose guided flight lands (0: none up to the base count)
  int samples = 0;       // the samples those coefficients replace
  double compression_ratio = 0.0;  // samples / coefficients
  Landing landing;                 // of the flight at that count
  int flights = 0;                 // guided flights the search flew for this arc
  std::int64_t flight_steps = 0;   // their integrator steps
};

// Per fitted arc, the fewest coefficients (same basis; Fourier counts odd) whose guided flight
// lands within `tol` (its a, e, i against the plan; its Δv and time, when `tol` bounds them,
// against the flight at the count of `base` under the same perturbation), every other arc
// flown at its count of `base`. The count is searched by
// bisection over [1, base count] assuming that landing, once reached, stays reached as the count
// grows (the brute-force scan of the test checks it on one arc); the count found is verified to
// land. The stop signal is polled between flights and inside them. The search is one request of
// `control`: its refits are held to what the base fits and the refits before them left of the
// per-request budget, and every flight's integrator steps go to control.on_work.
Expected<std::vector<UplinkArc>> smallest_uplink(const TransferRequest& request,
                                                 const TransferPlan& plan,
                                                 const TransferFitOptions& base,
                                                 const LandingTolerance& tol, const Perturbation& p,
                                                 const FitControl& control = {});

// The landing of the plan flown with `fits` (a helper of the search, public for its test); the
// flight polls control.cancelled and reports its steps to control.on_work.
Expected<Landing> guided_landing(const TransferRequest& request, const TransferPlan& plan,
                                 const std::vector<ArcFit>& fits, const Perturbation& p,
                                 const FitControl& control = {});

}  // namespace apsis
