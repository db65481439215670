// Spencer & Culp's strategy as data over the phase engine: raise apogee, coast, change the plane
// in windows about apogee, recircularize holding apogee, trim. The free parameters (where the
// first burn sits, the plane-change windows) are solved here; plan_transfer flies the result.

#include "spencer_culp.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "apsis/constants.hpp"
#include "apsis/steering.hpp"
#include "apsis/strategy.hpp"
#include "format_number.hpp"
#include "hybrid_nonlinear_solver.hpp"

namespace apsis {

using engine::EventDetector;
using engine::OrbitPoint;
using engine::PhaseFactory;
using engine::PhaseRun;
using engine::PhaseSpec;
using engine::StateVector;

namespace engine {

PhaseSpec first_burn_phase(double target_radius_km) {
  PhaseSpec spec;
  spec.phase = Phase::kFirstBurn;
  spec.burn_kind = ArcKind::kRaiseApogee;
  spec.steering = [](const OrbitPoint& pt) {
    return max_semi_major_axis_rate_direction(pt.el, pt.eccentric_longitude_rad);
  };
  spec.fire_at_start = true;
  spec.end = EventDetector{[target_radius_km](const OrbitPoint& pt) {
                             return apogee_radius_km(pt.el) - target_radius_km;
                           },
                           Crossing::kRising,
                           {}};
  return spec;
}

namespace {
// Window about apogee |E_apo − centre| < half: starts where sin(E_apo − centre + half) rises
// through zero and stops where sin(E_apo − centre − half) does. Both are smooth in the state
// and have slope ~1 at the crossing, however narrow the window (a millisecond at 1e5 N/kg).
double apogee_offset(const OrbitPoint& pt, double centre_rad) {
  return anomaly_from_apogee_rad(pt.el, pt.eccentric_longitude_rad) - centre_rad;
}

void set_apogee_windows(PhaseSpec& spec, double half_width_rad, double centre_rad) {
  spec.start_firing = {EventDetector{[=](const OrbitPoint& pt) {
                                       return std::sin(apogee_offset(pt, centre_rad) +
                                                       half_width_rad);
                                     },
                                     Crossing::kRising,
                                     {}}};
  spec.stop_firing = {EventDetector{[=](const OrbitPoint& pt) {
                                      return std::sin(apogee_offset(pt, centre_rad) -
                                                      half_width_rad);
                                    },
                                    Crossing::kRising,
                                    {}}};
}
}  // namespace

PhaseSpec plane_change_phase(const PlaneChangeWindows& windows) {
  PhaseSpec spec;
  spec.phase = Phase::kPlaneChange;
  spec.burn_kind = ArcKind::kPlaneChange;
  const double sign = windows.normal_sign;
  spec.steering = [sign](const OrbitPoint&) { return Vector3(0.0, 0.0, sign); };
  set_apogee_windows(spec, windows.half_width_rad, windows.centre_offset_rad);
  // Always begin with a coast: a phase that starts inside a window waits for the next one, so
  // every window is whole and symmetric.
  spec.fire_at_start = false;
  spec.end_after_burns = windows.count;
  return spec;
}

// See recircularization_phase: how close (eccentric anomaly) the perigee may come to the
// spacecraft during an outbound recircularization burn.
constexpr double kPerigeeGuardAnomalyRad = 2.0 * kRadPerDeg;

// Stops a burn when the osculating perigee comes within kPerigeeGuardAnomalyRad of the
// spacecraft from ahead: sin E falling through sin E_guard, E the eccentric anomaly from
// perigee (r·v ∝ e sin E).
EventDetector perigee_guard(std::function<bool(const OrbitPoint&)> armed) {
  return EventDetector{[](const OrbitPoint& pt) {
                         return radial_motion(pt.el, pt.eccentric_longitude_rad) /
                                    eccentricity(pt.el) -
                                std::sin(kPerigeeGuardAnomalyRad);
                       },
                       Crossing::kFalling, std::move(armed)};
}

PhaseSpec recircularization_phase(double stop_eccentricity, double coast_radius_ratio,
                                  const OrbitPoint& start) {
  PhaseSpec spec;
  spec.phase = Phase::kRecircularization;
  spec.burn_kind = ArcKind::kRecircularize;
  spec.steering = [](const OrbitPoint& pt) {
    return apogee_holding_direction(pt.el, pt.eccentric_longitude_rad);
  };
  auto ratio_margin = [coast_radius_ratio](const OrbitPoint& pt) {
    return radius_km(pt.el, pt.eccentric_longitude_rad) / perigee_radius_km(pt.el) -
           coast_radius_ratio;
  };
  auto inbound = [](const OrbitPoint& pt) {
    return radial_motion(pt.el, pt.eccentric_longitude_rad) < 0.0;
  };
  auto below_ratio = [ratio_margin](const OrbitPoint& pt) { return ratio_margin(pt) < 0.0; };
  // The coast rule "r/rp below the ratio on the way in to perigee", armed only inbound
  // (ERRATA 11), plus its outbound counterpart: a burn started outbound raises rp faster than r
  // grows and drags the osculating perigee up to the spacecraft; there the apogee-holding
  // direction turns radial with da/dt → 0 and flips sign across ν = 0 (the burn would chatter
  // in a sliding mode), so the burn also stops when the perigee comes within E_guard of it.
  spec.stop_firing = {EventDetector{ratio_margin, Crossing::kFalling, inbound},
                      perigee_guard(below_ratio)};
  spec.start_firing = {EventDetector{ratio_margin, Crossing::kRising, {}}};
  spec.end = EventDetector{
      [stop_eccentricity](const OrbitPoint& pt) { return eccentricity(pt.el) - stop_eccentricity; },
      Crossing::kFalling,
      {}};
  spec.fire_at_start = !(ratio_margin(start) < 0.0 && inbound(start));
  return spec;
}

PhaseSpec trim_phase(double final_eccentricity, double half_window_rad, const OrbitPoint& start) {
  PhaseSpec spec;
  spec.phase = Phase::kTrim;
  spec.burn_kind = ArcKind::kRecircularize;
  spec.steering = [](const OrbitPoint& pt) {
    return apogee_holding_direction(pt.el, pt.eccentric_longitude_rad);
  };
  // Windows about the osculating apogee, narrow enough that the thrust stays close to along
  // track: there it shrinks e without turning the line of apsides (at e of a few 1e-3 a burn
  // far from apogee turns it faster than the spacecraft moves, and the window edge chatters).
  set_apogee_windows(spec, half_window_rad, 0.0);
  spec.stop_firing.push_back(perigee_guard({}));
  spec.fire_at_start = std::abs(apogee_offset(start, 0.0)) < half_window_rad;
  spec.end = EventDetector{[final_eccentricity](const OrbitPoint& pt) {
                             return eccentricity(pt.el) - final_eccentricity;
                           },
                           Crossing::kFalling,
                           {}};
  return spec;
}

double window_inclination_change_rad(const Equinoctial& el, double accel_kmps2,
                                     double half_width_rad) {
  // di/dt = a_N r cos u / h (Gauss), with dt = r dE/(n a) and, apogee on the node,
  // r cos u = ∓a (cos E' + e), r = a (1 + e cos E') for E' measured from apogee.
  const double e = eccentricity(el);
  const double a = el.a_km;
  const double n = mean_motion_rad_per_s(a);
  const double h_ang = std::sqrt(kMuEarthKm3PerS2 * a * (1.0 - e * e));
  const double w = half_width_rad;
  const double integral =
      (1.0 + e * e) * 2.0 * std::sin(w) + 2.0 * e * w + e * (w + std::sin(w) * std::cos(w));
  return accel_kmps2 * a / (h_ang * n) * integral;
}

}  // namespace engine

namespace {

Expected<PhaseRun> run(const StrategyContext& ctx, const PhaseSpec& spec, const StateVector& x, double t,
                       engine::HistoryRecorder* recorder) {
  return engine::run_phase(spec, x, t, ctx.propulsion, ctx.integrator, ctx.cancelled, recorder);
}

// Angle by which the whole first burn is turned about the orbit normal so that its end state
// has the required geometry (the two-body problem with flight-direction thrust is symmetric
// under that rotation, so this replaces an iteration on the initial position).
double placement_rotation_rad(FirstBurnPlacement placement, const StateVector& x_end) {
  const OrbitPoint pt = engine::orbit_point(x_end, 0.0);  // the geometry only
  if (placement == FirstBurnPlacement::kEndAtNodeCrossing) {
    // Ω = 0 by construction, so the nodes are at true longitude 0 and π: end at the nearer.
    const double lon = true_longitude_rad(pt.el, pt.eccentric_longitude_rad);
    return -std::remainder(lon, kPi);
  }
  // Perigee on the ascending node (true longitude 0), apogee on the descending node.
  return -longitude_of_perigee_rad(pt.el);
}

StateVector rotated(const StateVector& x, double angle) {
  return engine::make_state(rotated_in_plane(engine::elements_of(x), angle), x[6]);
}

// Signed residual of the plane change in radians of inclination: the orbit pole must end at
// (p, q) = (0, tan(i_t/2)), i.e. the plane turned about the line of nodes alone.
Eigen::Vector2d plane_residual(const StateVector& x, double q_target) {
  const double scale = 2.0 / (1.0 + q_target * q_target);
  return {scale * x[3], scale * (x[4] - q_target)};
}

// How far the solved window centres may sit from apogee and still be "centred on apogee": beyond
// the window's own half-width, a shift of 1° costs at most 1 − cos 1° = 1.5e-4 of the plane
// change, which is within the plan's own accuracy.
constexpr double kMaxWindowCentreShiftRad = 1.0 * kRadPerDeg;

struct PlaneChangeOutcome {
  engine::PlaneChangeWindows windows;
  int evaluations = 0;
};

// Solves for the window half-width and a common shift of the window centres (ERRATA 9) so that
// `count` windows of normal thrust take the pole exactly to the target. Powell's hybrid method
// (MINPACK hybrd, Eigen) on variables scaled by the analytic estimate of the half-width.
Expected<PlaneChangeOutcome> solve_plane_change(const StrategyContext& ctx, const StateVector& x1,
                                                double t1, double q_target, double normal_sign) {
  const PlannerOptions& opt = ctx.request.options;
  const Equinoctial el = engine::elements_of(x1);
  const double di_needed = std::abs(2.0 * std::atan(q_target) - inclination_rad(el));
  const double accel = ctx.propulsion.accel_kmps2(x1[6]);
  const double max_half = opt.plane_change_max_half_window_deg * kRadPerDeg;
  const double di_widest = engine::window_inclination_change_rad(el, accel, max_half);
  const int first_count = std::max(1, static_cast<int>(std::ceil(di_needed / di_widest)));
  const double tol_rad = opt.inclination_tolerance_deg * kRadPerDeg;

  std::optional<Error> failure;
  double best_residual_deg = std::numeric_limits<double>::infinity();
  for (int count = first_count; count < first_count + 3; ++count) {
    // Analytic half-width for `count` equal windows, by bisection on the monotone estimate.
    double lo = 0.0;
    double hi = kPi / 2.0;
    for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
      const double mid = 0.5 * (lo + hi);
      (engine::window_inclination_change_rad(el, accel, mid) * count < di_needed ? lo : hi) = mid;
    }
    const double half_guess = 0.5 * (lo + hi);
    int evaluations = 0;
    auto windows_for = [&](const Eigen::VectorXd& z) {
      engine::PlaneChangeWindows w;
      w.count = count;
      w.half_width_rad = std::clamp(half_guess * z(0), 1e-14, kPi - 1e-9);
      w.centre_offset_rad = half_guess * z(1);
      w.normal_sign = normal_sign;
      return w;
    };
    struct Residual {
      std::function<int(const Eigen::VectorXd&, Eigen::VectorXd&)> f;
      int operator()(const Eigen::VectorXd& z, Eigen::VectorXd& out) const { return f(z, out); }
    };
    Residual residual{[&](const Eigen::VectorXd& z, Eigen::VectorXd& out) {
      ++evaluations;
      auto r = run(ctx, engine::plane_change_phase(windows_for(z)), x1, t1, nullptr);
      if (!r) {
        failure = r.error();
        return -1;
      }
      out = plane_residual(r->x, q_target);
      return 0;
    }};
    Eigen::HybridNonLinearSolver<Residual> solver(residual);
    solver.parameters.xtol = 1e-13;
    solver.parameters.maxfev = opt.max_plane_change_iterations;
    solver.parameters.epsfcn = 1e-10;
    Eigen::VectorXd z(2);
    z << 1.0, 0.0;
    solver.solveNumericalDiff(z);
    if (failure) return *failure;
    Eigen::VectorXd out(2);
    residual(z, out);
    if (failure) return *failure;
    const double residual_deg = out.norm() * kDegPerRad;
    best_residual_deg = std::min(best_residual_deg, residual_deg);
    const engine::PlaneChangeWindows solved = windows_for(z);
    if (out.norm() <= tol_rad && std::abs(solved.centre_offset_rad) >
                                     std::max(solved.half_width_rad, kMaxWindowCentreShiftRad)) {
      // The pole was reached only by moving the windows off apogee: not this strategy. This is
      // what happens when the apogee is far from the line of nodes (ERRATA 7).
      return Error{ErrorCode::kNotConverged,
                   "plane change: the inclination can only be removed with windows moved " +
                       format_number(solved.centre_offset_rad * kDegPerRad) +
                       " deg off apogee (window half-width " +
                       format_number(solved.half_width_rad * kDegPerRad) +
                       " deg); is the apogee far from the line of nodes?",
                   {}};
    }
    if (out.norm() <= tol_rad) return PlaneChangeOutcome{solved, evaluations};
    spdlog::debug("plane change with {} windows missed by {} deg; trying more windows", count,
                  residual_deg);
  }
  return Error{ErrorCode::kNotConverged,
               "plane change did not reach the target inclination: best residual " +
                   format_number(best_residual_deg) + " deg (tolerance " +
                   format_number(opt.inclination_tolerance_deg) + " deg)",
               {}};
}

// Everything after the first burn, for solved plane-change windows (none: coplanar). Without a
// plane change the spacecraft still coasts to apogee first: recircularization holds the apogee
// and raises the perigee, which it can only do efficiently from there.
std::vector<PhaseFactory> phases_after_first_burn(
    const TransferRequest& req, const std::optional<engine::PlaneChangeWindows>& windows) {
  std::vector<PhaseFactory> phases;
  if (windows) {
    phases.emplace_back([w = *windows](const OrbitPoint&) -> std::optional<PhaseSpec> {
      return engine::plane_change_phase(w);
    });
  } else {
    phases.emplace_back([](const OrbitPoint&) -> std::optional<PhaseSpec> {
      return engine::coast_to_apogee_phase(Phase::kRecircularization);
    });
  }
  const double e_tol = req.final_eccentricity_tolerance;
  const double e_stop = std::max(e_tol, req.options.recircularization_switch_eccentricity);
  const double coast_ratio = req.options.coast_radius_ratio;
  phases.emplace_back([=](const OrbitPoint& start) -> std::optional<PhaseSpec> {
    if (eccentricity(start.el) <= e_stop) return std::nullopt;
    return engine::recircularization_phase(e_stop, coast_ratio, start);
  });
  const double trim_half_rad = req.options.trim_half_window_deg * kRadPerDeg;
  phases.emplace_back([=](const OrbitPoint& start) -> std::optional<PhaseSpec> {
    if (eccentricity(start.el) <= e_tol) return std::nullopt;
    return engine::trim_phase(e_tol, trim_half_rad, start);
  });
  return phases;
}

}  // namespace

