#pragma once

// Continuous-thrust transfers between circular orbits. The request names a strategy
// (strategy.hpp): Spencer & Culp's (raise apogee, coast, plane change about apogee,
// recircularize; every reading of the paper is in tests/data/README.md), minimum time or
// minimum propellant. Every plan carries the bounds it is measured against (bounds.hpp).

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "apsis/equinoctial.hpp"
#include "apsis/error.hpp"

namespace apsis {

// Specific impulse used when the caller gives none. The paper never states one (ERRATA 3);
// 1000 s reproduces Table 1's first-burn column to about 1 m/s at every level, so it is the
// value that makes this planner comparable with the paper. tests/core/planner_test.cpp shows
// how much the low-thrust rows depend on it.
inline constexpr double kDefaultSpecificImpulseS = 1000.0;
// Eccentricity at which recircularization stops (ERRATA 10: the paper's column matches 0.01).
inline constexpr double kPaperFinalEccentricity = 0.01;
// The paper's recircularization coast rule: coast while r/rp is below this, inbound.
inline constexpr double kPaperCoastRadiusRatio = 1.01;

// Documented input ranges (validated by validate()).
// Thrust-to-mass from 1e-5 N/kg (electric orbit raising) upward. Below
// kMinOsculatingThrustToMassNPerKg minimum time flies the averaged optimum's steering (its
// circular spiral's tail solve is hundreds of trial flights of thousands of revolutions).
inline constexpr double kMinThrustToMassNPerKg = 1e-5;
inline constexpr double kMinOsculatingThrustToMassNPerKg = 1e-3;
// The paper's strategy and minimum propellant are flown osculating down to this: LEO to GEO at
// 1e-4 N/kg the paper's planner integrates 13,309 revolutions (measured, its trial flights
// included), 2/3 of the engine's default 20,000-revolution budget, and the count grows as 1/T
// below it. Below it the paper's strategy is planned averaged (averaged_spencer_culp.hpp).
inline constexpr double kMinPaperThrustToMassNPerKg = 1e-4;
// Below this T/m0 the planner's automatic choice of fidelity for minimum time is the averaged
// model (over 300 revolutions LEO to GEO); at and above it the osculating spiral, as before the
// averaged fidelity existed, so every answer at those levels is unchanged.
inline constexpr double kAutomaticAveragedThrustToMassNPerKg = 1e-3;
// The averaged model's upper limit: above it a LEO-to-GEO transfer is tens of revolutions.
inline constexpr double kMaxAveragedThrustToMassNPerKg = 1e-2;
// The paper's strategy averaged (automatic below kMinPaperThrustToMassNPerKg), up to this.
inline constexpr double kMaxAveragedPaperThrustToMassNPerKg = 1e-3;
// Initial mass and thrust when given in kilograms and newtons.
inline constexpr double kMaxInitialMassKg = 1.0e7;
inline constexpr double kMaxThrustN = 1.0e8;
inline constexpr double kMaxThrustToMassNPerKg = 1e6;
inline constexpr double kMaxOrbitRadiusKm = 1.0e6;
inline constexpr double kMinSpecificImpulseS = 1.0;
inline constexpr double kMaxSpecificImpulseS = 1.0e5;
inline constexpr double kMinFinalEccentricity = 1e-4;
inline constexpr double kMaxFinalEccentricity = 0.5;
inline constexpr std::int64_t kMaxHistorySamples = 200000;
// A history handed to a HistorySink is never held whole, so its cap bounds only the work: 20
// million samples is ~4 GB on the wire and minutes of streaming.
inline constexpr std::int64_t kMaxStreamedHistorySamples = 20000000;

// How close a plan must end to its target orbit to be an answer (plan_transfer's final check;
// the eccentricity tolerance is the request's own).
inline constexpr double kTargetInclinationToleranceDeg = 0.01;
// Relative semi-major-axis margin beyond the eccentricity tolerance.
inline constexpr double kTargetSemiMajorAxisMargin = 5e-4;
// Slack on the eccentricity: the end event locates e = tolerance to ~1e-12.
inline constexpr double kTargetEccentricitySlack = 1e-9;

struct CircularOrbit {
  double radius_km = 0.0;
  double inclination_deg = 0.0;
};

// An elliptical start orbit (a geostationary or super-synchronous transfer orbit), oriented in
// EME2000. The averaged model needs only its slow elements; true_anomaly_deg places the start
// on it for the osculating flight.
struct EllipticalStartOrbit {
  double perigee_radius_km = 0.0;
  double apogee_radius_km = 0.0;
  double inclination_deg = 0.0;
  double raan_deg = 0.0;
  double argument_of_perigee_deg = 0.0;
  double true_anomaly_deg = 0.0;
};

// Where the first burn is placed on the initial orbit (ERRATA 7).
enum class FirstBurnPlacement {
  kApsidesOnNodes,     // transfer orbit's apogee on the line of nodes (default)
  kEndAtNodeCrossing,  // the paper's literal text: the first burn ends at an equatorial crossing
};

// How the transfer is steered and what it optimizes.
enum class Strategy {
  kSpencerCulp,        // the paper's near-optimal strategy (the default)
  kMinimumTime,        // thrust all the way, steered to reach the target soonest
  kMinimumPropellant,  // burns and coasts placed and steered for the least propellant
};
const char* to_string(Strategy strategy);

// How the transfer's dynamics are integrated.
enum class Fidelity {
  kAutomatic,   // the planner chooses: averaged for the many-revolution regime (see below)
  kAveraged,    // Gauss equations averaged over each revolution (not minimum propellant's flights)
  kOsculating,  // the full osculating propagation
};
const char* to_string(Fidelity fidelity);

struct PlannerOptions {
  FirstBurnPlacement first_burn_placement = FirstBurnPlacement::kApsidesOnNodes;
  double coast_radius_ratio = kPaperCoastRadiusRatio;
  // Eccentricity below which the paper's coast rule can no longer finish; past it the
  // remaining eccentricity is removed by trim arcs around apogee.
  double recircularization_switch_eccentricity = kPaperFinalEccentricity;
  // Largest half-width of one plane-change window, in eccentric anomaly from apogee. More
  // windows (revolutions) are used when one window this wide cannot remove the inclination.
  double plane_change_max_half_window_deg = 60.0;
  // Half-width of the trim windows about apogee, in eccentric anomaly.
  double trim_half_window_deg = 30.0;
  // Integrator tolerances (Dormand–Prince 5(4), per component: abs + rel·|x|).
  double integrator_abs_tol = 1e-11;
  double integrator_rel_tol = 1e-11;
  // Tolerance on the final inclination reached by the plane-change iteration.
  double inclination_tolerance_deg = 1e-6;
  int max_plane_change_iterations = 60;
  int max_arcs = 20000;
  double max_revolutions = 20000.0;
};

struct TransferRequest {
  CircularOrbit initial_orbit{7000.0, 28.5};
  CircularOrbit target_orbit{42241.0, 0.0};
  double thrust_to_mass_n_per_kg = 1.0;
  double specific_impulse_s = kDefaultSpecificImpulseS;
  double final_eccentricity_tolerance = kPaperFinalEccentricity;
  // When set, the element history is sampled every history_step_s seconds.
  std::optional<double> history_step_s;
  Strategy strategy = Strategy::kSpencerCulp;
  // Longest transfer the caller accepts. A plan of the chosen strategy that needs longer fails
  // with ErrorCode::kInfeasible naming this field; minimum propellant trades Δv against it.
  std::optional<double> max_transfer_time_s;
  // Start on this elliptical orbit instead of initial_orbit (minimum time only).
  std::optional<EllipticalStartOrbit> initial_elliptical_orbit;
  // Where on the circular initial_orbit the spacecraft is at t = 0: the angle from the
  // ascending node along the motion, degrees, within [-360, 360]. Unset: the planner starts
  // where its strategy starts best (the plane change centred on the line of nodes, for the
  // paper's strategy). Set: a plan whose start is elsewhere begins by coasting there (an arc
  // of kind kCoast in the first phase, under a revolution), except the averaged model and its
  // steering, whose start is anywhere. Not with initial_elliptical_orbit (its true_anomaly_deg
  // places the start).
  std::optional<double> initial_argument_of_latitude_deg;
  // The spacecraft in kilograms and newtons: with initial_mass_kg, thrust_n replaces
  // thrust_to_mass_n_per_kg (which must then be 0) and the plan reports propellant in kg.
  std::optional<double> initial_mass_kg;
  std::optional<double> thrust_n;
  // Days since J2000.0 TT of the transfer's t = 0: where the Sun is, for earth_shadow.
  std::optional<double> epoch_days_since_j2000_tt;
  // The Earth's shadow (needs the epoch): the osculating flight's engine is off in the
  // cylindrical shadow; the averaged model's thrust follows the Sun's visible fraction through
  // the conical penumbra, off in the umbra (averaged_dynamics.hpp).
  bool earth_shadow = false;
  // The Earth's oblateness: secular J2 in the averaged model.
  bool j2 = false;
  Fidelity fidelity = Fidelity::kAutomatic;
  PlannerOptions options;
};

// T/m0 of the request: thrust_n / initial_mass_kg when the thrust is given in newtons.
double initial_thrust_to_mass_n_per_kg(const TransferRequest& request);
// The fidelity plan_transfer flies the request at: kAveraged for minimum time below
// kAutomaticAveragedThrustToMassNPerKg or from an elliptical start or with shadow (or J2 up to
// kMaxAveragedThrustToMassNPerKg),
// kOsculating otherwise, unless the request names one.
Fidelity resolved_fidelity(const TransferRequest& request);

enum class ArcKind {
  kRaiseApogee,
  kCoast,
  kPlaneChange,
  kRecircularize,
  kSpiral,    // continuous thrust steered for minimum time (in-plane and out-of-plane at once)
  kCombined,  // one burn that changes the orbit's size and its plane together
  kEclipse,   // engine off in the Earth's shadow: a coast of its own kind
};
enum class Phase {
  kFirstBurn,
  kPlaneChange,
  kRecircularization,
  kTrim,
  kSpiral,  // the minimum-time strategy's thrust-all-the-way phase
};

const char* to_string(ArcKind kind);
// Whether the engine fires on an arc of this kind (not on coasts and eclipses).
bool fires(ArcKind kind);
const char* to_string(Phase phase);

struct ArcState {
  Equinoctial elements;
  double mass_ratio = 1.0;
};

struct Arc {
  ArcKind kind = ArcKind::kCoast;
  Phase phase = Phase::kFirstBurn;
  double start_time_s = 0.0;
  double duration_s = 0.0;
  double delta_v_mps = 0.0;  // effective Δv, eq. 38 corrected: c·ln(η_start/η_end)
  ArcState start;
  ArcState end;
};

struct PhaseDeltaV {
  double first_burn_mps = 0.0;
  double plane_change_mps = 0.0;
  double recircularization_mps = 0.0;  // includes trim arcs
  double spiral_mps = 0.0;             // Phase::kSpiral
  double total_mps = 0.0;
};

// What any plan between the same two orbits is measured against (bounds.hpp).
struct TransferBounds {
  // Infimum over impulsive transfers (two impulses with the plane change split optimally, or
  // three through a higher apoapsis): a lower bound on the Δv at any thrust level.
  double impulsive_optimum_mps = 0.0;
  // Minimum-time continuous-thrust Δv in the many-revolution (averaged) limit, circular orbits,
  // the optimal yaw tan β = k cos u within each revolution.
  double low_thrust_limit_mps = 0.0;
  // Edelbaum's constant-yaw closed form, for comparison.
  double edelbaum_mps = 0.0;
  // (plan's Δv − impulsive optimum) / impulsive optimum · 100.
  double gap_to_impulsive_optimum_percent = 0.0;
};

struct OrbitSummary {
  double semi_major_axis_km = 0.0;
  double eccentricity = 0.0;
  double inclination_deg = 0.0;
  double apogee_radius_km = 0.0;
  double perigee_radius_km = 0.0;
};
OrbitSummary summarize(const Equinoctial& el);

struct HistorySample {
  double t_s = 0.0;
  Equinoctial elements;
  double eccentricity = 0.0;
  double inclination_deg = 0.0;
  double radius_km = 0.0;
  double apogee_radius_km = 0.0;
  double perigee_radius_km = 0.0;
  double mass_ratio = 1.0;
  bool thrusting = false;
  double yaw_rad = 0.0;    // α of eqs. 6-8 (from the f axis), 0 while coasting
  double pitch_rad = 0.0;  // β of eqs. 6-8, 0 while coasting
  int arc_index = 0;
};

// How the plane-change burn windows came out of the iteration (ERRATA 9).
struct PlaneChangeSolution {
  int windows = 0;
  double half_window_deg = 0.0;      // eccentric anomaly from apogee
  double centre_offset_deg = 0.0;    // common shift of the window centres
  double speed_threshold_mps = 0.0;  // burn while slower than this (equivalent of the window)
  double normal_thrust_sign = 0.0;   // thrust along +w (1) or −w (−1); 0 when no plane change
  int iterations = 0;
};

// The numerical work behind one plan: every trial flight of its strategy's solver, not only the
// flight of the answer (for metrics and budgets).
struct PlanningWork {
  std::int64_t integrator_steps = 0;  // Dormand-Prince steps taken
  double revolutions = 0.0;           // revolutions flown, in true longitude / 2π
};

// How a plan was computed: the model and the integrator (with the strategy and fidelity, the
// reproducibility stamp of every response and export).
struct PlanProvenance {
  double integrator_abs_tol = 0.0;
  double integrator_rel_tol = 0.0;
  bool earth_shadow = false;
  bool j2 = false;
};

struct TransferPlan {
  Strategy strategy = Strategy::kSpencerCulp;
  std::vector<Arc> arcs;
  PhaseDeltaV effective_delta_v;
  // The three-impulse reference between the two circles (absent for an elliptical start).
  std::optional<PhaseDeltaV> impulsive_delta_v;
  double transfer_time_s = 0.0;
  OrbitSummary final_orbit;
  Equinoctial final_elements;
  double final_mass_ratio = 1.0;
  PlaneChangeSolution plane_change;
  // Absent for an elliptical start (the bounds are those of circular orbits).
  std::optional<TransferBounds> bounds;
  PlanningWork work;
  std::vector<HistorySample> history;
  Fidelity fidelity = Fidelity::kOsculating;  // the one used (never kAutomatic)
  double eclipse_time_s = 0.0;                 // engine off in the Earth's shadow, in total
  // Right ascension of the final orbit's ascending node, degrees in (−180, 180], in the frame
  // of the start (initial_elliptical_orbit's EME2000, or the planner's frame with the initial
  // circular orbit's node at 0). Meaningless for a final inclination near 0.
  double final_raan_deg = 0.0;
  // When the request gives initial_mass_kg.
  std::optional<double> propellant_mass_kg;
  std::optional<double> final_mass_kg;
  PlanProvenance provenance;
};

// Called often while integrating; returning true stops the plan with ErrorCode::kCancelled.
using CancelCheck = std::function<bool()>;

// Checks every input against the documented ranges; returns every violation found.
std::vector<FieldViolation> validate(const TransferRequest& request);

// The Δv of each phase, summed over `arcs`, and their total.
PhaseDeltaV phase_totals(const std::vector<Arc>& arcs);

Expected<TransferPlan> plan_transfer(const TransferRequest& request,
                                     const CancelCheck& cancelled = {});

// Receives a plan's history one sample at a time instead of TransferPlan::history, so a history
// of any length (up to kMaxStreamedHistorySamples) is never held whole.
class HistorySink {
 public:
  virtual ~HistorySink() = default;
  // Once, before the first sample: the plan (its history empty, everything else final) and the
  // number of samples that follow. Returning false stops the plan with ErrorCode::kCancelled.
  virtual bool begin(const TransferPlan& plan, std::int64_t sample_count) = 0;
  // Every sample in time order; returning false stops the plan with ErrorCode::kCancelled.
  virtual bool add(const HistorySample& sample) = 0;
};

// plan_transfer with the history (request.history_step_s, required) handed to `sink` as it is
// computed. The returned plan is the one begin() saw. The samples are those plan_transfer
// would put in TransferPlan::history, bit for bit.
Expected<TransferPlan> plan_transfer(const TransferRequest& request, const CancelCheck& cancelled,
                                     HistorySink& sink);

// The "3 Impulse Approx." of eqs. 31, 34, 32: Hohmann burns between the two circles with the
// whole plane change at the transfer orbit's apogee.
PhaseDeltaV impulsive_reference(const CircularOrbit& initial, const CircularOrbit& target);

}  // namespace apsis
