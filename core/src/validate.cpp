#include <cmath>
#include <string>

#include "apsis/constants.hpp"
#include "apsis/transfer.hpp"
#include "format_number.hpp"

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

void validate_spacecraft(const TransferRequest& request, Checker& check) {
  if (request.initial_mass_kg) {
    check.in_range("initial_mass_kg", *request.initial_mass_kg, 1e-3, kMaxInitialMassKg, "kg");
  }
  if (!request.thrust_n) {
    check.in_range("thrust_to_mass_n_per_kg", request.thrust_to_mass_n_per_kg,
                   kMinThrustToMassNPerKg, kMaxThrustToMassNPerKg, "N/kg");
    return;
  }
  if (request.thrust_to_mass_n_per_kg != 0.0) {
    check.fail("thrust_n", "give thrust_to_mass_n_per_kg or thrust_n with initial_mass_kg, not both");
    return;
  }
  if (!request.initial_mass_kg) {
    check.fail("thrust_n", "needs initial_mass_kg (the thrust-to-mass ratio is thrust_n / initial_mass_kg)");
    return;
  }
  if (!check.in_range("thrust_n", *request.thrust_n, 0.0, kMaxThrustN, "N")) return;
  const double ratio = *request.thrust_n / *request.initial_mass_kg;
  if (std::isfinite(ratio) && (ratio < kMinThrustToMassNPerKg || ratio > kMaxThrustToMassNPerKg)) {
    check.fail("thrust_n", "thrust_n / initial_mass_kg must be within [" + format_number(kMinThrustToMassNPerKg) +
                               ", " + format_number(kMaxThrustToMassNPerKg) + "] N/kg, got " +
                               format_number(ratio));
  }
}

void validate_elliptical_start(const TransferRequest& request, Checker& check) {
  const EllipticalStartOrbit& o = *request.initial_elliptical_orbit;
  const std::string f = "initial_elliptical_orbit.";
  const bool perigee_ok = check.in_range(f + "perigee_radius_km", o.perigee_radius_km,
                                         kMinimumOrbitRadiusKm, kMaxOrbitRadiusKm, "km");
  if (check.in_range(f + "apogee_radius_km", o.apogee_radius_km, kMinimumOrbitRadiusKm,
                     kMaxOrbitRadiusKm, "km") &&
      perigee_ok && o.apogee_radius_km < o.perigee_radius_km) {
    check.fail(f + "apogee_radius_km", "must be at least perigee_radius_km");
  }
  check.inclination(f + "inclination_deg", o.inclination_deg);
  check.in_range(f + "raan_deg", o.raan_deg, -360.0, 360.0, "deg");
  check.in_range(f + "argument_of_perigee_deg", o.argument_of_perigee_deg, -360.0, 360.0, "deg");
  check.in_range(f + "true_anomaly_deg", o.true_anomaly_deg, -360.0, 360.0, "deg");
  // Minimum propellant where it is the averaged spiral (resolved_fidelity): the minimum-time
  // solve from the same start. The paper's strategy starts from a circle.
  const bool averaged_minimum_propellant = request.strategy == Strategy::kMinimumPropellant &&
                                           resolved_fidelity(request) == Fidelity::kAveraged;
  if (request.strategy != Strategy::kMinimumTime && !averaged_minimum_propellant) {
    check.fail("initial_elliptical_orbit",
               "an elliptical start is planned by STRATEGY_MINIMUM_TIME, and by "
               "STRATEGY_MINIMUM_PROPELLANT below " +
                   format_number(kAutomaticAveragedThrustToMassNPerKg) +
                   " N/kg to an equatorial target with the fidelity the planner's (its "
                   "many-revolution spiral)");
  }
}