Expected<SolvedStrategy> solve_spencer_culp(const StrategyContext& ctx) {
  const TransferRequest& request = ctx.request;
  const double target_radius_km = request.target_orbit.radius_km;
  const double q_target = std::tan(request.target_orbit.inclination_deg * kRadPerDeg / 2.0);

  // Phase 1 once from λ = 0, then turned into place (see placement_rotation_rad).
  auto probe = run(ctx, engine::first_burn_phase(target_radius_km), ctx.start, 0.0, nullptr);
  if (!probe) return probe.error();
  const double angle = placement_rotation_rad(request.options.first_burn_placement, probe->x);
  PhaseRun first = std::move(probe).value();
  first.x = rotated(first.x, angle);
  for (Arc& arc : first.arcs) {
    arc.start.elements = rotated_in_plane(arc.start.elements, angle);
    arc.end.elements = rotated_in_plane(arc.end.elements, angle);
  }

  SolvedStrategy solved;
  std::optional<engine::PlaneChangeWindows> windows;
  const Equinoctial el1 = engine::elements_of(first.x);
  if (std::abs(q_target - el1.q) > 0.0 || el1.p != 0.0) {
    // Thrust along ±w; the sign that moves q toward the target at apogee, where the in-plane
    // position along the node line is X = −r_a cos ϖ (dq/dt = a_N K X / (2 G n a²) u_w).
    const double sign = (q_target > el1.q ? 1.0 : -1.0) * (el1.k > 0.0 ? -1.0 : 1.0);
    auto outcome = solve_plane_change(ctx, first.x, first.t_s, q_target, sign);
    if (!outcome) return outcome.error();
    windows = outcome->windows;
    const double r_threshold =
        el1.a_km * (1.0 + eccentricity(el1) * std::cos(windows->half_width_rad));
    solved.plane_change = {windows->count,
                           windows->half_width_rad * kDegPerRad,
                           windows->centre_offset_rad * kDegPerRad,
                           1000.0 * speed_kmps(el1.a_km, r_threshold),
                           windows->normal_sign,
                           outcome->evaluations};
  }

  solved.schedule.start = rotated(ctx.start, angle);
  solved.schedule.phases.emplace_back(
      [target_radius_km](const OrbitPoint&) -> std::optional<PhaseSpec> {
        return engine::first_burn_phase(target_radius_km);
      });
  std::vector<PhaseFactory> rest_phases = phases_after_first_burn(request, windows);
  solved.schedule.phases.insert(solved.schedule.phases.end(), rest_phases.begin(),
                                rest_phases.end());

  // The flight: the probe's first burn (already in place) and the rest flown from its end.
  auto rest = ctx.fly(engine::Schedule{first.x, std::move(rest_phases), first.t_s});
  if (!rest) return rest.error();
  first.arcs.insert(first.arcs.end(), rest->arcs.begin(), rest->arcs.end());
  first.x = rest->x;
  first.t_s = rest->t_s;
  solved.flown = std::move(first);
  return solved;
}

}  // namespace apsis
