// STRATEGY_MINIMUM_PROPELLANT: burns and coasts placed and steered for the least propellant,
// within the caller's transfer-time limit.
//
// The strategy evaluates a portfolio of real families and returns the cheapest plan that meets
// the target and the time limit (the choice is logged at debug level):
//  1. Apsidal burns (solved here): the impulsive optimum's two impulses spread into finite arcs.
//     A first burn centred on the ascending node, then burns in windows about the osculating
//     perigee until the apogee reaches r_a*, all in the flight direction pitched out of plane
//     by tan β = k1 cos u (u the argument of latitude: the yaw law that is optimal within a
//     revolution, and at a node a constant out-of-plane angle that does part of the plane
//     change where it is cheapest per unit of in-plane work); then windows about the apogee
//     (on the descending node) with tan β = k2 cos u, which circularize and take out the rest
//     of the plane change in one combined burn, until e falls to the tolerance. Narrow windows
//     approach the impulsive optimum, wide ones are fast: the six parameters (first-burn arc,
//     window half-widths, k1, k2, r_a*) are optimised by NLopt's COBYLA for the least Δv with
//     the final i as an equality constraint, r_p ≤ r_t ≤ r_a and e ≤ e_tol as inequalities, and
//     the time limit as an inequality (with it, the apogee windows may also move before
//     apogee). A second form, over many perigee and apogee passes (ApsidalForm, below), is
//     the only one where the first burn takes more than a revolution (below ~0.27 N/kg for
//     LEO–GEO); the family is tried where it takes at most 16.5 (above ~0.025 N/kg).
//  2. The paper's schedule (solve_spencer_culp), whose plane-change windows its own solver
//     optimises: at low thrust and a time limit equal to the paper's own time no apsidal plan
//     fits, and this keeps the strategy never dearer than the paper's.
//  3. The minimum-time spiral (solve_minimum_time), when it exists and when no candidate is
//     already well below the averaged many-revolution optimum: at low thrust it is both faster
//     and cheaper than the paper's (measured, paper's orbits: 5570.5 against 6549.8 m/s at
//     0.03 N/kg, 5988.2 against 6321.2 at 0.07; at 0.1 the paper's 5956.5 wins over 6272.2).
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <optional>
#include <string>
#include <vector>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/steering.hpp"
#include "apsis/strategy.hpp"
#include "format_number.hpp"
#include "spencer_culp.hpp"

