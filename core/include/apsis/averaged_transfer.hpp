#pragma once

// Minimum-time transfers through the orbit-averaged model (averaged_minimum_time.hpp), as
// plan_transfer answers them: FIDELITY_AVERAGED, and the osculating flight of the same optimal
// steering, re-planned along the way (FIDELITY_OSCULATING from an elliptical start or below
// kMinOsculatingThrustToMassNPerKg: replanned_averaged_flight).

#include "apsis/averaged_minimum_time.hpp"
#include "apsis/phase_engine.hpp"
#include "apsis/transfer.hpp"

namespace apsis {

// The request's start as an elliptical orbit (a circular initial_orbit has e = 0, its node on
// the f axis and the start at its node).
EllipticalStartOrbit start_orbit_of(const TransferRequest& request);
// The osculating state at the start (mass ratio 1).
engine::StateVector start_state_of(const TransferRequest& request);

// The orbit the averaged model starts from. Without J2: the request's start. With J2 the
// request's start is an osculating orbit, and the averaged model's elements are mean ones:
// the osculating elements over one coasting revolution under J2 (sampled uniformly in time,
// their secular drift over the revolution removed), averaged. J2's first-order short-period
// terms are periodic in the mean anomaly with zero mean, so this is the mean orbit to O(J2²).
// At a 250 km GTO perigee the two differ by ~0.5 % in a, which moves the averaged optimum by
// percents (the osculating flight from the same start: averaged_transfer_test).
// An error only if that coast fails (kCancelled never: it is not polled, one revolution).
Expected<EllipticalStartOrbit> averaged_start_orbit_of(const TransferRequest& request);

// `warm_start`: shooting unknowns to try first (else those of a recent solve of the same start).
Expected<AveragedTransfer> solve_averaged(const TransferRequest& request, const CancelCheck& cancelled,
                                          std::optional<Eigen::VectorXd> warm_start = std::nullopt);
// The same from `start` as the averaged model's (mean) orbit, as it is.
Expected<AveragedTransfer> solve_averaged_from(const TransferRequest& request, const EllipticalStartOrbit& start,
                                               const CancelCheck& cancelled,
                                               std::optional<Eigen::VectorXd> warm_start = std::nullopt);

// The plan of an averaged solution: one spiral arc, the slow elements as its history. With the
// Earth's shadow, the spiral is cut by an eclipse arc (ArcKind::kEclipse) on every revolution
// that crosses the shadow (averaged_arcs).
Expected<TransferPlan> averaged_plan(const TransferRequest& request, const AveragedTransfer& solution);

// The arcs of an averaged solution. The averaged model carries no position along the orbit, so
// the eclipses are placed by the mean longitude λ(t) = λ0 + 2π·revolutions(t) (∫ n dt of the
// mean motion, from the request's start), with each revolution's shadow arcs (shadow_arcs) at
// its mean elements and the Sun at that time. Not included: the secular J2 rate of λ beyond n
// (3/4 n J2 (R/p)² √(1 − e²)(3 cos² i − 1), ~1e-4 of n at GEO), which shifts where in a
// revolution an eclipse falls but not its length.
std::vector<Arc> averaged_arcs(const TransferRequest& request, const AveragedTransfer& solution);

// A stretch of an averaged trajectory on which the engine fires wherever the orbit is lit.
struct FiringStretch {
  ArcKind kind = ArcKind::kSpiral;
  Phase phase = Phase::kSpiral;
  double from_s = 0.0;
  double to_s = 0.0;
};

// The stretch as `kind` arcs cut by an eclipse arc (ArcKind::kEclipse, no Δv) wherever the
// orbit crosses the shadow, placed as averaged_arcs says, λ(0) = `start_mean_longitude_rad`;
// one arc without request.earth_shadow. The arcs' Δv, from the trajectory's mass, add up to
// the stretch's.
std::vector<Arc> eclipse_cut_arcs(const TransferRequest& request, const AveragedTrajectory& trajectory,
                                  double start_mean_longitude_rad, const FiringStretch& stretch);

// The history of an averaged solution sampled every `step_s`: t = n·step_s < duration, then the
// end itself. for_each_averaged_sample hands each sample to `sink` in time order and returns
// false as soon as the sink does.
std::int64_t averaged_history_sample_count(const AveragedTransfer& solution, double step_s);
// Each sample carries the arc it falls on (`arcs`, as averaged_arcs) and is thrusting except
// in an eclipse.
bool for_each_averaged_sample(const AveragedTransfer& solution, const std::vector<Arc>& arcs,
                              double step_s, const std::function<bool(const HistorySample&)>& sink);
// kBudgetExceeded on history_step_s: `samples` is above `max_samples`.
Error history_too_long(std::int64_t samples, std::int64_t max_samples);

// The osculating flight of the averaged optimum's steering: u* = Bᵀλ/|Bᵀλ| at the osculating
// state, λ the averaged costates at the same time; the spiral ends where the semi-major axis
// reaches the target's on the averaged path's last approach to it.
engine::Schedule averaged_steering_schedule(const TransferRequest& request,
                                            const AveragedTransfer& solution);

// The osculating flight guided by re-planning, as an operator flies an electric orbit raising:
// the averaged optimum is solved from the start and flown for 1/kReplanSegments of its
// duration, then solved again from the flight's mean state over its last revolution (the
// osculating elements averaged over it: the thrust's forced response and J2's short-period
// terms removed; its mass, its date), from the last solution's costates there, and so on; a
// solution with at most kLastSegmentFraction segments left is flown to its end time (its mean
// orbit is then the target's; the osculating a is off by the short-period oscillation, up to
// 2f/n²; measured, a cut-off where the osculating a reaches the target's left e 0.0058). The
// open-loop flight of the first solution (averaged_steering_schedule) drifts off the
// optimum's schedule: from a GTO at 1e-4 N/kg it arrives with e = 0.0058.
inline constexpr int kReplanSegments = 16;
inline constexpr double kLastSegmentFraction = 1.5;
inline constexpr int kMaxReplanSegments = 4 * kReplanSegments;
struct ReplannedFlight {
  engine::Schedule schedule;  // one phase per segment, each steered by its own solution
  engine::PhaseRun flown;     // the schedule flown from the request's start
  int replans = 0;
};
Expected<ReplannedFlight> replanned_averaged_flight(const TransferRequest& request,
                                                    const engine::Propulsion& propulsion,
                                                    const engine::IntegratorSettings& settings,
                                                    const CancelCheck& cancelled);

}  // namespace apsis
