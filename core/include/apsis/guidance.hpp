#pragma once

// Fourier-driven guidance: the control angles re-expressed from fitted histories (paper eqs. 13
// and 17, re-derived with the thrust-acceleration factor, ERRATA 14), and the replay that flies
// the planned arc schedule with those angles and measures how far it lands from the plan.
//
// Eccentricity (eqs. 6-10, 12-13). With u = (cos α cos β, sin α cos β, sin β) in f, g, w and
// a_T = (T/m0)/η the thrust acceleration,
//   de/dt = a_T [ (A cos α + B sin α) cos β + D sin β ],
//   A = (h M21 + k M31)/e,  B = (h M22 + k M32)/e,  D = (h M23 + k M33)/e.
// Given β and a commanded ė (the fit's rate), α solves A cos α + B sin α = C with
//   C = (ė/a_T − D sin β)/cos β;  with R = √(A² + B²), φ = atan2(B, A): α = φ ± acos(C/R).
// The root nearer a reference yaw is taken (the planned yaw at that time: the root the original
// control law flew). |C| > R has no solution: α = φ (C > 0) or φ + π (C < 0), the extremal
// rate, counted as saturated. e → 0 (the direction (h, k)/e is undefined), R → 0 or cos β → 0
// are singular: the reference yaw is flown and the sample is counted as singular.
//
// Inclination (eqs. 14-17). With s = tan(i/2) = √(p² + q²), ṗ = a_T M43 sin β, q̇ = a_T M53 sin β:
//   di/dt = 2(p ṗ + q q̇)/(s(1 + s²)) = a_T W sin β,  W = 2(p M43 + q M53)/(s(1 + s²)),
// so sin β = (di/dt)/(a_T W) — eq. 17 with the factor a_T restored (its tan(i/2) sec²(i/2)/2 is
// s(1 + s²)/2). |sin β| > 1 is saturated (β = ±π/2); i → 0 (the node, hence the sign of W, is
// undefined) or W → 0 (spacecraft 90° from the line of nodes, where normal thrust only turns the
// node) are singular: the reference pitch is flown.

#include <optional>
#include <string>
#include <vector>

#include "apsis/dynamics.hpp"
#include "apsis/fit.hpp"
#include "apsis/transfer.hpp"