namespace apsis {

namespace {

using engine::Crossing;
using engine::EventDetector;
using engine::OrbitPoint;
using engine::PhaseRun;
using engine::PhaseSpec;
using engine::StateVector;

// The optimiser's inclination target, tighter than the driver's acceptance (0.01°) so that a
// converged plan passes with margin; and the scale (relative) of the radius constraint.
constexpr double kInclinationToleranceRad = 1e-3 * kRadPerDeg;
constexpr double kSemiMajorAxisToleranceRel = 1e-4;
// The least fraction of the averaged many-revolution optimum the minimum-time spiral is taken to
// cost (the measured least is 0.982, above).
constexpr double kSpiralUndercut = 0.95;
// Above this thrust over gravity at the outer orbit the spiral is not solved: its Δv over the
// averaged optimum grows with it (measured, paper's orbits: −1.2 % at 0.13, +6.2 % at 0.31,
// +11.3 % at 0.45, +34 % at 0.9), and at 0.45 (0.1 N/kg) the paper's schedule is already the
// cheaper (5956.5 against 6272.2 m/s), after seconds of the spiral's solve.
constexpr double kSpiralCandidateMaxThrustToGravity = 0.35;
// The apogee burns stop when the eccentricity along the initial apse line falls to this
// fraction of the tolerance: the component across it (from the apse line turning during a
// finite burn) then still fits within the tolerance.
constexpr double kEndEccentricityFraction = 0.98;
constexpr int kMaxApogeeWindows = 20;
// Windows stop short of a whole revolution: at ±π the start and stop events coincide.
constexpr double kMaxHalfWindowRad = kPi - 0.05;
// Narrowest window: below a few degrees the Δv gain over the impulsive limit is a few m/s
// (the loss of an arc of half-width w is ~w²/6 of its Δv), while the number of revolutions,
// and the CPU time of every trial flight, grows as 1/w.
constexpr double kMinHalfWindowRad = 3.0 * kRadPerDeg;
// The number of perigee passes a trial flight may need (CPU budget: a plan under 1 s).
constexpr double kMaxPerigeePasses = 60.0;
// The family is tried where its first burn, flown without a break, takes at most this many
// revolutions of the initial orbit (down to about 0.025 N/kg for LEO to GEO). Below it, a plan
// takes about 1 s (measured, paper's orbits: 0.84 s at 0.025 N/kg, 0.95 s at 0.02) and at
// 0.015 N/kg none is found, in 3.8 s with the spiral's solve after it.
constexpr double kMaxApsidalFirstBurnRevolutions = 16.5;
// The perigee-passes form's starts, each tried where the ones before it found no plan: the
// apogee windows' half-width (0.3 rad: at 0.05 N/kg LEO to GEO, six passes) and the perigee
// windows' as a multiple of the narrowest (min_perigee_half_). Measured, paper's orbits: the
// first alone finds no plan at 3 N/kg and at 0.2, 0.15 or 0.1 N/kg as the code around it
// changes; the second covers those at low thrust, the third 3 N/kg (4124.6 m/s).
struct PerigeePassesStart {
  double apogee_half_rad;
  double perigee_half_factor;
};
constexpr std::array<PerigeePassesStart, 3> kPerigeePassesStarts{
    {{0.3, 1.0}, {0.45, 1.0}, {0.3, 2.0}}};
// COBYLA's budget of trial flights per start and its convergence tolerance on the scaled
// parameters. The perigee-passes form often spends the whole budget; the best flight seen
// that meets the target is the answer.
constexpr int kMaxEvaluations = 250;
// Under a time limit the narrow starts meet, the perigee-passes form is started again with its
// perigee windows widened to aim the transfer time at these fractions of the limit, in turn
// until one finds a plan (ApsidalProblem::timed_start). The time is a staircase in the
// parameters (a pass more or less), so COBYLA from a start far slower than the limit often
// ends on a step just above it. Measured, paper's orbits, limits every 20,000 s from 140,000
// to 540,000 s at 0.1 N/kg: an apsidal plan at 15 of the 21 limits instead of 10 (the paper's
// schedule, 5956.5 m/s, at the others, all below 260,000 s; 4388.5 m/s at 260,000 s, 4379.4
// at 280,000), 17.5 s for the 21 instead of 13.6; at 1 N/kg, every 18,000 s from 22,000 to
// 382,000 s: cheaper at 5 of the 21 (4290.1 instead of 4323.5 m/s at 22,000 s), dearer at
// none, 10.6 s instead of 8.8.
constexpr double kTimedStartFractions[] = {0.9, 0.7, 0.5};
constexpr double kParameterTolerance = 1e-7;

double signed_inclination_rad(const Equinoctial& el) {
  // The plane is turned about the line of nodes set by the first burn (Ω ≈ 0); passing through
  // i = 0 flips Ω to π. Signing i by q keeps the constraint smooth through a zero target.
  const double t = std::sqrt(el.p * el.p + el.q * el.q);
  return 2.0 * std::atan(el.q < 0.0 ? -t : t);
}

// Flight direction pitched out of the plane by tan β = k cos L, L the true longitude from the
// equinoctial f axis, which lies on the initial line of nodes (Ω = 0) and stays there while
// the plane turns about it. Not the osculating argument of latitude: when the plane change takes
// i through zero (as to an equatorial target) the osculating node jumps by π, cos u flips, and
// the law would hold i at zero in a chattering sliding mode; cos L carries on smoothly and the
// signed inclination goes on past zero, which the constraint sees.
engine::SteeringLaw combined_steering(double k) {
  return [k](const OrbitPoint& pt) {
    const Vector3 d = max_semi_major_axis_rate_direction(pt.el, pt.eccentric_longitude_rad);
    const double t = k * std::cos(true_longitude_rad(pt.el, pt.eccentric_longitude_rad));
    return Vector3((d + Vector3(0.0, 0.0, t)) / std::sqrt(1.0 + t * t));
  };
}

double anomaly_from_perigee_rad(const OrbitPoint& pt) {
  return wrap_pi(pt.eccentric_longitude_rad - longitude_of_perigee_rad(pt.el));
}

// Windows |anomaly + shift| < half, as in the paper's plane change: sin(anomaly + shift ± half)
// rising.
void set_windows(PhaseSpec& spec, double (*anomaly)(const OrbitPoint&), double half,
                 double shift = 0.0) {
  spec.start_firing = {
      EventDetector{[=](const OrbitPoint& pt) { return std::sin(anomaly(pt) + shift + half); },
                    Crossing::kRising,
                    {}}};
  spec.stop_firing = {
      EventDetector{[=](const OrbitPoint& pt) { return std::sin(anomaly(pt) + shift - half); },
                    Crossing::kRising,
                    {}}};
}

double apogee_anomaly(const OrbitPoint& pt) {
  return anomaly_from_apogee_rad(pt.el, pt.eccentric_longitude_rad);
}

// The six free parameters of the apsidal family, in physical units.
struct ApsidalParameters {
  double first_half_arc_rad;  // first burn from true longitude −θ to +θ (node at 0)
  double perigee_half_rad;    // later burns: |E − E_perigee| < this
  double k1;                  // tan β = k1 cos u on the perigee burns
  double apogee_ratio;        // r_a*/r_target at which the perigee burns end
  double apogee_half_rad;     // |E − E_apogee| < this
  double k2;                  // tan β = k2 cos u on the apogee burns
  double apogee_shift_rad;    // the apogee windows centred this far before apogee
};

// The apsidal family's two forms.
//  - kOneRevolutionFirstBurn: the first burn is the impulsive first burn spread over an arc of
//    at most a revolution, and the apogee burns circularize about the apse line it set, until
//    e along that line falls to the tolerance.
//  - kPerigeePasses: the first burn starts as one more perigee window, and the apogee burns
//    take several passes too. The apse line turns under them, so their windows may move by up
//    to half a width either way (which keeps them on the line of nodes), they end where the
//    plane reaches the target's, and the paper's trim takes out the e they leave.
// Where the first burn fits in a revolution both are optimised (neither wins everywhere:
// measured, paper's orbits, 4126.7 against 4206.9 m/s at 7 N/kg, none against 4125.2 at 2;
// at 3 N/kg neither finds a plan); below, only the second.
enum class ApsidalForm { kOneRevolutionFirstBurn, kPerigeePasses };

engine::Schedule apsidal_schedule(const StrategyContext& ctx, const ApsidalParameters& prm,
                                  ApsidalForm form) {
  const TransferRequest& req = ctx.request;
  const bool plane_change =
      req.target_orbit.inclination_deg != req.initial_orbit.inclination_deg;
  const ArcKind perigee_kind = plane_change ? ArcKind::kCombined : ArcKind::kRaiseApogee;
  const ArcKind apogee_kind = plane_change ? ArcKind::kCombined : ArcKind::kRecircularize;
  const double r_apogee_km = prm.apogee_ratio * req.target_orbit.radius_km;
  const double e_stop = kEndEccentricityFraction * req.final_eccentricity_tolerance;
  auto apogee_reached = EventDetector{
      [r_apogee_km](const OrbitPoint& pt) { return apogee_radius_km(pt.el) - r_apogee_km; },
      Crossing::kRising,
      {}};

  engine::Schedule schedule;
  schedule.start =
      engine::make_state(rotated_in_plane(engine::elements_of(ctx.start), -prm.first_half_arc_rad),
                         ctx.start[6]);
  const double theta = prm.first_half_arc_rad;
  schedule.phases.emplace_back([=](const OrbitPoint&) -> std::optional<PhaseSpec> {
    PhaseSpec spec;
    spec.phase = Phase::kFirstBurn;
    spec.burn_kind = perigee_kind;
    spec.steering = combined_steering(prm.k1);
    spec.fire_at_start = true;
    // From −θ the only rising zero of sin(L − θ) within one revolution is L = θ.
    spec.stop_firing = {EventDetector{
        [theta](const OrbitPoint& pt) {
          return std::sin(true_longitude_rad(pt.el, pt.eccentric_longitude_rad) - theta);
        },
        Crossing::kRising,
        {}}};
    spec.end = apogee_reached;
    spec.end_after_burns = 1;
    return spec;
  });
  schedule.phases.emplace_back([=](const OrbitPoint& start) -> std::optional<PhaseSpec> {
    if (apogee_radius_km(start.el) >= r_apogee_km) return std::nullopt;
    PhaseSpec spec;
    spec.phase = Phase::kFirstBurn;
    spec.burn_kind = perigee_kind;
    spec.steering = combined_steering(prm.k1);
    set_windows(spec, &anomaly_from_perigee_rad, prm.perigee_half_rad);
    spec.fire_at_start = std::abs(anomaly_from_perigee_rad(start)) < prm.perigee_half_rad;
    spec.end = apogee_reached;
    return spec;
  });
  schedule.phases.emplace_back([=](const OrbitPoint& start) -> std::optional<PhaseSpec> {
    if (eccentricity(start.el) <= e_stop) return std::nullopt;
    PhaseSpec spec;
    spec.phase = Phase::kRecircularization;
    spec.burn_kind = apogee_kind;
    spec.steering = combined_steering(prm.k2);
    set_windows(spec, &apogee_anomaly, prm.apogee_half_rad, prm.apogee_shift_rad);
    spec.fire_at_start =
        std::abs(wrap_pi(apogee_anomaly(start) + prm.apogee_shift_rad)) < prm.apogee_half_rad;
    // The end is the eccentricity vector's component along the apse line at the phase start:
    // it falls smoothly through zero where the orbit is circular and the apsides swap, while
    // |e| touches its minimum and rises again within a fraction of a sample interval, where a
    // zero crossing of e − e_stop can be missed altogether.
    const double lp = longitude_of_perigee_rad(start.el);
    const double cl = std::cos(lp);
    const double sl = std::sin(lp);
    spec.end = EventDetector{
        [=](const OrbitPoint& pt) { return pt.el.k * cl + pt.el.h * sl - e_stop; },
        Crossing::kFalling,
        {}};
    // The plane turns about the initial line of nodes (Ω ≈ 0), so the end is where the
    // equinoctial q = tan(i/2) cos Ω falls (or rises) to the target's tan(i/2): smooth, where
    // |i| passing near zero is not.
    if (form == ApsidalForm::kPerigeePasses && plane_change) {
      const double q_target = std::tan(0.5 * req.target_orbit.inclination_deg * kRadPerDeg);
      const Crossing turning = start.el.q > q_target ? Crossing::kFalling : Crossing::kRising;
      spec.end = EventDetector{[=](const OrbitPoint& pt) { return pt.el.q - q_target; }, turning,
                               {}};
    }
    // A plan that circularizes with a few windows at most: more means the burn cannot reach the
    // circle (it overshoots), and the trial is over.
    spec.end_after_burns = kMaxApogeeWindows;
    return spec;
  });
  if (form == ApsidalForm::kPerigeePasses) {
    // Only where e is over the tolerance: from just above e_stop the trim would be an arc of
    // microseconds.
    const double trim_half_rad = req.options.trim_half_window_deg * kRadPerDeg;
    const double e_tol = req.final_eccentricity_tolerance;
    schedule.phases.emplace_back([=](const OrbitPoint& start) -> std::optional<PhaseSpec> {
      if (eccentricity(start.el) <= e_tol) return std::nullopt;
      return engine::trim_phase(e_stop, trim_half_rad, start);
    });
  }
  return schedule;
}

struct Candidate {
  const char* family = "";
  engine::Schedule schedule;
  PhaseRun flown;
  PlaneChangeSolution plane_change;
  double delta_v_mps = 0.0;
};

double total_delta_v_mps(const StrategyContext& ctx, const PhaseRun& run) {
  return ctx.propulsion.delta_v_mps(1.0, run.x[6]);
}

// The driver's acceptance test (transfer.cpp), applied before a candidate is offered.
bool meets_target(const TransferRequest& req, const StateVector& x) {
  const Equinoctial el = engine::elements_of(x);
  const double r_t = req.target_orbit.radius_km;
  return eccentricity(el) <= req.final_eccentricity_tolerance + kTargetEccentricitySlack &&
         std::abs(el.a_km - r_t) / r_t <=
             req.final_eccentricity_tolerance + kTargetSemiMajorAxisMargin &&
         std::abs(inclination_rad(el) * kDegPerRad - req.target_orbit.inclination_deg) <=
             kTargetInclinationToleranceDeg;
}

bool within_time(const TransferRequest& req, double t_s) {
  return !req.max_transfer_time_s || t_s <= *req.max_transfer_time_s;
}

// The optimisation of the apsidal family: COBYLA over scaled parameters, trial flights cached
// by parameter vector (NLopt asks for the objective and each constraint separately).
class ApsidalProblem {
 public:
  static constexpr unsigned kDim = 7;

