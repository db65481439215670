#include "apsis/phase_engine.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <boost/math/tools/toms748_solve.hpp>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <string>
#include <utility>

#include "apsis/constants.hpp"
#include "apsis/steering.hpp"
#include "apsis/sun.hpp"
#include "format_number.hpp"

namespace apsis::engine {

namespace odeint = boost::numeric::odeint;

Equinoctial elements_of(const StateVector& x) { return {x[0], x[1], x[2], x[3], x[4], x[5]}; }

StateVector make_state(const Equinoctial& el, double mass_ratio) {
  return {el.a_km, el.h, el.k, el.p, el.q, el.lambda_rad, mass_ratio};
}

double Propulsion::delta_v_mps(double eta0, double eta1) const {
  return -1000.0 * exhaust_speed_kmps * std::log1p((eta1 - eta0) / eta0);
}

OrbitPoint orbit_point(const StateVector& x, double t_s) {
  const Equinoctial el = elements_of(x);
  return {el, eccentric_longitude_rad(el), x[6], t_s};
}

namespace {

// Event times are located to this relative (and absolute, in s) precision.
constexpr double kEventTimeRelTol = 1e-14;
constexpr double kEventTimeAbsTolS = 1e-12;
constexpr std::uintmax_t kEventMaxIterations = 200;
// How often (in integrator steps) the cancellation hook is polled.
constexpr int kCancelPollSteps = 16;
// The highest apogee a flight may reach: twice the highest orbit a request may name.
constexpr double kMaxFlownApogeeKm = 2.0 * kMaxOrbitRadiusKm;

// Watched during every burn: the plan fails (ErrorCode::kBudgetExceeded) when the mass ratio
// falls to kMinimumMassRatio rather than integrating towards η = 0, where the acceleration
// T/m diverges and the integrator's step collapses.
const EventDetector kPropellantExhausted{
    [](const OrbitPoint& pt) { return pt.mass_ratio - kMinimumMassRatio; }, Crossing::kFalling, {}};

struct Rhs {
  const Propulsion& propulsion;
  const ForceModel& forces;
  const SteeringLaw* steering;  // null while coasting

