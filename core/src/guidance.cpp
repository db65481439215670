#include "apsis/guidance.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <utility>

#include "apsis/constants.hpp"
#include "apsis/phase_engine.hpp"
#include "apsis/steering.hpp"

namespace apsis {

const char* to_string(AngleStatus status) {
  switch (status) {
    case AngleStatus::kSolved:
      return "solved";
    case AngleStatus::kSaturated:
      return "saturated";
    case AngleStatus::kSingular:
      return "singular";
  }
  return "unknown";
}

const char* to_string(FitQuantity quantity) {
  switch (quantity) {
    case FitQuantity::kEccentricity:
      return "eccentricity";
    case FitQuantity::kInclinationDeg:
      return "inclination_deg";
  }
  return "unknown";
}

Vector3 thrust_direction(double yaw_rad, double pitch_rad) {
  const double cb = std::cos(pitch_rad);
  return {std::cos(yaw_rad) * cb, std::sin(yaw_rad) * cb, std::sin(pitch_rad)};
}

AngleSolution yaw_for_eccentricity_rate(const Equinoctial& el, const GaussMatrix& m,
                                        double pitch_rad, double e_rate_per_s,
                                        double thrust_accel_kmps2, double reference_yaw_rad,
                                        double singular_eccentricity) {
  const double e = eccentricity(el);
  const double cb = std::cos(pitch_rad);
  const double sb = std::sin(pitch_rad);
  AngleSolution out{reference_yaw_rad, AngleStatus::kSingular, 0.0};
  if (e < singular_eccentricity) return out;
  const double a_coef = (el.h * m(1, 0) + el.k * m(2, 0)) / e;
  const double b_coef = (el.h * m(1, 1) + el.k * m(2, 1)) / e;
  const double d_coef = (el.h * m(1, 2) + el.k * m(2, 2)) / e;
  const double r = std::hypot(a_coef, b_coef);
  const double lever_scale = m.block<2, 2>(1, 0).norm();
  out.max_rate_per_s = thrust_accel_kmps2 * (r * std::abs(cb) + d_coef * sb);
  if (r <= kGuidanceSingularLeverRatio * lever_scale ||
      std::abs(cb) < kGuidanceSingularLeverRatio || !(thrust_accel_kmps2 > 0.0)) {
    return out;
  }
  const double c = (e_rate_per_s / thrust_accel_kmps2 - d_coef * sb) / cb;
  const double phi = std::atan2(b_coef, a_coef);
  const double ratio = c / r;
  double alpha = 0.0;
  if (ratio >= 1.0 || ratio <= -1.0) {
    alpha = ratio >= 1.0 ? phi : phi + kPi;
    out.status = std::abs(ratio) == 1.0 ? AngleStatus::kSolved : AngleStatus::kSaturated;
  } else {
    const double spread = std::acos(ratio);
    const double plus = phi + spread;
    const double minus = phi - spread;
    alpha =
        std::abs(wrap_pi(plus - reference_yaw_rad)) <= std::abs(wrap_pi(minus - reference_yaw_rad))
            ? plus
            : minus;
    out.status = AngleStatus::kSolved;
  }
  // Returned next to the reference (no 2π jump against a continuous reference yaw).
  out.angle_rad = reference_yaw_rad + wrap_pi(alpha - reference_yaw_rad);
  return out;
}

AngleSolution pitch_for_inclination_rate(const Equinoctial& el, const GaussMatrix& m,
                                         double i_rate_rad_per_s, double thrust_accel_kmps2,
                                         double reference_pitch_rad) {
  const double s = std::hypot(el.p, el.q);
  const double one_plus_s2 = 1.0 + s * s;
  AngleSolution out{reference_pitch_rad, AngleStatus::kSingular, 0.0};
  if (2.0 * std::atan(s) < kGuidanceSingularInclinationRad) return out;
  const double w = 2.0 * (el.p * m(3, 2) + el.q * m(4, 2)) / (s * one_plus_s2);
  const double lever_scale = 2.0 * std::hypot(m(3, 2), m(4, 2)) / one_plus_s2;
  out.max_rate_per_s = thrust_accel_kmps2 * std::abs(w);
  if (std::abs(w) <= kGuidanceSingularLeverRatio * lever_scale || !(thrust_accel_kmps2 > 0.0)) {
    return out;
  }
  const double sin_beta = i_rate_rad_per_s / (thrust_accel_kmps2 * w);
  if (std::abs(sin_beta) > 1.0) {
    out.angle_rad = std::copysign(kPi / 2.0, sin_beta);
    out.status = AngleStatus::kSaturated;
  } else {
    out.angle_rad = std::asin(sin_beta);
    out.status = AngleStatus::kSolved;
  }
  return out;
}

double eccentricity_rate(const Equinoctial& el, const Eigen::Matrix<double, 6, 1>& rates) {
  const double e = eccentricity(el);
  if (e == 0.0) return std::hypot(rates(1), rates(2));
  return (el.h * rates(1) + el.k * rates(2)) / e;
}

double inclination_rate(const Equinoctial& el, const Eigen::Matrix<double, 6, 1>& rates) {
  const double s = std::hypot(el.p, el.q);
  if (s == 0.0) return 2.0 * std::hypot(rates(3), rates(4));
  return 2.0 * (el.p * rates(3) + el.q * rates(4)) / (s * (1.0 + s * s));
}

// ---- Fitting a plan's histories ---------------------------------------------------------------

TransferFitOptions paper_fit_options() {
  auto fourier = [](int count) {
    FitOptions o;
    o.basis = FitBasis::kFourier;
    o.coefficients = count;
    return o;
  };
  TransferFitOptions o;
  o.first_burn = fourier(kPaperFirstBurnCoefficients);
  o.plane_change = fourier(kPaperPlaneChangeCoefficients);
  o.recircularization = fourier(kPaperRecircularizationCoefficients);
  return o;
}

namespace {

// Samples this close to an arc end are the end itself (the recorder's grid can hit it).
constexpr double kSameTimeS = 1e-6;

double quantity_of(const Equinoctial& el, FitQuantity quantity) {
  return quantity == FitQuantity::kEccentricity ? eccentricity(el)
                                                : inclination_rad(el) * kDegPerRad;
}

struct PhaseSelection {
  const std::optional<FitOptions>* options;
  const char* name;
  FitQuantity quantity;
};

std::optional<PhaseSelection> selection_for(const TransferFitOptions& o, ArcKind kind) {
  switch (kind) {
    case ArcKind::kRaiseApogee:
      return PhaseSelection{&o.first_burn, "first_burn", FitQuantity::kEccentricity};
    case ArcKind::kPlaneChange:
      return PhaseSelection{&o.plane_change, "plane_change", FitQuantity::kInclinationDeg};
    case ArcKind::kRecircularize:
      return PhaseSelection{&o.recircularization, "recircularization", FitQuantity::kEccentricity};
    case ArcKind::kCoast:
    case ArcKind::kEclipse:
    case ArcKind::kSpiral:    // not the paper's laws: no eq. 13 / 17 re-expression
    case ArcKind::kCombined:
      return std::nullopt;
  }
  return std::nullopt;
}

}  // namespace

Expected<ArcSamples> arc_samples(const TransferPlan& plan, int arc_index, FitQuantity quantity) {
  if (arc_index < 0 || arc_index >= static_cast<int>(plan.arcs.size())) {
    return invalid_argument("arc_index", "no arc " + std::to_string(arc_index) + " in the plan");
  }
  const Arc& arc = plan.arcs[static_cast<std::size_t>(arc_index)];
  if (arc.kind == ArcKind::kCoast) {
    return invalid_argument("arc_index", "arc " + std::to_string(arc_index) + " is a coast");
  }
  const double t0 = arc.start_time_s;
  const double t1 = arc.start_time_s + arc.duration_s;
  auto first = std::lower_bound(plan.history.begin(), plan.history.end(), t0 + kSameTimeS,
                                [](const HistorySample& s, double t) { return s.t_s < t; });
  std::vector<double> t{t0};
  std::vector<double> y{quantity_of(arc.start.elements, quantity)};
  for (auto it = first; it != plan.history.end() && it->t_s < t1 - kSameTimeS; ++it) {
    if (it->arc_index != arc_index) continue;
    t.push_back(it->t_s);
    y.push_back(quantity == FitQuantity::kEccentricity ? it->eccentricity : it->inclination_deg);
  }
  if (t1 > t0 + kSameTimeS) {
    t.push_back(t1);
    y.push_back(quantity_of(arc.end.elements, quantity));
  }
  ArcSamples out;
  out.t_s = Eigen::Map<const Eigen::VectorXd>(t.data(), static_cast<Eigen::Index>(t.size()));
  out.values = Eigen::Map<const Eigen::VectorXd>(y.data(), static_cast<Eigen::Index>(y.size()));
  return out;
}

namespace {

// One selected burn arc, ready to fit.
struct PlannedFit {
  int index = 0;
  ArcKind kind = ArcKind::kRaiseApogee;
  Phase phase = Phase::kFirstBurn;
  PhaseSelection chosen;
  ArcSamples samples;
  FitOptions options;
  int requested = 0;
};

std::string g(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", x);
  return buffer;
}

// "first_burn: <message> (arc 0, 2241 samples)" with the per-phase field names.
Error on_arc(Error e, const PlannedFit& p) {
  const std::string where = " (arc " + std::to_string(p.index) + ", " +
                            std::to_string(p.samples.t_s.size()) + " samples)";
  for (auto& v : e.violations) {
    v.field = std::string(p.chosen.name) + "." + v.field;
    v.description += where;
  }
  e.message = std::string(p.chosen.name) + ": " + e.message + where;
  return e;
}

}  // namespace

namespace {

using ArcSampler = std::function<Expected<ArcSamples>(int arc_index, FitQuantity quantity)>;

Expected<std::vector<ArcFit>> fit_sampled(const TransferPlan& plan,
                                          const TransferFitOptions& options,
                                          const FitControl& control, const ArcSampler& sampler,
                                          bool needs_history) {
  const Error stopped{ErrorCode::kCancelled, "fit stopped", {}};
  // Every selected arc with its samples and options, before any fit (the budget is checked on
  // the whole request first).
  std::vector<PlannedFit> planned;
  for (std::size_t j = 0; j < plan.arcs.size(); ++j) {
    if (control.cancelled && control.cancelled()) return stopped;
    const Arc& arc = plan.arcs[j];
    const auto sel = selection_for(options, arc.kind);
    if (!sel || !sel->options->has_value()) continue;
    if (needs_history && plan.history.empty()) {
      return invalid_argument("history", "the plan has no history; plan with history_step_s set");
    }
    PlannedFit p;
    p.index = static_cast<int>(j);
    p.kind = arc.kind;
    p.phase = arc.phase;
    p.chosen = *sel;
    auto samples = sampler(p.index, sel->quantity);
    if (!samples) return samples.error();
    p.samples = *std::move(samples);
    p.options = **sel->options;
    p.requested = p.options.coefficients.value_or(0);
    if (options.clamp_coefficients_to_samples && p.options.coefficients) {
      const auto n = p.samples.t_s.size();
      std::int64_t cap = std::min<std::int64_t>({n, kMaxFitCoefficients, kMaxFitDesignEntries / n});
      if (p.options.basis == FitBasis::kFourier && cap % 2 == 0) --cap;
      if (p.options.basis != FitBasis::kLine && p.requested > cap) {
        p.options.coefficients = static_cast<int>(std::max<std::int64_t>(cap, 1));
      }
    }
    planned.push_back(std::move(p));
  }
  // Count mode: the whole request's work is known before any solve.
  std::int64_t known_work = 0;
  for (const PlannedFit& p : planned) {
    if (p.options.coefficients && is_valid_count(p.options.basis, *p.options.coefficients)) {
      known_work += fit_solve_work(p.samples.t_s.size(), *p.options.coefficients);
    }
  }
  if (control.budget.max_request_work && known_work > *control.budget.max_request_work) {
    return Error{ErrorCode::kBudgetExceeded,
                 "fit work budget: the fits of " + std::to_string(planned.size()) +
                     " arcs need " + g(static_cast<double>(known_work)) +
                     " work units (samples x coefficients^2 summed over arcs), above the "
                     "per-request budget of " +
                     g(static_cast<double>(*control.budget.max_request_work)) +
                     "; use a larger history_step_s or fewer coefficients",
                 {}};
  }
  std::vector<ArcFit> fits;
  std::int64_t spent = 0;
  for (const PlannedFit& p : planned) {
    if (control.cancelled && control.cancelled()) return stopped;
    FitControl arc_control;
    arc_control.cancelled = control.cancelled;
    arc_control.budget = control.budget;
    if (control.budget.max_request_work) {
      arc_control.budget.max_request_work = *control.budget.max_request_work - spent;
    }
    arc_control.on_work = [&](const WorkReport& report) {
      spent += report.solve_work;
      if (control.on_work) control.on_work(report);
    };
    auto fit = fit_history(p.samples.t_s, p.samples.values, p.options, arc_control);
    if (!fit) {
      if (fit.error().code == ErrorCode::kCancelled) return fit.error();
      return on_arc(fit.error(), p);
    }
    fits.push_back(
        ArcFit{p.index, p.kind, p.phase, p.chosen.quantity, p.requested, *std::move(fit)});
  }
  return fits;
}

}  // namespace

Expected<std::vector<ArcFit>> fit_transfer(const TransferPlan& plan,
                                           const TransferFitOptions& options,
                                           const FitControl& control) {
  if (options.samples_per_arc) {
    return invalid_argument("samples_per_arc", "resampling the arcs needs the transfer request");
  }
  return fit_sampled(
      plan, options, control,
      [&plan](int arc_index, FitQuantity quantity) { return arc_samples(plan, arc_index, quantity); },
      true);
}

Expected<std::vector<ArcFit>> fit_transfer(const TransferRequest& request, const TransferPlan& plan,
                                           const TransferFitOptions& options,
                                           const FitControl& control) {
  if (!options.samples_per_arc) return fit_transfer(plan, options, control);
  const int n = *options.samples_per_arc;
  return fit_sampled(
      plan, options, control,
      [&](int arc_index, FitQuantity quantity) {
        return resampled_arc(request, plan, arc_index, quantity, n);
      },
      false);
}

Expected<ArcSamples> resampled_arc(const TransferRequest& request, const TransferPlan& plan,
                                   int arc_index, FitQuantity quantity, int samples) {
  if (arc_index < 0 || arc_index >= static_cast<int>(plan.arcs.size())) {
    return invalid_argument("arc_index", "no arc " + std::to_string(arc_index) + " in the plan");
  }
  if (samples < kMinFitSamples || samples > kMaxFitSamples) {
    return invalid_argument("samples_per_arc", "must be in [" + std::to_string(kMinFitSamples) +
                                                   ", " + std::to_string(kMaxFitSamples) + "]");
  }
  const Arc& arc = plan.arcs[static_cast<std::size_t>(arc_index)];
  engine::PhaseSpec spec;
  spec.phase = arc.phase;
  spec.burn_kind = arc.kind;
  switch (arc.kind) {
    case ArcKind::kRaiseApogee:
      spec.steering = [](const engine::OrbitPoint& pt) {
        return max_semi_major_axis_rate_direction(pt.el, pt.eccentric_longitude_rad);
      };
      break;
    case ArcKind::kPlaneChange: {
      const double sign = plan.plane_change.normal_thrust_sign;
      spec.steering = [sign](const engine::OrbitPoint&) { return Vector3(0.0, 0.0, sign); };
      break;
    }
    case ArcKind::kRecircularize:
      spec.steering = [](const engine::OrbitPoint& pt) {
        return apogee_holding_direction(pt.el, pt.eccentric_longitude_rad);
      };
      break;
    default:
      return invalid_argument("arc_index", "arc " + std::to_string(arc_index) + " is a " +
                                               to_string(arc.kind) +
                                               ", not a burn of the paper's phases");
  }
  // The burn clock: the arc ends when η reaches its planned end, i.e. after its planned burn time.
  const double eta_end = arc.end.mass_ratio;
  spec.fire_at_start = true;
  spec.end = engine::EventDetector{
      [eta_end](const engine::OrbitPoint& pt) { return pt.mass_ratio - eta_end; },
      engine::Crossing::kFalling,
      {}};
  const double step = arc.duration_s / (samples - 1);
  std::vector<HistorySample> history;
  engine::HistoryRecorder recorder(step, history);
  engine::Propulsion propulsion{request.thrust_to_mass_n_per_kg / 1000.0,
                                request.specific_impulse_s * kStandardGravityMps2 / 1000.0};
  engine::IntegratorSettings settings;
  settings.abs_tol = request.options.integrator_abs_tol;
  settings.rel_tol = request.options.integrator_rel_tol;
  auto run = engine::run_phase(spec, engine::make_state(arc.start.elements, arc.start.mass_ratio),
                               0.0, propulsion, settings, {}, &recorder);
  if (!run) return run.error();
  std::vector<double> t;
  std::vector<double> y;
  for (const HistorySample& h : history) {
    if (h.t_s >= arc.duration_s - 0.5 * step) break;
    t.push_back(arc.start_time_s + h.t_s);
    y.push_back(quantity == FitQuantity::kEccentricity ? h.eccentricity : h.inclination_deg);
  }
  t.push_back(arc.start_time_s + arc.duration_s);
  y.push_back(quantity_of(arc.end.elements, quantity));
  ArcSamples out;
  out.t_s = Eigen::Map<const Eigen::VectorXd>(t.data(), static_cast<Eigen::Index>(t.size()));
  out.values = Eigen::Map<const Eigen::VectorXd>(y.data(), static_cast<Eigen::Index>(y.size()));
  return out;
}

}  // namespace apsis
