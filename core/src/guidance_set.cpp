// The guidance set: evaluator (no allocation), validation, JSON text (guidance_set.hpp).

#include "apsis/guidance_set.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <utility>
#include <variant>

#include "apsis/constants.hpp"
#include "apsis/steering.hpp"

namespace apsis {

const char* to_string(ReferenceDirection d) {
  switch (d) {
    case ReferenceDirection::kFlightDirection:
      return "flight-direction";
    case ReferenceDirection::kApogeeHolding:
      return "apogee-holding";
    case ReferenceDirection::kOrbitNormal:
      return "orbit-normal";
  }
  return "unknown";
}

const char* to_string(SteeringLawKind k) {
  switch (k) {
    case SteeringLawKind::kEccentricityYaw:
      return "eccentricity-yaw";
    case SteeringLawKind::kEccentricityYawHoldingApogee:
      return "eccentricity-yaw-holding-apogee";
    case SteeringLawKind::kInclinationPitch:
      return "inclination-pitch";
  }
  return "unknown";
}

Vector3 reference_direction(ReferenceDirection d, double normal_sign, const Equinoctial& el,
                            double eccentric_longitude_rad) {
  switch (d) {
    case ReferenceDirection::kFlightDirection:
      return max_semi_major_axis_rate_direction(el, eccentric_longitude_rad);
    case ReferenceDirection::kApogeeHolding:
      return apogee_holding_direction(el, eccentric_longitude_rad);
    case ReferenceDirection::kOrbitNormal:
      return {0.0, 0.0, normal_sign};
  }
  return {0.0, 0.0, normal_sign};
}

namespace {

// A rate term of a law: the rate the thrust gives at angle x, per unit thrust acceleration,
// A cos x + B sin x (eq. 13's R cos(α − φ), eq. 17's W sin β, the apogee rate), and the rate
// commanded of it.
struct RateTerm {
  double a = 0.0;
  double b = 0.0;
  double command = 0.0;
  double value(double x) const { return a * std::cos(x) + b * std::sin(x); }
  double slope(double x) const { return -a * std::sin(x) + b * std::cos(x); }
};

// Minimizes J(x) = Σ_k (f_k(x) − c_k)² + w²(x − x_ref)² on [lo, hi] (f_k = terms[k].value, at
// most two terms) by a safeguarded Newton descent from x_ref: the exact second derivative where
// J is convex there, a bounded step along −J' where it is not (x_ref can be a maximum of a rate
// term: normal thrust when less than the extremal rate is asked for), and step halving until J
// decreases. So the result is the local minimizer in the basin of the reference. A fixed number
// of iterations: no allocation, bounded work per call.
//
// Each command is first limited to where its own term is convex at x_ref, (f_k − c_k) f_k'' ≥
// −(1 − kConvexMargin)(f_k'² + w²/n) (n terms; f'' = −f for these terms), so that J''(x_ref) ≥
// kConvexMargin·2(Σ f_k'² + w²): beyond (a command well inside the extremum while x_ref sits on
// it), J has two minima symmetric about x_ref and the one taken would flip with the sign of a
// vanishing gradient, so the thrust would chatter between them. `clipped` says a command was
// limited there.
constexpr double kConvexMargin = 0.1;

template <std::size_t N>
double regularized_solve(std::array<RateTerm, N> terms, double w, double x_ref, double lo,
                         double hi, bool& clipped) {
  constexpr double kMaxStepRad = 0.5;
  constexpr int kMaxHalvings = 40;
  const double w2 = w * w;
  clipped = false;
  for (RateTerm& t : terms) {
    const double f = t.value(x_ref);
    const double fp = t.slope(x_ref);
    const double curvature = -f;
    const double limit = -(1.0 - kConvexMargin) * (fp * fp + w2 / static_cast<double>(N));
    if ((f - t.command) * curvature < limit) {
      clipped = true;
      t.command = f - limit / curvature;
    }
  }
  auto cost = [&](double x) {
    double j = w2 * (x - x_ref) * (x - x_ref);
    for (const RateTerm& t : terms) {
      const double r = t.value(x) - t.command;
      j += r * r;
    }
    return j;
  };
  double x = x_ref;
  double j = cost(x);
  for (int it = 0; it < kGuidanceSolverIterations; ++it) {
    double grad = 2.0 * w2 * (x - x_ref);
    double hess = 2.0 * w2;
    for (const RateTerm& t : terms) {
      const double f = t.value(x);
      const double fp = t.slope(x);
      grad += 2.0 * (f - t.command) * fp;
      hess += 2.0 * (fp * fp - (f - t.command) * f);
    }
    double step = hess > 0.0 ? -grad / hess : (grad > 0.0 ? -kMaxStepRad : kMaxStepRad);
    step = std::clamp(step, -kMaxStepRad, kMaxStepRad);
    double x_new = std::clamp(x + step, lo, hi);
    double j_new = cost(x_new);
    for (int h = 0; h < kMaxHalvings && j_new > j; ++h) {
      step *= 0.5;
      x_new = std::clamp(x + step, lo, hi);
      j_new = cost(x_new);
    }
    if (!(j_new <= j)) break;
    const double moved = x_new - x;
    x = x_new;
    j = j_new;
    if (!(std::abs(moved) > 1e-15 * std::max(1.0, std::abs(x)))) break;
  }
  return x;
}

struct Fitted {
  double value;
  double per_delta_v;  // dq/dΔv along the fitted (planned) burn, per km/s
  double accel_kmps2;  // the planned thrust acceleration at that point of the burn
};

// The fit at the point of the planned burn where `delta_v_kmps` has been gained: the planned burn
// time of that Δv (η = η0·exp(−Δv/c), t = (η0 − η)/|η̇|), and the rate per unit Δv. Beyond the
// fitted span the fit is continued linearly from its end.
Fitted fitted_at(const GuidanceSet& set, const GuidanceArc& arc, double delta_v_kmps) {
  const double accel0 = set.thrust_to_mass_n_per_kg / 1000.0;
  const double exhaust = set.specific_impulse_s * kStandardGravityMps2 / 1000.0;
  const double flow = accel0 / exhaust;  // |η̇|
  const double eta0 = arc.start_mass_ratio;
  const double t_s = arc.t0_s + eta0 / flow * -std::expm1(-delta_v_kmps / exhaust);
  const Eigen::Map<const Eigen::VectorXd> c(arc.coefficients.data(),
                                            static_cast<Eigen::Index>(arc.coefficients.size()));
  const double t_eval = std::min(t_s, arc.t1_s);
  const double value = evaluate_basis(arc.basis, c, arc.t0_s, arc.t1_s, arc.period_s, t_eval);
  const double rate = evaluate_basis_rate(arc.basis, c, arc.t0_s, arc.t1_s, arc.period_s, t_eval);
  const double accel = accel0 / (eta0 - flow * (t_eval - arc.t0_s));
  return {value + rate * (t_s - t_eval), rate / accel, accel};
}

// dq/dΔv commanded: the fitted dq/dΔv plus sat((q_f − q)/(τ·a_T)), |sat| ≤ σ·max, where `max` is
// the largest |dq/dΔv| the thrust can give at this state (R for e, |W| for i).
double commanded(const GuidanceArc& arc, const Fitted& f, double flown, double accel_kmps2,
                 double max_per_delta_v) {
  const double bound = arc.correction_fraction * std::abs(max_per_delta_v);
  const double correction =
      std::clamp((f.value - flown) / (arc.time_constant_s * accel_kmps2), -bound, bound);
  return f.per_delta_v + correction;
}

}  // namespace

GuidanceCommand evaluate_guidance(const GuidanceSet& set, const GuidanceArc& arc,
                                  double delta_v_mps, const Equinoctial& el, double accel_kmps2) {
  const double big_f = eccentric_longitude_rad(el);
  const Vector3 u_ref = reference_direction(arc.reference, arc.normal_sign, el, big_f);
  const Fitted fit = fitted_at(set, arc, delta_v_mps / 1000.0);
  GuidanceCommand out{u_ref, AngleStatus::kSingular, fit.value, fit.per_delta_v * fit.accel_kmps2};
  if (!(accel_kmps2 > 0.0)) return out;
  const GaussMatrix m = gauss_matrix(el, big_f);
  if (arc.law != SteeringLawKind::kInclinationPitch) {
    const double e = eccentricity(el);
    if (e < std::max(arc.reference_below_eccentricity, kGuidanceSingularEccentricity)) return out;
    // de/dt = a_T (R cos(α − φ) cos β + D sin β), β = 0 on these arcs.
    const double a_coef = (el.h * m(1, 0) + el.k * m(2, 0)) / e;
    const double b_coef = (el.h * m(1, 1) + el.k * m(2, 1)) / e;
    const double r = std::hypot(a_coef, b_coef);
    if (r <= kGuidanceSingularLeverRatio * m.block<2, 2>(1, 0).norm()) return out;
    const double yaw_ref = std::atan2(u_ref.y(), u_ref.x());
    bool clipped = false;
    double c = 0.0;
    double yaw = yaw_ref;
    if (arc.law == SteeringLawKind::kEccentricityYaw) {
      c = commanded(arc, fit, e, accel_kmps2, r);
      yaw = regularized_solve(std::array<RateTerm, 1>{RateTerm{a_coef, b_coef, c}},
                              arc.regularization * r, yaw_ref, yaw_ref - kPi, yaw_ref + kPi,
                              clipped);
    } else {
      // Holding the apogee (see kEccentricityYawHoldingApogee): the fitted de/dΔv as commanded,
      // and the apogee's rate in e's units, d(r_a)/dΔv / a = (1 + e) da/dΔv / a + de/dΔv,
      // commanded to bring r_a back to the held radius in τ, bounded like the e correction.
      c = fit.per_delta_v;
      const double ra_km = el.a_km * (1.0 + e);
      const double a_hold = m(0, 0) * (1.0 + e) / el.a_km + a_coef;
      const double b_hold = m(0, 1) * (1.0 + e) / el.a_km + b_coef;
      const double bound = arc.correction_fraction * std::hypot(a_hold, b_hold);
      const double hold = std::clamp((set.events.target_apogee_radius_km - ra_km) /
                                         (el.a_km * arc.time_constant_s * accel_kmps2),
                                     -bound, bound);
      yaw = regularized_solve(
          std::array<RateTerm, 2>{RateTerm{a_coef, b_coef, c}, RateTerm{a_hold, b_hold, hold}},
          arc.regularization * r, yaw_ref, yaw_ref - kPi, yaw_ref + kPi, clipped);
    }
    out.commanded_rate = c * accel_kmps2;
    out.u_fgw = thrust_direction(yaw, 0.0);
    out.status = std::abs(c) > r || clipped ? AngleStatus::kSaturated : AngleStatus::kSolved;
    return out;
  }
  // di/dt = a_T W sin β (eq. 17 with a_T restored), i in degrees in the fit.
  const double s = std::hypot(el.p, el.q);
  // Near i = 0 the line of nodes, hence the sign of W, swings with the pole (the plane change
  // ends at i = 0 for a GEO target): the last kPitchReferenceBelowInclinationDeg are flown on the
  // reference normal thrust (the pole event ends the window).
  if (2.0 * std::atan(s) < kPitchReferenceBelowInclinationDeg * kRadPerDeg) return out;
  const double one_plus_s2 = 1.0 + s * s;
  const double w = 2.0 * (el.p * m(3, 2) + el.q * m(4, 2)) / (s * one_plus_s2);
  // Where W changes sign (the spacecraft 90° from the node, where normal thrust turns the node
  // and not the inclination) the sign of the solved pitch flips with it; below this lever the
  // reference normal thrust is flown, so the thrust does not chatter across W = 0.
  if (std::abs(w) <= kPitchSingularLeverRatio * 2.0 * std::hypot(m(3, 2), m(4, 2)) / one_plus_s2) {
    return out;
  }
  const double flown_deg = inclination_rad(el) * kDegPerRad;
  const double c = commanded(arc, fit, flown_deg, accel_kmps2, w * kDegPerRad) * kRadPerDeg;
  out.commanded_rate = c * accel_kmps2 * kDegPerRad;
  const double pitch_ref = std::copysign(kPi / 2.0, u_ref.z());
  bool clipped = false;
  const double pitch =
      regularized_solve(std::array<RateTerm, 1>{RateTerm{0.0, w, c}}, arc.regularization * std::abs(w),
                        pitch_ref, -kPi / 2.0, kPi / 2.0, clipped);
  const Vector3 flight = max_semi_major_axis_rate_direction(el, big_f);
  out.u_fgw = thrust_direction(std::atan2(flight.y(), flight.x()), pitch);
  out.status =
      std::abs(c) > std::abs(w) || clipped ? AngleStatus::kSaturated : AngleStatus::kSolved;
  return out;
}

// ---- Validation -------------------------------------------------------------------------------

Error invalid_arguments(std::vector<FieldViolation> v) {
  Error e = invalid_argument(v.front().field, v.front().description);
  e.violations = std::move(v);
  return e;
}

std::vector<FieldViolation> validate(const GuidanceSet& set) {
  std::vector<FieldViolation> v;
  auto add = [&](std::string field, std::string what) {
    v.push_back({std::move(field), std::move(what)});
  };
  auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (set.version != kGuidanceSetVersion) {
    add("version", "must be " + std::to_string(kGuidanceSetVersion));
  }
  if (!positive(set.thrust_to_mass_n_per_kg)) add("thrust_to_mass_n_per_kg", "must be > 0");
  if (!positive(set.specific_impulse_s)) add("specific_impulse_s", "must be > 0");
  const GuidanceEvents& ev = set.events;
  if (!positive(ev.target_apogee_radius_km)) add("events.target_apogee_radius_km", "must be > 0");
  if (ev.plane_change_windows < 0) add("events.plane_change_windows", "must be >= 0");
  if (ev.plane_change_windows > 0) {
    if (!positive(ev.window_half_width_rad) || ev.window_half_width_rad >= kPi) {
      add("events.window_half_width_rad", "must be in (0, pi)");
    }
    if (!(ev.window_guard_half_width_rad >= ev.window_half_width_rad &&
          ev.window_guard_half_width_rad < kPi)) {
      add("events.window_guard_half_width_rad", "must be in [window_half_width_rad, pi)");
    }
    if (!std::isfinite(ev.window_centre_offset_rad)) {
      add("events.window_centre_offset_rad", "must be finite");
    }
    if (std::abs(ev.normal_sign) != 1.0) add("events.normal_sign", "must be 1 or -1");
    auto per_window = [&](const char* name, const std::vector<double>& values) {
      if (static_cast<int>(values.size()) != ev.plane_change_windows) {
        add(std::string("events.") + name, "must have one entry per window");
      }
      for (std::size_t j = 0; j < values.size(); ++j) {
        if (!std::isfinite(values[j])) {
          add(std::string("events.") + name + "[" + std::to_string(j) + "]", "must be finite");
        }
      }
    };
    per_window("window_end_p", ev.window_end_p);
    per_window("window_end_q", ev.window_end_q);
    per_window("window_centre_longitude_rad", ev.window_centre_longitude_rad);
    per_window("window_aim_rad", ev.window_aim_rad);
  }
  if (!(ev.recircularization_stop_eccentricity >= 0.0 &&
        ev.recircularization_stop_eccentricity < 1.0)) {
    add("events.recircularization_stop_eccentricity", "must be in [0, 1)");
  }
  if (!(ev.coast_radius_ratio >= 1.0 && std::isfinite(ev.coast_radius_ratio))) {
    add("events.coast_radius_ratio", "must be >= 1");
  }
  if (!(ev.final_eccentricity > 0.0 && ev.final_eccentricity < 1.0)) {
    add("events.final_eccentricity", "must be in (0, 1)");
  }
  if (!(ev.trim_half_window_rad > 0.0 && ev.trim_half_window_rad < kPi)) {
    add("events.trim_half_window_rad", "must be in (0, pi)");
  }
  for (std::size_t j = 0; j < set.arcs.size(); ++j) {
    const GuidanceArc& a = set.arcs[j];
    const std::string at = "arcs[" + std::to_string(j) + "].";
    const int n = static_cast<int>(a.coefficients.size());
    if (!is_valid_count(a.basis, n) || n < 1) {
      add(at + "coefficients",
          "count " + std::to_string(n) + " is not valid for the " + to_string(a.basis) + " basis");
    }
    if (!std::all_of(a.coefficients.begin(), a.coefficients.end(),
                     [](double c) { return std::isfinite(c); })) {
      add(at + "coefficients", "must all be finite");
    }
    if (!(a.start_mass_ratio > 0.0 && a.start_mass_ratio <= 1.0)) {
      add(at + "start_mass_ratio", "must be in (0, 1]");
    }
    if (!(std::isfinite(a.t0_s) && std::isfinite(a.t1_s) && a.t1_s > a.t0_s)) {
      add(at + "t1_s", "must be finite and > t0_s");
    }
    if (a.basis == FitBasis::kFourier && !positive(a.period_s)) {
      add(at + "period_s", "must be > 0 for the fourier basis");
    }
    if (!positive(a.time_constant_s)) add(at + "time_constant_s", "must be > 0");
    if (!(a.correction_fraction >= 0.0 && a.correction_fraction <= 1.0)) {
      add(at + "correction_fraction", "must be in [0, 1]");
    }
    if (!positive(a.regularization)) add(at + "regularization", "must be > 0");
    if (!(a.reference_below_eccentricity >= 0.0 && a.reference_below_eccentricity < 1.0)) {
      add(at + "reference_below_eccentricity", "must be in [0, 1)");
    }
    if (std::abs(a.normal_sign) != 1.0) add(at + "normal_sign", "must be 1 or -1");
    const bool e_law = a.law != SteeringLawKind::kInclinationPitch;
    const bool normal = a.reference == ReferenceDirection::kOrbitNormal;
    const bool holds_apogee = a.law == SteeringLawKind::kEccentricityYawHoldingApogee;
    if (e_law == normal ||
        (holds_apogee && a.reference != ReferenceDirection::kApogeeHolding)) {
      add(at + "reference", std::string("does not go with the law ") + to_string(a.law));
    }
  }
  return v;
}

// ---- JSON -------------------------------------------------------------------------------------

namespace {

std::string number(double x) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", x);
  return buffer;
}

std::string quoted(const char* s) { return std::string("\"") + s + "\""; }

std::string numbers(const std::vector<double>& values) {
  std::string out = "[";
  for (std::size_t j = 0; j < values.size(); ++j) out += (j ? ", " : "") + number(values[j]);
  return out + "]";
}

}  // namespace

