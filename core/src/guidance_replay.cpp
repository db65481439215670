// The replay: the planned arc schedule flown with Fourier-driven angles (guidance.hpp).

#include <algorithm>
#include <array>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <utility>

#include "apsis/constants.hpp"
#include "apsis/guidance.hpp"
#include "apsis/guidance_set.hpp"

namespace apsis {

namespace {

namespace odeint = boost::numeric::odeint;

// a_km, h, k, p, q, λ, η = m/m0.
using State = std::array<double, 7>;

constexpr int kMaxStepsPerArc = 20'000'000;
// Rejected steps in a row before the tolerances are declared unreachable.
constexpr int kMaxConsecutiveRejections = 200;
// Samples this close to an arc end are the end itself (as in arc_samples).
constexpr double kSameTimeS = 1e-6;

State state_of(const ArcState& s) {
  const Equinoctial& el = s.elements;
  return {el.a_km, el.h, el.k, el.p, el.q, el.lambda_rad, s.mass_ratio};
}
ArcState arc_state_of(const State& x) {
  return {Equinoctial{x[0], x[1], x[2], x[3], x[4], x[5]}, x[6]};
}

// The planned angles of one burn arc, linear in time between the history samples (yaw unwrapped
// along the arc), extrapolated linearly over the < 1 step to each arc end.
class PlannedAngles {
 public:
  PlannedAngles(const TransferPlan& plan, int arc_index) {
    const Arc& arc = plan.arcs[static_cast<std::size_t>(arc_index)];
    const double t0 = arc.start_time_s;
    const double t1 = t0 + arc.duration_s;
    auto it = std::lower_bound(plan.history.begin(), plan.history.end(), t0 - kSameTimeS,
                               [](const HistorySample& s, double t) { return s.t_s < t; });
    for (; it != plan.history.end() && it->t_s <= t1 + kSameTimeS; ++it) {
      if (it->arc_index != arc_index || !it->thrusting) continue;
      double yaw = it->yaw_rad;
      if (!yaw_.empty()) yaw = yaw_.back() + wrap_pi(yaw - yaw_.back());
      t_.push_back(it->t_s);
      yaw_.push_back(yaw);
      pitch_.push_back(it->pitch_rad);
    }
  }
  [[nodiscard]] std::size_t size() const { return t_.size(); }
  [[nodiscard]] std::pair<double, double> at(double t) const {
    if (t_.size() == 1) return {yaw_[0], pitch_[0]};
    const auto hi = std::upper_bound(t_.begin(), t_.end(), t);
    std::size_t j = static_cast<std::size_t>(
        std::clamp<std::ptrdiff_t>(hi - t_.begin(), 1, static_cast<std::ptrdiff_t>(t_.size()) - 1));
    const double w = (t - t_[j - 1]) / (t_[j] - t_[j - 1]);
    return {yaw_[j - 1] + w * (yaw_[j] - yaw_[j - 1]),
            pitch_[j - 1] + w * (pitch_[j] - pitch_[j - 1])};
  }

 private:
  std::vector<double> t_;
  std::vector<double> yaw_;
  std::vector<double> pitch_;
};

struct Control {
  Vector3 u;
  AngleStatus status;
};

// The thrust direction on one burn arc at (t, state).
struct ArcGuidance {
  const PlannedAngles& planned;
  const ArcFit* fit;  // null: fly the planned angles
  double thrust_to_mass_kmps2;
  double singular_eccentricity;
  std::optional<double> feedback_time_constant_s;

  // The commanded rate of the fitted quantity (per second, in its fitted units).
  double commanded_rate(double t, const Equinoctial& el) const {
    double rate = fit->fit.rate_per_s(t);
    if (feedback_time_constant_s) {
      const double flown = fit->quantity == FitQuantity::kEccentricity
                               ? eccentricity(el)
                               : inclination_rad(el) * kDegPerRad;
      rate += (fit->fit.value(t) - flown) / *feedback_time_constant_s;
    }
    return rate;
  }

