// STRATEGY_MINIMUM_TIME: thrust all the way, steered by the averaged optimum (averaged.cpp).
//
// Three thrusting phases, all Phase::kSpiral / ArcKind::kSpiral:
//  1. Spiral: in-plane thrust along the flight direction (against it when lowering), yaw out of
//     the plane β = atan(σ k(V) cos u) with k from the averaged solution at the osculating
//     circular speed V = √(μ/a), signed to move i toward the target; ends when a reaches the
//     target radius.
//  2. Circularize: a spiral arrives with the osculating eccentricity of its own radial drift,
//     e ≈ 2 a_T⟨cos β⟩/(μ/r²) (0.08 at GEO at 0.01 N/kg with the optimal yaw, 0.008 at 1e-3),
//     which no choice of cut-off removes. The in-plane component turns to the steepest descent
//     of e (rows h, k of the Gauss matrix), which has zero mean along-track thrust and so holds a
//     on average, while the out-of-plane component keeps the yaw law; ends when e falls below
//     kEccentricityGoal of the tolerance. Skipped when the spiral already arrives circular.
//  3. Plane finish: pure normal thrust, switched at the antinodes to move i toward the target.
//     Normal thrust changes neither a nor e (their Gauss rows have no normal column), so this
//     phase removes the inclination left over (the forced out-of-plane oscillation of a
//     thrusting orbit, ~a_T/(4 μ/r²) rad, and the averaged-vs-osculating difference) without
//     undoing phases 1-2; d|i − i_T|/dt = −a_T|cos u|/V ≤ 0, so the end event always comes.
// σ (1 = the averaged optimum) is left at 1: phase 3 absorbs its error at first order cost,
// and the plan must stay within a few flights' time.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <string>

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

// Phase 2 stops at this fraction of the requested eccentricity tolerance, so that the history
// flight (tighter integrator tolerances than ours) cannot end above the tolerance.
constexpr double kEccentricityGoal = 0.8;
// Phase 3 ends when |i − i_T| falls through this: 1 % of the 0.01° acceptance.
constexpr double kInclinationGoalRad = 1e-4 * kRadPerDeg;
// A thrust acceleration above local gravity at the outer orbit cannot spiral: the orbit is
// torn open within a revolution, and no thrust-all-the-way law ends on a circle.
constexpr double kMaxThrustToGravity = 1.0;

double argument_of_latitude_rad(const OrbitPoint& pt) {
  const double node = std::atan2(pt.el.p, pt.el.q);
  return true_longitude_rad(pt.el, pt.eccentric_longitude_rad) - node;
}

// Unit normal sign that moves i toward the target at argument of latitude u: di/dt ∝ w cos u.
double toward_target_sign(const OrbitPoint& pt, double target_inclination_rad, double cos_u) {
  const double error = inclination_rad(pt.el) - target_inclination_rad;
  return (error * cos_u > 0.0) ? -1.0 : 1.0;
}

struct LawData {
  AveragedMinimumTime averaged;
  double target_inclination_rad;
  double in_plane_sign;  // +1 raising (prograde), −1 lowering
  double gain_scale;     // σ
};

// Yaw out of the plane (signed toward the target) and its cosine for the spiral law.
Vector3 combine(const LawData& law, const OrbitPoint& pt, const Vector3& in_plane) {
  const double u = argument_of_latitude_rad(pt);
  const double cos_u = std::cos(u);
  const double k = law.gain_scale * law.averaged.yaw_gain_at(std::sqrt(kMuEarthKm3PerS2 / pt.el.a_km));
  const double beta = std::atan(k * std::abs(cos_u));
  const double sign = toward_target_sign(pt, law.target_inclination_rad, cos_u);
  return std::cos(beta) * in_plane + std::sin(beta) * sign * Vector3::UnitZ();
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

PhaseSpec circularize_phase(const LawData& law, double eccentricity_goal) {
  PhaseSpec spec;
  spec.phase = Phase::kSpiral;
  spec.burn_kind = ArcKind::kSpiral;
  spec.steering = [law](const OrbitPoint& pt) {
    const GaussMatrix m = gauss_matrix(pt.el, pt.eccentric_longitude_rad);
    // ∂e/∂(thrust direction) ∝ h·M_h + k·M_k; its in-plane part reversed is the steepest
    // descent of e.
    Vector3 grad = pt.el.h * m.row(1).transpose() + pt.el.k * m.row(2).transpose();
    grad.z() = 0.0;
    const double norm = grad.norm();
    const Vector3 descent =
        norm > 0.0 ? Vector3(-grad / norm)
                   : max_semi_major_axis_rate_direction(pt.el, pt.eccentric_longitude_rad);
    return combine(law, pt, descent);
  };
  spec.end = EventDetector{[eccentricity_goal](const OrbitPoint& pt) {
                             return eccentricity(pt.el) - eccentricity_goal;
                           },
                           Crossing::kFalling,
                           {}};
  return spec;
}

PhaseSpec plane_finish_phase(double target_inclination_rad) {
  PhaseSpec spec;
  spec.phase = Phase::kSpiral;
  spec.burn_kind = ArcKind::kSpiral;
  spec.steering = [target_inclination_rad](const OrbitPoint& pt) {
    const double cos_u = std::cos(argument_of_latitude_rad(pt));
    return Vector3(toward_target_sign(pt, target_inclination_rad, cos_u) * Vector3::UnitZ());
  };
  spec.end = EventDetector{[target_inclination_rad](const OrbitPoint& pt) {
                             return std::abs(inclination_rad(pt.el) - target_inclination_rad) -
                                    kInclinationGoalRad;
                           },
                           Crossing::kFalling,
                           {}};
  return spec;
}

Error infeasible(const std::string& why, double thrust_to_mass_n_per_kg) {
  return Error{ErrorCode::kInfeasible,
               "minimum time: thrusting all the way cannot end on the target orbit: " + why,
               {{"thrust_to_mass_n_per_kg",
                 "thrust-to-mass " + std::to_string(thrust_to_mass_n_per_kg) + " N/kg: " + why}}};
}

bool monotone(const std::vector<double>& v) {
  return std::is_sorted(v.begin(), v.end()) || std::is_sorted(v.rbegin(), v.rend());
}

}  // namespace