namespace apsis {

enum class AngleStatus {
  kSolved,     // the commanded rate is met exactly
  kSaturated,  // |commanded| beyond what the thrust can give: the extremal angle is flown
  kSingular,   // the rate does not depend on the angle (or its direction is undefined)
};
const char* to_string(AngleStatus status);

// Below this eccentricity the direction (h, k)/e is taken as undefined (eq. 13 singular).
inline constexpr double kGuidanceSingularEccentricity = 1e-12;
// Below this inclination the line of nodes is taken as undefined (eq. 17 singular).
inline constexpr double kGuidanceSingularInclinationRad = 1e-12;
// Relative size under which the angle's lever arm (R against the in-plane rows of M, W against
// the out-of-plane rows) is taken as zero.
inline constexpr double kGuidanceSingularLeverRatio = 1e-9;

struct AngleSolution {
  double angle_rad = 0.0;
  AngleStatus status = AngleStatus::kSolved;
  // The most the angle can give: a_T·R·cos β + a_T·D sin β for ė (at C = ±R), a_T·|W| for di/dt.
  double max_rate_per_s = 0.0;
};

// Eq. 13: the yaw giving de/dt = e_rate_per_s at the given pitch. `m` is gauss_matrix(el, F).
// Below `singular_eccentricity` the reference yaw is flown (status kSingular).
AngleSolution yaw_for_eccentricity_rate(
    const Equinoctial& el, const GaussMatrix& m, double pitch_rad, double e_rate_per_s,
    double thrust_accel_kmps2, double reference_yaw_rad,
    double singular_eccentricity = kGuidanceSingularEccentricity);

// Eq. 17: the pitch giving di/dt = i_rate_rad_per_s (β ∈ [−π/2, π/2]; the in-plane part of the
// thrust follows the yaw the caller flies).
AngleSolution pitch_for_inclination_rate(const Equinoctial& el, const GaussMatrix& m,
                                         double i_rate_rad_per_s, double thrust_accel_kmps2,
                                         double reference_pitch_rad);

// de/dt (eq. 10) and di/dt (eq. 15) of an element-rate vector (a, h, k, p, q, λ).
double eccentricity_rate(const Equinoctial& el, const Eigen::Matrix<double, 6, 1>& rates);
double inclination_rate(const Equinoctial& el, const Eigen::Matrix<double, 6, 1>& rates);

// u = (cos α cos β, sin α cos β, sin β) of eqs. 6-8.
Vector3 thrust_direction(double yaw_rad, double pitch_rad);

// ---- Fitting a plan's histories ---------------------------------------------------------------

enum class FitQuantity {
  kEccentricity,    // e(t), first burn and recircularization (incl. trim) arcs
  kInclinationDeg,  // i(t) in degrees, plane-change arcs
};
const char* to_string(FitQuantity quantity);

// Fit settings per phase; an unset phase is not fitted (and is replayed on the planned angles).
struct TransferFitOptions {
  std::optional<FitOptions> first_burn;         // ArcKind::kRaiseApogee arcs
  std::optional<FitOptions> plane_change;       // ArcKind::kPlaneChange arcs
  std::optional<FitOptions> recircularization;  // ArcKind::kRecircularize arcs (incl. trim)
  // With a count: false rejects an arc with fewer samples than the count (kInvalidArgument);
  // true fits such an arc with the largest count its samples support (ArcFit says so).
  bool clamp_coefficients_to_samples = false;
  // When set, every fitted arc is sampled at this many uniform times over its own span by flying
  // it again from its planned start with its phase's law (resampled_arc), instead of taking the
  // plan's history: at 1e5 N/kg a 23 ms first burn has no history sample at any step the
  // transfer's 200000-sample cap allows. Needs the request (fit_transfer's request overload).
  std::optional<int> samples_per_arc;
};
// The paper's counts, Fourier on every phase: 317 (first burn), 81 (plane change), 563 (recirc).
inline constexpr int kPaperFirstBurnCoefficients = 317;
inline constexpr int kPaperPlaneChangeCoefficients = 81;
inline constexpr int kPaperRecircularizationCoefficients = 563;
TransferFitOptions paper_fit_options();

struct ArcSamples {
  Eigen::VectorXd t_s;
  Eigen::VectorXd values;  // e, or i in degrees
};
// The samples of one burn arc: its exact start and end states (from the Arc) with the history
// samples of that arc in between. kInvalidArgument (field "arc_index") for a coast or bad index.
Expected<ArcSamples> arc_samples(const TransferPlan& plan, int arc_index, FitQuantity quantity);

struct ArcFit {
  int arc_index = 0;
  ArcKind kind = ArcKind::kRaiseApogee;
  Phase phase = Phase::kFirstBurn;
  FitQuantity quantity = FitQuantity::kEccentricity;
  int requested_coefficients = 0;  // 0 in tolerance mode; > fit.count() when clamped
  FitResult fit;
};

// Fits every burn arc of the selected phases. Needs the plan's history (history_step_s): field
// "history" when it is empty. Errors of one arc's fit name "<phase>.<field>" (e.g.
// "plane_change.coefficients") and the arc in the description. `control`: the stop signal is
// polled between arcs and inside each fit (fit_history); with coefficient counts, the whole
// request's work (samples × coefficients² summed over the arcs) is checked against
// control.budget.max_request_work before any solve, and every solve against the per-solve
// budgets (kBudgetExceeded naming the budget and the figures).
Expected<std::vector<ArcFit>> fit_transfer(const TransferPlan& plan,
                                           const TransferFitOptions& options,
                                           const FitControl& control = {});
// The same, and with options.samples_per_arc the arcs resampled (request: the engine's T/m0, Isp).
Expected<std::vector<ArcFit>> fit_transfer(const TransferRequest& request, const TransferPlan& plan,
                                           const TransferFitOptions& options,
                                           const FitControl& control = {});

// One burn arc flown again from its planned start with its phase's law (flight direction, orbit
// normal, apogee holding) until its mass ratio reaches the planned end's, i.e. for exactly its
// planned burn time, sampled at `samples` uniform times (plan time) from start to end.
// kInvalidArgument: "arc_index" (a coast, or not one of the paper's burn kinds), "samples_per_arc"
// (below kMinFitSamples or above kMaxFitSamples).
Expected<ArcSamples> resampled_arc(const TransferRequest& request, const TransferPlan& plan,
                                   int arc_index, FitQuantity quantity, int samples);

// ---- Replay -----------------------------------------------------------------------------------

// Engine and navigation errors of a flight (all zero: the nominal flight).
struct Perturbation {
  double thrust_error_percent = 0.0;  // T = T_nominal·(1 + x/100)
  double isp_error_percent = 0.0;     // Isp = Isp_nominal·(1 + x/100)
  // Initial-state error: the position moved along the local radial direction by this much, the
  // velocity along the flight direction (signed; the orbit is recomputed from the moved state).
  double position_error_km = 0.0;
  double velocity_error_mps = 0.0;
};
inline constexpr double kMaxThrustErrorPercent = 20.0;
inline constexpr double kMaxIspErrorPercent = 20.0;
inline constexpr double kMaxPositionErrorKm = 100.0;
inline constexpr double kMaxVelocityErrorMps = 100.0;
// Every violation, named by the field (thrust_error_percent, ...), prefixed by `prefix`.
std::vector<FieldViolation> validate(const Perturbation& p, const std::string& prefix = "");
bool is_nominal(const Perturbation& p);
// The start state with the initial-state error applied (mass ratio unchanged).
ArcState perturbed_start(const ArcState& start, const Perturbation& p);


inline constexpr double kReplayPlannedYawBelowEccentricity = 1e-3;

struct ReplayOptions {
  TransferFitOptions fits = paper_fit_options();
  // Dormand–Prince 5(4) tolerances, per component abs + rel·|x|.
  double abs_tol = 1e-10;
  double rel_tol = 1e-10;
  // Eq. 13 is flown only once e reaches this; below it the planned yaw is flown (counted as
  // singular). Why: the first burn starts from a circular orbit, where eq. 13 is singular (e = 0)
  // and then sits on its double root (tangential thrust at the newborn perigee is the extremum
  // of de/dt), so a relative rate error δ turns the yaw by √(2δ) and with it the newborn line of
  // apsides, which the schedule (apogee on the node) depends on. Flying the plan for the first
  // 1e-3 of eccentricity (~10 s at 1 N/kg, ~40 s at 0.1 N/kg) removes that: at 0.1 N/kg the
  // final Δi goes from 0.040° to 5e-5°. kGuidanceSingularEccentricity gives the literal law.
  double singular_eccentricity = kReplayPlannedYawBelowEccentricity;
  // Not in the paper: when set, the commanded rate also pulls the flown value back to the fit,
  // rate = fit'(t) + (fit(t) − value)/τ (e and i in their fitted units), τ in seconds.
  std::optional<double> feedback_time_constant_s;
  // Engine and navigation errors the replay is flown with (guidance_flight.hpp): the true thrust
  // and Isp drive the dynamics while eq. 13/17 use the nominal acceleration; the start state is
  // moved by the initial-state error. The schedule stays the plan's (open loop in time).
  Perturbation perturbation;
};

struct ArcReplay {
  int arc_index = 0;
  ArcKind kind = ArcKind::kCoast;
  Phase phase = Phase::kFirstBurn;
  bool fourier_driven = false;  // false: flown on the planned angles, interpolated in time
  ArcState planned_end;
  ArcState replayed_end;
  // Accepted integrator steps, and how many of them started saturated or singular.
  int steps = 0;
  int saturated_steps = 0;
  int singular_steps = 0;
  double saturated_time_s = 0.0;
  double singular_time_s = 0.0;
};

struct ReplayResult {
  std::vector<ArcFit> fits;
  std::vector<ArcReplay> arcs;
  OrbitSummary planned_final;
  OrbitSummary replayed_final;
  double final_semi_major_axis_error_km = 0.0;  // replayed − planned
  double final_semi_major_axis_relative_error = 0.0;
  double final_eccentricity_error = 0.0;
  double final_inclination_error_deg = 0.0;
  double planned_delta_v_mps = 0.0;
  double replayed_delta_v_mps = 0.0;
  double delta_v_error_mps = 0.0;
  // The replay flies the planned schedule, so arc timing and transfer time match by construction
  // (transfer_time_error_s == 0); the burn time, hence Δv, can differ only through rounding.
  double transfer_time_error_s = 0.0;
  int steps = 0;
  int saturated_steps = 0;
  int singular_steps = 0;
};

// Flies plan.arcs in order from the plan's start state with the same dynamics (eq. 1 with
// T/m = (T/m0)/η, eq. 5): coasts analytically (only λ moves), burns by dopri5 with the angles
// from the fits of the selected phases (eq. 13 yaw given the planned pitch on e arcs, eq. 17
// pitch with the planned yaw on i arcs) or, for unselected phases, the planned angles
// interpolated linearly from the history. The plan needs its history (history_step_s).
// `control` is passed to fit_transfer; its stop signal is also polled between arcs and every
// kReplayCancelPollSteps integrator steps, and every step is reported to control.on_work.
inline constexpr int kReplayCancelPollSteps = 256;
Expected<ReplayResult> replay_transfer(const TransferRequest& request, const TransferPlan& plan,
                                       const ReplayOptions& options,
                                       const FitControl& control = {});

}  // namespace apsis