std::string to_json(const GuidanceSet& set) {
  const GuidanceEvents& ev = set.events;
  std::string out =
      "{\n  \"format\": \"apsis-guidance-set\",\n  \"version\": " + std::to_string(set.version) +
      ",\n  \"thrust_to_mass_n_per_kg\": " + number(set.thrust_to_mass_n_per_kg) +
      ",\n  \"specific_impulse_s\": " + number(set.specific_impulse_s) +
      ",\n  \"events\": {\n    \"target_apogee_radius_km\": " + number(ev.target_apogee_radius_km) +
      ",\n    \"plane_change_windows\": " + std::to_string(ev.plane_change_windows) +
      ",\n    \"window_half_width_rad\": " + number(ev.window_half_width_rad) +
      ",\n    \"window_centre_offset_rad\": " + number(ev.window_centre_offset_rad) +
      ",\n    \"window_guard_half_width_rad\": " + number(ev.window_guard_half_width_rad) +
      ",\n    \"normal_sign\": " + number(ev.normal_sign) +
      ",\n    \"window_end_p\": " + numbers(ev.window_end_p) +
      ",\n    \"window_end_q\": " + numbers(ev.window_end_q) +
      ",\n    \"window_centre_longitude_rad\": " + numbers(ev.window_centre_longitude_rad) +
      ",\n    \"window_aim_rad\": " + numbers(ev.window_aim_rad) +
      ",\n    \"recircularization_stop_eccentricity\": " +
      number(ev.recircularization_stop_eccentricity) +
      ",\n    \"coast_radius_ratio\": " + number(ev.coast_radius_ratio) +
      ",\n    \"final_eccentricity\": " + number(ev.final_eccentricity) +
      ",\n    \"trim_half_window_rad\": " + number(ev.trim_half_window_rad) +
      "\n  },\n  \"arcs\": [";
  for (std::size_t j = 0; j < set.arcs.size(); ++j) {
    const GuidanceArc& a = set.arcs[j];
    out += std::string(j ? "," : "") + "\n    {\"arc_index\": " + std::to_string(a.arc_index) +
           ", \"phase\": " + quoted(to_string(a.phase)) + ", \"law\": " + quoted(to_string(a.law)) +
           ", \"reference\": " + quoted(to_string(a.reference)) +
           ", \"normal_sign\": " + number(a.normal_sign) +
           ", \"basis\": " + quoted(to_string(a.basis)) + ", \"t0_s\": " + number(a.t0_s) +
           ", \"start_mass_ratio\": " + number(a.start_mass_ratio) +
           ", \"t1_s\": " + number(a.t1_s) + ", \"period_s\": " + number(a.period_s) +
           ", \"time_constant_s\": " + number(a.time_constant_s) +
           ", \"correction_fraction\": " + number(a.correction_fraction) +
           ", \"regularization\": " + number(a.regularization) +
           ", \"reference_below_eccentricity\": " + number(a.reference_below_eccentricity) +
           ",\n     \"coefficients\": [";
    out += numbers(a.coefficients).substr(1) + "}";
  }
  out += "\n  ]\n}\n";
  return out;
}