  ApsidalProblem(const StrategyContext& ctx, ApsidalForm form) : ctx_(ctx), form_(form) {
    const TransferRequest& req = ctx.request;
    const double mu = kMuEarthKm3PerS2;
    const double r1 = req.initial_orbit.radius_km;
    const double r2 = req.target_orbit.radius_km;
    const double v1 = std::sqrt(mu / r1);
    const double v2 = std::sqrt(mu / r2);
    const double vp = std::sqrt(mu * (2.0 / r1 - 2.0 / (r1 + r2)));
    const double va = std::sqrt(mu * (2.0 / r2 - 2.0 / (r1 + r2)));
    const double di = (req.target_orbit.inclination_deg - req.initial_orbit.inclination_deg) *
                      kRadPerDeg;
    // The first guess: the two-impulse split of the plane change. Finite burns move it a
    // little; the optimiser does the rest.
    const ImpulsiveOptimum impulsive = impulsive_optimum(req.initial_orbit, req.target_orbit);
    const double s = impulsive.impulses == 2
                         ? impulsive.first_impulse_plane_change_deg * kRadPerDeg
                         : 0.1 * std::abs(di);
    const double dir = di >= 0.0 ? 1.0 : -1.0;
    const double dv1 = std::sqrt(v1 * v1 + vp * vp - 2 * v1 * vp * std::cos(s));
    const double dv2 = std::sqrt(va * va + v2 * v2 - 2 * va * v2 * std::cos(std::abs(di) - s));
    k1_guess_ = dir * vp * std::sin(s) / (vp * std::cos(s) - v1);
    k2_guess_ = dir * v2 * std::sin(std::abs(di) - s) / (v2 * std::cos(std::abs(di) - s) - va);
    const double accel = ctx.propulsion.accel_kmps2(1.0);
    const double n1 = mean_motion_rad_per_s(r1);
    first_arc_ref_ = 0.5 * n1 * dv1 / accel;
    // The apogee burn's half-arc in eccentric anomaly at the transfer orbit's apogee, where
    // dE/dt = n/(1 + e).
    const double at = 0.5 * (r1 + r2);
    const double et = (r2 - r1) / (r2 + r1);
    apogee_arc_ref_ = 0.5 * mean_motion_rad_per_s(at) / (1.0 + et) * dv2 / accel;
    min_perigee_half_ = std::clamp(dv1 * n1 / (2.0 * accel * kMaxPerigeePasses),
                                   kMinHalfWindowRad, kMaxHalfWindowRad);
  }

