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
#include <vector>

#include <boost/math/tools/toms748_solve.hpp>

#include "apsis/averaged_dynamics.hpp"
#include "apsis/sun.hpp"
#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"
#include "apsis/strategy.hpp"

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

namespace {

Equinoctial equinoctial_of(const EllipticalStartOrbit& o) {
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
  return el;
}

}  // namespace

engine::StateVector start_state_of(const TransferRequest& request) {
  return engine::make_state(equinoctial_of(start_orbit_of(request)), 1.0);
}

namespace {

// Samples of the coasting revolution that gives the mean start orbit, uniform in time: the
// trapezoidal rule is spectrally accurate for the periodic short-period terms. In the mean
// anomaly their harmonics decay as ρ^k, ρ = e/(1 + √(1 − e²)) (0.43 for a GTO, 0.52 at
// e = 0.82), so 64 samples alias at ρ^64 < 1e-17.
constexpr int kMeanElementSamples = 64;

EllipticalStartOrbit elliptical_orbit_of(const Equinoctial& el) {
  const double e = std::hypot(el.h, el.k);
  const double varpi = std::atan2(el.h, el.k);
  const double raan = std::atan2(el.p, el.q);
  const double eccentric_anomaly = eccentric_longitude_rad(el) - varpi;
  const double true_anomaly =
      2.0 * std::atan2(std::sqrt(1.0 + e) * std::sin(0.5 * eccentric_anomaly),
                       std::sqrt(1.0 - e) * std::cos(0.5 * eccentric_anomaly));
  return {el.a_km * (1.0 - e),
          el.a_km * (1.0 + e),
          2.0 * std::atan(std::hypot(el.p, el.q)) * kDegPerRad,
          raan * kDegPerRad,
          std::remainder(varpi - raan, kTwoPi) * kDegPerRad,
          true_anomaly * kDegPerRad};
}

// The mean elements of `osculating` averaged over a coasting window of `window_s` under J2,
// each less its secular drift (the first-order rates at the osculating elements; their error
// is O(J2²)); the mean longitude unwrapped against that drift.
Expected<Equinoctial> averaged_over_coast(const engine::StateVector& osculating, double window_s) {
  const Equinoctial el0 = engine::elements_of(osculating);
  const J2SecularRates secular = j2_secular_rates(el0);
  const double varpi_rate = secular.raan_rad_per_s + secular.argument_of_perigee_rad_per_s;
  const double lambda_rate = mean_motion_rad_per_s(el0.a_km) + secular.mean_anomaly_drift_rad_per_s + varpi_rate;
  engine::PhaseSpec coast;
  coast.fire_at_start = false;
  coast.end = engine::EventDetector{[window_s](const engine::OrbitPoint& pt) { return pt.t_s - window_s; },
                                    engine::Crossing::kRising,
                                    {}};
  engine::IntegratorSettings settings;
  settings.forces.j2 = kJ2Earth;
  std::vector<HistorySample> samples;
  engine::HistoryRecorder recorder(window_s / kMeanElementSamples, samples);
  auto run = engine::run_phase(coast, osculating, 0.0, {}, settings, {}, &recorder);
  if (!run) return run.error();
  if (samples.size() < static_cast<std::size_t>(kMeanElementSamples)) {
    return Error{ErrorCode::kInternal,
                 "the mean start orbit's coast recorded " + std::to_string(samples.size()) + " of " +
                     std::to_string(kMeanElementSamples) + " samples",
                 {}};
  }
  Equinoctial mean{0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  for (int j = 0; j < kMeanElementSamples; ++j) {
    const HistorySample& sample = samples[static_cast<std::size_t>(j)];
    const Equinoctial& el = sample.elements;
    const double t = sample.t_s;
    // Back along the drift to t = 0: the rotations of the eccentricity vector by ϖ̇t and of the
    // node vector by Ω̇t, to first order.
    const double lambda = el0.lambda_rad + lambda_rate * t +
                          std::remainder(el.lambda_rad - el0.lambda_rad - lambda_rate * t, kTwoPi);
    mean.a_km += el.a_km / kMeanElementSamples;
    mean.h += (el.h - el.k * varpi_rate * t) / kMeanElementSamples;
    mean.k += (el.k + el.h * varpi_rate * t) / kMeanElementSamples;
    mean.p += (el.p - el.q * secular.raan_rad_per_s * t) / kMeanElementSamples;
    mean.q += (el.q + el.p * secular.raan_rad_per_s * t) / kMeanElementSamples;
    mean.lambda_rad += (lambda - lambda_rate * t) / kMeanElementSamples;
  }
  return mean;
}

}  // namespace

Expected<EllipticalStartOrbit> averaged_start_orbit_of(const TransferRequest& request) {
  if (!request.j2) return start_orbit_of(request);
  const engine::StateVector x0 = start_state_of(request);
  // The window is one anomalistic period of the mean orbit, where the short-period terms
  // return to their start: first the osculating orbit's period, then the mean one's.
  auto first = averaged_over_coast(x0, orbital_period_s(x0[0]));
  if (!first) return first.error();
  const double n = mean_motion_rad_per_s(first->a_km) + j2_secular_rates(*first).mean_anomaly_drift_rad_per_s;
  auto mean = averaged_over_coast(x0, kTwoPi / n);
  if (!mean) return mean.error();
  return elliptical_orbit_of(*mean);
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
  static Key key_of(const TransferRequest& request, const EllipticalStartOrbit& o) {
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

Expected<AveragedTransfer> solve_averaged(const TransferRequest& request, const CancelCheck& cancelled,
                                          std::optional<Eigen::VectorXd> warm_start) {
  const auto start = averaged_start_orbit_of(request);
  if (!start) return start.error();
  return solve_averaged_from(request, *start, cancelled, std::move(warm_start));
}

Expected<AveragedTransfer> solve_averaged_from(const TransferRequest& request, const EllipticalStartOrbit& start,
                                               const CancelCheck& cancelled,
                                               std::optional<Eigen::VectorXd> warm_start) {
  AveragedTransferOptions options;
  options.target_radius_km = request.target_orbit.radius_km;
  options.thrust_to_mass_n_per_kg = initial_thrust_to_mass_n_per_kg(request);
  options.specific_impulse_s = request.specific_impulse_s;
  options.earth_shadow = request.earth_shadow;
  options.epoch_days_since_j2000_tt = request.epoch_days_since_j2000_tt.value_or(0.0);
  options.j2 = request.j2;
  // A caller's warm start (a re-plan's) is for a start nobody asks for again: not cached.
  const WarmStarts::Key key = WarmStarts::key_of(request, start);
  const bool cached = !warm_start;
  options.warm_start = cached ? warm_starts().find(key) : std::move(warm_start);
  auto solution = solve_averaged_minimum_time(start, options, cancelled);
  if (!solution) return solution;
  if (cached) warm_starts().store(key, solution->shooting_unknowns);
  solution->start_mean_longitude_rad = equinoctial_of(start).lambda_rad;
  return solution;
}

Expected<TransferPlan> averaged_plan(const TransferRequest& request, const AveragedTransfer& solution) {
  TransferPlan plan;
  plan.strategy = request.strategy;
  plan.fidelity = Fidelity::kAveraged;
  plan.arcs = averaged_arcs(request, solution);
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
    for_each_averaged_sample(solution, plan.arcs, *request.history_step_s,
                             [&](const HistorySample& s) {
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

namespace {

// Eclipse boundaries in time: to a microsecond (the mean longitude is known to ~1e-12 rad, a
// nanosecond of a GEO revolution; a microsecond bounds the root finder's work).
constexpr double kEclipseTimeToleranceS = 1e-6;
constexpr std::uintmax_t kMaxBoundaryIterations = 100;
// Each pass moves the entry by the change of the shadow over the last move: from a revolution
// (~1° of the Sun, ~0.1 % of the orbit) down to microseconds within a few passes.
constexpr int kMaxEclipseRefinements = 8;

// Where an averaged trajectory is in its revolution: the unwrapped mean longitude.
class MeanLongitudeClock {
 public:
  MeanLongitudeClock(const AveragedTrajectory& trajectory, double lambda0_rad)
      : trajectory_(trajectory), lambda0_rad_(lambda0_rad),
        revolutions0_(trajectory.at(0.0).revolutions) {}

  double lambda_at(double t_s) const {
    return lambda0_rad_ + kTwoPi * (trajectory_.at(t_s).revolutions - revolutions0_);
  }

  // The time in [t_from, end] when λ reaches `lambda_rad`; empty past `end_s`.
  std::optional<double> time_of(double lambda_rad, double t_from_s, double end_s) const {
    const auto gap = [&](double t) { return lambda_at(t) - lambda_rad; };
    if (gap(t_from_s) >= 0.0) return t_from_s;
    if (gap(end_s) < 0.0) return std::nullopt;
    // λ rises at n, which changes by little over a revolution: bracket from its value here.
    const Equinoctial el = trajectory_.at(t_from_s).elements;
    const double n = std::sqrt(kMuEarthKm3PerS2 / (el.a_km * el.a_km * el.a_km));
    double hi = t_from_s;
    double step = (lambda_rad - lambda_at(t_from_s)) / n;
    do {
      hi = std::min(end_s, hi + 1.25 * step);
      step *= 2.0;
    } while (gap(hi) < 0.0);
    std::uintmax_t iterations = kMaxBoundaryIterations;
    const auto [lo_s, hi_s] = boost::math::tools::toms748_solve(
        gap, t_from_s, hi, [](double a, double b) { return b - a < kEclipseTimeToleranceS; },
        iterations);
    return 0.5 * (lo_s + hi_s);
  }

 private:
  const AveragedTrajectory& trajectory_;
  double lambda0_rad_;
  double revolutions0_;
};

// Whether the search may return the shadow arc the orbit is already in: only at the start (after
// an eclipse, the arc just left, recomputed at the exit's elements, may end a hair later).
enum class InShadow { kCounts, kSkipped };

// The next shadow arc the orbit enters at or after mean longitude `lambda_rad` (or, with
// InShadow::kCounts, the one it is in), as unwrapped mean longitudes (entry, exit); empty when
// the orbit misses the shadow.
std::optional<std::pair<double, double>> next_shadow(const Equinoctial& el, const Vector3& sun,
                                                     double lambda_rad, InShadow in_shadow) {
  std::optional<std::pair<double, double>> next;
  for (const LongitudeArc& arc : shadow_arcs(el, sun, kEarthEquatorialRadiusKm)) {
    const double entry = mean_longitude_from_eccentric_rad(el.h, el.k, arc.begin_rad);
    const double length = mean_longitude_from_eccentric_rad(el.h, el.k, arc.end_rad) - entry;
    if (!(length > 0.0)) continue;  // the orbit grazing the cylinder: no time in it
    double shifted = entry + kTwoPi * std::floor((lambda_rad - entry) / kTwoPi);  // ≤ λ
    const bool inside = in_shadow == InShadow::kCounts && shifted + length > lambda_rad;
    // Otherwise the next one, strictly ahead: after an eclipse, an entry at λ itself is the arc
    // just left.
    if (!inside) shifted += kTwoPi;
    if (!next || shifted < next->first) next = std::make_pair(shifted, shifted + length);
  }
  return next;
}

// An arc of the trajectory from `from_s` to `to_s`, with the effective Δv c·ln(η_from/η_to) of
// its mass flow (the trajectory's own ∫ f dt leaves the mass flow out).
Arc arc_between(const AveragedTrajectory& trajectory, double exhaust_mps, ArcKind kind, Phase phase,
                double from_s, double to_s) {
  const AveragedPoint a = trajectory.at(from_s);
  const AveragedPoint b = trajectory.at(to_s);
  Arc arc;
  arc.kind = kind;
  arc.phase = phase;
  arc.start_time_s = from_s;
  arc.duration_s = to_s - from_s;
  arc.delta_v_mps = exhaust_mps * std::log(a.mass_ratio / b.mass_ratio);
  arc.start = {a.elements, a.mass_ratio};
  arc.end = {b.elements, b.mass_ratio};
  return arc;
}

}  // namespace

std::vector<Arc> eclipse_cut_arcs(const TransferRequest& request, const AveragedTrajectory& trajectory,
                                  double start_mean_longitude_rad, const FiringStretch& stretch) {
  const double exhaust_mps = kStandardGravityMps2 * request.specific_impulse_s;
  const auto arc = [&](ArcKind kind, double from_s, double to_s) {
    return arc_between(trajectory, exhaust_mps, kind, stretch.phase, from_s, to_s);
  };
  const double end_s = stretch.to_s;
  std::vector<Arc> arcs;
  if (!request.earth_shadow) {
    arcs.push_back(arc(stretch.kind, stretch.from_s, end_s));
    return arcs;
  }
  const MeanLongitudeClock clock(trajectory, start_mean_longitude_rad);
  const double epoch_days = request.epoch_days_since_j2000_tt.value_or(0.0);
  double lit_from_s = stretch.from_s;
  double t_s = stretch.from_s;
  while (t_s < end_s) {
    const double lambda = clock.lambda_at(t_s);
    const InShadow in_shadow = t_s == stretch.from_s ? InShadow::kCounts : InShadow::kSkipped;
    // The shadow of the orbit and the Sun at the entry itself, which is up to a revolution
    // after t: from those at t, then at each entry found, until the entry moves by less than
    // kEclipseTimeToleranceS (or the orbit misses the shadow there: no eclipse this time).
    std::optional<std::pair<double, double>> shadow;
    std::optional<double> entry_s;
    double at_s = t_s;
    for (int pass = 0; pass < kMaxEclipseRefinements; ++pass) {
      shadow = next_shadow(trajectory.at(at_s).elements,
                           sun_direction_eme2000(epoch_days + at_s / kSecondsPerDay), lambda,
                           in_shadow);
      if (!shadow) break;
      entry_s = clock.time_of(shadow->first, t_s, end_s);
      if (!entry_s || std::abs(*entry_s - at_s) < kEclipseTimeToleranceS) break;
      at_s = *entry_s;
    }
    if (shadow && !entry_s) break;  // the next entry lies past the end
    const double exit_s =
        shadow ? clock.time_of(shadow->second, *entry_s, end_s).value_or(end_s) : t_s;
    // No shadow on this revolution, or an eclipse shorter than the boundaries' tolerance:
    // look again one revolution on (so the search always moves forward).
    if (!shadow || exit_s - *entry_s < kEclipseTimeToleranceS) {
      const auto next = clock.time_of(lambda + kTwoPi, t_s, end_s);
      if (!next) break;
      t_s = *next;
      continue;
    }
    if (*entry_s > lit_from_s) arcs.push_back(arc(stretch.kind, lit_from_s, *entry_s));
    arcs.push_back(arc(ArcKind::kEclipse, *entry_s, exit_s));
    lit_from_s = exit_s;
    t_s = exit_s;
  }
  if (lit_from_s < end_s) arcs.push_back(arc(stretch.kind, lit_from_s, end_s));
  // The averaged mass flows at its revolution's mean rate, eclipses included: an eclipse's
  // share goes to the firing arc before it (after it, for one at the start), so that
  // eclipses fire nothing and the arcs' Δv add up to the stretch's.
  for (std::size_t i = 0; i < arcs.size(); ++i) {
    if (arcs[i].kind != ArcKind::kEclipse) continue;
    if (i > 0) {
      arcs[i - 1].delta_v_mps += arcs[i].delta_v_mps;
    } else if (arcs.size() > 1) {
      arcs[1].delta_v_mps += arcs[i].delta_v_mps;
    }
    arcs[i].delta_v_mps = 0.0;
  }
  return arcs;
}

std::vector<Arc> averaged_arcs(const TransferRequest& request, const AveragedTransfer& solution) {
  std::vector<Arc> arcs =
      eclipse_cut_arcs(request, solution.trajectory, solution.start_mean_longitude_rad,
                       {ArcKind::kSpiral, Phase::kSpiral, 0.0, solution.time_s});
  // The plan's own ends: the request's start (osculating λ) and the solution's final state.
  arcs.front().start = {engine::elements_of(start_state_of(request)), 1.0};
  arcs.back().end = {solution.final_elements, solution.final_mass_ratio};
  return arcs;
}

Error history_too_long(std::int64_t samples, std::int64_t max_samples) {
  return Error{ErrorCode::kBudgetExceeded,
               "history_step_s: the history would exceed " + std::to_string(max_samples) +
                   " samples (" + std::to_string(samples) + "); use a larger step",
               {}};
}

bool for_each_averaged_sample(const AveragedTransfer& solution, const std::vector<Arc>& arcs,
                              double step_s, const std::function<bool(const HistorySample&)>& sink) {
  std::size_t arc = 0;  // the arc of the last sample: the samples come in time order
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
    while (arc + 1 < arcs.size() && arcs[arc + 1].start_time_s <= t_s) ++arc;
    s.arc_index = static_cast<int>(arc);
    s.thrusting = arc >= arcs.size() || fires(arcs[arc].kind);
    return s;
  };
  for (std::int64_t n = 0; static_cast<double>(n) * step_s < solution.time_s; ++n) {
    if (!sink(sample_at(static_cast<double>(n) * step_s))) return false;
  }
  return sink(sample_at(solution.time_s));
}

namespace {

// A phase steered by an averaged solution begun at t0_s: u* = Bᵀλ/|Bᵀλ| at the osculating
// state, λ the solution's costates at t − t0_s; engine off in the request's shadow. It ends at
// `end_time_s` when given, else where the semi-major axis reaches the target's on the averaged
// path's last approach to it.
engine::PhaseFactory steering_phase(const TransferRequest& request, const AveragedTransfer& solution,
                                    double t0_s, std::optional<double> end_time_s) {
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
  spec.steering = [trajectory, approach, t0_s](const engine::OrbitPoint& pt) -> Vector3 {
    const double true_longitude = true_longitude_rad(pt.el, pt.eccentric_longitude_rad);
    const LocalFrame frame = local_frame_fgw(true_longitude);
    const std::optional<Vector3> u = trajectory->steering_rtn(pt.el, pt.t_s - t0_s);
    // Degenerate costates (Bᵀλ = 0) only at isolated points: along-track meanwhile.
    if (!u) return approach * frame.transverse;
    return (*u)[0] * frame.radial + (*u)[1] * frame.transverse + (*u)[2] * frame.normal;
  };
  if (end_time_s) {
    const double end_s = *end_time_s;
    spec.end = engine::EventDetector{[end_s](const engine::OrbitPoint& pt) { return pt.t_s - end_s; },
                                     engine::Crossing::kRising,
                                     {}};
  } else {
    const double armed_from_s = t0_s + kEndArmedFraction * duration_s;
    spec.end = engine::EventDetector{
        [approach, a_target_km](const engine::OrbitPoint& pt) { return approach * (pt.el.a_km - a_target_km); },
        engine::Crossing::kRising,
        [armed_from_s](const engine::OrbitPoint& pt) { return pt.t_s >= armed_from_s; }};
  }
  const std::optional<engine::EarthShadow> shadow = earth_shadow_of(request);
  return [spec, shadow](const engine::OrbitPoint& start) {
    return shadow ? engine::fire_outside_shadow(spec, *shadow, start) : spec;
  };
}

// The flight's mean state over one revolution [t_a, t_b] (samples between, the ends given): the
// slow elements and the mass ratio by the trapezoidal rule, at the window's middle. The
// short-period terms (the thrust's forced response and J2's) are periodic over the revolution
// and average out; the secular drift, linear over it, averages to its value at the middle.
struct MeanState {
  Equinoctial elements;  // λ not kept (0)
  double mass_ratio = 1.0;
  double t_s = 0.0;
};

MeanState revolution_mean(const engine::StateVector& x_a, double t_a_s, const std::vector<HistorySample>& inside,
                          const engine::StateVector& x_b, double t_b_s) {
  struct Point {
    double t_s;
    Equinoctial el;
    double mass_ratio;
  };
  std::vector<Point> points{{t_a_s, engine::elements_of(x_a), x_a[6]}};
  for (const HistorySample& s : inside) {
    if (s.t_s > t_a_s && s.t_s < t_b_s) points.push_back({s.t_s, s.elements, s.mass_ratio});
  }
  points.push_back({t_b_s, engine::elements_of(x_b), x_b[6]});
  MeanState mean;
  mean.elements = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  mean.mass_ratio = 0.0;
  const double window_s = t_b_s - t_a_s;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    const double w = 0.5 * (points[i + 1].t_s - points[i].t_s) / window_s;
    for (const Point* pt : {&points[i], &points[i + 1]}) {
      mean.elements.a_km += w * pt->el.a_km;
      mean.elements.h += w * pt->el.h;
      mean.elements.k += w * pt->el.k;
      mean.elements.p += w * pt->el.p;
      mean.elements.q += w * pt->el.q;
      mean.mass_ratio += w * pt->mass_ratio;
    }
  }
  mean.t_s = 0.5 * (t_a_s + t_b_s);
  return mean;
}

// The request re-posed from the flight's mean state: that orbit as the start, the thrust-to-mass
// of the mass left, the epoch moved on.
TransferRequest replanned_request(const TransferRequest& request, const MeanState& mean) {
  TransferRequest next = request;
  next.initial_elliptical_orbit = elliptical_orbit_of(mean.elements);
  next.initial_argument_of_latitude_deg.reset();
  next.thrust_to_mass_n_per_kg = initial_thrust_to_mass_n_per_kg(request) / mean.mass_ratio;
  next.thrust_n.reset();
  next.initial_mass_kg.reset();
  if (next.epoch_days_since_j2000_tt) *next.epoch_days_since_j2000_tt += mean.t_s / kSecondsPerDay;
  return next;
}

// Samples per revolution for its mean: the trapezoid's error on the short-period terms is
// (2π/N)²/12 of their second harmonic's amplitude at worst, 5e-5 of ~1e-3 in e.
constexpr int kMeanSamplesPerRevolution = 256;

// The shooting unknowns of the same optimum re-posed at `elapsed_s` into `solution` for
// `next` (averaged_minimum_time.cpp's scaling): the costates there, normalized (their scale is
// free), the time left in next's τ = t f/V_T, and with shadow the mass costate on the same
// scale, times the mass ratio there (it is conjugate to the mass ratio from the new start).
Eigen::VectorXd unknowns_at(const TransferRequest& next, const AveragedTransfer& solution, double elapsed_s) {
  const AveragedPoint pt = solution.trajectory.at(elapsed_s);
  SlowVector lambda = pt.costates;
  lambda(0) *= next.target_orbit.radius_km;
  const double norm = lambda.norm();
  const double speed_kmps = std::sqrt(kMuEarthKm3PerS2 / next.target_orbit.radius_km);
  Eigen::VectorXd z(next.earth_shadow ? 7 : 6);
  z.head<5>() = lambda / norm;
  z[5] = (solution.time_s - elapsed_s) * next.thrust_to_mass_n_per_kg * 1e-3 / speed_kmps;
  if (next.earth_shadow) z[6] = pt.mass_costate * pt.mass_ratio / norm;
  return z;
}

}  // namespace

engine::Schedule averaged_steering_schedule(const TransferRequest& request,
                                            const AveragedTransfer& solution) {
  engine::Schedule schedule;
  schedule.start = start_state_of(request);
  schedule.phases.push_back(steering_phase(request, solution, 0.0, std::nullopt));
  return schedule;
}

Expected<ReplannedFlight> replanned_averaged_flight(const TransferRequest& request,
                                                    const engine::Propulsion& propulsion,
                                                    const engine::IntegratorSettings& settings,
                                                    const CancelCheck& cancelled) {
  auto solution = solve_averaged(request, cancelled);
  if (!solution) return solution.error();
  const double longest_segment_s = solution->time_s / kReplanSegments;
  ReplannedFlight out;
  out.schedule.start = start_state_of(request);
  out.flown.x = out.schedule.start;
  double solution_start_s = 0.0;  // when the current solution's start state is the flight's
  auto fly_to = [&](std::optional<double> end_time_s, engine::HistoryRecorder* recorder) -> std::optional<Error> {
    engine::PhaseFactory phase = steering_phase(request, *solution, solution_start_s, end_time_s);
    auto run = engine::fly(engine::Schedule{out.flown.x, {phase}, out.flown.t_s}, propulsion, settings, cancelled,
                           recorder);
    if (!run) return run.error();
    out.schedule.phases.push_back(std::move(phase));
    out.flown.arcs.insert(out.flown.arcs.end(), run->arcs.begin(), run->arcs.end());
    out.flown.x = run->x;
    out.flown.t_s = run->t_s;
    return std::nullopt;
  };
  for (int segment = 0;; ++segment) {
    const double remaining_s = solution_start_s + solution->time_s - out.flown.t_s;
    if (segment + 1 >= kMaxReplanSegments || remaining_s <= kLastSegmentFraction * longest_segment_s) {
      if (auto failed = fly_to(solution_start_s + solution->time_s, nullptr)) return *failed;
      return out;
    }
    // The segment, its last revolution sampled for the mean state.
    const double window_start_s =
        out.flown.t_s + longest_segment_s - orbital_period_s(engine::elements_of(out.flown.x).a_km);
    if (window_start_s > out.flown.t_s) {
      if (auto failed = fly_to(window_start_s, nullptr)) return *failed;
    }
    const engine::StateVector x_a = out.flown.x;
    const double t_a_s = out.flown.t_s;
    const double window_s = orbital_period_s(engine::elements_of(x_a).a_km);
    std::vector<HistorySample> samples;
    engine::HistoryRecorder recorder(window_s / kMeanSamplesPerRevolution, samples);
    if (auto failed = fly_to(t_a_s + window_s, &recorder)) return *failed;
    const MeanState mean = revolution_mean(x_a, t_a_s, samples, out.flown.x, out.flown.t_s);
    const TransferRequest next = replanned_request(request, mean);
    auto replanned = solve_averaged_from(next, *next.initial_elliptical_orbit, cancelled,
                                         unknowns_at(next, *solution, mean.t_s - solution_start_s));
    // A re-plan that does not converge leaves the flight on the plan it has, as an operator would.
    if (!replanned) {
      if (replanned.error().code != ErrorCode::kNotConverged) return replanned.error();
      continue;
    }
    solution = std::move(replanned);
    solution_start_s = mean.t_s;
    ++out.replans;
  }
}

}  // namespace apsis
