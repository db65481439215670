#pragma once

// An uplinkable guidance set and its self-contained evaluator.
//
// A GuidanceSet is what a spacecraft would be sent: per burn arc the fitted coefficients of the
// arc's control quantity (e(t), or i(t) in degrees) with their basis, period and time span, the
// steering law to apply, and per phase the events that end its burns (apogee radius reached,
// window stops, inclination reached, eccentricity reached). evaluate_guidance() turns one arc's
// entry, the Δv gained since that burn started and the (navigated) state into a thrust direction.
// It depends on the Gauss matrix (dynamics.hpp), the closed-form reference directions
// (steering.hpp) and the basis evaluation (fit.hpp), never on the planner; it does not allocate.
//
// The tracked law (issue 12). With q the arc's quantity (e, or i in degrees), q_f(t) its fit:
//   q̇_cmd = q̇_f(t) + sat((q_f(t) − q)/τ),   |sat(x)| ≤ σ·q̇_max(state),
// where q̇_max = a_T·R (e arcs: the extremal |de/dt| over the yaw, eq. 13's R) or a_T·|W| (i arcs,
// eq. 17's W), τ = kTrackingTimeFraction × (planned arc duration) and σ =
// kTrackingCorrectionFraction. Why these: the error dynamics of the loop, unsaturated, are
// δq̇ = −δq/τ, so an error present at the start of a burn (the navigation error, or what the
// previous arc left) decays by exp(−T/τ) = exp(−10) ≈ 4.5e-5 over the burn; τ is a fixed fraction
// of the burn so the gain is the same at 1e5 N/kg (a 23 ms first burn) and at 0.01 N/kg (days).
// σ = 5 % keeps the correction a perturbation of the fitted rate: the loop never asks for more
// than a twentieth of what the thrust can give, so a large error (a 2 % thrust deficit integrated
// over a burn) is removed at a bounded rate instead of swinging the thrust off the plan. An arc
// longer than one revolution gets σ = 0 (guidance_set_from_fits says why).
//
// The angle, well conditioned at the double root. Eq. 13 is A cos α + B sin α = C, i.e.
// R cos(α − φ) = C; when the commanded rate is near the extremum (|C| → R, the recircularization
// flies there for its whole length, ERRATA 14 / guidance_test) the two roots merge and a relative
// rate error δ moves the root by √(2δ): dα/dC = −1/(R sin(α − φ)) is unbounded. Instead of the
// root we take the yaw that minimizes the squared rate error plus a penalty on leaving the
// reference yaw α_ref (the closed-form law the plan flew on that phase, computed from the state):
//   J(α) = (R cos(α − φ) − C)² + (κR)² (α − α_ref)²,
// solved by a safeguarded Newton descent from α_ref (kGuidanceSolverIterations steps at most; the
// local minimizer in the reference's basin). Its sensitivity is bounded, |dα/dC| ≤ 1/(2κR), for
// every C: a relative rate error δ turns the yaw by at most δ/(2κ) (κ = kGuidanceRegularization
// = 0.25, the default; guidance_set_from_fits raises an arc's where its fit is poor: 2δ instead of
// √(2δ), i.e. 2e-5 rad instead of 4.5e-3 rad for δ = 1e-5). Why 0.25: at a
// reference on the extremum (apogee-holding thrust at apogee is exactly the extremum of de/dt)
// J is convex at α_ref as long as the commanded rate is within κ²R of the extremal one; beyond,
// J has two minima symmetric about α_ref and the chosen one would flip with the sign of a
// vanishing gradient (the thrust chatters). κ² = 0.0625 exceeds the correction bound σ = 0.05
// plus the plan's own distance from the extremum on the recircularization (≤ 7e-3 relative), so
// that split cannot happen there. Where the rate is reachable and the lever R sin(α − φ) is large
// against κR, the minimizer is near the eq. 13 root nearest α_ref (within O(κ²) of it); beyond the
// extremum (|C| > R, no root) it stops at the extremal yaw side (counted as saturated), so the
// feasible-rate bound is
// explicit. Eq. 17 is the same problem in the pitch: W sin β = C, extremum at the planned normal
// thrust β = ±π/2, where the same √(2δ) appears; J(β) = (W sin β − C)² + (κW)²(β − β_ref)² with
// β_ref = ±π/2, β clamped to [−π/2, π/2], the in-plane part along the flight direction.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "apsis/dynamics.hpp"
#include "apsis/error.hpp"
#include "apsis/fit.hpp"
#include "apsis/guidance.hpp"
#include "apsis/transfer.hpp"