  ApsidalParameters physical(const double* z) const {
    return {std::min(kMaxHalfWindowRad, first_arc_ref_ * z[0]),
            z[1],
            z[2],
            z[3],
            std::min(kMaxHalfWindowRad, apogee_arc_ref_ * z[4]),
            z[5],
            std::min(kMaxHalfWindowRad, apogee_arc_ref_ * z[4]) * z[6]};
  }

  struct Evaluation {
    std::array<double, kDim> z{};
    bool flown = false;
    double delta_v_mps = 0.0;
    double a_error = 0.0;  // (a − r_t)/r_t
    double i_error = 0.0;  // i_signed − i_t, rad
    double time_s = 0.0;
    double e_excess = 0.0;  // e/e_tol − 1
    double eccentricity = 0.0;
  };

  const Evaluation& evaluate(const double* z) {
    if (last_ && std::equal(z, z + kDim, last_->z.begin())) return *last_;
    Evaluation ev;
    std::copy(z, z + kDim, ev.z.begin());
    if (ctx_.cancelled && ctx_.cancelled()) {
      cancelled_ = true;
      throw nlopt::forced_stop();
    }
    const engine::Schedule schedule = apsidal_schedule(ctx_, physical(z), form_);
    // A trial flight that needs more arcs than the family's budget is a failed trial, not a
    // long computation.
    engine::IntegratorSettings settings = ctx_.integrator;
    settings.max_arcs = std::min(
        settings.max_arcs, static_cast<int>(4.0 * kMaxPerigeePasses) + 4 * kMaxApogeeWindows + 8);
    auto run = engine::fly(schedule, ctx_.propulsion, settings, ctx_.cancelled, nullptr);
    ++evaluations_;
    if (!run && run.error().code == ErrorCode::kCancelled) {
      cancelled_ = true;
      throw nlopt::forced_stop();
    }
    if (run) {
      const TransferRequest& req = ctx_.request;
      const Equinoctial el = engine::elements_of(run->x);
      ev.flown = true;
      if (!first_flight_) first_flight_ = TimedFlight{physical(z).perigee_half_rad, run->t_s};
      ev.delta_v_mps = total_delta_v_mps(ctx_, *run);
      ev.a_error = el.a_km / req.target_orbit.radius_km - 1.0;
      // In the perigee-passes form q ends on the target's by construction and the residue is
      // across the line of nodes, where the sign of q (so of the signed inclination) is noise:
      // the error is the inclination's own.
      ev.i_error = (form_ == ApsidalForm::kPerigeePasses ? inclination_rad(el)
                                                          : signed_inclination_rad(el)) -
                   req.target_orbit.inclination_deg * kRadPerDeg;
      ev.time_s = run->t_s;
      ev.eccentricity = eccentricity(el);
      ev.e_excess = ev.eccentricity / req.final_eccentricity_tolerance - 1.0;
      if (run->t_s < fastest_s_ && meets_target(req, run->x)) fastest_s_ = run->t_s;
      const bool converged = std::abs(ev.i_error) <= 2.0 * kInclinationToleranceRad &&
                             std::abs(ev.a_error) <= ev.eccentricity + kSemiMajorAxisToleranceRel;
      if (converged && meets_target(req, run->x) && within_time(req, run->t_s) &&
          (!best_ || ev.delta_v_mps < best_->delta_v_mps)) {
        best_ = Candidate{"apsidal burns", schedule, std::move(run).value(), {}, ev.delta_v_mps};
      }
    }
    last_ = ev;
    return *last_;
  }

