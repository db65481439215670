// Flying a guidance set over the phase engine (guidance_flight.hpp).

#include "apsis/guidance_flight.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <utility>

#include "apsis/constants.hpp"
#include "apsis/phase_engine.hpp"
#include "apsis/steering.hpp"
#include "format_number.hpp"
#include "spencer_culp.hpp"

namespace apsis {

using engine::Crossing;
using engine::EventDetector;
using engine::OrbitPoint;
using engine::PhaseSpec;
using engine::StateVector;

std::vector<FieldViolation> validate(const Perturbation& p, const std::string& prefix) {
  std::vector<FieldViolation> v;
  auto check = [&](const char* name, double x, double bound, const char* unit) {
    if (!(std::isfinite(x) && std::abs(x) <= bound)) {
      v.push_back({prefix + name, "must be finite and within +-" + format_number(bound) + " " +
                                      unit + " (got " + format_number(x) + ")"});
    }
  };
  check("thrust_error_percent", p.thrust_error_percent, kMaxThrustErrorPercent, "%");
  check("isp_error_percent", p.isp_error_percent, kMaxIspErrorPercent, "%");
  check("position_error_km", p.position_error_km, kMaxPositionErrorKm, "km");
  check("velocity_error_mps", p.velocity_error_mps, kMaxVelocityErrorMps, "m/s");
  return v;
}

bool is_nominal(const Perturbation& p) {
  return p.thrust_error_percent == 0.0 && p.isp_error_percent == 0.0 &&
         p.position_error_km == 0.0 && p.velocity_error_mps == 0.0;
}

ArcState perturbed_start(const ArcState& start, const Perturbation& p) {
  if (p.position_error_km == 0.0 && p.velocity_error_mps == 0.0) return start;
  CartesianState c = to_cartesian(start.elements);
  const Vector3 r_hat = c.r_km.normalized();
  const Vector3 v_hat = c.v_kmps.normalized();
  c.r_km += p.position_error_km * r_hat;
  c.v_kmps += (p.velocity_error_mps / 1000.0) * v_hat;
  Equinoctial el = to_equinoctial(c);
  // Keep λ continuous with the planned start (to_equinoctial wraps it).
  el.lambda_rad = start.elements.lambda_rad + wrap_pi(el.lambda_rad - start.elements.lambda_rad);
  return {el, start.mass_ratio};
}

namespace {

SteeringLawKind law_for(Phase phase) {
  switch (phase) {
    case Phase::kFirstBurn:
      return SteeringLawKind::kEccentricityYaw;
    case Phase::kPlaneChange:
      return SteeringLawKind::kInclinationPitch;
    default:
      return SteeringLawKind::kEccentricityYawHoldingApogee;
  }
}
ReferenceDirection reference_for(Phase phase) {
  switch (phase) {
    case Phase::kFirstBurn:
      return ReferenceDirection::kFlightDirection;
    case Phase::kPlaneChange:
      return ReferenceDirection::kOrbitNormal;
    default:
      return ReferenceDirection::kApogeeHolding;
  }
}

// κ for an arc: kGuidanceRegularization, or more where the fit's own rate error would turn the
// yaw (pitch) by more than kFitRateAngleErrorRad. The regularized solve turns the angle by at
// most δ/(2κ) for a rate error δ relative to the lever (guidance_set.hpp), so κ ≥ δ/(2·bound).
// δ: a fit whose values are within max_residual has its rate within ω·max_residual, ω the
// highest angular frequency of the basis (Bernstein's inequality for a trigonometric
// polynomial of K harmonics over the period P: ω = 2πK/P; Markov's for a polynomial of degree
// n − 1 over the span T: ω = 2(n − 1)²/T), over the largest rate the thrust gives there: a_T·2/v
// for e (along-track thrust, de/dt = 2 a_T cos ν / v at e → 0), a_T/v for i in degrees per
// radian (normal thrust at the node, di/dt = a_T r cos u / h), v the circular speed at the arc's
// start. At the paper's counts from 1e5 to 0.1 N/kg this leaves κ = 0.25 (δ ≤ 1e-5); at 0.01 N/kg
// the 317-term fit of the 4-day first burn (max residual 7.7e-4 in e) raises it: there eq. 13
// flown on the fit turned the yaw back and forth against the real e.
double regularization_for(const ArcFit& f, const ArcState& start, double accel0_kmps2) {
  const int n = f.fit.count();
  const double span_s = f.fit.t1_s - f.fit.t0_s;
  double omega = 0.0;
  if (f.fit.basis == FitBasis::kFourier) {
    omega = f.fit.period_s > 0.0 ? 2.0 * kPi * ((n - 1) / 2) / f.fit.period_s : 0.0;
  } else if (span_s > 0.0) {
    omega = 2.0 * (n - 1) * (n - 1) / span_s;
  }
  const double speed_kmps = std::sqrt(kMuEarthKm3PerS2 / start.elements.a_km);
  const double accel_kmps2 = accel0_kmps2 / start.mass_ratio;
  const double largest_rate = f.phase == Phase::kPlaneChange
                                  ? accel_kmps2 / speed_kmps * kDegPerRad
                                  : 2.0 * accel_kmps2 / speed_kmps;
  const double relative_rate_error = omega * f.fit.max_residual / largest_rate;
  return std::max(kGuidanceRegularization, relative_rate_error / (2.0 * kFitRateAngleErrorRad));
}

}  // namespace

int plane_change_window_budget(int planned_windows, double eccentricity) {
  const double off_apogee = (1.0 + eccentricity) / (1.0 - eccentricity);
  return static_cast<int>(std::ceil(planned_windows * off_apogee)) + kMaxExtraPlaneChangeWindows;
}

Expected<GuidanceSet> guidance_set_from_fits(const TransferRequest& request,
                                             const TransferPlan& plan,
                                             const std::vector<ArcFit>& fits) {
  if (plan.strategy != Strategy::kSpencerCulp) {
    return invalid_argument("strategy", "a guidance set flies the paper's phases only");
  }
  GuidanceSet set;
  set.thrust_to_mass_n_per_kg = request.thrust_to_mass_n_per_kg;
  set.specific_impulse_s = request.specific_impulse_s;
  GuidanceEvents& ev = set.events;
  ev.target_apogee_radius_km = request.target_orbit.radius_km;
  ev.plane_change_windows = plan.plane_change.windows;
  ev.window_half_width_rad = plan.plane_change.half_window_deg * kRadPerDeg;
  ev.window_centre_offset_rad = plan.plane_change.centre_offset_deg * kRadPerDeg;
  ev.window_guard_half_width_rad = std::min(kWindowGuardFactor * ev.window_half_width_rad,
                                            0.5 * (ev.window_half_width_rad + kPi));
  ev.normal_sign = plan.plane_change.windows > 0 ? plan.plane_change.normal_thrust_sign : 1.0;
  for (const Arc& arc : plan.arcs) {
    if (arc.kind != ArcKind::kPlaneChange) continue;
    const Equinoctial& el0 = arc.start.elements;
    const Equinoctial& el1 = arc.end.elements;
    ev.window_end_p.push_back(el1.p);
    ev.window_end_q.push_back(el1.q);
    ev.window_aim_rad.push_back(
        std::atan2(ev.normal_sign * (el1.p - el0.p), ev.normal_sign * (el1.q - el0.q)));
    const double e = eccentricity(el0);
    const double big_e = kPi + ev.window_centre_offset_rad;
    ev.window_centre_longitude_rad.push_back(
        longitude_of_perigee_rad(el0) +
        std::atan2(std::sqrt(1.0 - e * e) * std::sin(big_e), std::cos(big_e) - e));
  }
  ev.recircularization_stop_eccentricity = std::max(
      request.final_eccentricity_tolerance, request.options.recircularization_switch_eccentricity);
  ev.coast_radius_ratio = request.options.coast_radius_ratio;
  ev.final_eccentricity = request.final_eccentricity_tolerance;
  ev.trim_half_window_rad = request.options.trim_half_window_deg * kRadPerDeg;
  for (const ArcFit& f : fits) {
    GuidanceArc a;
    a.arc_index = f.arc_index;
    a.phase = f.phase;
    a.law = law_for(f.phase);
    a.reference = reference_for(f.phase);
    a.normal_sign = f.phase == Phase::kPlaneChange ? ev.normal_sign : 1.0;
    a.basis = f.fit.basis;
    a.coefficients.assign(f.fit.coefficients.data(),
                          f.fit.coefficients.data() + f.fit.coefficients.size());
    a.t0_s = f.fit.t0_s;
    a.start_mass_ratio = plan.arcs[static_cast<std::size_t>(f.arc_index)].start.mass_ratio;
    a.t1_s = f.fit.t1_s;
    a.period_s = f.fit.period_s;
    a.time_constant_s = kTrackingTimeFraction * (f.fit.t1_s - f.fit.t0_s);
    // An arc longer than a revolution carries e's once-per-revolution oscillation; flown with
    // another thrust (or from another start) the spacecraft meets a given Δv at another point of
    // its orbit, and a correction toward the fitted value chases that oscillation instead of the
    // trajectory (at 0.1 N/kg with thrust −2 % even σ = 0.01 stretches the first burn from
    // 32300 s to 45900 s). There the fitted rate is flown without the correction.
    const ArcState& start = plan.arcs[static_cast<std::size_t>(f.arc_index)].start;
    if (f.fit.t1_s - f.fit.t0_s > orbital_period_s(start.elements.a_km)) {
      a.correction_fraction = 0.0;
    }
    a.regularization = regularization_for(f, start, request.thrust_to_mass_n_per_kg / 1000.0);
    set.arcs.push_back(std::move(a));
  }
  if (auto v = validate(set); !v.empty()) return invalid_arguments(std::move(v));
  return set;
}

namespace {

// Counters shared by the laws of one flight.
struct Tally {
  std::int64_t solved = 0;
  std::int64_t saturated = 0;
  std::int64_t singular = 0;
};

// The steering of one burn: the set's arc (or, when null, its reference direction) on the burn
// clock read off the mass ratio.
engine::SteeringLaw burn_law(const GuidanceSet& set, const GuidanceArc* arc,
                             ReferenceDirection fallback, double normal_sign, double eta0,
                             double true_exhaust_kmps, Tally* tally) {
  if (arc == nullptr) {
    return [fallback, normal_sign](const OrbitPoint& pt) {
      return reference_direction(fallback, normal_sign, pt.el, pt.eccentric_longitude_rad);
    };
  }
  const double nominal_accel_kmps2 = set.thrust_to_mass_n_per_kg / 1000.0;
  return [&set, arc, eta0, true_exhaust_kmps, nominal_accel_kmps2, tally](const OrbitPoint& pt) {
    // The velocity gained since the burn started (the accelerometer's reading).
    const double delta_v_mps = 1000.0 * true_exhaust_kmps * std::log(eta0 / pt.mass_ratio);
    const GuidanceCommand c =
        evaluate_guidance(set, *arc, delta_v_mps, pt.el, nominal_accel_kmps2 / pt.mass_ratio);
    switch (c.status) {
      case AngleStatus::kSolved:
        ++tally->solved;
        break;
      case AngleStatus::kSaturated:
        ++tally->saturated;
        break;
      case AngleStatus::kSingular:
        ++tally->singular;
        break;
    }
    return c.u_fgw;
  };
}

// True when the state is at or past the detector's crossing (the engine stops just past it).
bool passed(const EventDetector& ev, const StateVector& x, double t_s) {
  const double g = ev.g(engine::orbit_point(x, t_s));
  return ev.crossing == Crossing::kRising ? g >= 0.0 : g <= 0.0;
}

double apogee_offset(const OrbitPoint& pt, double centre_rad) {
  return anomaly_from_apogee_rad(pt.el, pt.eccentric_longitude_rad) - centre_rad;
}

// Where a plane-change window is centred and what it aims at. Normal thrust σ·w at true longitude
// L moves the pole (p, q) along σ·(sin L, cos L) (ṗ, q̇ = a_N (r/h)(1 + s²)/2 (sin L, cos L)), so
// the direction a window moves the pole turns with its centre: by as much as the centre moves in
// L. The plan's window k was centred at L_k and moved the pole along θ_k = atan2(σΔp, σΔq); a
// flown window aims at the same end pole from where the pole actually is, along θ, so it is
// centred at L_k + (θ − θ_k), converted to eccentric anomaly from the flown apogee. For the plan's
// own state this is the plan's window exactly; a first burn that ends with its apsides turned (a
// thrust error makes it longer) or a pole left short by an earlier window moves it. Extra windows
// aim at the final pole with the last window's geometry.
struct WindowAim {
  double centre_rad = 0.0;  // eccentric anomaly from apogee
  double half_rad = 0.0;    // half-width (eccentric anomaly)
  double guard_rad = 0.0;   // where the burn stops at the latest
  double p_target = 0.0;
  double q_target = 0.0;
  double dir_p = 0.0;  // unit Δ at the window's start
  double dir_q = 0.0;
  // (pole − target)·Δ̂: negative before the target, zero on it.
  [[nodiscard]] double progress(const Equinoctial& el) const {
    return (el.p - p_target) * dir_p + (el.q - q_target) * dir_q;
  }
};

WindowAim aim_window(const GuidanceEvents& ev, int window_index, const Equinoctial& el,
                     double accel_kmps2) {
  const std::size_t k =
      std::min<std::size_t>(static_cast<std::size_t>(window_index), ev.window_end_q.size() - 1);
  WindowAim aim;
  aim.p_target = ev.window_end_p[k];
  aim.q_target = ev.window_end_q[k];
  const double sigma = ev.normal_sign;
  const double dp = aim.p_target - el.p;
  const double dq = aim.q_target - el.q;
  const double norm = std::hypot(dp, dq);
  const double theta = std::atan2(sigma * dp, sigma * dq);
  aim.dir_p = norm > 0.0 ? dp / norm : sigma * std::sin(theta);
  aim.dir_q = norm > 0.0 ? dq / norm : sigma * std::cos(theta);
  // An extra window (past the planned ones) is short: it is centred where the pole moves along
  // Δ, L = θ, without the planned window's offset (which belongs to that window's width).
  const bool extra = window_index >= static_cast<int>(ev.window_end_q.size());
  const double l_c =
      extra ? theta : ev.window_centre_longitude_rad[k] + wrap_pi(theta - ev.window_aim_rad[k]);
  const double e = eccentricity(el);
  const double nu = l_c - longitude_of_perigee_rad(el);
  const double big_e = std::atan2(std::sqrt(1.0 - e * e) * std::sin(nu), e + std::cos(nu));
  aim.centre_rad = wrap_pi(big_e - kPi);
  aim.half_rad = ev.window_half_width_rad;
  aim.guard_rad = ev.window_guard_half_width_rad;
  if (extra) {
    // Just long enough, at the centre's radius, to move the pole by |Δ| (|d(p, q)/dt| =
    // a_T (r/h)(1 + s²)/2, dE/dt = n a / r), so that the burn is centred where it was aimed.
    const double r = el.a_km * (1.0 - e * std::cos(big_e));
    const double h = std::sqrt(kMuEarthKm3PerS2 * el.a_km * (1.0 - e * e));
    const double s2 = el.p * el.p + el.q * el.q;
    const double pole_rate = accel_kmps2 * r / h * (1.0 + s2) / 2.0;
    const double span = norm / pole_rate * mean_motion_rad_per_s(el.a_km) * el.a_km / r;
    aim.half_rad = std::min(0.5 * span, ev.window_half_width_rad);
    aim.guard_rad =
        std::min(kWindowGuardFactor * aim.half_rad + 1e-6, ev.window_guard_half_width_rad);
  }
  return aim;
}

struct FlightContext {
  const GuidanceSet& set;
  engine::Propulsion propulsion;  // the flown (true) engine
  engine::IntegratorSettings settings;
  const CancelCheck& cancelled;
  const WorkObserver& on_work;
  PlanningWork work;  // settings.work points here
  GuidedFlight& out;
  Tally tally;
  StateVector x;
  double t_s;
};

// Flies one phase burn by burn; `arcs` are the set's entries for it, in order.
Expected<bool> fly_phase(FlightContext& ctx, const PhaseSpec& base,
                         const std::vector<const GuidanceArc*>& arcs) {
  const GuidanceEvents& ev = ctx.set.events;
  bool firing = base.fire_at_start;
  int burns = 0;
  const ReferenceDirection fallback = reference_for(base.phase);
  WindowAim window{};
  const int window_budget =
      plane_change_window_budget(ev.plane_change_windows, eccentricity(engine::elements_of(ctx.x)));
  for (;;) {
    if (ctx.cancelled && ctx.cancelled()) {
      return Error{ErrorCode::kCancelled, "guided flight cancelled", {}};
    }
    if (static_cast<int>(ctx.out.arcs.size()) >= ctx.settings.max_arcs) {
      return Error{
          ErrorCode::kBudgetExceeded,
          "guided flight needed more than " + std::to_string(ctx.settings.max_arcs) + " arcs",
          {}};
    }
    PhaseSpec spec = base;
    spec.fire_at_start = firing;
    spec.end_after_burns.reset();
    if (firing) {
      spec.end_after_burns = 1;
      const GuidanceArc* arc =
          burns < static_cast<int>(arcs.size()) ? arcs[static_cast<std::size_t>(burns)] : nullptr;
      (arc ? ctx.out.fitted_burns : ctx.out.unfitted_burns)++;
      spec.steering = burn_law(ctx.set, arc, fallback, ev.normal_sign, ctx.x[6],
                               ctx.propulsion.exhaust_speed_kmps, &ctx.tally);
      if (base.phase == Phase::kPlaneChange) {
        // Pole reached: the pole's offset from this window's target, projected on the direction
        // the window was centred for, rises through zero; guard: the window edge at the guard
        // half-width about the same centre.
        const WindowAim aim = window;
        const double guard = aim.guard_rad;
        spec.stop_firing = {
            EventDetector{
                [aim](const OrbitPoint& pt) { return aim.progress(pt.el); }, Crossing::kRising, {}},
            EventDetector{[aim, guard](const OrbitPoint& pt) {
                            return std::sin(apogee_offset(pt, aim.centre_rad) - guard);
                          },
                          Crossing::kRising,
                          {}}};
      }
    } else {
      spec.end_after_burns = 0;
      if (base.phase == Phase::kPlaneChange) {
        window = aim_window(ev, burns, engine::elements_of(ctx.x),
                            ctx.set.thrust_to_mass_n_per_kg / 1000.0 / ctx.x[6]);
        const WindowAim aim = window;
        const double half = aim.half_rad;
        spec.start_firing = {EventDetector{[aim, half](const OrbitPoint& pt) {
                                             return std::sin(apogee_offset(pt, aim.centre_rad) +
                                                             half);
                                           },
                                           Crossing::kRising,
                                           {}}};
      }
    }
    const double eta0 = ctx.x[6];
    const std::int64_t steps_before = ctx.work.integrator_steps;
    auto run = engine::run_phase(spec, ctx.x, ctx.t_s, ctx.propulsion, ctx.settings, ctx.cancelled,
                                 nullptr);
    if (ctx.on_work) ctx.on_work(WorkReport{0, 0, ctx.work.integrator_steps - steps_before});
    if (!run) return run.error();
    ctx.out.arcs.insert(ctx.out.arcs.end(), run->arcs.begin(), run->arcs.end());
    ctx.x = run->x;
    ctx.t_s = run->t_s;
    if (firing) {
      ctx.out.delta_v_mps += ctx.propulsion.delta_v_mps(eta0, ctx.x[6]);
      ++burns;
    }
    bool ended = (base.end && passed(*base.end, ctx.x, ctx.t_s)) ||
                 (base.end_after_burns && burns >= *base.end_after_burns);
    if (base.phase == Phase::kPlaneChange) {
      // The plane change ends when the pole has reached its final planned position, after the
      // planned windows or up to the window budget (a thrust deficit, or an apogee moved off the
      // node by the flown first burn, leaves the plane short).
      // Reached: within kPoleReachedDeg of the final pole (the window's own stop only says the
      // pole got there along the direction it was aimed; a turned apsides line leaves an error
      // across it, which an extra window aimed at it removes).
      const Equinoctial el = engine::elements_of(ctx.x);
      const double miss = std::hypot(el.p - ev.window_end_p.back(), el.q - ev.window_end_q.back());
      const bool reached = 2.0 * std::atan(miss) < kPoleReachedDeg * kRadPerDeg;
      ended = firing &&
              ((burns >= ev.plane_change_windows && reached) || burns >= window_budget);
    }
    if (ended) return true;
    firing = !firing;
  }
}

// A recircularization this close short of its planned start (eccentric anomaly) starts at once:
// the start event of a coast begun on its own crossing would wait a revolution.
constexpr double kRecircularizationStartSlackRad = 1e-9;

std::vector<const GuidanceArc*> arcs_of(const GuidanceSet& set, Phase phase) {
  std::vector<const GuidanceArc*> out;
  for (const GuidanceArc& a : set.arcs) {
    if (a.phase == phase) out.push_back(&a);
  }
  return out;
}

}  // namespace

Expected<GuidedFlight> fly_guidance_set(const GuidanceSet& set, const ArcState& start,
                                        double start_time_s, const Perturbation& p,
                                        const CancelCheck& cancelled,
                                        const WorkObserver& on_work) {
  if (auto v = validate(set); !v.empty()) return invalid_arguments(std::move(v));
  if (auto v = validate(p); !v.empty()) return invalid_arguments(std::move(v));
  GuidedFlight out;
  const double thrust =
      set.thrust_to_mass_n_per_kg / 1000.0 * (1.0 + p.thrust_error_percent / 100.0);
  const double exhaust =
      set.specific_impulse_s * (1.0 + p.isp_error_percent / 100.0) * kStandardGravityMps2 / 1000.0;
  FlightContext ctx{set,
                    engine::Propulsion{thrust, exhaust},
                    {},
                    cancelled,
                    on_work,
                    {},
                    out,
                    {},
                    engine::make_state(start.elements, start.mass_ratio),
                    start_time_s};
  ctx.settings.work = &ctx.work;
  const GuidanceEvents& ev = set.events;
  auto fly = [&](const PhaseSpec& spec) -> Expected<bool> {
    return fly_phase(ctx, spec, arcs_of(set, spec.phase));
  };
  if (auto r = fly(engine::first_burn_phase(ev.target_apogee_radius_km)); !r) return r.error();
  if (ev.plane_change_windows > 0) {
    engine::PlaneChangeWindows w;
    w.count = ev.plane_change_windows;
    w.half_width_rad = ev.window_half_width_rad;
    w.centre_offset_rad = ev.window_centre_offset_rad;
    w.normal_sign = ev.normal_sign;
    if (auto r = fly(engine::plane_change_phase(w)); !r) return r.error();
  } else if (auto r = fly(engine::coast_to_apogee_phase(Phase::kRecircularization)); !r) {
    return r.error();
  }
  if (ev.plane_change_windows > 0) {
    // The recircularization starts where the plan's did: where its last window ended, past
    // apogee by the window's centre offset plus its half-width. Its fitted e(Δv) was flown from
    // there, and eq. 13 turns the planned rate into the apogee-holding yaw only at the planned
    // orbit position: started from apogee instead (after an extra window aimed at a small pole
    // error, which can sit anywhere on the orbit), the same rates lower the apogee (at 0.1 N/kg
    // with issue 12's errors, by 195 km). A flight that is already between that point and the
    // guard's edge (a window cut at its guard) starts there; one short of it (a pole reached
    // early) or anywhere else coasts to it.
    const double planned_start_rad = ev.window_centre_offset_rad + ev.window_half_width_rad;
    const double latest_start_rad = ev.window_centre_offset_rad + ev.window_guard_half_width_rad;
    const OrbitPoint pt = engine::orbit_point(ctx.x, ctx.t_s);
    const double now_rad = anomaly_from_apogee_rad(pt.el, pt.eccentric_longitude_rad);
    if (now_rad < planned_start_rad - kRecircularizationStartSlackRad || now_rad > latest_start_rad) {
      if (auto r =
              fly(engine::coast_to_anomaly_phase(Phase::kRecircularization, planned_start_rad));
          !r) {
        return r.error();
      }
    }
  }
  if (eccentricity(engine::elements_of(ctx.x)) > ev.recircularization_stop_eccentricity) {
    if (auto r =
            fly(engine::recircularization_phase(ev.recircularization_stop_eccentricity,
                                                ev.coast_radius_ratio, engine::orbit_point(ctx.x, ctx.t_s)));
        !r) {
      return r.error();
    }
  }
  if (eccentricity(engine::elements_of(ctx.x)) > ev.final_eccentricity) {
    if (auto r = fly(engine::trim_phase(ev.final_eccentricity, ev.trim_half_window_rad,
                                        engine::orbit_point(ctx.x, ctx.t_s)));
        !r) {
      return r.error();
    }
  }
  out.integrator_steps = ctx.work.integrator_steps;
  out.final_elements = engine::elements_of(ctx.x);
  out.final_mass_ratio = ctx.x[6];
  out.transfer_time_s = ctx.t_s - start_time_s;
  out.solved_evaluations = ctx.tally.solved;
  out.saturated_evaluations = ctx.tally.saturated;
  out.singular_evaluations = ctx.tally.singular;
  return out;
}

Landing landing_of(const TransferPlan& plan, const GuidedFlight& flight) {
  const OrbitSummary planned = summarize(plan.final_elements);
  const OrbitSummary flown = summarize(flight.final_elements);
  Landing l;
  l.semi_major_axis_error_km = flown.semi_major_axis_km - planned.semi_major_axis_km;
  l.semi_major_axis_relative_error = l.semi_major_axis_error_km / planned.semi_major_axis_km;
  l.eccentricity_error = flown.eccentricity - planned.eccentricity;
  l.inclination_error_deg = flown.inclination_deg - planned.inclination_deg;
  l.delta_v_error_mps = flight.delta_v_mps - plan.effective_delta_v.total_mps;
  l.transfer_time_error_s = flight.transfer_time_s - plan.transfer_time_s;
  l.delta_v_relative_error = l.delta_v_error_mps / plan.effective_delta_v.total_mps;
  l.transfer_time_relative_error = l.transfer_time_error_s / plan.transfer_time_s;
  return l;
}

Expected<TrackedReplay> tracked_replay(const TransferRequest& request, const TransferPlan& plan,
                                       const TransferFitOptions& fit_options, const Perturbation& p,
                                       const FitControl& control) {
  if (auto v = validate(p); !v.empty()) return invalid_arguments(std::move(v));
  if (plan.arcs.empty()) return invalid_argument("plan", "the plan has no arcs");
  auto fits = fit_transfer(request, plan, fit_options, control);
  if (!fits) return fits.error();
  auto set = guidance_set_from_fits(request, plan, *fits);
  if (!set) return set.error();
  const Arc& first = plan.arcs.front();
  auto flight = fly_guidance_set(*set, perturbed_start(first.start, p), first.start_time_s, p,
                                 control.cancelled, control.on_work);
  if (!flight) return flight.error();
  TrackedReplay out;
  out.fits = *std::move(fits);
  out.set = *std::move(set);
  out.flight = *std::move(flight);
  out.landing = landing_of(plan, out.flight);
  return out;
}

}  // namespace apsis

