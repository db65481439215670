// STRATEGY_MINIMUM_TIME: thrust all the way, steered by the averaged optimum (averaged.cpp).
//
// One thrusting phase, Phase::kSpiral / ArcKind::kSpiral: in-plane thrust along the flight
// direction (against it when lowering), yaw out of the plane β = atan(σ k(V) cos u) with k from
// the averaged solution at the osculating circular speed V = √(μ/a), signed to move i toward
// the target; it ends when a reaches the target radius.
//
// Why a shooting on σ: the averaged optimum (σ = 1) is exact for mean elements, but a thrusting
// orbit carries a forced short-period response of ~a_T/(4 μ/r²) rad in its plane, so the
// osculating inclination at the cut-off misses by up to that (0.07° at 1e-3 N/kg at GEO). σ is
// solved (TOMS 748) on the last stretch of the spiral only (the tail, from kTailSpeedFraction
// of the speed change on), which moves the cut-off inclination by degrees at a second-order Δv
// cost; the stretch before it is flown once with σ = 1.
//
// What cannot be removed with thrust always on: the eccentricity of the spiral's own radial
// drift, e ≈ 2 a_T⟨cos β⟩/(μ/r²) at the cut-off (0.08 at GEO at 0.01 N/kg with the optimal
// yaw, 0.008 at 1e-3). Feedback on the osculating e chatters once e is of that size (Filippov
// sliding), and killing it costs about e·V/2 of extra Δv, beyond the 1 % that keeps this a
// minimum-time answer. A request whose tolerance is below it is kInfeasible, with the figures.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <unsupported/Eigen/NonLinearOptimization>
#include <optional>
#include <string>
#include <utility>

#include "apsis/averaged_transfer.hpp"
#include "format_number.hpp"
#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/steering.hpp"
#include "apsis/strategy.hpp"