namespace {

// A JSON value tree (what the reader needs: objects, arrays, numbers, strings, literals).
struct Json;
using JsonObject = std::map<std::string, Json, std::less<>>;
using JsonArray = std::vector<Json>;
struct Json {
  std::variant<std::nullptr_t, bool, double, std::string, std::shared_ptr<JsonArray>,
               std::shared_ptr<JsonObject>>
      v;
};

constexpr int kMaxJsonDepth = 16;

class Reader {
 public:
  explicit Reader(std::string_view text) : s_(text) {}
  std::optional<Json> document() {
    auto value = parse_value(0);
    skip_space();
    if (value && pos_ != s_.size()) return fail("unexpected text after the document");
    return value;
  }
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  std::optional<Json> fail(const std::string& what) {
    if (error_.empty()) error_ = "does not parse at byte " + std::to_string(pos_) + ": " + what;
    return std::nullopt;
  }
  void skip_space() {
    while (pos_ < s_.size() &&
           (s_[pos_] == ' ' || s_[pos_] == '\n' || s_[pos_] == '\r' || s_[pos_] == '\t')) {
      ++pos_;
    }
  }
  // Skips spaces, then the character c if it is next.
  bool consume(char c) {
    skip_space();
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  bool literal(std::string_view word) {
    if (s_.substr(pos_, word.size()) != word) return false;
    pos_ += word.size();
    return true;
  }
  std::optional<std::string> parse_string() {
    std::string out;
    ++pos_;  // opening quote
    while (pos_ < s_.size() && s_[pos_] != '"') {
      if (s_[pos_] == '\\') {
        ++pos_;
        if (pos_ >= s_.size()) break;
        const char c = s_[pos_];
        if (c == '"' || c == '\\' || c == '/') {
          out += c;
        } else if (c == 'n') {
          out += '\n';
        } else if (c == 't') {
          out += '\t';
        } else {
          fail("unsupported escape in a string");
          return std::nullopt;
        }
      } else {
        out += s_[pos_];
      }
      ++pos_;
    }
    if (pos_ >= s_.size()) {
      fail("unterminated string");
      return std::nullopt;
    }
    ++pos_;
    return out;
  }
  std::optional<Json> parse_value(int depth) {
    if (depth > kMaxJsonDepth) return fail("nested too deeply");
    skip_space();
    if (pos_ >= s_.size()) return fail("unexpected end of text");
    const char c = s_[pos_];
    if (c == '{') return parse_object(depth);
    if (c == '[') return parse_array(depth);
    if (c == '"') {
      auto str = parse_string();
      if (!str) return std::nullopt;
      return Json{*std::move(str)};
    }
    if (literal("true")) return Json{true};
    if (literal("false")) return Json{false};
    if (literal("null")) return Json{nullptr};
    double x = 0.0;
    const char* first = s_.data() + pos_;
    const auto [end, ec] = std::from_chars(first, s_.data() + s_.size(), x);
    if (ec != std::errc() || end == first) return fail("expected a value");
    pos_ += static_cast<std::size_t>(end - first);
    return Json{x};
  }
  std::optional<Json> parse_array(int depth) {
    auto arr = std::make_shared<JsonArray>();
    ++pos_;
    if (consume(']')) return Json{arr};
    for (;;) {
      auto value = parse_value(depth + 1);
      if (!value) return std::nullopt;
      arr->push_back(*std::move(value));
      if (consume(',')) continue;
      if (consume(']')) return Json{arr};
      return fail("expected ',' or ']'");
    }
  }
  std::optional<Json> parse_object(int depth) {
    auto obj = std::make_shared<JsonObject>();
    ++pos_;
    if (consume('}')) return Json{obj};
    for (;;) {
      skip_space();
      if (pos_ >= s_.size() || s_[pos_] != '"') return fail("expected a member name");
      auto key = parse_string();
      if (!key) return std::nullopt;
      if (!consume(':')) return fail("expected ':'");
      auto value = parse_value(depth + 1);
      if (!value) return std::nullopt;
      (*obj)[*std::move(key)] = *std::move(value);
      if (consume(',')) continue;
      if (consume('}')) return Json{obj};
      return fail("expected ',' or '}'");
    }
  }

  std::string_view s_;
  std::size_t pos_ = 0;
  std::string error_;
};

// Reads members of one object, collecting the first error with its path.
class Fields {
 public:
  Fields(const JsonObject& obj, std::string prefix, std::optional<Error>& error)
      : obj_(obj), prefix_(std::move(prefix)), error_(error) {}
  const Json* get(const std::string& name) {
    const auto it = obj_.find(name);
    if (it == obj_.end()) {
      set_error(name, "is missing");
      return nullptr;
    }
    return &it->second;
  }
  void number(const std::string& name, double& out) {
    const Json* j = get(name);
    if (j == nullptr) return;
    if (const double* x = std::get_if<double>(&j->v)) {
      out = *x;
    } else {
      set_error(name, "must be a number");
    }
  }
  void integer(const std::string& name, int& out) {
    double x = 0.0;
    number(name, x);
    if (error_) return;
    if (x != std::floor(x) || std::abs(x) > 1e9) {
      set_error(name, "must be an integer");
      return;
    }
    out = static_cast<int>(x);
  }
  void numbers(const std::string& name, std::vector<double>& out) {
    const Json* j = get(name);
    if (j == nullptr) return;
    const auto* arr = std::get_if<std::shared_ptr<JsonArray>>(&j->v);
    if (arr == nullptr) {
      set_error(name, "must be an array of numbers");
      return;
    }
    out.clear();
    for (std::size_t i = 0; i < (*arr)->size(); ++i) {
      const double* x = std::get_if<double>(&(**arr)[i].v);
      if (x == nullptr) {
        set_error(name + "[" + std::to_string(i) + "]", "must be a number");
        return;
      }
      out.push_back(*x);
    }
  }
  // An enum given by name: `names` lists (name, value) pairs.
  template <typename E, std::size_t N>
  void choice(const std::string& name, const std::array<std::pair<const char*, E>, N>& names,
              E& out) {
    const Json* j = get(name);
    if (j == nullptr) return;
    const std::string* s = std::get_if<std::string>(&j->v);
    if (s != nullptr) {
      for (const auto& [n, value] : names) {
        if (*s == n) {
          out = value;
          return;
        }
      }
    }
    std::string known;
    for (const auto& [n, value] : names) known += (known.empty() ? "" : ", ") + std::string(n);
    set_error(name,
              "unknown " + name + (s ? " \"" + *s + "\"" : "") + "; expected one of " + known);
  }
  void set_error(const std::string& name, const std::string& what) {
    if (!error_) error_ = invalid_argument(prefix_ + name, what);
  }

