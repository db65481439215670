#include "apsis/transfer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/phase_engine.hpp"
#include "apsis/strategy.hpp"
#include "apsis/averaged_transfer.hpp"
#include "format_number.hpp"

namespace apsis {

const char* to_string(ArcKind kind) {
  switch (kind) {
    case ArcKind::kRaiseApogee:
      return "raise-apogee";
    case ArcKind::kCoast:
      return "coast";
    case ArcKind::kPlaneChange:
      return "plane-change";
    case ArcKind::kRecircularize:
      return "recircularize";
    case ArcKind::kSpiral:
      return "spiral";
    case ArcKind::kCombined:
      return "combined";
  }
  return "unknown";
}

const char* to_string(Phase phase) {
  switch (phase) {
    case Phase::kFirstBurn:
      return "first-burn";
    case Phase::kPlaneChange:
      return "plane-change";
    case Phase::kRecircularization:
      return "recircularization";
    case Phase::kTrim:
      return "trim";
    case Phase::kSpiral:
      return "spiral";
  }
  return "unknown";
}

const char* to_string(Strategy strategy) {
  for (const StrategyDefinition& s : strategies()) {
    if (s.id == strategy) return s.name;
  }
  return "unknown";
}

std::span<const StrategyDefinition> strategies() {
  static constexpr std::array<StrategyDefinition, 3> kStrategies{{
      {Strategy::kSpencerCulp, "spencer-culp", &solve_spencer_culp},
      {Strategy::kMinimumTime, "minimum-time", &solve_minimum_time},
      {Strategy::kMinimumPropellant, "minimum-propellant", &solve_minimum_propellant},
  }};
  return kStrategies;
}

OrbitSummary summarize(const Equinoctial& el) {
  return {el.a_km, eccentricity(el), inclination_rad(el) * kDegPerRad, apogee_radius_km(el),
          perigee_radius_km(el)};
}

namespace {

PhaseDeltaV phase_totals(const std::vector<Arc>& arcs) {
  PhaseDeltaV dv;
  for (const Arc& arc : arcs) {
    switch (arc.phase) {
      case Phase::kFirstBurn:
        dv.first_burn_mps += arc.delta_v_mps;
        break;
      case Phase::kPlaneChange:
        dv.plane_change_mps += arc.delta_v_mps;
        break;
      case Phase::kRecircularization:
      case Phase::kTrim:
        dv.recircularization_mps += arc.delta_v_mps;
        break;
      case Phase::kSpiral:
        dv.spiral_mps += arc.delta_v_mps;
        break;
    }
  }
  dv.total_mps = dv.first_burn_mps + dv.plane_change_mps + dv.recircularization_mps + dv.spiral_mps;
  return dv;
}


// Rule: a plan that ends off its target orbit is never an answer. The target is the circular
// orbit within the request's eccentricity tolerance: e ≤ tolerance, a within (tolerance +
// kTargetSemiMajorAxisMargin) of the radius (an orbit held at apogee r_t with e = tolerance has
// a = r_t/(1+e)), i within kTargetInclinationToleranceDeg.
std::optional<Error> check_target(const TransferRequest& request, const OrbitSummary& reached) {
  const double e_tol = request.final_eccentricity_tolerance;
  const double r_t = request.target_orbit.radius_km;
  std::string miss;
  if (reached.eccentricity > e_tol + kTargetEccentricitySlack) {
    miss += " eccentricity " + format_number(reached.eccentricity) + " > " + format_number(e_tol) + ";";
  }
  const double da_rel = std::abs(reached.semi_major_axis_km - r_t) / r_t;
  if (da_rel > e_tol + kTargetSemiMajorAxisMargin) {
    miss += " semi-major axis " + format_number(reached.semi_major_axis_km) + " km vs " +
            format_number(r_t) + " km;";
  }
  const double di_deg = std::abs(reached.inclination_deg - request.target_orbit.inclination_deg);
  if (di_deg > kTargetInclinationToleranceDeg) {
    miss += " inclination " + format_number(reached.inclination_deg) + " deg vs " +
            format_number(request.target_orbit.inclination_deg) + " deg;";
  }
  if (miss.empty()) return std::nullopt;
  miss.pop_back();
  return Error{ErrorCode::kTargetMissed,
               std::string(to_string(request.strategy)) + " plan missed the target orbit:" + miss,
               {}};
}

}  // namespace

const char* to_string(Fidelity fidelity) {
  switch (fidelity) {
    case Fidelity::kAutomatic:
      return "automatic";
    case Fidelity::kAveraged:
      return "averaged";
    case Fidelity::kOsculating:
      return "osculating";
  }
  return "unknown";
}

double initial_thrust_to_mass_n_per_kg(const TransferRequest& request) {
  if (request.thrust_n && request.initial_mass_kg) return *request.thrust_n / *request.initial_mass_kg;
  return request.thrust_to_mass_n_per_kg;
}

Fidelity resolved_fidelity(const TransferRequest& request) {
  if (request.fidelity != Fidelity::kAutomatic) return request.fidelity;
  const bool many_revolutions =
      initial_thrust_to_mass_n_per_kg(request) < kAutomaticAveragedThrustToMassNPerKg;
  const bool averaged_only = request.earth_shadow || request.j2;
  if (request.strategy == Strategy::kMinimumTime &&
      (many_revolutions || averaged_only || request.initial_elliptical_orbit)) {
    return Fidelity::kAveraged;
  }
  return Fidelity::kOsculating;
}

namespace {

// What every plan reports the same way, whatever flew it.
void complete(const TransferRequest& request, TransferPlan& plan) {
  plan.provenance = {request.options.integrator_abs_tol, request.options.integrator_rel_tol,
                     request.earth_shadow, request.j2};
  plan.final_raan_deg = std::atan2(plan.final_elements.p, plan.final_elements.q) * kDegPerRad;
  if (request.initial_mass_kg) {
    plan.final_mass_kg = *request.initial_mass_kg * plan.final_mass_ratio;
    plan.propellant_mass_kg = *request.initial_mass_kg - *plan.final_mass_kg;
  }
}

Expected<TransferPlan> checked(const TransferRequest& request, TransferPlan plan) {
  complete(request, plan);
  if (auto miss = check_target(request, plan.final_orbit)) return *miss;
  if (request.max_transfer_time_s && plan.transfer_time_s > *request.max_transfer_time_s) {
    const std::string why = std::string(to_string(request.strategy)) + " needs " +
                            format_number(plan.transfer_time_s) + " s, more than the limit " +
                            format_number(*request.max_transfer_time_s) + " s";
    return Error{ErrorCode::kInfeasible, "max_transfer_time_s: " + why, {{"max_transfer_time_s", why}}};
  }
  return plan;
}

}  // namespace

Expected<TransferPlan> plan_transfer(const TransferRequest& original, const CancelCheck& cancelled) {
  if (auto violations = validate(original); !violations.empty()) {
    std::string message = "invalid transfer request:";
    for (const auto& v : violations) message += " " + v.field + " (" + v.description + ")";
    return Error{ErrorCode::kInvalidArgument, message, std::move(violations)};
  }
  // The strategies see T/m0, however the request gave the thrust.
  TransferRequest request = original;
  request.thrust_to_mass_n_per_kg = initial_thrust_to_mass_n_per_kg(original);
  if (resolved_fidelity(request) == Fidelity::kAveraged) {
    auto solution = solve_averaged(request, cancelled);
    if (!solution) return solution.error();
    auto plan = averaged_plan(request, *solution);
    if (!plan) return plan.error();
    return checked(request, std::move(plan).value());
  }
  const PlannerOptions& opt = request.options;
  // The initial circular orbit with its ascending node on the f axis (Ω = 0), at λ = 0.
  Equinoctial initial;
  initial.a_km = request.initial_orbit.radius_km;
  initial.q = std::tan(request.initial_orbit.inclination_deg * kRadPerDeg / 2.0);
  PlanningWork work;
  const StrategyContext ctx{
      request,
      engine::Propulsion{request.thrust_to_mass_n_per_kg / 1000.0,
                         request.specific_impulse_s * kStandardGravityMps2 / 1000.0},
      {opt.integrator_abs_tol, opt.integrator_rel_tol, opt.max_arcs, opt.max_revolutions, &work},
      cancelled,
      engine::make_state(initial, 1.0)};

  const auto definition =
      std::find_if(strategies().begin(), strategies().end(),
                   [&](const StrategyDefinition& s) { return s.id == request.strategy; });
  if (definition == strategies().end()) return invalid_argument("strategy", "unknown strategy");
  auto solved = definition->solve(ctx);
  if (!solved) return solved.error();

  TransferPlan plan;
  plan.strategy = request.strategy;
  plan.plane_change = solved->plane_change;
  std::optional<engine::PhaseRun> flown = std::move(solved->flown);
  if (request.history_step_s || !flown) {
    std::optional<engine::HistoryRecorder> recorder;
    if (request.history_step_s) recorder.emplace(*request.history_step_s, plan.history);
    auto again = engine::fly(solved->schedule, ctx.propulsion, ctx.integrator, cancelled,
                             recorder ? &*recorder : nullptr);
    if (!again) return again.error();
    flown = std::move(again).value();
  }

  plan.arcs = std::move(flown->arcs);
  plan.effective_delta_v = phase_totals(plan.arcs);
  plan.transfer_time_s = flown->t_s;
  plan.final_elements = engine::elements_of(flown->x);
  plan.final_mass_ratio = flown->x[6];
  plan.final_orbit = summarize(plan.final_elements);
  if (!request.initial_elliptical_orbit) {
    plan.impulsive_delta_v = impulsive_reference(request.initial_orbit, request.target_orbit);
    plan.bounds = transfer_bounds(request.initial_orbit, request.target_orbit,
                                  plan.effective_delta_v.total_mps);
  }
  plan.work = work;
  plan.fidelity = Fidelity::kOsculating;
  return checked(request, std::move(plan));
}

}  // namespace apsis