  // One COBYLA run from z0; the best target-meeting flight seen is kept in best().
  void optimise(std::array<double, kDim> z0) {
    const TransferRequest& req = ctx_.request;
    nlopt::opt opt(nlopt::LN_COBYLA, kDim);
    const double arc_hi = std::max(0.2, std::min(5.0, kMaxHalfWindowRad / first_arc_ref_));
    const double apo_hi = std::max(0.2, std::min(20.0, kMaxHalfWindowRad / apogee_arc_ref_));
    const bool plane_change =
        req.target_orbit.inclination_deg != req.initial_orbit.inclination_deg;
    const double k_bound = plane_change ? 5.0 : 0.0;
    // The apogee windows may move before apogee (by up to one half-width) only to finish sooner.
    // In the perigee-passes form they may also move by up to half of it either way.
    const bool perigee_passes = form_ == ApsidalForm::kPerigeePasses;
    const double shift_lo = perigee_passes ? -0.5 : 0.0;
    const double shift_hi = req.max_transfer_time_s ? 1.0 : -shift_lo;
    const std::array<double, kDim> start = narrow_start();
    opt.set_lower_bounds({std::min(0.2, start[0]), min_perigee_half_, -k_bound, 0.8,
                          std::min(0.2, start[4]), -k_bound, shift_lo});
    opt.set_upper_bounds({arc_hi, kMaxHalfWindowRad, k_bound, 1.3, apo_hi, k_bound, shift_hi});
    // NLopt wants every step non-zero, also for the variables its bounds fix (k when coplanar,
    // the shift without a time limit).
    opt.set_initial_step({0.2, 0.2, 0.05, 0.01, 0.3, 0.05, 0.1});
    opt.set_min_objective(
        [](unsigned, const double* z, double*, void* self) {
          const Evaluation& ev = static_cast<ApsidalProblem*>(self)->evaluate(z);
          return ev.flown ? ev.delta_v_mps / 1000.0 : 1e3;
        },
        this);
    // The target radius must lie between the final perigee and apogee, |a − r_t| ≤ a·e: the
    // paper's own criterion (it holds r_a = r_t and stops at e = e_tol), within the driver's
    // acceptance |a − r_t| ≤ (e_tol + 5e-4)·r_t.
    opt.add_inequality_constraint(
        [](unsigned, const double* z, double*, void* self) {
          const Evaluation& ev = static_cast<ApsidalProblem*>(self)->evaluate(z);
          return ev.flown ? (std::abs(ev.a_error) - ev.eccentricity) / kSemiMajorAxisToleranceRel
                          : 1e3;
        },
        this, 0.0);
    if (plane_change) {
      if (perigee_passes) {
        // |i − i_t| ≤ tolerance: near an equatorial target i = 2|p| has a kink at its
        // minimum, which an equality constraint would sit on.
        opt.add_inequality_constraint(
            [](unsigned, const double* z, double*, void* self) {
              const Evaluation& ev = static_cast<ApsidalProblem*>(self)->evaluate(z);
              return ev.flown ? std::abs(ev.i_error) / kInclinationToleranceRad - 1.0 : 1e3;
            },
            this, 0.0);
      } else {
        opt.add_equality_constraint(
            [](unsigned, const double* z, double*, void* self) {
              const Evaluation& ev = static_cast<ApsidalProblem*>(self)->evaluate(z);
              return ev.flown ? ev.i_error / kInclinationToleranceRad : 1e3;
            },
            this, 0.5);
      }
    }
    opt.add_inequality_constraint(
        [](unsigned, const double* z, double*, void* self) {
          const Evaluation& ev = static_cast<ApsidalProblem*>(self)->evaluate(z);
          return ev.flown ? ev.e_excess : 1e3;
        },
        this, 0.0);
    if (req.max_transfer_time_s) {
      opt.add_inequality_constraint(
          [](unsigned, const double* z, double*, void* self) {
            auto* problem = static_cast<ApsidalProblem*>(self);
            const Evaluation& ev = problem->evaluate(z);
            // Scaled by the limit, but never by less than one initial revolution: a limit of
            // 1e-298 s (fuzzed) would otherwise overflow the constraint to inf, and COBYLA's
            // next point to NaN.
            const TransferRequest& request = problem->ctx_.request;
            const double scale_s = std::max(*request.max_transfer_time_s,
                                            orbital_period_s(request.initial_orbit.radius_km));
            return ev.flown ? (ev.time_s - *request.max_transfer_time_s) / scale_s : 1e3;
          },
          this, 0.0);
    }
    opt.set_xtol_abs(kParameterTolerance);
    opt.set_maxeval(kMaxEvaluations);
    std::vector<double> z(z0.begin(), z0.end());
    const std::vector<double> lo = opt.get_lower_bounds();
    const std::vector<double> hi = opt.get_upper_bounds();
    for (unsigned j = 0; j < kDim; ++j) z[j] = std::clamp(z[j], lo[j], hi[j]);
    double f = 0.0;
    try {
      opt.optimize(z, f);
    } catch (const nlopt::forced_stop&) {
    } catch (const std::exception& e) {
      spdlog::debug("minimum propellant: COBYLA stopped: {}", e.what());
    }
  }

