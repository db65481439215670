#include "apsis/averaged_transfer.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>
#include <memory>
#include <string>
#include <utility>

#include "apsis/averaged_dynamics.hpp"
#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"

namespace apsis {

namespace {

// The osculating flight's end is armed from this fraction of the averaged transfer time on:
// before it, the semi-major axis may pass the target's on the way (a super-synchronous start
// lowers its apogee while raising its perigee).
constexpr double kEndArmedFraction = 0.9;

double mean_anomaly_rad(double eccentricity, double true_anomaly_rad) {
  const double half = std::atan(std::sqrt((1.0 - eccentricity) / (1.0 + eccentricity)) *
                                std::tan(0.5 * true_anomaly_rad));
  // atan folds ν/2 into (−π/2, π/2); put E back on ν's branch.
  const double branch = std::round((0.5 * true_anomaly_rad - half) / kPi) * kPi;
  const double eccentric = 2.0 * (half + branch);
  return eccentric - eccentricity * std::sin(eccentric);
}

}  // namespace

EllipticalStartOrbit start_orbit_of(const TransferRequest& request) {
  if (request.initial_elliptical_orbit) return *request.initial_elliptical_orbit;
  const CircularOrbit& c = request.initial_orbit;
  // Node on the f axis, perigee (undefined) there too: the true anomaly is the argument of
  // latitude.
  return {c.radius_km, c.radius_km, c.inclination_deg, 0.0, 0.0,
          request.initial_argument_of_latitude_deg.value_or(0.0)};
}

engine::StateVector start_state_of(const TransferRequest& request) {
  const EllipticalStartOrbit o = start_orbit_of(request);
  const double a = 0.5 * (o.perigee_radius_km + o.apogee_radius_km);
  const double e = (o.apogee_radius_km - o.perigee_radius_km) / (o.apogee_radius_km + o.perigee_radius_km);
  const double raan = o.raan_deg * kRadPerDeg;
  const double varpi = raan + o.argument_of_perigee_deg * kRadPerDeg;
  const double rho = std::tan(0.5 * o.inclination_deg * kRadPerDeg);
  const Equinoctial el{a,
                       e * std::sin(varpi),
                       e * std::cos(varpi),
                       rho * std::sin(raan),
                       rho * std::cos(raan),
                       wrap_pi(varpi + mean_anomaly_rad(e, o.true_anomaly_deg * kRadPerDeg))};
  return engine::make_state(el, 1.0);
}

namespace {

// The shooting unknowns of recent solves, by everything but the thrust level. Without shadow
// and J2 the scaled averaged problem does not depend on T/m0 (averaged_minimum_time.hpp), so a
// sweep over thrust levels, or a repeated plan, solves in one shooting evaluation from them;
// with shadow or J2 they are a close first guess. A guess that fails costs one shooting and the
// solve falls back to the continuation, so the cache changes the work done, never the answer's
// tolerance.
class WarmStarts {
 public:
  using Key = std::array<double, 10>;
  static Key key_of(const TransferRequest& request) {
    const EllipticalStartOrbit o = start_orbit_of(request);
    return {o.perigee_radius_km, o.apogee_radius_km, o.inclination_deg, o.raan_deg,
            o.argument_of_perigee_deg, request.target_orbit.radius_km, request.specific_impulse_s,
            request.earth_shadow ? 1.0 : 0.0, request.j2 ? 1.0 : 0.0,
            request.epoch_days_since_j2000_tt.value_or(0.0)};
  }
  std::optional<Eigen::VectorXd> find(const Key& key) {
    const std::lock_guard lock(mutex_);
    for (const auto& [k, z] : entries_) {
      if (k == key) return z;
    }
    return std::nullopt;
  }
  void store(const Key& key, const Eigen::VectorXd& z) {
    const std::lock_guard lock(mutex_);
    for (auto& [k, stored] : entries_) {
      if (k == key) {
        stored = z;
        return;
      }
    }
    if (entries_.size() >= kCapacity) entries_.pop_front();
    entries_.emplace_back(key, z);
  }

