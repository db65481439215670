// STRATEGY_MINIMUM_TIME: thrust all the way. Up to 0.01 N/kg from a circular start, steered by
// the averaged optimum (averaged.cpp), as below; above 0.02 N/kg, the indirect extremal on the
// osculating equations (indirect_minimum_time.hpp, solve_indirect); in between, both, the
// faster flown. From an elliptical start or below kMinOsculatingThrustToMassNPerKg, the
// averaged model's own steering, re-planned along the way (replanned_averaged_flight).
//
// One thrusting phase, Phase::kSpiral / ArcKind::kSpiral: in-plane thrust along the flight
// direction (against it when lowering), yaw out of the plane β = atan(σ k(V) cos u) with k from
// the averaged solution at the osculating circular speed V = √(μ/a), signed to move i toward
// the target; it ends when a reaches the target radius.
//
// Why a solve on the last stretch (the tail): the averaged optimum (σ = 1) is exact for mean
// elements, but a thrusting orbit carries a forced short-period response, and the cut-off
// lands on it:
// - in its plane, ~a_T/(4 μ/r²) rad (0.07° at 1e-3 N/kg at GEO);
// - in its shape, the radial drift of the spiral itself, e ≈ 2 a_T⟨cos β⟩/(μ/r²) (0.09 at GEO
//   at 0.01 N/kg, 0.009 at 1e-3), which no cut-off time removes while the thrust is on.
// The tail's steering (TailSteering) ends the spiral on the target plane, with e within the
// tolerance:
// 1. σ and ψ in β = atan(σ k(V) cos(u − ψ)) place the pole (Powell's hybrid method, two
//    equations in two unknowns).
// 2. Where the spiral's own e is then beyond the tolerance, an in-plane pitch from the flight
//    direction toward the radius, α = (a/a_tail)^p (c cos L + d sin L) in the true longitude L,
//    brings it to kEccentricityAim of the tolerance along its own direction (the least e to
//    remove). Its once-per-revolution radial thrust moves e secularly at first order in α, at a
//    cost of only 1 − cos α ≈ α²/2 of the thrust along the flight direction. σ, ψ, c, d are
//    solved together (four equations), and the profile p by Brent's method (Boost) on the
//    cut-off time. The best p depends on the case (measured at 0.01 N/kg): about −1.3 for the
//    paper's orbits, where the yaw is large at the end; about 1.4 coplanar, where e built early
//    decays ∝ V under the along-track thrust (ė = −(a_T/V) e); about 0 from 41°.
// The pitch's cost falls with the length of the tail as (Δe)²/(tail), so the tail is long where
// the forced e is large (tail_start_speed_fraction). Before the tail the spiral is flown once
// with σ = 1 and no pitch.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/math/tools/minima.hpp>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "apsis/averaged_dynamics.hpp"
#include "apsis/averaged_transfer.hpp"
#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/indirect_minimum_time.hpp"
#include "apsis/steering.hpp"
#include "apsis/strategy.hpp"
#include "format_number.hpp"
#include "hybrid_nonlinear_solver.hpp"