  // In the perigee-passes form the first burn starts as one more perigee window, and the
  // windows as `start` says.
  std::array<double, kDim> narrow_start(
      const PerigeePassesStart& start = kPerigeePassesStarts.front()) const {
    if (form_ == ApsidalForm::kPerigeePasses) {
      const double perigee_half =
          std::min(kMaxHalfWindowRad, start.perigee_half_factor * min_perigee_half_);
      return {perigee_half / first_arc_ref_, perigee_half, k1_guess_, 1.0,
              std::min(1.0, start.apogee_half_rad / apogee_arc_ref_), k2_guess_, 0.0};
    }
    return {1.0, min_perigee_half_, k1_guess_, 1.0, 1.0, k2_guess_, 0.0};
  }
  // For a time limit the narrow starts do not meet: the first narrow start with its perigee
  // windows (and the first burn, one of them) widened so that the transfer time, taken as
  // inversely proportional to their width as the number of perigee passes is, from the first
  // flight's, is `fraction` of the limit. Empty before any flight.
  std::optional<std::array<double, kDim>> timed_start(double limit_s, double fraction) const {
    if (!first_flight_) return std::nullopt;
    std::array<double, kDim> z = narrow_start();
    const double perigee_half =
        std::clamp(first_flight_->perigee_half_rad * first_flight_->time_s /
                       (fraction * limit_s),
                   min_perigee_half_, kMaxHalfWindowRad);
    z[0] = perigee_half / first_arc_ref_;
    z[1] = perigee_half;
    return z;
  }
  std::array<double, kDim> wide_start() const {
    // The first burn still centred on the node; the perigee windows cover the whole orbit, so
    // the perigee burns run on without a break until the apogee is up.
    return {1.0, kMaxHalfWindowRad, k1_guess_, 1.0, 1.0, k2_guess_, 0.0};
  }