  Control operator()(double t, const Equinoctial& el, const GaussMatrix& m, double eta) const {
    const auto [yaw_ref, pitch_ref] = planned.at(t);
    if (fit == nullptr) return {thrust_direction(yaw_ref, pitch_ref), AngleStatus::kSolved};
    const double accel = thrust_to_mass_kmps2 / eta;
    if (fit->quantity == FitQuantity::kEccentricity) {
      const AngleSolution s = yaw_for_eccentricity_rate(el, m, pitch_ref, commanded_rate(t, el),
                                                        accel, yaw_ref, singular_eccentricity);
      return {thrust_direction(s.angle_rad, pitch_ref), s.status};
    }
    const AngleSolution s =
        pitch_for_inclination_rate(el, m, commanded_rate(t, el) * kRadPerDeg, accel, pitch_ref);
    return {thrust_direction(yaw_ref, s.angle_rad), s.status};
  }
};

struct Rhs {
  const ArcGuidance& guidance;
  double true_thrust_to_mass_kmps2;  // the flown engine's (the guidance uses the nominal one)
  double mass_rate_per_s;

  void operator()(const State& x, State& dxdt, double t) const {
    const Equinoctial el{x[0], x[1], x[2], x[3], x[4], x[5]};
    const GaussMatrix m = gauss_matrix(el, eccentric_longitude_rad(el));
    const Control c = guidance(t, el, m, x[6]);
    const Eigen::Matrix<double, 6, 1> rates = (true_thrust_to_mass_kmps2 / x[6]) * (m * c.u);
    for (std::size_t i = 0; i < 6; ++i) dxdt[i] = rates(static_cast<Eigen::Index>(i));
    dxdt[5] += mean_motion_rad_per_s(el.a_km);
    dxdt[6] = mass_rate_per_s;
  }
};

AngleStatus status_at(const ArcGuidance& g, double t, const State& x) {
  const Equinoctial el{x[0], x[1], x[2], x[3], x[4], x[5]};
  return g(t, el, gauss_matrix(el, eccentric_longitude_rad(el)), x[6]).status;
}

}  // namespace

Expected<ReplayResult> replay_transfer(const TransferRequest& request, const TransferPlan& plan,
                                       const ReplayOptions& options, const FitControl& control) {
  const CancelCheck& cancelled = control.cancelled;
  if (!validate(request).empty()) {
    Error e = invalid_argument("request", "the transfer request is invalid");
    e.violations = validate(request);
    e.message = e.violations.front().field + ": " + e.violations.front().description;
    return e;
  }
  if (!(options.abs_tol > 0.0 && options.rel_tol > 0.0 && std::isfinite(options.abs_tol) &&
        std::isfinite(options.rel_tol))) {
    return invalid_argument("abs_tol", "integrator tolerances must be finite and > 0");
  }
  if (!(options.singular_eccentricity >= 0.0 && options.singular_eccentricity < 1.0)) {
    return invalid_argument("singular_eccentricity", "must be in [0, 1)");
  }
  if (options.feedback_time_constant_s && !(std::isfinite(*options.feedback_time_constant_s) &&
                                            *options.feedback_time_constant_s > 0.0)) {
    return invalid_argument("feedback_time_constant_s", "must be finite and > 0");
  }
  if (auto v = validate(options.perturbation, "perturbation."); !v.empty()) {
    return invalid_arguments(std::move(v));
  }
  if (plan.arcs.empty()) return invalid_argument("plan", "the plan has no arcs");
  if (plan.history.empty()) {
    return invalid_argument("history", "the plan has no history; plan with history_step_s set");
  }
  auto fits = fit_transfer(request, plan, options.fits, control);
  if (!fits) return fits.error();

  ReplayResult out;
  out.fits = *std::move(fits);
  const Perturbation& perturbation = options.perturbation;
  const double thrust_to_mass_kmps2 = request.thrust_to_mass_n_per_kg / 1000.0;
  const double true_thrust_to_mass_kmps2 =
      thrust_to_mass_kmps2 * (1.0 + perturbation.thrust_error_percent / 100.0);
  const double exhaust_kmps = request.specific_impulse_s *
                              (1.0 + perturbation.isp_error_percent / 100.0) *
                              kStandardGravityMps2 / 1000.0;
  const double mass_rate = -true_thrust_to_mass_kmps2 / exhaust_kmps;

  State x = state_of(perturbed_start(plan.arcs.front().start, perturbation));
  std::size_t next_fit = 0;
  auto stepper = odeint::make_controlled(options.abs_tol, options.rel_tol,
                                         odeint::runge_kutta_dopri5<State>());
  for (std::size_t j = 0; j < plan.arcs.size(); ++j) {
    if (cancelled && cancelled()) return Error{ErrorCode::kCancelled, "replay cancelled", {}};
    const Arc& arc = plan.arcs[j];
    const int index = static_cast<int>(j);
    ArcReplay r;
    r.arc_index = index;
    r.kind = arc.kind;
    r.phase = arc.phase;
    r.planned_end = arc.end;
    const double t0 = arc.start_time_s;
    const double t1 = t0 + arc.duration_s;
    if (arc.kind == ArcKind::kCoast) {
      // Two-body coast: only λ moves, at the mean motion.
      x[5] += mean_motion_rad_per_s(x[0]) * arc.duration_s;
      r.replayed_end = arc_state_of(x);
      out.arcs.push_back(r);
      continue;
    }
    const ArcFit* fit = nullptr;
    while (next_fit < out.fits.size() && out.fits[next_fit].arc_index < index) ++next_fit;
    if (next_fit < out.fits.size() && out.fits[next_fit].arc_index == index) {
      fit = &out.fits[next_fit];
    }
    r.fourier_driven = fit != nullptr;
    const PlannedAngles planned(plan, index);
    if (planned.size() == 0) {
      char duration[32];
      std::snprintf(duration, sizeof duration, "%g", arc.duration_s);
      return invalid_argument("history_step_s", "burn arc " + std::to_string(index) + " (" +
                                                    duration +
                                                    " s) has no history sample; use a smaller step");
    }
    const ArcGuidance guidance{planned, fit, thrust_to_mass_kmps2, options.singular_eccentricity,
                               options.feedback_time_constant_s};
    const Rhs rhs{guidance, true_thrust_to_mass_kmps2, mass_rate};
    const double eta0 = x[6];
    double t = t0;
    double dt = std::max(1e-3, 1e-3 * std::min(arc.duration_s, orbital_period_s(x[0])));
    int failures = 0;
    while (t1 - t > 1e-12 * std::max(1.0, std::abs(t1))) {
      if (r.steps % kReplayCancelPollSteps == 0 && cancelled && cancelled()) {
        return Error{ErrorCode::kCancelled, "replay cancelled", {}};
      }
      if (r.steps >= kMaxStepsPerArc || failures > kMaxConsecutiveRejections) {
        return Error{ErrorCode::kBudgetExceeded,
                     "replay of arc " + std::to_string(index) + " exceeded its step budget",
                     {}};
      }
      dt = std::min(dt, t1 - t);
      const double t_before = t;
      const AngleStatus status = status_at(guidance, t, x);
      const bool accepted = stepper.try_step(rhs, x, t, dt) == odeint::success;
      if (control.on_work) control.on_work(WorkReport{0, 0, 1});
      if (accepted) {
        ++r.steps;
        const double taken = t - t_before;
        if (status == AngleStatus::kSaturated) {
          ++r.saturated_steps;
          r.saturated_time_s += taken;
        } else if (status == AngleStatus::kSingular) {
          ++r.singular_steps;
          r.singular_time_s += taken;
        }
        failures = 0;
      } else {
        ++failures;
      }
    }
    r.replayed_end = arc_state_of(x);
    out.replayed_delta_v_mps += 1000.0 * exhaust_kmps * std::log(eta0 / x[6]);
    out.steps += r.steps;
    out.saturated_steps += r.saturated_steps;
    out.singular_steps += r.singular_steps;
    out.arcs.push_back(r);
  }

  const Equinoctial replayed{x[0], x[1], x[2], x[3], x[4], x[5]};
  out.planned_final = summarize(plan.final_elements);
  out.replayed_final = summarize(replayed);
  out.final_semi_major_axis_error_km =
      out.replayed_final.semi_major_axis_km - out.planned_final.semi_major_axis_km;
  out.final_semi_major_axis_relative_error =
      out.final_semi_major_axis_error_km / out.planned_final.semi_major_axis_km;
  out.final_eccentricity_error = out.replayed_final.eccentricity - out.planned_final.eccentricity;
  out.final_inclination_error_deg =
      out.replayed_final.inclination_deg - out.planned_final.inclination_deg;
  out.planned_delta_v_mps = plan.effective_delta_v.total_mps;
  out.delta_v_error_mps = out.replayed_delta_v_mps - out.planned_delta_v_mps;
  out.transfer_time_error_s = 0.0;
  return out;
}

}  // namespace apsis