namespace apsis {

inline constexpr double kTrackingTimeFraction = 0.1;         // τ / planned arc duration
inline constexpr double kTrackingCorrectionFraction = 0.05;  // σ: correction ≤ σ·q̇_max
inline constexpr double kGuidanceRegularization = 0.25;      // κ
inline constexpr int kGuidanceSolverIterations = 12;
// |W| below this fraction of its largest value (|(M43, M53)|·2/(1 + s²)): eq. 17 is not solved.
inline constexpr double kPitchSingularLeverRatio = 1e-3;
inline constexpr double kPitchReferenceBelowInclinationDeg = 0.1;
// Below this eccentricity an e arc flies its reference direction (as the open-loop replay, see
// ReplayOptions::singular_eccentricity: eq. 13 is singular at e = 0 and sits on its double root
// just after).
inline constexpr double kTrackingReferenceBelowEccentricity = kReplayPlannedYawBelowEccentricity;
inline constexpr int kGuidanceSetVersion = 1;

// The closed-form direction an arc's law is regularized towards (and flown where the law is
// singular): the planner's laws, functions of the state alone.
enum class ReferenceDirection {
  kFlightDirection,  // eq. 21: along the velocity (first burn)
  kApogeeHolding,    // eq. 29 rederived (recircularization, trim)
  kOrbitNormal,      // ±w (plane change), sign in GuidanceArc::normal_sign
};
const char* to_string(ReferenceDirection d);

// The law of an arc: which angle is solved from the fitted quantity's commanded rate.
enum class SteeringLawKind {
  kEccentricityYaw,   // eq. 13 (regularized), pitch 0
  kInclinationPitch,  // eq. 17 (regularized), in-plane part along the flight direction
  // Eq. 13 with the apogee held (recircularization and trim arcs), pitch 0: the yaw minimizes
  //   J(α) = (R cos(α − φ) − C)² + (ρ(α) − D)² + (κR)²(α − α_ref)²,
  // C the fitted de/dΔv (no e correction), ρ(α) = d(r_a)/dΔv / a the apogee's rate in e's units
  // and D = sat((r_a,held − r_a)/(a·τ·a_T)), |D| ≤ σ·max|ρ|, r_a,held =
  // events.target_apogee_radius_km (the plan holds the apogee the first burn reached). Why: these
  // arcs fly next to eq. 13's double root, where a few per cent of rate error (a flight that left
  // the first burn at another e, or at another point of the orbit) turns the yaw by tenths of a
  // radian off the apogee-holding direction, and the apogee walks: at 0.1 N/kg with issue 12's
  // errors, 160 to 925 km, against 42 km allowed (0.1 % in a). The measured error the fitted
  // history implies there is the apogee's, r_a − r_a,held (the plan holds it constant), not e's
  // (e is planned against Δv along the planned orbit, and the phase ends on e anyway). Equal
  // weights: in e's units an apogee-rate error and an e-rate error move a and e by the same
  // relative amount, and the landing tolerance is the same on both (1e-3). On the plan both
  // residuals vanish at the same yaw (the fit is of an apogee-holding flight), so the nominal
  // flight is eq. 13's.
  kEccentricityYawHoldingApogee,
};
const char* to_string(SteeringLawKind k);

struct GuidanceArc {
  int arc_index = 0;  // the planned arc it replaces (information; burns are matched in order)
  Phase phase = Phase::kFirstBurn;
  SteeringLawKind law = SteeringLawKind::kEccentricityYaw;
  ReferenceDirection reference = ReferenceDirection::kFlightDirection;
  double normal_sign = 1.0;  // kOrbitNormal only
  FitBasis basis = FitBasis::kFourier;
  std::vector<double> coefficients;  // fit.hpp layout
  double t0_s = 0.0;                 // fitted span (planned time); the burn starts at t0_s
  double start_mass_ratio = 1.0;     // planned η at t0_s (maps Δv to planned time)
  double t1_s = 0.0;
  double period_s = 0.0;         // Fourier series period; 0 for the polynomial bases
  double time_constant_s = 0.0;  // τ
  double correction_fraction = kTrackingCorrectionFraction;
  double regularization = kGuidanceRegularization;
  double reference_below_eccentricity = kTrackingReferenceBelowEccentricity;
};

// The events that end the burns of each phase (what the planner's phases watch).
struct GuidanceEvents {
  double target_apogee_radius_km = 0.0;  // first burn: stops when r_a reaches it
  // Plane change: windows about apogee (eccentric anomaly); each burn stops when the pole
  // component the plane change turns, q = tan(i/2)·cos Ω, reaches its planned end-of-window value
  // (the "inclination reached" event: signed, so it also fires when the target is i = 0, which an
  // event on i ≥ 0 cannot cross), or at the guard half-width if it never does.
  int plane_change_windows = 0;  // 0: no plane change (coast to apogee)
  double window_half_width_rad = 0.0;
  double window_centre_offset_rad = 0.0;
  double window_guard_half_width_rad = 0.0;
  double normal_sign = 1.0;
  // Per planned window: the pole (p, q) it ends at, and where it was centred: the true longitude
  // of its centre and the direction the pole moved, θ = atan2(σΔp, σΔq) (see aim_window).
  std::vector<double> window_end_p;
  std::vector<double> window_end_q;
  std::vector<double> window_centre_longitude_rad;
  std::vector<double> window_aim_rad;
  double recircularization_stop_eccentricity = 0.0;
  double coast_radius_ratio = 0.0;
  double final_eccentricity = 0.0;  // trim
  double trim_half_window_rad = 0.0;
};

struct GuidanceSet {
  int version = kGuidanceSetVersion;
  double thrust_to_mass_n_per_kg = 0.0;  // nominal, used by the law's a_T
  double specific_impulse_s = 0.0;
  GuidanceEvents events;
  std::vector<GuidanceArc> arcs;  // burn arcs in flight order
};

struct GuidanceCommand {
  Vector3 u_fgw = Vector3::UnitX();
  AngleStatus status = AngleStatus::kSolved;
  double fitted_value = 0.0;    // q_f at the evaluated point of the burn
  double commanded_rate = 0.0;  // q̇_cmd (per second at accel_kmps2, in the quantity's units)
};

// The thrust direction for one arc of `set`, `delta_v_mps` into the burn (the velocity gained
// since it started, what an accelerometer integrates), at the navigated state `el`, with thrust
// acceleration `accel_kmps2` (the spacecraft's estimate: nominal T/m0 over its mass ratio).
//
// The fit is indexed by Δv, not by time: the planned burn time at which the plan had gained that
// Δv, t = t0 + η0/|η̇|·(1 − exp(−Δv/c)) (nominal T/m0 and c of the set). For the nominal engine
// this is the elapsed time exactly; with a thrust error it keeps the burn on the planned
// geometry (e as a function of Δv), where a time index would demand e on the planned schedule
// while a grows at another rate. The commanded rate per unit Δv, dq/dΔv = q̇_f/a_planned, is what
// eq. 13 / 17 need (C = ė/a_T), so the law needs no thrust magnitude except in the correction,
// sat((q_f − q)/(τ·a_T)). Beyond the fitted span the fit is continued linearly from its end
// (value and rate at t1): a Fourier series past its span is unconstrained. No allocation.
GuidanceCommand evaluate_guidance(const GuidanceSet& set, const GuidanceArc& arc,
                                  double delta_v_mps, const Equinoctial& el, double accel_kmps2);

// The closed-form reference direction at a state (unit, f, g, w).
Vector3 reference_direction(ReferenceDirection d, double normal_sign, const Equinoctial& el,
                            double eccentric_longitude_rad);

// kInvalidArgument carrying every violation, the message naming the first (v must not be empty).
Error invalid_arguments(std::vector<FieldViolation> v);

// Checks a set: every violation named by its JSON path ("arcs[2].coefficients", ...).
std::vector<FieldViolation> validate(const GuidanceSet& set);

// JSON text of a set. Every double is written with %.17g, so reading it back gives the same bits
// (guidance_set_from_json). Field names are those of the structs above; enums as strings
// ("fourier", "eccentricity_yaw", "flight_direction", "first_burn", ...).
std::string to_json(const GuidanceSet& set);
// Parses and validates a set. kInvalidArgument naming the field: "json" (with the byte offset)
// when the text does not parse, "arcs[1].basis" for an unknown basis, etc.
Expected<GuidanceSet> guidance_set_from_json(std::string_view text);

}  // namespace apsis