namespace apsis {

namespace {

using engine::Crossing;
using engine::EventDetector;
using engine::OrbitPoint;
using engine::PhaseSpec;

// The tail, where σ is solved, starts when the circular speed has covered this fraction of its
// change from V1 to V2: late enough that σ ≠ 1 costs little, early enough that it can move the
// inclination by more than the forced response (the averaged path still removes degrees there).
constexpr double kTailSpeedFraction = 0.85;
// The cut-off pole is solved to this, in radians of inclination (1 % of
// kTargetInclinationToleranceDeg).
constexpr double kInclinationGoalRad = 1e-4 * kRadPerDeg;
// A thrust acceleration above local gravity at the outer orbit cannot spiral: the orbit is
// torn open within a revolution, and no thrust-all-the-way law ends on a circle.
constexpr double kMaxThrustToGravity = 1.0;

// The plane turns about the initial line of nodes, the f axis (Ω = 0 at the start): the angle
// from it is the true longitude. Not the argument of latitude from the current node, which is
// undefined at i = 0 and jumps by π as the pole passes through it (an equatorial target).
double angle_from_rotation_axis_rad(const OrbitPoint& pt) {
  return true_longitude_rad(pt.el, pt.eccentric_longitude_rad);
}

struct LawData {
  AveragedMinimumTime averaged;
  // −1 when the plane change lowers i, +1 when it raises it. Fixed for the whole spiral, not a
  // feedback on the current i: feedback flips at the target and leaves the cut-off on the forced
  // oscillation, where no gain can move it; with the sign fixed, i at the cut-off is monotone
  // in σ and the shooting has a root.
  double plane_sign;
  double in_plane_sign;  // +1 raising (prograde), −1 lowering
  double gain_scale;     // σ
  double phase_offset_rad = 0.0;  // ψ
};

// The two free parameters of the spiral's last stretch: β = atan(σ k(V) cos(u − ψ)). σ scales
// the inclination removed; ψ turns the mean motion of the pole, which moves the node
// component p. Together they place the cut-off pole on the target: the forced oscillation of
// the pole is a circle traced at 2u, so one parameter alone leaves it in p (or in q).
struct Steering {
  double gain_scale = 1.0;
  double phase_offset_rad = 0.0;
};

// The spiral's thrust direction: `in_plane` turned out of the plane by the yaw law.
Vector3 combine(const LawData& law, const OrbitPoint& pt, const Vector3& in_plane) {
  const double u = angle_from_rotation_axis_rad(pt);
  const double cos_u = std::cos(u - law.phase_offset_rad);
  const double k = law.gain_scale * law.averaged.yaw_gain_at(std::sqrt(kMuEarthKm3PerS2 / pt.el.a_km));
  // di/dt = a_N r cos u / h: the normal component follows cos u, signed by the plane change.
  const double beta = std::atan(k * cos_u);
  return std::cos(beta) * in_plane + law.plane_sign * std::sin(beta) * Vector3::UnitZ();
}

PhaseSpec spiral_phase(const LawData& law, double target_radius_km) {
  PhaseSpec spec;
  spec.phase = Phase::kSpiral;
  spec.burn_kind = ArcKind::kSpiral;
  spec.fire_at_start = true;
  spec.steering = [law](const OrbitPoint& pt) {
    const Vector3 along =
        law.in_plane_sign * max_semi_major_axis_rate_direction(pt.el, pt.eccentric_longitude_rad);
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

constexpr int kMaxShootingEvaluations = 40;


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

bool monotone(const std::vector<double>& v) {
  return std::is_sorted(v.begin(), v.end()) || std::is_sorted(v.rbegin(), v.rend());
}

}  // namespace

Expected<SolvedStrategy> solve_minimum_time(const StrategyContext& ctx) {
  const TransferRequest& request = ctx.request;
  // From an elliptical start, or at thrust levels of many thousand revolutions, the osculating
  // flight follows the averaged optimum's own steering (averaged_transfer.hpp).
  if (request.initial_elliptical_orbit ||
      request.thrust_to_mass_n_per_kg < kMinOsculatingThrustToMassNPerKg) {
    auto averaged = solve_averaged(request, ctx.cancelled);
    if (!averaged) return averaged.error();
    return SolvedStrategy{averaged_steering_schedule(request, *averaged), std::nullopt, {}};
  }
  const double r1 = request.initial_orbit.radius_km;
  const double r2 = request.target_orbit.radius_km;
  const double r_max = std::max(r1, r2);
  const double thrust_to_gravity =
      ctx.propulsion.thrust_to_mass_kmps2 / (kMuEarthKm3PerS2 / (r_max * r_max));
  if (thrust_to_gravity >= kMaxThrustToGravity) {
    return infeasible("the thrust acceleration is " + format_number(thrust_to_gravity) +
                          " times gravity at the outer orbit, so the spacecraft cannot spiral "
                          "(it needs thrust well below local gravity); use another strategy",
                      request.thrust_to_mass_n_per_kg);
  }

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
  LawData law{std::move(averaged).value(), i2 < i1 ? -1.0 : 1.0, r2 >= r1 ? 1.0 : -1.0, 1.0};
  const double v1 = std::sqrt(kMuEarthKm3PerS2 / r1);
  const double v2 = std::sqrt(kMuEarthKm3PerS2 / r2);
  const double v_tail = v1 + kTailSpeedFraction * (v2 - v1);
  const double r_tail = kMuEarthKm3PerS2 / (v_tail * v_tail);

  auto spiral_to = [law](double radius_km, const Steering& steering) -> engine::PhaseFactory {
    LawData tuned = law;
    tuned.gain_scale = steering.gain_scale;
    tuned.phase_offset_rad = steering.phase_offset_rad;
    return [tuned, radius_km](const OrbitPoint& start) -> std::optional<PhaseSpec> {
      if (start.el.a_km == radius_km) return std::nullopt;
      return spiral_phase(tuned, radius_km);
    };
  };

  const Steering optimum{1.0, 0.0};
  auto head = ctx.fly(engine::Schedule{ctx.start, {spiral_to(r_tail, optimum)}, 0.0});
  if (!head) return not_spiralling(head.error(), request.thrust_to_mass_n_per_kg);
  auto tail_with = [&](const Steering& steering) {
    return ctx.fly(engine::Schedule{head->x, {spiral_to(r2, steering)}, head->t_s});
  };

  // The pole must end at (p, q) = (0, tan(i_T/2)) (the node stays on the f axis): residual in
  // radians of inclination, as the paper's plane change is solved.
  const double q_target = std::tan(i2 / 2.0);
  auto pole_residual = [q_target](const engine::StateVector& x) {
    const double scale = 2.0 / (1.0 + q_target * q_target);
    return Eigen::Vector2d(scale * x[3], scale * (x[4] - q_target));
  };

  Steering steering = optimum;
  const bool coplanar = i1 == i2;
  if (!coplanar) {
    std::optional<Error> failure;
    struct Residual {
      std::function<int(const Eigen::VectorXd&, Eigen::VectorXd&)> f;
      int operator()(const Eigen::VectorXd& z, Eigen::VectorXd& out) const { return f(z, out); }
    };
    // Variables scaled to O(1) per unit of correction: σ − 1 and ψ in radians.
    auto steering_of = [](const Eigen::VectorXd& z) { return Steering{1.0 + z(0), z(1)}; };
    Residual residual{[&](const Eigen::VectorXd& z, Eigen::VectorXd& out) {
      auto tail = tail_with(steering_of(z));
      if (!tail) {
        failure = tail.error();
        return -1;
      }
      out = pole_residual(tail->x);
      return 0;
    }};
    Eigen::HybridNonLinearSolver<Residual> solver(residual);
    solver.parameters.xtol = 1e-12;
    solver.parameters.maxfev = kMaxShootingEvaluations;
    solver.parameters.epsfcn = 1e-10;
    Eigen::VectorXd z = Eigen::VectorXd::Zero(2);
    solver.solveNumericalDiff(z);
    if (failure) return not_spiralling(*failure, request.thrust_to_mass_n_per_kg);
    Eigen::VectorXd out(2);
    residual(z, out);
    if (failure) return not_spiralling(*failure, request.thrust_to_mass_n_per_kg);
    if (out.norm() > kInclinationGoalRad) {
      return infeasible("no yaw gain and phase near the averaged optimum's end the spiral on the "
                            "target plane (best miss " +
                            format_number(out.norm() * kDegPerRad) + " deg after " +
                            std::to_string(solver.nfev) + " flights of the last stretch)",
                        request.thrust_to_mass_n_per_kg);
    }
    steering = steering_of(z);
  }

  auto tail = tail_with(steering);
  if (!tail) return not_spiralling(tail.error(), request.thrust_to_mass_n_per_kg);
  const Equinoctial end = engine::elements_of(tail->x);
  const double e_end = eccentricity(end);
  if (e_end > request.final_eccentricity_tolerance) {
    return infeasible("the spiral arrives with the eccentricity of its own radial drift, e = " +
                          format_number(e_end) + " > final_eccentricity_tolerance " +
                          format_number(request.final_eccentricity_tolerance) +
                          " (about 2 a_T/g at the target radius); a lower thrust, or a larger "
                          "tolerance, or another strategy",
                      request.thrust_to_mass_n_per_kg);
  }
  spdlog::debug("minimum time: σ = {:.6f}, ψ = {:.3e} rad on the tail from {:.1f} km, {:.1f} s",
                steering.gain_scale, steering.phase_offset_rad, r_tail, tail->t_s);

  SolvedStrategy solved;
  solved.schedule = engine::Schedule{ctx.start, {spiral_to(r_tail, optimum), spiral_to(r2, steering)},
                                     0.0};
  engine::PhaseRun flown = std::move(head).value();
  flown.arcs.insert(flown.arcs.end(), tail->arcs.begin(), tail->arcs.end());
  flown.x = tail->x;
  flown.t_s = tail->t_s;
  solved.flown = std::move(flown);
  return solved;
}

}  // namespace apsis