Expected<SolvedStrategy> solve_minimum_time(const StrategyContext& ctx) {
  const TransferRequest& request = ctx.request;
  const double r1 = request.initial_orbit.radius_km;
  const double r2 = request.target_orbit.radius_km;
  const double r_max = std::max(r1, r2);
  const double thrust_to_gravity =
      ctx.propulsion.thrust_to_mass_kmps2 / (kMuEarthKm3PerS2 / (r_max * r_max));
  if (thrust_to_gravity >= kMaxThrustToGravity) {
    return infeasible("the thrust acceleration is " + std::to_string(thrust_to_gravity) +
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

  LawData law{std::move(averaged).value(), request.target_orbit.inclination_deg * kRadPerDeg,
              r2 >= r1 ? 1.0 : -1.0, 1.0};
  const double e_goal = kEccentricityGoal * request.final_eccentricity_tolerance;
  const double i_target = law.target_inclination_rad;

  engine::Schedule schedule;
  schedule.start = ctx.start;
  schedule.phases.push_back([law, r2](const OrbitPoint& start) -> std::optional<PhaseSpec> {
    if (start.el.a_km == r2) return std::nullopt;
    return spiral_phase(law, r2);
  });
  // Not yet flown: circularize_phase and plane_finish_phase. Both are feedback laws on the
  // osculating e and i, and both chatter (Filippov sliding, the integrator grinding at 1e-4 s
  // steps) once e or i falls below ~a_T/(μ/r²), the size of the forced response of a
  // thrusting orbit (0.08 at GEO at 0.01 N/kg, 0.008 at 1e-3): with thrust always on, the
  // final orbit can only be hit by timing the cut-off (terminal shooting), not by feedback.
  (void)e_goal;
  (void)i_target;
  (void)&circularize_phase;
  (void)&plane_finish_phase;

  auto flown = ctx.fly(schedule);
  if (!flown) {
    if (flown.error().code == ErrorCode::kBudgetExceeded) {
      return infeasible("the steering law did not converge (" + flown.error().message + ")",
                        request.thrust_to_mass_n_per_kg);
    }
    return flown.error();
  }
  spdlog::debug("minimum time: {} arcs, {:.1f} s", flown->arcs.size(), flown->t_s);
  const Equinoctial end = engine::elements_of(flown->x);
  const double e_end = eccentricity(end);
  const double di_end_deg = std::abs(inclination_rad(end) - i_target) * kDegPerRad;
  if (e_end > request.final_eccentricity_tolerance || di_end_deg > 0.01) {
    return Error{ErrorCode::kNotConverged,
                 "minimum time: the spiral reaches the target radius with e = " +
                     std::to_string(e_end) + ", |i - i_target| = " + std::to_string(di_end_deg) +
                     " deg after " + std::to_string(1000.0 * ctx.propulsion.exhaust_speed_kmps *
                                                    std::log(1.0 / flown->x[6])) +
                     " m/s; the terminal correction is not built yet",
                 {}};
  }
  SolvedStrategy solved;
  solved.schedule = std::move(schedule);
  solved.flown = std::move(flown).value();
  return solved;
}

}  // namespace apsis