  void operator()(const StateVector& x, StateVector& dxdt, double t) const {
    const OrbitPoint pt = orbit_point(x, t);
    const double n = mean_motion_rad_per_s(pt.el.a_km);
    dxdt.fill(0.0);
    dxdt[5] = n;
    if (steering == nullptr && forces.j2 == 0.0) return;
    const GaussMatrix m = gauss_matrix(pt.el, pt.eccentric_longitude_rad);
    Eigen::Matrix<double, 6, 1> rates = Eigen::Matrix<double, 6, 1>::Zero();
    if (steering != nullptr) {
      rates = propulsion.accel_kmps2(pt.mass_ratio) * (m * (*steering)(pt));
      dxdt[6] = propulsion.mass_ratio_rate_per_s();
    }
    if (forces.j2 != 0.0) {
      rates += m * j2_acceleration_fgw(pt.el, pt.eccentric_longitude_rad, forces.j2);
    }
    for (int i = 0; i < 6; ++i) dxdt[static_cast<std::size_t>(i)] += rates(i);
  }
};

Vector3 position_km(const OrbitPoint& pt) {
  const InPlaneState s = in_plane_state(pt.el, pt.eccentric_longitude_rad);
  const EquinoctialFrame frame = equinoctial_frame(pt.el.p, pt.el.q);
  return s.x_km * frame.f + s.y_km * frame.g;
}

bool crosses(Crossing c, double g0, double g1) {
  return c == Crossing::kRising ? (g0 < 0.0 && g1 >= 0.0) : (g0 > 0.0 && g1 <= 0.0);
}

Arc make_arc(const PhaseSpec& spec, bool firing, double t0, const StateVector& x0, double t1,
             const StateVector& x1, const Propulsion& propulsion) {
  Arc arc;
  arc.kind = firing ? spec.burn_kind : spec.coast_kind;
  arc.phase = spec.phase;
  arc.start_time_s = t0;
  arc.duration_s = t1 - t0;
  arc.delta_v_mps = firing ? propulsion.delta_v_mps(x0[6], x1[6]) : 0.0;
  arc.start = {elements_of(x0), x0[6]};
  arc.end = {elements_of(x1), x1[6]};
  return arc;
}

}  // namespace

HistoryRecorder::HistoryRecorder(double step_s, std::vector<HistorySample>& out)
    : HistoryRecorder(step_s, kMaxHistorySamples, [&out](const HistorySample& sample) {
        out.push_back(sample);
        return true;
      }) {}

HistoryRecorder::HistoryRecorder(double step_s, std::int64_t max_samples, Sink sink)
    : step_s_(step_s), max_samples_(max_samples), sink_(std::move(sink)) {}

HistorySample HistoryRecorder::sample_at(double t, const StateVector& x, const SteeringLaw* law,
                                         int arc_index) const {
  const OrbitPoint pt = orbit_point(x, t);
  HistorySample s;
  s.t_s = t;
  s.elements = pt.el;
  s.eccentricity = eccentricity(pt.el);
  s.inclination_deg = inclination_rad(pt.el) * kDegPerRad;
  s.radius_km = radius_km(pt.el, pt.eccentric_longitude_rad);
  s.apogee_radius_km = apogee_radius_km(pt.el);
  s.perigee_radius_km = perigee_radius_km(pt.el);
  s.mass_ratio = pt.mass_ratio;
  s.thrusting = law != nullptr;
  if (law != nullptr) {
    const Vector3 u = (*law)(pt);
    s.yaw_rad = std::atan2(u.y(), u.x());
    s.pitch_rad = std::asin(std::clamp(u.z(), -1.0, 1.0));
  }
  s.arc_index = arc_offset_ + arc_index;
  return s;
}

std::optional<Error> HistoryRecorder::record(double t0_s, double t1_s, bool last,
                                             const std::function<StateVector(double)>& state_at,
                                             const SteeringLaw* law, int arc_index) {
  for (;;) {
    const double t = static_cast<double>(next_index_) * step_s_;
    if (t < t0_s) {  // a grid time that fell exactly on an earlier boundary
      ++next_index_;
      continue;
    }
    if (t > t1_s || (t == t1_s && !last)) return std::nullopt;
    if (recorded_ >= max_samples_) {
      return Error{ErrorCode::kBudgetExceeded,
                   "history_step_s: the history would exceed " + std::to_string(max_samples_) +
                       " samples; use a larger step",
                   {}};
    }
    if (!sink_(sample_at(t, state_at(t), law, arc_index))) {
      return history_receiver_stopped();
    }
    ++recorded_;
    ++next_index_;
  }
}

Error history_receiver_stopped() {
  return Error{ErrorCode::kCancelled, "the history's receiver stopped the plan", {}};
}

std::int64_t history_sample_count(double duration_s, double step_s) {
  if (!(duration_s >= 0.0) || !(step_s > 0.0)) return 0;
  const double quotient = std::floor(duration_s / step_s);
  // Beyond any cap (and beyond exact integers in a double): saturate.
  if (!(quotient < 1e15)) return std::numeric_limits<std::int64_t>::max();
  // The recorder's own test, n·step_s ≤ duration_s in doubles, about the quotient's floor.
  auto n = static_cast<std::int64_t>(quotient);
  while (n > 0 && static_cast<double>(n) * step_s > duration_s) --n;
  while (static_cast<double>(n + 1) * step_s <= duration_s) ++n;
  return n + 1;
}

namespace {

Expected<PhaseRun> integrate_phase(const PhaseSpec& spec, const StateVector& x0, double t0_s,
                                   const Propulsion& propulsion,
                                   const IntegratorSettings& settings,
                                   const CancelCheck& cancelled, HistoryRecorder* recorder) {
  using Stepper = odeint::runge_kutta_dopri5<StateVector>;
  auto stepper = odeint::make_dense_output(settings.abs_tol, settings.rel_tol, Stepper());

  PhaseRun run{x0, t0_s, {}};
  bool firing = spec.fire_at_start;
  int burns_stopped = 0;
  const double lambda_start = x0[5];
  int steps = 0;
  // Counted however the phase ends (an error too: that work was done).
  struct AddWork {
    PlanningWork* work;
    const int& steps;
    const StateVector& x;
    double lambda_start;
    ~AddWork() {
      if (work == nullptr) return;
      work->integrator_steps += steps;
      work->revolutions += (x[5] - lambda_start) / (2.0 * kPi);
    }
  } add_work{settings.work, steps, run.x, lambda_start};

  for (;;) {
    if (static_cast<int>(run.arcs.size()) >= settings.max_arcs) {
      return Error{ErrorCode::kBudgetExceeded,
                   std::string("phase ") + to_string(spec.phase) + " needed more than " +
                       std::to_string(settings.max_arcs) + " arcs",
                   {}};
    }
    const SteeringLaw* law = firing ? &spec.steering : nullptr;
    const Rhs rhs{propulsion, settings.forces, law};
    // The detectors watched on this arc; the terminal one (if any) is last.
    std::vector<const EventDetector*> detectors;
    for (const EventDetector& ev : firing ? spec.stop_firing : spec.start_firing) {
      detectors.push_back(&ev);
    }
    const std::size_t n_switch = detectors.size();
    if (spec.end) detectors.push_back(&*spec.end);
    const std::size_t propellant_index = detectors.size();
    if (firing) detectors.push_back(&kPropellantExhausted);
    int samples_per_revolution = kEventSamplesPerRevolution;
    for (const EventDetector* ev : detectors) {
      samples_per_revolution = std::max(samples_per_revolution, ev->samples_per_revolution);
    }

    const OrbitPoint start_pt = orbit_point(run.x, run.t_s);
    const double period = orbital_period_s(start_pt.el.a_km);
    double dt0 = period / 100.0;
    if (firing) {
      const double r = radius_km(start_pt.el, start_pt.eccentric_longitude_rad);
      const double v = speed_kmps(start_pt.el.a_km, r);
      dt0 = 1e-3 * std::min(period, v / propulsion.accel_kmps2(run.x[6]));
    }
    stepper.initialize(run.x, run.t_s, dt0);

    const double arc_t0 = run.t_s;
    const StateVector arc_x0 = run.x;
    std::vector<double> g_prev;
    for (const EventDetector* ev : detectors) g_prev.push_back(ev->g(start_pt));

    struct Hit {
      double t;
      std::size_t detector;  // index into detectors: below n_switch a switch, else the end
    };
    std::optional<Hit> hit;
    while (!hit) {
      if (++steps % kCancelPollSteps == 0 && cancelled && cancelled()) {
        return Error{ErrorCode::kCancelled, "cancelled while integrating", {}};
      }
      const auto [ta, tb] = stepper.do_step(rhs);
      // A solver's trial steering can drive the state out of the elements' domain (a ≤ 0,
      // e ≥ 1, NaN) or toward escape (an apogee past the Earth's sphere of influence, 0.93e6
      // km, where the steps shrink without end as e → 1); the arc is then no flight at all, and
      // is reported, not integrated on.
      const StateVector& x_now = stepper.current_state();
      const double e_now = std::hypot(x_now[1], x_now[2]);
      if (!std::all_of(x_now.begin(), x_now.end(), [](double v) { return std::isfinite(v); }) ||
          x_now[0] <= 0.0 || e_now >= 1.0 || x_now[0] * (1.0 + e_now) > kMaxFlownApogeeKm) {
        return Error{ErrorCode::kNotConverged,
                     std::string("phase ") + to_string(spec.phase) +
                         ": the integration left the elliptic domain (a <= 0, e >= 1, apogee "
                         "above " + format_number(kMaxFlownApogeeKm) + " km or not finite) at t = " +
                         format_number(tb) + " s",
                     {}};
      }
      StateVector xs;
      auto state_at = [&](double t) {
        stepper.calc_state(t, xs);
        return xs;
      };
      const double sample_dt =
          orbital_period_s(stepper.current_state()[0]) / samples_per_revolution;
      const int n_sub = std::max(1, static_cast<int>(std::ceil((tb - ta) / sample_dt)));
      double t_prev = ta;
      for (int j = 1; j <= n_sub && !hit; ++j) {
        const double t_j = (j == n_sub) ? tb : ta + (tb - ta) * j / n_sub;
        const OrbitPoint pt = orbit_point(j == n_sub ? stepper.current_state() : state_at(t_j), t_j);
        auto locate = [&](const EventDetector& ev, double g0, double g1) -> std::optional<double> {
          if (!crosses(ev.crossing, g0, g1)) return std::nullopt;
          auto g_of_t = [&](double t) { return ev.g(orbit_point(state_at(t), t)); };
          std::uintmax_t iterations = kEventMaxIterations;
          auto tol = [](double a, double b) {
            return std::abs(b - a) <=
                   kEventTimeRelTol * std::max(std::abs(a), std::abs(b)) + kEventTimeAbsTolS;
          };
          const auto [lo, hi] =
              boost::math::tools::toms748_solve(g_of_t, t_prev, t_j, g0, g1, tol, iterations);
          // The far end of the bracket: the next arc starts just past the crossing.
          (void)lo;
          const double t_root = hi;
          if (ev.armed && !ev.armed(orbit_point(state_at(t_root), t_root))) return std::nullopt;
          return t_root;
        };
        // The earliest crossing among all detectors in this sub-interval.
        for (std::size_t d = 0; d < detectors.size(); ++d) {
          const double g = detectors[d]->g(pt);
          const std::optional<double> t_root = locate(*detectors[d], g_prev[d], g);
          g_prev[d] = g;
          if (t_root && (!hit || *t_root < hit->t)) hit = Hit{*t_root, d};
        }
        t_prev = t_j;
      }
      const double t_stop = hit ? hit->t : tb;
      if (recorder != nullptr) {
        if (auto stopped = recorder->record(ta, t_stop, false, state_at, law,
                                            static_cast<int>(run.arcs.size()))) {
          return *std::move(stopped);
        }
      }
      if (hit && hit->detector == propellant_index) {
        return Error{ErrorCode::kBudgetExceeded,
                     std::string("propellant exhausted in phase ") + to_string(spec.phase) +
                         ": the mass ratio fell to " + format_number(kMinimumMassRatio) +
                         " at t = " + format_number(hit->t) +
                         " s; a higher specific_impulse_s is needed",
                     {}};
      }
      if (hit) {
        run.x = state_at(hit->t);
        run.t_s = hit->t;
      } else {
        run.x = stepper.current_state();
        run.t_s = tb;
        if ((run.x[5] - lambda_start) / (2.0 * kPi) > settings.max_revolutions) {
          return Error{ErrorCode::kBudgetExceeded,
                       std::string("phase ") + to_string(spec.phase) + " did not end within " +
                           format_number(settings.max_revolutions) + " revolutions",
                       {}};
        }
      }
    }

    run.arcs.push_back(make_arc(spec, firing, arc_t0, arc_x0, run.t_s, run.x, propulsion));
    spdlog::trace("{} {} arc {}: t {:.6f} -> {:.6f} s, e {:.6f}, ra {:.3f} km, rp {:.3f} km",
                  to_string(spec.phase), firing ? "burn" : "coast", run.arcs.size(), arc_t0,
                  run.t_s, eccentricity(elements_of(run.x)), apogee_radius_km(elements_of(run.x)),
                  perigee_radius_km(elements_of(run.x)));
    const bool phase_ended = hit->detector >= n_switch;
    if (firing && !phase_ended) ++burns_stopped;
    const bool done =
        phase_ended || (spec.end_after_burns && burns_stopped >= *spec.end_after_burns);
    if (done) {
      if (recorder != nullptr) {
        const StateVector x_end = run.x;
        if (auto stopped = recorder->record(
                run.t_s, run.t_s, true, [&](double) { return x_end; }, law,
                static_cast<int>(run.arcs.size()) - 1)) {
          return *std::move(stopped);
        }
      }
      return run;
    }
    firing = !firing;
  }
}

}  // namespace

namespace {
// Shadow sampling: one sample per degree of mean anomaly. An eclipse shorter than one
// interval (240 s at GEO, under 2 min in a GTO) can fall between two samples and be missed:
// only grazing passes at the ends of an eclipse season are that short (a central eclipse lasts
// 72 min at GEO, 21 min at a GTO perigee).
constexpr int kShadowSamplesPerRevolution = 360;
}  // namespace

double shadow_depth_km(const EarthShadow& shadow, const OrbitPoint& pt) {
  const Vector3 sun =
      sun_direction_eme2000(shadow.epoch_days_since_j2000_tt + pt.t_s / kSecondsPerDay);
  return apsis::shadow_depth_km(position_km(pt), sun, shadow.radius_km);
}

PhaseSpec fire_outside_shadow(PhaseSpec spec, const EarthShadow& shadow, const OrbitPoint& start) {
  const auto depth = [shadow](const OrbitPoint& pt) { return shadow_depth_km(shadow, pt); };
  spec.stop_firing.push_back(
      EventDetector{depth, Crossing::kRising, {}, kShadowSamplesPerRevolution});
  spec.start_firing.push_back(
      EventDetector{depth, Crossing::kFalling, {}, kShadowSamplesPerRevolution});
  spec.coast_kind = ArcKind::kEclipse;
  spec.fire_at_start = spec.fire_at_start && shadow_depth_km(shadow, start) <= 0.0;
  return spec;
}

Expected<PhaseRun> run_phase(const PhaseSpec& spec, const StateVector& x0, double t0_s,
                             const Propulsion& propulsion, const IntegratorSettings& settings,
                             const CancelCheck& cancelled, HistoryRecorder* recorder) {
  // Boost.Odeint and Boost.Math report a collapsed step or a root they cannot bracket by
  // throwing; to the caller that is a plan that did not converge, with the reason.
  try {
    return integrate_phase(spec, x0, t0_s, propulsion, settings, cancelled, recorder);
  } catch (const std::exception& e) {
    return Error{ErrorCode::kNotConverged,
                 std::string("phase ") + to_string(spec.phase) + ": integration failed: " +
                     e.what(),
                 {}};
  }
}

Expected<PhaseRun> fly(const Schedule& schedule, const Propulsion& propulsion,
                       const IntegratorSettings& settings, const CancelCheck& cancelled,
                       HistoryRecorder* recorder) {
  PhaseRun flown{schedule.start, schedule.start_time_s, {}};
  for (const PhaseFactory& make_phase : schedule.phases) {
    const std::optional<PhaseSpec> spec = make_phase(orbit_point(flown.x, flown.t_s));
    if (!spec) continue;
    if (recorder != nullptr) recorder->set_arc_offset(static_cast<int>(flown.arcs.size()));
    auto run = run_phase(*spec, flown.x, flown.t_s, propulsion, settings, cancelled, recorder);
    if (!run) return run.error();
    flown.arcs.insert(flown.arcs.end(), run->arcs.begin(), run->arcs.end());
    flown.x = run->x;
    flown.t_s = run->t_s;
  }
  return flown;
}

PhaseSpec coast_to_apogee_phase(Phase phase) { return coast_to_anomaly_phase(phase, 0.0); }

PhaseSpec coast_to_anomaly_phase(Phase phase, double anomaly_rad) {
  PhaseSpec spec;
  spec.phase = phase;
  spec.fire_at_start = false;
  // The eccentric anomaly from apogee rises through `anomaly_rad` there (and jumps from π to −π
  // at perigee, where the sine falls): sin of the difference rising through zero is the passage.
  spec.end = EventDetector{[anomaly_rad](const OrbitPoint& pt) {
                             return std::sin(anomaly_from_apogee_rad(pt.el,
                                                                     pt.eccentric_longitude_rad) -
                                             anomaly_rad);
                           },
                           Crossing::kRising,
                           {}};
  return spec;
}

}  // namespace apsis::engine
