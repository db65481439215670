#include <cmath>
#include <string>

#include "apsis/constants.hpp"
#include "apsis/transfer.hpp"

namespace apsis {

namespace {

class Checker {
 public:
  explicit Checker(std::vector<FieldViolation>& out) : out_(out) {}

  // True when value is finite and within [lo, hi]; records a violation otherwise.
  bool in_range(const std::string& field, double value, double lo, double hi,
                const std::string& unit) {
    if (!std::isfinite(value)) return fail(field, "must be a finite number");
    if (value < lo || value > hi) {
      return fail(field, "must be within [" + fmt(lo) + ", " + fmt(hi) + "] " + unit + ", got " +
                             fmt(value));
    }
    return true;
  }
  bool inclination(const std::string& field, double value_deg) {
    if (!std::isfinite(value_deg)) return fail(field, "must be a finite number");
    if (value_deg < 0.0 || value_deg >= 180.0) {
      return fail(field, "must be within [0, 180) deg, got " + fmt(value_deg));
    }
    return true;
  }
  bool fail(const std::string& field, const std::string& description) {
    out_.push_back({field, description});
    return false;
  }

 private:
  static std::string fmt(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
  }
  std::vector<FieldViolation>& out_;
};

}  // namespace

std::vector<FieldViolation> validate(const TransferRequest& request) {
  std::vector<FieldViolation> violations;
  Checker check(violations);
  const bool initial_ok = check.in_range("initial_orbit.radius_km", request.initial_orbit.radius_km,
                                         kMinimumOrbitRadiusKm, kMaxOrbitRadiusKm, "km");
  const bool target_ok = check.in_range("target_orbit.radius_km", request.target_orbit.radius_km,
                                        kMinimumOrbitRadiusKm, kMaxOrbitRadiusKm, "km");
  if (initial_ok && target_ok &&
      request.target_orbit.radius_km <= request.initial_orbit.radius_km) {
    check.fail("target_orbit.radius_km", "must be above initial_orbit.radius_km");
  }
  check.inclination("initial_orbit.inclination_deg", request.initial_orbit.inclination_deg);
  check.inclination("target_orbit.inclination_deg", request.target_orbit.inclination_deg);
  check.in_range("thrust_to_mass_n_per_kg", request.thrust_to_mass_n_per_kg, kMinThrustToMassNPerKg,
                 kMaxThrustToMassNPerKg, "N/kg");
  check.in_range("specific_impulse_s", request.specific_impulse_s, kMinSpecificImpulseS,
                 kMaxSpecificImpulseS, "s");
  check.in_range("final_eccentricity_tolerance", request.final_eccentricity_tolerance,
                 kMinFinalEccentricity, kMaxFinalEccentricity, "");
  if (request.history_step_s) {
    const double step = *request.history_step_s;
    if (!std::isfinite(step) || step <= 0.0) {
      check.fail("history_step_s", "must be a positive finite number of seconds");
    }
  }
  if (request.max_transfer_time_s) {
    const double limit = *request.max_transfer_time_s;
    if (!std::isfinite(limit) || limit <= 0.0) {
      check.fail("max_transfer_time_s", "must be a positive finite number of seconds");
    }
  }
  switch (request.strategy) {
    case Strategy::kSpencerCulp:
    case Strategy::kMinimumTime:
    case Strategy::kMinimumPropellant:
      break;
    default:
      check.fail("strategy", "unknown strategy");
  }
  const PlannerOptions& o = request.options;
  check.in_range("options.coast_radius_ratio", o.coast_radius_ratio, 1.0, 2.0, "");
  check.in_range("options.recircularization_switch_eccentricity",
                 o.recircularization_switch_eccentricity, kMinFinalEccentricity,
                 kMaxFinalEccentricity, "");
  check.in_range("options.plane_change_max_half_window_deg", o.plane_change_max_half_window_deg,
                 1e-3, 90.0, "deg");
  check.in_range("options.trim_half_window_deg", o.trim_half_window_deg, 1.0, 180.0, "deg");
  check.in_range("options.integrator_abs_tol", o.integrator_abs_tol, 1e-15, 1e-3, "");
  check.in_range("options.integrator_rel_tol", o.integrator_rel_tol, 1e-15, 1e-3, "");
  check.in_range("options.inclination_tolerance_deg", o.inclination_tolerance_deg, 1e-9, 1.0,
                 "deg");
  if (o.max_plane_change_iterations < 1) {
    check.fail("options.max_plane_change_iterations", "must be at least 1");
  }
  if (o.max_arcs < 1) check.fail("options.max_arcs", "must be at least 1");
  check.in_range("options.max_revolutions", o.max_revolutions, 1.0, 1e6, "");
  return violations;
}

}  // namespace apsis