 private:
  static constexpr std::size_t kCapacity = 64;
  std::mutex mutex_;
  std::deque<std::pair<Key, Eigen::VectorXd>> entries_;
};

WarmStarts& warm_starts() {
  static WarmStarts cache;
  return cache;
}

}  // namespace

Expected<AveragedTransfer> solve_averaged(const TransferRequest& request, const CancelCheck& cancelled) {
  AveragedTransferOptions options;
  options.target_radius_km = request.target_orbit.radius_km;
  options.thrust_to_mass_n_per_kg = initial_thrust_to_mass_n_per_kg(request);
  options.specific_impulse_s = request.specific_impulse_s;
  options.earth_shadow = request.earth_shadow;
  options.epoch_days_since_j2000_tt = request.epoch_days_since_j2000_tt.value_or(0.0);
  options.j2 = request.j2;
  const WarmStarts::Key key = WarmStarts::key_of(request);
  options.warm_start = warm_starts().find(key);
  auto solution = solve_averaged_minimum_time(start_orbit_of(request), options, cancelled);
  if (solution) warm_starts().store(key, solution->shooting_unknowns);
  return solution;
}

Expected<TransferPlan> averaged_plan(const TransferRequest& request, const AveragedTransfer& solution) {
  TransferPlan plan;
  plan.strategy = Strategy::kMinimumTime;
  plan.fidelity = Fidelity::kAveraged;
  const engine::StateVector x0 = start_state_of(request);
  Arc arc;
  arc.kind = ArcKind::kSpiral;
  arc.phase = Phase::kSpiral;
  arc.duration_s = solution.time_s;
  arc.delta_v_mps = solution.delta_v_mps;
  arc.start = {engine::elements_of(x0), 1.0};
  arc.end = {solution.final_elements, solution.final_mass_ratio};
  plan.arcs.push_back(arc);
  plan.effective_delta_v.spiral_mps = solution.delta_v_mps;
  plan.effective_delta_v.total_mps = solution.delta_v_mps;
  plan.transfer_time_s = solution.time_s;
  plan.final_elements = solution.final_elements;
  plan.final_mass_ratio = solution.final_mass_ratio;
  plan.final_orbit = summarize(plan.final_elements);
  plan.eclipse_time_s = solution.eclipse_time_s;
  plan.work.revolutions = solution.revolutions;
  if (!request.initial_elliptical_orbit) {
    plan.impulsive_delta_v = impulsive_reference(request.initial_orbit, request.target_orbit);
    plan.bounds = transfer_bounds(request.initial_orbit, request.target_orbit, solution.delta_v_mps);
  }
  if (request.history_step_s) {
    const std::int64_t samples = averaged_history_sample_count(solution, *request.history_step_s);
    if (samples > kMaxHistorySamples) return history_too_long(samples, kMaxHistorySamples);
    plan.history.reserve(static_cast<std::size_t>(samples));
    for_each_averaged_sample(solution, *request.history_step_s, [&](const HistorySample& s) {
      plan.history.push_back(s);
      return true;
    });
  }
  return plan;
}

std::int64_t averaged_history_sample_count(const AveragedTransfer& solution, double step_s) {
  // The grid times n·step_s < duration (those below the last one that reaches it), then the end.
  const std::int64_t reaching = engine::history_sample_count(solution.time_s, step_s);
  if (reaching == std::numeric_limits<std::int64_t>::max()) return reaching;
  const bool end_on_grid = static_cast<double>(reaching - 1) * step_s == solution.time_s;
  return end_on_grid ? reaching : reaching + 1;
}

Error history_too_long(std::int64_t samples, std::int64_t max_samples) {
  return Error{ErrorCode::kBudgetExceeded,
               "history_step_s: the history would exceed " + std::to_string(max_samples) +
                   " samples (" + std::to_string(samples) + "); use a larger step",
               {}};
}

bool for_each_averaged_sample(const AveragedTransfer& solution, double step_s,
                              const std::function<bool(const HistorySample&)>& sink) {
  const auto sample_at = [&](double t_s) {
    const AveragedPoint pt = solution.trajectory.at(t_s);
    HistorySample s;
    s.t_s = t_s;
    s.elements = pt.elements;
    s.eccentricity = eccentricity(pt.elements);
    s.inclination_deg = inclination_rad(pt.elements) * kDegPerRad;
    s.radius_km = pt.elements.a_km;
    s.apogee_radius_km = apogee_radius_km(pt.elements);
    s.perigee_radius_km = perigee_radius_km(pt.elements);
    s.mass_ratio = pt.mass_ratio;
    s.thrusting = true;
    return s;
  };
  for (std::int64_t n = 0; static_cast<double>(n) * step_s < solution.time_s; ++n) {
    if (!sink(sample_at(static_cast<double>(n) * step_s))) return false;
  }
  return sink(sample_at(solution.time_s));
}

engine::Schedule averaged_steering_schedule(const TransferRequest& request,
                                            const AveragedTransfer& solution) {
  // Shared by every copy of the steering law and of the end detector.
  const auto trajectory = std::make_shared<const AveragedTrajectory>(solution.trajectory);
  const double duration_s = solution.time_s;
  const double a_target_km = request.target_orbit.radius_km;
  // The direction of the averaged path's last approach to the target's semi-major axis.
  const double approach =
      trajectory->at(kEndArmedFraction * duration_s).elements.a_km < a_target_km ? 1.0 : -1.0;

  engine::PhaseSpec spec;
  spec.phase = Phase::kSpiral;
  spec.burn_kind = ArcKind::kSpiral;
  spec.fire_at_start = true;
  spec.steering = [trajectory, approach](const engine::OrbitPoint& pt) -> Vector3 {
    const double true_longitude = true_longitude_rad(pt.el, pt.eccentric_longitude_rad);
    const LocalFrame frame = local_frame_fgw(true_longitude);
    const std::optional<Vector3> u = trajectory->steering_rtn(pt.el, pt.t_s);
    // Degenerate costates (Bᵀλ = 0) only at isolated points: along-track meanwhile.
    if (!u) return approach * frame.transverse;
    return (*u)[0] * frame.radial + (*u)[1] * frame.transverse + (*u)[2] * frame.normal;
  };
  const double armed_from_s = kEndArmedFraction * duration_s;
  spec.end = engine::EventDetector{
      [approach, a_target_km](const engine::OrbitPoint& pt) { return approach * (pt.el.a_km - a_target_km); },
      engine::Crossing::kRising,
      [armed_from_s](const engine::OrbitPoint& pt) { return pt.t_s >= armed_from_s; }};

  engine::Schedule schedule;
  schedule.start = start_state_of(request);
  schedule.phases.push_back([spec](const engine::OrbitPoint&) { return spec; });
  return schedule;
}

}  // namespace apsis