  bool cancelled() const { return cancelled_; }
  int evaluations() const { return evaluations_; }
  std::optional<Candidate>& best() { return best_; }
  double fastest_s() const { return fastest_s_; }

 private:
  const StrategyContext& ctx_;
  ApsidalForm form_;
  double k1_guess_ = 0.0;
  double k2_guess_ = 0.0;
  double first_arc_ref_ = 1.0;
  double apogee_arc_ref_ = 1.0;
  double min_perigee_half_ = kMinHalfWindowRad;
  std::optional<Evaluation> last_;
  std::optional<Candidate> best_;
  struct TimedFlight {
    double perigee_half_rad;
    double time_s;
  };
  std::optional<TimedFlight> first_flight_;
  double fastest_s_ = std::numeric_limits<double>::infinity();
  bool cancelled_ = false;
  int evaluations_ = 0;
};

// Revolutions of the initial orbit that the first burn's impulsive Δv takes at full thrust.
double apsidal_first_burn_revolutions(const StrategyContext& ctx) {
  const TransferRequest& req = ctx.request;
  const double mu = kMuEarthKm3PerS2;
  const double r1 = req.initial_orbit.radius_km;
  const double r2 = req.target_orbit.radius_km;
  const double dv1 = std::sqrt(mu * (2.0 / r1 - 2.0 / (r1 + r2))) - std::sqrt(mu / r1);
  return dv1 / ctx.propulsion.accel_kmps2(1.0) / orbital_period_s(r1);
}

Error cancelled_error() { return Error{ErrorCode::kCancelled, "cancelled while optimising", {}}; }

// A portfolio entry from another strategy's solver: flown (again, if it did not fly itself)
// and kept only when it meets the target. Its own errors only drop it from the portfolio.
std::optional<Candidate> from_solver(const StrategyContext& ctx, const char* family,
                                     Expected<SolvedStrategy> solved, bool& cancelled) {
  if (!solved) {
    cancelled = cancelled || solved.error().code == ErrorCode::kCancelled;
    spdlog::debug("minimum propellant: {} unavailable: {}", family, solved.error().message);
    return std::nullopt;
  }
  std::optional<PhaseRun> flown = std::move(solved->flown);
  if (!flown) {
    auto run = ctx.fly(solved->schedule);
    if (!run) {
      cancelled = cancelled || run.error().code == ErrorCode::kCancelled;
      return std::nullopt;
    }
    flown = std::move(run).value();
  }
  if (!meets_target(ctx.request, flown->x)) return std::nullopt;
  const double dv = total_delta_v_mps(ctx, *flown);
  return Candidate{family, std::move(solved->schedule), std::move(*flown), solved->plane_change,
                   dv};
}

}  // namespace

Expected<SolvedStrategy> solve_minimum_propellant(const StrategyContext& ctx) {
  const TransferRequest& req = ctx.request;
  std::vector<Candidate> candidates;
  double fastest_s = std::numeric_limits<double>::infinity();
  bool cancelled = false;

  // The apsidal family raises the orbit (perigee burns first); a lowering or same-radius
  // transfer is left to the other families. It is tried only where its first burn, flown
  // without a break, would take at most kMaxApsidalFirstBurnRevolutions: below that thrust
  // (about 0.025 N/kg for LEO to GEO) a plan would take over a second.
  const double first_burn_revolutions = apsidal_first_burn_revolutions(ctx);
  if (req.target_orbit.radius_km > req.initial_orbit.radius_km &&
      first_burn_revolutions <= kMaxApsidalFirstBurnRevolutions) {
    std::vector<ApsidalForm> forms{ApsidalForm::kPerigeePasses};
    if (first_burn_revolutions <= 1.0) {
      forms.insert(forms.begin(), ApsidalForm::kOneRevolutionFirstBurn);
    }
    for (const ApsidalForm form : forms) {
      ApsidalProblem problem(ctx, form);
      // The starts: narrow windows (the impulsive limit, best with no time limit) and, when
      // those find nothing within a time limit, windows widened for the limit
      // (kTimedStartFractions), then wide ones (fast, the feasible side of a tight limit).
      problem.optimise(problem.narrow_start());
      if (problem.cancelled()) return cancelled_error();
      if (form == ApsidalForm::kPerigeePasses) {
        for (std::size_t k = 1; k < kPerigeePassesStarts.size() && !problem.best(); ++k) {
          problem.optimise(problem.narrow_start(kPerigeePassesStarts[k]));
          if (problem.cancelled()) return cancelled_error();
        }
      }
      if (req.max_transfer_time_s && !problem.best() && form == ApsidalForm::kPerigeePasses) {
        for (const double fraction : kTimedStartFractions) {
          if (problem.best()) break;
          if (const auto z = problem.timed_start(*req.max_transfer_time_s, fraction)) {
            problem.optimise(*z);
          }
          if (problem.cancelled()) return cancelled_error();
        }
      }
      if (req.max_transfer_time_s && !problem.best()) problem.optimise(problem.wide_start());
      if (problem.cancelled()) return cancelled_error();
      fastest_s = std::min(fastest_s, problem.fastest_s());
      spdlog::debug("minimum propellant: apsidal burns ({}), {} trial flights, best {} m/s",
                    form == ApsidalForm::kPerigeePasses ? "perigee passes"
                                                        : "one-revolution first burn",
                    problem.evaluations(),
                    problem.best() ? problem.best()->delta_v_mps : std::nan(""));
      if (problem.best()) candidates.push_back(std::move(*problem.best()));
    }
  }

  // The paper's schedule costs a few trial flights: always in the portfolio.
  if (auto c = from_solver(ctx, "paper's schedule", solve_spencer_culp(ctx), cancelled)) {
    fastest_s = std::min(fastest_s, c->flown.t_s);
    if (within_time(req, c->flown.t_s)) candidates.push_back(std::move(*c));
  }
  if (cancelled) return cancelled_error();
  // The minimum-time spiral thrusts all the way, so it costs about the many-revolution averaged
  // optimum or more; its eccentric extremals between 0.01 and 0.1 N/kg undercut it by up to
  // 1.8 % (5532.6 against 5636.5 m/s at 0.02 N/kg). When a candidate is already cheaper than
  // kSpiralUndercut of the averaged optimum, the spiral cannot win and is not solved.
  auto averaged = averaged_minimum_time(req.initial_orbit, req.target_orbit);
  const double cheapest_mps =
      candidates.empty()
          ? std::numeric_limits<double>::infinity()
          : std::min_element(candidates.begin(), candidates.end(),
                             [](const Candidate& a, const Candidate& b) {
                               return a.delta_v_mps < b.delta_v_mps;
                             })->delta_v_mps;
  const double r_outer_km = std::max(req.initial_orbit.radius_km, req.target_orbit.radius_km);
  const double thrust_to_gravity =
      ctx.propulsion.thrust_to_mass_kmps2 / (kMuEarthKm3PerS2 / (r_outer_km * r_outer_km));
  if ((!averaged || kSpiralUndercut * averaged->delta_v_mps < cheapest_mps) &&
      thrust_to_gravity <= kSpiralCandidateMaxThrustToGravity) {
    if (auto c = from_solver(ctx, "minimum-time spiral", solve_minimum_time(ctx), cancelled)) {
      fastest_s = std::min(fastest_s, c->flown.t_s);
      if (within_time(req, c->flown.t_s)) candidates.push_back(std::move(*c));
    }
    if (cancelled) return cancelled_error();
  }

  if (candidates.empty()) {
    if (req.max_transfer_time_s) {
      const std::string why =
          "limit " + format_number(*req.max_transfer_time_s) +
          " s is below the shortest transfer this strategy found, " +
          (std::isfinite(fastest_s) ? format_number(fastest_s) + " s" : std::string("none"));
      return Error{ErrorCode::kInfeasible, "max_transfer_time_s: " + why,
                   {{"max_transfer_time_s", why}}};
    }
    return Error{ErrorCode::kNotConverged,
                 "minimum propellant: no family reached the target orbit", {}};
  }
  auto best = std::min_element(candidates.begin(), candidates.end(),
                               [](const Candidate& a, const Candidate& b) {
                                 return a.delta_v_mps < b.delta_v_mps;
                               });
  spdlog::debug("minimum propellant: chose {} ({} m/s, {} s) of {} candidates", best->family,
                best->delta_v_mps, best->flown.t_s, candidates.size());
  SolvedStrategy solved;
  solved.schedule = std::move(best->schedule);
  solved.flown = std::move(best->flown);
  solved.plane_change = best->plane_change;
  return solved;
}

}  // namespace apsis