 private:
  const JsonObject& obj_;
  std::string prefix_;
  std::optional<Error>& error_;
};

const JsonObject* as_object(const Json* j) {
  if (j == nullptr) return nullptr;
  const auto* obj = std::get_if<std::shared_ptr<JsonObject>>(&j->v);
  return obj ? obj->get() : nullptr;
}

constexpr std::array<std::pair<const char*, Phase>, 4> kPhaseNames{{
    {"first-burn", Phase::kFirstBurn},
    {"plane-change", Phase::kPlaneChange},
    {"recircularization", Phase::kRecircularization},
    {"trim", Phase::kTrim},
}};
constexpr std::array<std::pair<const char*, SteeringLawKind>, 3> kLawNames{{
    {"eccentricity-yaw", SteeringLawKind::kEccentricityYaw},
    {"eccentricity-yaw-holding-apogee", SteeringLawKind::kEccentricityYawHoldingApogee},
    {"inclination-pitch", SteeringLawKind::kInclinationPitch},
}};
constexpr std::array<std::pair<const char*, ReferenceDirection>, 3> kReferenceNames{{
    {"flight-direction", ReferenceDirection::kFlightDirection},
    {"apogee-holding", ReferenceDirection::kApogeeHolding},
    {"orbit-normal", ReferenceDirection::kOrbitNormal},
}};
constexpr std::array<std::pair<const char*, FitBasis>, 3> kBasisNames{{
    {"fourier", FitBasis::kFourier},
    {"chebyshev", FitBasis::kChebyshev},
    {"line", FitBasis::kLine},
}};

}  // namespace

Expected<GuidanceSet> guidance_set_from_json(std::string_view text) {
  Reader reader(text);
  const std::optional<Json> doc = reader.document();
  if (!doc) return invalid_argument("json", reader.error());
  const JsonObject* root = as_object(&*doc);
  if (root == nullptr) return invalid_argument("json", "the document must be an object");
  std::optional<Error> error;
  GuidanceSet set;
  Fields top(*root, "", error);
  top.integer("version", set.version);
  top.number("thrust_to_mass_n_per_kg", set.thrust_to_mass_n_per_kg);
  top.number("specific_impulse_s", set.specific_impulse_s);
  if (error) return *error;
  const JsonObject* events = as_object(top.get("events"));
  if (error) return *error;
  if (events == nullptr) return invalid_argument("events", "must be an object");
  Fields ev(*events, "events.", error);
  GuidanceEvents& e = set.events;
  ev.number("target_apogee_radius_km", e.target_apogee_radius_km);
  ev.integer("plane_change_windows", e.plane_change_windows);
  ev.number("window_half_width_rad", e.window_half_width_rad);
  ev.number("window_centre_offset_rad", e.window_centre_offset_rad);
  ev.number("window_guard_half_width_rad", e.window_guard_half_width_rad);
  ev.number("normal_sign", e.normal_sign);
  ev.numbers("window_end_p", e.window_end_p);
  ev.numbers("window_end_q", e.window_end_q);
  ev.numbers("window_centre_longitude_rad", e.window_centre_longitude_rad);
  ev.numbers("window_aim_rad", e.window_aim_rad);
  ev.number("recircularization_stop_eccentricity", e.recircularization_stop_eccentricity);
  ev.number("coast_radius_ratio", e.coast_radius_ratio);
  ev.number("final_eccentricity", e.final_eccentricity);
  ev.number("trim_half_window_rad", e.trim_half_window_rad);
  if (error) return *error;
  const Json* arcs = top.get("arcs");
  if (error) return *error;
  const auto* arr = std::get_if<std::shared_ptr<JsonArray>>(&arcs->v);
  if (arr == nullptr) return invalid_argument("arcs", "must be an array");
  for (std::size_t j = 0; j < (*arr)->size(); ++j) {
    const std::string at = "arcs[" + std::to_string(j) + "]";
    const JsonObject* obj = as_object(&(**arr)[j]);
    if (obj == nullptr) return invalid_argument(at, "must be an object");
    Fields f(*obj, at + ".", error);
    GuidanceArc a;
    f.integer("arc_index", a.arc_index);
    f.choice("phase", kPhaseNames, a.phase);
    f.choice("law", kLawNames, a.law);
    f.choice("reference", kReferenceNames, a.reference);
    f.number("normal_sign", a.normal_sign);
    f.choice("basis", kBasisNames, a.basis);
    f.number("t0_s", a.t0_s);
    f.number("start_mass_ratio", a.start_mass_ratio);
    f.number("t1_s", a.t1_s);
    f.number("period_s", a.period_s);
    f.number("time_constant_s", a.time_constant_s);
    f.number("correction_fraction", a.correction_fraction);
    f.number("regularization", a.regularization);
    f.number("reference_below_eccentricity", a.reference_below_eccentricity);
    f.numbers("coefficients", a.coefficients);
    if (error) return *error;
    set.arcs.push_back(std::move(a));
  }
  if (auto v = validate(set); !v.empty()) return invalid_arguments(std::move(v));
  return set;
}

}  // namespace apsis