void validate_force_model(const TransferRequest& request, Checker& check) {
  if (request.epoch_days_since_j2000_tt) {
    check.in_range("epoch", *request.epoch_days_since_j2000_tt, -73050.0, 73050.0,
                   "days from J2000 (1800 to 2200)");
  }
  if (request.earth_shadow && !request.epoch_days_since_j2000_tt) {
    check.fail("epoch", "is required with earth_shadow (it places the Sun)");
  }
  switch (request.fidelity) {
    case Fidelity::kAutomatic:
    case Fidelity::kAveraged:
    case Fidelity::kOsculating:
      break;
    default:
      check.fail("fidelity", "unknown fidelity");
      return;
  }
  const bool averaged = resolved_fidelity(request) == Fidelity::kAveraged;
  const bool averaged_paper = averaged && request.strategy == Strategy::kSpencerCulp;
  if (averaged && !averaged_paper && request.strategy != Strategy::kMinimumTime &&
      !(request.strategy == Strategy::kMinimumPropellant && request.fidelity == Fidelity::kAutomatic)) {
    check.fail("fidelity", "the averaged model plans STRATEGY_MINIMUM_TIME and the paper's "
                           "strategy (and minimum propellant's many-revolution spiral when the "
                           "planner chooses)");
  }
  // The paper's averaged plane change ends on any inclination (averaged_spencer_culp.hpp).
  if (averaged && !averaged_paper && request.target_orbit.inclination_deg != 0.0) {
    check.fail("target_orbit.inclination_deg", "the averaged model plans to an equatorial target (0) only");
  }
  // Above it the osculating first burn ends on its forced eccentricity (~2f/(n²a), 0.014 at
  // 1e-3 N/kg) where the averaged one ends on a circle: 0.4 % apart in Δv at 1e-3 N/kg, 5 % at
  // 1e-2 (averaged_spencer_culp_test).
  if (averaged_paper &&
      initial_thrust_to_mass_n_per_kg(request) > kMaxAveragedPaperThrustToMassNPerKg) {
    check.fail(request.thrust_n ? "thrust_n" : "thrust_to_mass_n_per_kg",
               "the paper's strategy is planned averaged at T/m0 up to " +
                   format_number(kMaxAveragedPaperThrustToMassNPerKg) + " N/kg");
  }
  // The osculating flight has J2 for every strategy. The shadow only interrupts a phase that
  // fires throughout (engine::fire_outside_shadow) and is steered knowing it: the averaged
  // optimum's own steering (from an elliptical start, or below
  // kMinOsculatingThrustToMassNPerKg). The circular spiral's yaw law is solved without it.
  if (!averaged && request.earth_shadow) {
    if (request.strategy == Strategy::kSpencerCulp) {
      check.fail("earth_shadow",
                 "the paper's strategy is planned with the shadow averaged only (FIDELITY_AVERAGED, "
                 "T/m0 up to " + format_number(kMaxAveragedPaperThrustToMassNPerKg) + " N/kg)");
    } else if (request.strategy != Strategy::kMinimumTime) {
      check.fail("earth_shadow",
                 "is modelled for STRATEGY_MINIMUM_TIME only (the other strategies place their "
                 "burns without it)");
    } else if (!request.initial_elliptical_orbit &&
               initial_thrust_to_mass_n_per_kg(request) >= kMinOsculatingThrustToMassNPerKg) {
      check.fail("earth_shadow",
                 "with FIDELITY_OSCULATING from a circular start at " +
                     format_number(kMinOsculatingThrustToMassNPerKg) +
                     " N/kg or more: the spiral's yaw law is solved without the shadow (use "
                     "FIDELITY_AVERAGED)");
    }
  }
  if (averaged && initial_thrust_to_mass_n_per_kg(request) > kMaxAveragedThrustToMassNPerKg) {
    check.fail(request.thrust_n ? "thrust_n" : "thrust_to_mass_n_per_kg", "the averaged model needs T/m0 at most " + format_number(kMaxAveragedThrustToMassNPerKg) +
                               " N/kg (fewer revolutions than that are not a many-revolution transfer)");
  }
  const double ratio = initial_thrust_to_mass_n_per_kg(request);
  // (Out of range altogether is validate_spacecraft's violation.) Minimum propellant there is
  // the averaged many-revolution spiral when the planner chooses the fidelity (to an
  // equatorial target, resolved_fidelity).
  const bool averaged_minimum_propellant =
      request.strategy == Strategy::kMinimumPropellant && averaged;
  if (request.strategy != Strategy::kMinimumTime && !averaged_minimum_propellant &&
      !averaged_paper &&
      ratio >= kMinThrustToMassNPerKg && ratio < kMinPaperThrustToMassNPerKg) {
    check.fail(request.thrust_n ? "thrust_n" : "thrust_to_mass_n_per_kg",
               "below " + format_number(kMinPaperThrustToMassNPerKg) +
                   " N/kg the paper's strategy is planned averaged (not FIDELITY_OSCULATING), "
                   "and STRATEGY_MINIMUM_PROPELLANT only to an equatorial target with the "
                   "fidelity the planner's (an osculating flight there is over the 20,000 of "
                   "the revolution budget)");
  }
}

}  // namespace

std::vector<FieldViolation> validate(const TransferRequest& request) {
  std::vector<FieldViolation> violations;
  Checker check(violations);
  const bool target_ok = check.in_range("target_orbit.radius_km", request.target_orbit.radius_km,
                                        kMinimumOrbitRadiusKm, kMaxOrbitRadiusKm, "km");
  // With an elliptical start, initial_orbit is not used (and the target may be below it: a
  // super-synchronous start lowers its apogee).
  if (!request.initial_elliptical_orbit) {
    const bool initial_ok = check.in_range("initial_orbit.radius_km", request.initial_orbit.radius_km,
                                           kMinimumOrbitRadiusKm, kMaxOrbitRadiusKm, "km");
    if (initial_ok && target_ok &&
        request.target_orbit.radius_km <= request.initial_orbit.radius_km) {
      check.fail("target_orbit.radius_km", "must be above initial_orbit.radius_km");
    }
    check.inclination("initial_orbit.inclination_deg", request.initial_orbit.inclination_deg);
  }
  check.inclination("target_orbit.inclination_deg", request.target_orbit.inclination_deg);
  validate_spacecraft(request, check);
  if (request.initial_elliptical_orbit) validate_elliptical_start(request, check);
  if (request.initial_argument_of_latitude_deg) {
    if (request.initial_elliptical_orbit) {
      check.fail("initial_argument_of_latitude_deg",
                 "not with initial_elliptical_orbit: its true_anomaly_deg places the start");
    } else {
      check.in_range("initial_argument_of_latitude_deg", *request.initial_argument_of_latitude_deg,
                     -360.0, 360.0, "deg");
    }
  }
  validate_force_model(request, check);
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