namespace apsis {

bool lands(const Landing& l, const LandingTolerance& tol) {
  const auto within = [](double error, const std::optional<double>& bound) {
    return !bound || std::abs(error) < *bound;
  };
  return std::abs(l.inclination_error_deg) < tol.inclination_deg &&
         std::abs(l.eccentricity_error) < tol.eccentricity &&
         std::abs(l.semi_major_axis_relative_error) < tol.semi_major_axis_relative &&
         within(l.delta_v_relative_error, tol.delta_v_relative) &&
         within(l.transfer_time_relative_error, tol.transfer_time_relative);
}

Expected<Landing> guided_landing(const TransferRequest& request, const TransferPlan& plan,
                                 const std::vector<ArcFit>& fits, const Perturbation& p,
                                 const FitControl& control) {
  auto set = guidance_set_from_fits(request, plan, fits);
  if (!set) return set.error();
  const Arc& first = plan.arcs.front();
  auto flight = fly_guidance_set(*set, perturbed_start(first.start, p), first.start_time_s, p,
                                 control.cancelled, control.on_work);
  if (!flight) return flight.error();
  return landing_of(plan, *flight);
}

Expected<std::vector<UplinkArc>> smallest_uplink(const TransferRequest& request,
                                                 const TransferPlan& plan,
                                                 const TransferFitOptions& base,
                                                 const LandingTolerance& tol, const Perturbation& p,
                                                 const FitControl& control) {
  // The whole search is one request: its refits are held to what is left of the per-request
  // budget after the base fits and the refits before them.
  RequestLedger ledger(control);
  auto fits = fit_transfer(request, plan, base, ledger.remaining());
  if (!fits) return fits.error();
  std::vector<UplinkArc> out;
  for (std::size_t j = 0; j < fits->size(); ++j) {
    const ArcFit& arc = (*fits)[j];
    auto samples = base.samples_per_arc ? resampled_arc(request, plan, arc.arc_index, arc.quantity,
                                                        *base.samples_per_arc)
                                        : arc_samples(plan, arc.arc_index, arc.quantity);
    if (!samples) return samples.error();
    UplinkArc u;
    u.arc_index = arc.arc_index;
    u.phase = arc.phase;
    u.samples = static_cast<int>(samples->t_s.size());
    const bool fourier = arc.fit.basis == FitBasis::kFourier;
    // Count index k ↔ count: Fourier 2k + 1, else k + 1.
    auto count_of = [&](int k) { return fourier ? 2 * k + 1 : k + 1; };
    auto flight_at = [&](int count) -> Expected<Landing> {
      if (control.cancelled && control.cancelled()) {
        return Error{ErrorCode::kCancelled, "uplink search cancelled", {}};
      }
      FitOptions o;
      o.basis = arc.fit.basis;
      o.coefficients = count;
      auto refit = fit_history(samples->t_s, samples->values, o, ledger.remaining());
      if (!refit) return refit.error();
      std::vector<ArcFit> trial = *fits;
      trial[j].fit = *std::move(refit);
      ++u.flights;
      FitControl flight_control = control;
      flight_control.on_work = [&](const WorkReport& report) {
        u.flight_steps += report.replay_steps;
        if (control.on_work) control.on_work(report);
      };
      return guided_landing(request, plan, trial, p, flight_control);
    };
    int lo = 0;  // index below which no count is known to land
    int hi = fourier ? (arc.fit.count() - 1) / 2 : arc.fit.count() - 1;
    auto top = flight_at(count_of(hi));
    if (!top) return top.error();
    // The orbit against the plan; the cost against the fitted set's own flight under the same
    // errors (what a smaller count adds).
    LandingTolerance orbit_only = tol;
    orbit_only.delta_v_relative.reset();
    orbit_only.transfer_time_relative.reset();
    const auto lands_like_top = [&](const Landing& l) {
      const auto within = [](double a, double b, const std::optional<double>& bound) {
        return !bound || std::abs(a - b) < *bound;
      };
      return lands(l, orbit_only) &&
             within(l.delta_v_relative_error, top->delta_v_relative_error, tol.delta_v_relative) &&
             within(l.transfer_time_relative_error, top->transfer_time_relative_error,
                    tol.transfer_time_relative);
    };
    if (lands(*top, orbit_only)) {
      Landing at_hi = *top;
      while (lo < hi) {
        const int mid = lo + (hi - lo) / 2;
        auto l = flight_at(count_of(mid));
        if (!l) return l.error();
        if (lands_like_top(*l)) {
          hi = mid;
          at_hi = *l;
        } else {
          lo = mid + 1;
        }
      }
      u.coefficients = count_of(hi);
      u.landing = at_hi;
      u.compression_ratio = static_cast<double>(u.samples) / u.coefficients;
    } else {
      u.landing = *top;
    }
    out.push_back(u);
  }
  return out;
}

}  // namespace apsis