namespace apsis {

namespace {

using engine::Crossing;
using engine::EventDetector;
using engine::OrbitPoint;
using engine::PhaseSpec;

// The tail starts when the circular speed has covered a fraction of its change from V1 to V2,
// between these two: late enough that σ ≠ 1 costs little, early enough that it can move the
// inclination by more than the forced response (the averaged path still removes degrees there).
constexpr double kLatestTailSpeedFraction = 0.85;
constexpr double kEarliestTailSpeedFraction = 0.15;
// Within those, the tail spans ln(V_tail/V_2) = kTailLogSpeedPerEccentricity · e_forced, the
// pitch's "authority" ∫dv/V. Measured at 0.01 N/kg, 7000 km → 26000 km coplanar, profile p = 1:
// 9 gives +0.97 % over the averaged optimum, 20 and 40 +0.74 % (the earliest start). Where no
// pitch is needed (the forced e within the aim), the tail starts at the latest.
constexpr double kTailLogSpeedPerEccentricity = 40.0;
// The cut-off pole is solved to this, in radians of inclination (1 % of
// kTargetInclinationToleranceDeg).
constexpr double kInclinationGoalRad = 1e-4 * kRadPerDeg;
// A thrust acceleration this far above local gravity at the outer orbit cannot end on it: the
// orbit is torn open within a revolution. Measured on the paper's orbits, the indirect
// extremal's continuation reaches 0.32 N/kg (1.4 times gravity at GEO) and fails at 0.34.
constexpr double kMaxThrustToGravity = 2.0;
constexpr int kMaxShootingEvaluations = 60;
// Powell stops at the first flight whose residual is within this fraction of the goals
// (kInclinationGoalRad for the pole, and for e about the aim): inside, so the answer does not
// sit on the goal's edge; the test of e at 0.9 + 1e-4 of the tolerance 0.01 needs it below
// 0.57. Measured at 0.01 N/kg, paper's orbits: the same Δv as with 0.1, in 119 flights
// instead of 132.
constexpr double kGoalSafetyFraction = 0.5;
// Powell's relative step tolerance, the fallback where the goals are not met: the pole alone as
// tight as the method goes; with the pitch, 1e-8 of unknowns of ~0.1 leaves residuals ~1e-9.
constexpr double kPoleStepTolerance = 1e-12;
constexpr double kPitchStepTolerance = 1e-8;
// Powell's first step, in the scaled unknowns (σ − 1, ψ and the pitch in radians): MINPACK's
// default (100) jumps to far roots of large pitch.
constexpr double kFirstStepBound = 0.3;
// Where the pitch aims the cut-off eccentricity, as a fraction of the tolerance: inside it by a
// margin for the flight again from the history (which differs by ~1e-5 in e), and no further,
// since every bit of e removed costs time.
constexpr double kEccentricityAim = 0.9;
// The most e the pitch is asked to remove. Its authority is about (α/2)·ln(V_tail/V2): 0.2 for
// α = 0.5 rad from LEO to GEO. Measured, paper's orbits: it removes 0.17 at 0.02 N/kg and does
// not find a root for 0.29 at 0.05 N/kg or 0.42 at 0.1 N/kg (1.5 s of trial flights each).
constexpr double kMaxPitchedEccentricityChange = 0.25;
// Brent's search for the pitch profile's exponent p: the interval, and the precision: Boost's
// relative tolerance 2^(1 − bits), Brent stopping when the bracket is within 0.5 |p| + 0.125 of
// its best p. Each trial is a four-unknown solve (10 to 60 flights). Measured at 0.01 N/kg
// against 3 bits: the same p and Δv on the paper's orbits (4 trials instead of 5, 132 flights
// instead of 195) and at 41° (7 trials instead of 6), +0.5 m/s coplanar (2 trials instead of
// 4); from 3e-3 to 1.5e-2 N/kg within 2 m/s.
constexpr double kLowestPitchExponent = -2.0;
constexpr double kHighestPitchExponent = 2.0;
constexpr int kPitchExponentBits = 2;
constexpr std::uintmax_t kMaxPitchExponentTrials = 8;

// The plane turns about the initial line of nodes, the f axis (Ω = 0 at the start): the angle
// from it is the true longitude. Not the argument of latitude from the current node, which is
// undefined at i = 0 and jumps by π as the pole passes through it (an equatorial target).
double angle_from_rotation_axis_rad(const OrbitPoint& pt) {
  return true_longitude_rad(pt.el, pt.eccentric_longitude_rad);
}

// The free parameters of the spiral's last stretch. In β = atan(σ k(V) cos(u − ψ)), σ scales
// the inclination removed; ψ turns the mean motion of the pole, which moves the node
// component p. Together they place the cut-off pole on the target: the forced oscillation of
// the pole is a circle traced at 2u, so one parameter alone leaves it in p (or in q). The pitch
// α = (a/a_tail)^p (c cos L + d sin L) places the eccentricity vector.
struct TailSteering {
  double gain_scale = 1.0;        // σ
  double phase_offset_rad = 0.0;  // ψ
  double pitch_cos_rad = 0.0;     // c
  double pitch_sin_rad = 0.0;     // d
  double pitch_exponent = 0.0;    // p
};

// The unknowns Powell solves, scaled to O(1) per unit of correction: (σ − 1, ψ, c, d).
using TailVector = Eigen::Vector4d;

TailSteering with_unknowns(TailSteering steering, const TailVector& z) {
  steering.gain_scale = 1.0 + z(0);
  steering.phase_offset_rad = z(1);
  steering.pitch_cos_rad = z(2);
  steering.pitch_sin_rad = z(3);
  return steering;
}

TailVector unknowns_of(const TailSteering& st) {
  return {st.gain_scale - 1.0, st.phase_offset_rad, st.pitch_cos_rad, st.pitch_sin_rad};
}

struct LawData {
  AveragedMinimumTime averaged;
  // −1 when the plane change lowers i, +1 when it raises it. Fixed for the whole spiral, not a
  // feedback on the current i: feedback flips at the target and leaves the cut-off on the forced
  // oscillation, where no gain can move it; with the sign fixed, i at the cut-off is monotone
  // in σ and the shooting has a root.
  double plane_sign;
  double in_plane_sign;  // +1 raising (prograde), −1 lowering
  double tail_start_radius_km;
  TailSteering steering;
};

// The spiral's thrust direction: `in_plane` turned out of the plane by the yaw law.
Vector3 combine(const LawData& law, const OrbitPoint& pt, const Vector3& in_plane) {
  const double u = angle_from_rotation_axis_rad(pt);
  const double cos_u = std::cos(u - law.steering.phase_offset_rad);
  const double k = law.steering.gain_scale *
                   law.averaged.yaw_gain_at(std::sqrt(kMuEarthKm3PerS2 / pt.el.a_km));
  // di/dt = a_N r cos u / h: the normal component follows cos u, signed by the plane change.
  const double beta = std::atan(k * cos_u);
  return std::cos(beta) * in_plane + law.plane_sign * std::sin(beta) * Vector3::UnitZ();
}

// The in-plane pitch toward the radius (zero before the tail, where c = d = 0).
double pitch_rad(const LawData& law, const OrbitPoint& pt) {
  const TailSteering& st = law.steering;
  if (st.pitch_cos_rad == 0.0 && st.pitch_sin_rad == 0.0) return 0.0;
  const double lon = angle_from_rotation_axis_rad(pt);
  const double profile = std::pow(pt.el.a_km / law.tail_start_radius_km, st.pitch_exponent);
  return profile * (st.pitch_cos_rad * std::cos(lon) + st.pitch_sin_rad * std::sin(lon));
}

PhaseSpec spiral_phase(const LawData& law, double target_radius_km) {
  PhaseSpec spec;
  spec.phase = Phase::kSpiral;
  spec.burn_kind = ArcKind::kSpiral;
  spec.fire_at_start = true;
  spec.steering = [law](const OrbitPoint& pt) {
    Vector3 along =
        law.in_plane_sign * max_semi_major_axis_rate_direction(pt.el, pt.eccentric_longitude_rad);
    const double alpha = pitch_rad(law, pt);
    // along × w is the radius for a prograde `along`.
    if (alpha != 0.0) along = std::cos(alpha) * along + std::sin(alpha) * along.cross(Vector3::UnitZ());
    return combine(law, pt, along);
  };
  const double sign = law.in_plane_sign;
  spec.end = EventDetector{[target_radius_km, sign](const OrbitPoint& pt) {
                             return sign * (pt.el.a_km - target_radius_km);
                           },
                           Crossing::kRising,
                           {}};
  return spec;
}

engine::PhaseFactory spiral_to(const LawData& law, double radius_km, const TailSteering& steering) {
  LawData tuned = law;
  tuned.steering = steering;
  return [tuned, radius_km](const OrbitPoint& start) -> std::optional<PhaseSpec> {
    if (start.el.a_km == radius_km) return std::nullopt;
    return spiral_phase(tuned, radius_km);
  };
}

Error infeasible(const std::string& why, double thrust_to_mass_n_per_kg) {
  return Error{ErrorCode::kInfeasible,
               "minimum time: thrusting all the way cannot end on the target orbit: " + why,
               {{"thrust_to_mass_n_per_kg",
                 "thrust-to-mass " + format_number(thrust_to_mass_n_per_kg) + " N/kg: " + why}}};
}

// A spiral that runs out of its revolution budget (or propellant) is not a minimum-time
// transfer at this level; other failures (cancelled) pass through.
Error not_spiralling(const Error& error, double thrust_to_mass_n_per_kg) {
  if (error.code != ErrorCode::kBudgetExceeded) return error;
  return infeasible("the spiral did not reach the target (" + error.message + ")",
                    thrust_to_mass_n_per_kg);
}

// Where the tail starts, as a fraction of the speed change (the constants above). Where the
// forced e is already within the aim, the tail only places the pole and starts at the latest:
// measured at 1e-3 N/kg on the paper's orbits (forced e 0.0089), 0.85 instead of the pitch's
// 0.71 gives 5630.75 m/s instead of 5631.29, in 11 tail flights of ~790 steps instead of 14 of
// ~1600 (18,772 integrator steps instead of 33,128); from 0.001° to 10° of plane change it
// costs 0.07 to 0.17 m/s more.
double tail_start_speed_fraction(double v1_kmps, double v2_kmps, double forced_eccentricity,
                                 double aim_eccentricity) {
  if (forced_eccentricity <= aim_eccentricity) return kLatestTailSpeedFraction;
  const double v_tail = v2_kmps * std::exp(std::copysign(
                                      kTailLogSpeedPerEccentricity * forced_eccentricity,
                                      v1_kmps - v2_kmps));
  const double fraction = (v_tail - v1_kmps) / (v2_kmps - v1_kmps);
  return std::clamp(fraction, kEarliestTailSpeedFraction, kLatestTailSpeedFraction);
}

bool monotone(const std::vector<double>& v) {
  return std::is_sorted(v.begin(), v.end()) || std::is_sorted(v.rbegin(), v.rend());
}

struct TailFlight {
  TailSteering steering;
  engine::PhaseRun run;
  double pole_miss_rad = 0.0;
  Eigen::Vector2d eccentricity_vector = Eigen::Vector2d::Zero();  // (h, k)
  double eccentricity() const { return eccentricity_vector.norm(); }
};

// The last stretch flown from the head's end, and what its cut-off misses.
struct TailProblem {
  const StrategyContext& ctx;
  LawData law;
  engine::PhaseRun head;
  double target_radius_km;
  double target_inclination_rad;
  // Where the cut-off's eccentricity vector (h, k) is aimed.
  Eigen::Vector2d eccentricity_aim = Eigen::Vector2d::Zero();
  int flights = 0;

  Expected<TailFlight> fly(const TailSteering& steering) {
    ++flights;
    auto run = ctx.fly(
        engine::Schedule{head.x, {spiral_to(law, target_radius_km, steering)}, head.t_s});
    if (!run) return run.error();
    TailFlight flight{steering, std::move(run).value()};
    flight.pole_miss_rad = residual(flight.run.x).head<2>().norm();
    flight.eccentricity_vector = {flight.run.x[1], flight.run.x[2]};
    return flight;
  }

  // Rows 0, 1: the pole must end at (p, q) = (0, tan(i_T/2)) (the node stays on the f axis), in
  // radians of inclination as the paper's plane change is solved. Rows 2, 3: (h, k) at the aim.
  Eigen::Vector4d residual(const engine::StateVector& x) const {
    const double q_target = std::tan(target_inclination_rad / 2.0);
    const double scale = 2.0 / (1.0 + q_target * q_target);
    return {scale * x[3], scale * (x[4] - q_target), x[1] - eccentricity_aim(0),
            x[2] - eccentricity_aim(1)};
  }
};

// Powell's hybrid method on the unknowns `unknowns` of (σ − 1, ψ, c, d) (the others as in
// `start`), for as many residual rows `rows`. It stops at the first flight within
// kGoalSafetyFraction of the goals, or else at the step tolerance.
Expected<TailFlight> solve_tail_root(TailProblem& problem, const std::vector<int>& unknowns,
                                     const std::vector<int>& rows, const TailSteering& start,
                                     double relative_step_tolerance) {
  const int n = static_cast<int>(unknowns.size());
  const TailVector z0 = unknowns_of(start);
  auto steering_at = [&](const Eigen::VectorXd& z) {
    TailVector full = z0;
    for (int j = 0; j < n; ++j) full(unknowns[j]) = z(j);
    return with_unknowns(start, full);
  };
  // Every flight of this solve, by its z: the solver asks for some again (after two failed
  // steps it evaluates the Jacobian at the same point, and retries the same steps when no step
  // has succeeded yet), and the answer is one of them.
  std::deque<std::pair<Eigen::VectorXd, TailFlight>> flights;
  auto flown_at = [&](const Eigen::VectorXd& z) -> TailFlight* {
    for (auto& [flown_z, flight] : flights) {
      if (flown_z == z) return &flight;
    }
    return nullptr;
  };
  std::optional<Error> failure;
  const TailFlight* accepted = nullptr;
  struct Residual {
    std::function<int(const Eigen::VectorXd&, Eigen::VectorXd&)> f;
    int operator()(const Eigen::VectorXd& z, Eigen::VectorXd& out) const { return f(z, out); }
  };
  Residual residual{[&](const Eigen::VectorXd& z, Eigen::VectorXd& out) {
    const TailFlight* tail = flown_at(z);
    if (!tail) {
      auto flight = problem.fly(steering_at(z));
      if (!flight) {
        failure = flight.error();
        return -1;
      }
      tail = &flights.emplace_back(z, std::move(flight).value()).second;
    }
    const Eigen::Vector4d r = problem.residual(tail->run.x);
    out.resize(n);
    for (int i = 0; i < n; ++i) out(i) = r(rows[i]);
    if (out.norm() <= kGoalSafetyFraction * kInclinationGoalRad) {
      accepted = tail;
      return -1;  // stops the solver (its "user asked")
    }
    return 0;
  }};
  Eigen::HybridNonLinearSolver<Residual> solver(residual);
  solver.parameters.xtol = relative_step_tolerance;
  solver.parameters.maxfev = kMaxShootingEvaluations;
  solver.parameters.epsfcn = 1e-10;
  solver.parameters.factor = kFirstStepBound;
  Eigen::VectorXd z(n);
  for (int j = 0; j < n; ++j) z(j) = z0(unknowns[j]);
  solver.solveNumericalDiff(z);
  if (failure) return *failure;
  if (accepted) return *accepted;
  if (const TailFlight* answer = flown_at(z)) return *answer;
  return problem.fly(steering_at(z));
}

// Stage 2: the pitch that brings e to the aim, its profile exponent by Brent's method on the
// cut-off time. Returns the fastest tail that meets the aim and the pole goals, or nothing.
Expected<std::optional<TailFlight>> solve_pitched_tail(TailProblem& problem,
                                                       const TailFlight& pole_root,
                                                       bool coplanar) {
  const std::vector<int> unknowns = coplanar ? std::vector<int>{2, 3} : std::vector<int>{0, 1, 2, 3};
  const std::vector<int> rows = coplanar ? std::vector<int>{2, 3} : std::vector<int>{0, 1, 2, 3};
  // How far from the aim a root may land: the pole goal, in e as in radians of inclination.
  const double aim_goal = kInclinationGoalRad;
  std::optional<TailFlight> best;
  std::optional<Error> stop;
  auto lands = [&](const TailFlight& tail) {
    return tail.pole_miss_rad <= kInclinationGoalRad &&
           problem.residual(tail.run.x).tail<2>().norm() <= aim_goal;
  };
  auto cut_off_time = [&](double exponent) {
    if (stop) return std::numeric_limits<double>::infinity();
    // From the fastest root so far: its c, d are near the next one's, as p moves little.
    TailSteering start = best ? best->steering : pole_root.steering;
    start.pitch_exponent = exponent;
    auto tail = solve_tail_root(problem, unknowns, rows, start, kPitchStepTolerance);
    if (best && tail && !lands(*tail)) {
      // The four equations have several roots, and from the fastest one so far Powell's method
      // can miss every one (a perturbation at rounding level decides: measured at 0.01 N/kg on
      // the paper's orbits, a trial at p = −0.47 that did not converge in 60 flights sent
      // Brent's search away from p ≈ −1.06, for 5668 m/s instead of 5645). Again from the pole
      // root, unpitched, where the first trial started.
      TailSteering unpitched = pole_root.steering;
      unpitched.pitch_exponent = exponent;
      tail = solve_tail_root(problem, unknowns, rows, unpitched, kPitchStepTolerance);
    }
    if (tail) {
      spdlog::debug("minimum time: pitch exponent {:.4f}: cut-off {:.1f} s, pole miss {:.3g} rad, "
                    "e miss {:.3g}, after {} flights of the tail",
                    exponent, tail->run.t_s, tail->pole_miss_rad,
                    problem.residual(tail->run.x).tail<2>().norm(), problem.flights);
    }
    if (!tail) {
      // A trial that runs out of budget is a failed trial; a cancel stops the search.
      if (tail.error().code != ErrorCode::kBudgetExceeded) stop = tail.error();
      return std::numeric_limits<double>::infinity();
    }
    if (!lands(*tail)) return std::numeric_limits<double>::infinity();
    const double t = tail->run.t_s;
    if (!best || t < best->run.t_s) best = std::move(tail).value();
    return t;
  };
  std::uintmax_t trials = kMaxPitchExponentTrials;
  boost::math::tools::brent_find_minima(cut_off_time, kLowestPitchExponent,
                                        kHighestPitchExponent, kPitchExponentBits, trials);
  if (stop) return *stop;
  return best;
}

// Above kIndirectMinimumTimeAboveNPerKg: the indirect extremal (indirect_minimum_time.hpp),
// flown by the engine with the thrust along its primer at the flight's own osculating state
// and the solution's costates at the time since the phase began (a requested start coasts
// there first).
Expected<SolvedStrategy> solve_indirect(const StrategyContext& ctx) {
  const TransferRequest& request = ctx.request;
  IndirectMinimumTimeOptions options;
  options.thrust_to_mass_n_per_kg = request.thrust_to_mass_n_per_kg;
  options.specific_impulse_s = request.specific_impulse_s;
  options.j2 = ctx.integrator.forces.j2;
  auto solution = solve_indirect_minimum_time(request.initial_orbit, request.target_orbit, options,
                                              ctx.cancelled);
  if (!solution) {
    if (solution.error().code != ErrorCode::kNotConverged) return solution.error();
    return infeasible("no thrust-all-the-way extremal was found (" + solution.error().message + ")",
                      request.thrust_to_mass_n_per_kg);
  }
  spdlog::debug("minimum time: indirect extremal, {:.2f} m/s in {:.1f} s after {} trajectories, "
                "{} solves", solution->delta_v_mps, solution->time_s, solution->trajectories,
                solution->continuation_steps);
  const double duration_s = solution->time_s;
  // Shared by every copy of the steering law (its costate history is thousands of samples).
  const auto extremal = std::make_shared<const IndirectMinimumTime>(std::move(solution).value());
  engine::PhaseFactory phase = [extremal, duration_s](const OrbitPoint& start) -> std::optional<PhaseSpec> {
    const double t0_s = start.t_s;
    PhaseSpec spec;
    spec.phase = Phase::kSpiral;
    spec.burn_kind = ArcKind::kSpiral;
    spec.fire_at_start = true;
    spec.steering = [extremal, t0_s](const OrbitPoint& pt) -> Vector3 {
      const double true_longitude = true_longitude_rad(pt.el, pt.eccentric_longitude_rad);
      const std::optional<Vector3> u = extremal->thrust_direction_rtn(pt.el, true_longitude, pt.t_s - t0_s);
      // Bᵀλ vanishes nowhere on a minimum-time extremal (H = |Bᵀλ|/η + … > 0); along-track
      // if it ever did.
      return rtn_to_fgw(u.value_or(Vector3::UnitY()), true_longitude);
    };
    spec.end = EventDetector{[t0_s, duration_s](const OrbitPoint& pt) { return pt.t_s - t0_s - duration_s; },
                             Crossing::kRising,
                             {}};
    return spec;
  };
  SolvedStrategy solved;
  solved.schedule = engine::Schedule{ctx.start, {std::move(phase)}, 0.0};
  return solved;
}

Expected<SolvedStrategy> solve_tail_steered(const StrategyContext& ctx, double thrust_to_gravity);

}  // namespace

Expected<SolvedStrategy> solve_minimum_time(const StrategyContext& ctx) {
  const TransferRequest& request = ctx.request;
  // From an elliptical start, or at thrust levels of many thousand revolutions, the osculating
  // flight follows the averaged optimum's own steering (averaged_transfer.hpp).
  if (request.initial_elliptical_orbit ||
      request.thrust_to_mass_n_per_kg < kMinOsculatingThrustToMassNPerKg) {
    auto guided = replanned_averaged_flight(request, ctx.propulsion, ctx.integrator, ctx.cancelled);
    if (!guided) return guided.error();
    spdlog::debug("minimum time: the averaged optimum flown osculating, re-planned {} times", guided->replans);
    return SolvedStrategy{std::move(guided->schedule), std::move(guided->flown), {}};
  }
  const double r1 = request.initial_orbit.radius_km;
  const double r2 = request.target_orbit.radius_km;
  const double r_max = std::max(r1, r2);
  const double thrust_to_gravity =
      ctx.propulsion.thrust_to_mass_kmps2 / (kMuEarthKm3PerS2 / (r_max * r_max));
  if (thrust_to_gravity >= kMaxThrustToGravity) {
    return infeasible("the thrust acceleration is " + format_number(thrust_to_gravity) +
                          " times gravity at the outer orbit, so the spacecraft cannot spiral "
                          "onto it (it needs thrust below about twice local gravity); use another "
                          "strategy",
                      request.thrust_to_mass_n_per_kg);
  }
  if (request.thrust_to_mass_n_per_kg > kTailMinimumTimeToNPerKg) return solve_indirect(ctx);
  if (request.thrust_to_mass_n_per_kg <= kIndirectMinimumTimeAboveNPerKg) return solve_tail_steered(ctx, thrust_to_gravity);
  // Both: the faster that lands.
  auto indirect = solve_indirect(ctx);
  if (!indirect && indirect.error().code != ErrorCode::kInfeasible) return indirect.error();
  auto tail = solve_tail_steered(ctx, thrust_to_gravity);
  if (!tail && tail.error().code != ErrorCode::kInfeasible) return tail.error();
  if (!indirect) return tail;
  if (!tail) return indirect;
  auto flown = ctx.fly(indirect->schedule);
  if (!flown) return flown.error();
  spdlog::debug("minimum time: indirect extremal {:.1f} s, tail-steered spiral {:.1f} s", flown->t_s, tail->flown->t_s);
  if (flown->t_s < tail->flown->t_s) {
    indirect->flown = std::move(flown).value();
    return indirect;
  }
  return tail;
}

namespace {

// Up to kTailMinimumTimeToNPerKg: the averaged optimum's yaw law, its last stretch solved.
Expected<SolvedStrategy> solve_tail_steered(const StrategyContext& ctx, double thrust_to_gravity) {
  const TransferRequest& request = ctx.request;
  const double r1 = request.initial_orbit.radius_km;
  const double r2 = request.target_orbit.radius_km;

  auto averaged = averaged_minimum_time(request.initial_orbit, request.target_orbit);
  if (!averaged) return averaged.error();
  if (!monotone(averaged->speed_kmps) ||
      !std::all_of(averaged->yaw_gain.begin(), averaged->yaw_gain.end(),
                   [](double k) { return std::isfinite(k); })) {
    return infeasible("the optimal averaged path overshoots the target radius (a plane change "
                          "this large is cheaper beyond it), which the speed-scheduled yaw law "
                          "does not fly",
                      request.thrust_to_mass_n_per_kg);
  }

  const double i1 = request.initial_orbit.inclination_deg * kRadPerDeg;
  const double i2 = request.target_orbit.inclination_deg * kRadPerDeg;
  const double v1 = std::sqrt(kMuEarthKm3PerS2 / r1);
  const double v2 = std::sqrt(kMuEarthKm3PerS2 / r2);
  const double forced_eccentricity = 2.0 * thrust_to_gravity;
  const double aim = kEccentricityAim * request.final_eccentricity_tolerance;
  const double v_tail =
      v1 + tail_start_speed_fraction(v1, v2, forced_eccentricity, aim) * (v2 - v1);
  const double r_tail = kMuEarthKm3PerS2 / (v_tail * v_tail);
  const LawData law{std::move(averaged).value(), i2 < i1 ? -1.0 : 1.0, r2 >= r1 ? 1.0 : -1.0,
                    r_tail, TailSteering{}};

  auto head = ctx.fly(engine::Schedule{ctx.start, {spiral_to(law, r_tail, TailSteering{})}, 0.0});
  if (!head) return not_spiralling(head.error(), request.thrust_to_mass_n_per_kg);
  TailProblem tail_problem{ctx, law, *head, r2, i2};
  const bool coplanar = i1 == i2;

  // Stage 1: σ and ψ for the pole (nothing to solve when coplanar: no yaw).
  auto pole_root = coplanar ? tail_problem.fly(TailSteering{})
                            : solve_tail_root(tail_problem, {0, 1}, {0, 1}, TailSteering{},
                                              kPoleStepTolerance);
  if (!pole_root) return not_spiralling(pole_root.error(), request.thrust_to_mass_n_per_kg);
  if (pole_root->pole_miss_rad > kInclinationGoalRad) {
    return infeasible("no yaw gain and phase near the averaged optimum's end the spiral on the "
                          "target plane (best miss " +
                          format_number(pole_root->pole_miss_rad * kDegPerRad) + " deg after " +
                          std::to_string(tail_problem.flights) + " flights of the last stretch)",
                      request.thrust_to_mass_n_per_kg);
  }
  TailFlight best = std::move(pole_root).value();

  // Stage 2, where the spiral's own e is beyond the tolerance.
  const double spiral_eccentricity = best.eccentricity();
  if (spiral_eccentricity > request.final_eccentricity_tolerance) {
    if (spiral_eccentricity - aim > kMaxPitchedEccentricityChange) {
      return infeasible("the spiral arrives with the eccentricity of its own radial drift, e = " +
                            format_number(spiral_eccentricity) +
                            " (about 2 a_T/g at the outer radius), more than the last stretch's "
                            "pitch removes (" + format_number(kMaxPitchedEccentricityChange) +
                            ") to reach final_eccentricity_tolerance " +
                            format_number(request.final_eccentricity_tolerance) +
                            "; a lower thrust, or a larger tolerance, or another strategy",
                        request.thrust_to_mass_n_per_kg);
    }
    tail_problem.eccentricity_aim = aim * best.eccentricity_vector / spiral_eccentricity;
    auto pitched = solve_pitched_tail(tail_problem, best, coplanar);
    if (!pitched) return pitched.error();
    if (!*pitched) {
      return infeasible("no pitch of the last stretch brings the eccentricity of the spiral's "
                            "own radial drift (e = " + format_number(spiral_eccentricity) +
                            ", about 2 a_T/g at the outer radius) within "
                            "final_eccentricity_tolerance " +
                            format_number(request.final_eccentricity_tolerance) + " (after " +
                            std::to_string(tail_problem.flights) +
                            " flights of the last stretch); a lower thrust, or a larger "
                            "tolerance, or another strategy",
                        request.thrust_to_mass_n_per_kg);
    }
    best = std::move(**pitched);
  }
  spdlog::debug("minimum time: σ = {:.6f}, ψ = {:.3e} rad, pitch ({:.4f}, {:.4f}) rad × "
                "(a/a_tail)^{:.3f} on the tail from {:.1f} km; e {:.3g} → {:.3g}; {:.1f} s "
                "after {} flights of the tail",
                best.steering.gain_scale, best.steering.phase_offset_rad,
                best.steering.pitch_cos_rad, best.steering.pitch_sin_rad,
                best.steering.pitch_exponent, r_tail, spiral_eccentricity, best.eccentricity(),
                best.run.t_s, tail_problem.flights);

  SolvedStrategy solved;
  solved.schedule = engine::Schedule{
      ctx.start, {spiral_to(law, r_tail, TailSteering{}), spiral_to(law, r2, best.steering)}, 0.0};
  engine::PhaseRun flown = std::move(head).value();
  flown.arcs.insert(flown.arcs.end(), best.run.arcs.begin(), best.run.arcs.end());
  flown.x = best.run.x;
  flown.t_s = best.run.t_s;
  solved.flown = std::move(flown);
  return solved;
}

}  // namespace

}  // namespace apsis
