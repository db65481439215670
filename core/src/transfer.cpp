#include "apsis/transfer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <cstdio>
#include <optional>
#include <string>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/phase_engine.hpp"
#include "apsis/strategy.hpp"
#include "apsis/averaged_spencer_culp.hpp"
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
    case ArcKind::kEclipse:
      return "eclipse";
  }
  return "unknown";
}

std::optional<engine::EarthShadow> earth_shadow_of(const TransferRequest& request) {
  if (!request.earth_shadow) return std::nullopt;
  return engine::EarthShadow{request.epoch_days_since_j2000_tt.value_or(0.0)};
}

bool fires(ArcKind kind) { return kind != ArcKind::kCoast && kind != ArcKind::kEclipse; }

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

namespace {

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
  // J2 above the averaged model's range: the osculating flight has it (minimum time's indirect
  // extremal is solved with it); the shadow it does not.
  const bool averaged_only =
      request.earth_shadow ||
      (request.j2 && initial_thrust_to_mass_n_per_kg(request) <= kMaxAveragedThrustToMassNPerKg);
  if (request.strategy == Strategy::kMinimumTime &&
      (many_revolutions || averaged_only || request.initial_elliptical_orbit)) {
    return Fidelity::kAveraged;
  }
  // The paper's strategy below the thrust its osculating flight is planned at (over the
  // revolution budget there), and with J2 up to 1e-3 N/kg (there, over months, J2 turns the
  // osculating apsides off the line of nodes, where its windows are placed), and with the
  // shadow up to 1e-3 N/kg (the osculating schedule places its burns without it): the same
  // phases averaged (averaged_spencer_culp.hpp), the windows following the node.
  const double ratio = initial_thrust_to_mass_n_per_kg(request);
  if (request.strategy == Strategy::kSpencerCulp &&
      (ratio < kMinPaperThrustToMassNPerKg ||
       ((request.j2 || request.earth_shadow) && ratio <= kMaxAveragedPaperThrustToMassNPerKg))) {
    return Fidelity::kAveraged;
  }
  // Many revolutions to an equatorial target: minimum propellant's families there are the
  // paper's schedule and the minimum-time spiral, and the spiral (the averaged optimum) is the
  // cheaper by ~10 % (5636 against 6234 m/s LEO to GEO at 1e-4 N/kg); its open-loop osculating
  // flight misses the target's 0.01° (solve_minimum_propellant drops it), the averaged plan does
  // not. The same with shadow or J2, which the paper's schedule does not fly there.
  if (request.strategy == Strategy::kMinimumPropellant && many_revolutions &&
      request.target_orbit.inclination_deg == 0.0) {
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

namespace {

// An averaged plan without its history, and the path its history is sampled from.
struct AveragedAnswer {
  AveragedTransfer path;
  TransferPlan plan;
};

Expected<AveragedAnswer> averaged_answer_of(const TransferRequest& request,
                                            const CancelCheck& cancelled) {
  TransferRequest summary_request = request;
  summary_request.history_step_s.reset();
  if (request.strategy == Strategy::kSpencerCulp) {
    auto solved = solve_averaged_spencer_culp(request, cancelled);
    if (!solved) return solved.error();
    auto plan = averaged_spencer_culp_plan(summary_request, *solved);
    if (!plan) return plan.error();
    return AveragedAnswer{std::move(solved->path), std::move(plan).value()};
  }
  auto solution = solve_averaged(request, cancelled);
  if (!solution) return solution.error();
  auto plan = averaged_plan(summary_request, *solution);
  if (!plan) return plan.error();
  return AveragedAnswer{std::move(solution).value(), std::move(plan).value()};
}

// Every averaged solve and plan (both families) goes through here. Boost.Odeint and Boost.Math
// report a collapsed step or a root they cannot bracket by throwing; to the caller that is a
// plan that did not converge, with the reason (as engine::run_phase for the osculating flights).
Expected<AveragedAnswer> averaged_answer(const TransferRequest& request,
                                         const CancelCheck& cancelled) {
  try {
    return averaged_answer_of(request, cancelled);
  } catch (const std::exception& e) {
    return Error{ErrorCode::kNotConverged,
                 std::string(to_string(request.strategy)) + ", averaged: integration failed: " + e.what(), {}};
  }
}

// The plan of an averaged solution; with a sink, its history goes there after begin().
Expected<TransferPlan> plan_averaged(const TransferRequest& request, const CancelCheck& cancelled,
                                     HistorySink* sink) {
  auto solved = averaged_answer(request, cancelled);
  if (!solved) return solved.error();
  auto answer = checked(request, std::move(solved->plan));
  if (!answer || !request.history_step_s) return answer;
  const double step_s = *request.history_step_s;
  const std::int64_t samples = averaged_history_sample_count(solved->path, step_s);
  const std::int64_t max_samples = sink != nullptr ? kMaxStreamedHistorySamples : kMaxHistorySamples;
  if (samples > max_samples) return history_too_long(samples, max_samples);
  if (sink == nullptr) {
    answer->history.reserve(static_cast<std::size_t>(samples));
    for_each_averaged_sample(solved->path, answer->arcs, step_s, [&](const HistorySample& s) {
      answer->history.push_back(s);
      return true;
    });
    return answer;
  }
  if (!sink->begin(*answer, samples) ||
      !for_each_averaged_sample(solved->path, answer->arcs, step_s,
                                [&](const HistorySample& s) { return sink->add(s); })) {
    return engine::history_receiver_stopped();
  }
  return answer;
}

// The plan of a flown schedule (its history, if any, already recorded).
TransferPlan plan_of_flight(const TransferRequest& request, const SolvedStrategy& solved,
                            engine::PhaseRun flown, const PlanningWork& work) {
  TransferPlan plan;
  plan.strategy = request.strategy;
  plan.plane_change = solved.plane_change;
  plan.arcs = std::move(flown.arcs);
  plan.effective_delta_v = phase_totals(plan.arcs);
  plan.transfer_time_s = flown.t_s;
  plan.final_elements = engine::elements_of(flown.x);
  plan.final_mass_ratio = flown.x[6];
  plan.final_orbit = summarize(plan.final_elements);
  if (!request.initial_elliptical_orbit) {
    plan.impulsive_delta_v = impulsive_reference(request.initial_orbit, request.target_orbit);
    plan.bounds = transfer_bounds(request.initial_orbit, request.target_orbit,
                                  plan.effective_delta_v.total_mps);
  }
  for (const Arc& arc : plan.arcs) {
    if (arc.kind == ArcKind::kEclipse) plan.eclipse_time_s += arc.duration_s;
  }
  plan.work = work;
  plan.fidelity = Fidelity::kOsculating;
  return plan;
}

// Within this of the start its strategy chose, a requested start is that start (no coast).
constexpr double kSameStartRad = 1e-9;

// `schedule` begun from the request's argument of latitude on the circular initial orbit: a
// coast to where the schedule starts (its phase: the first one's), then the schedule. Two-body
// motion on a circle brings the spacecraft to the schedule's start state exactly (to the
// event's location, ~1e-12 rad), so the phases that follow fly as solved.
engine::Schedule starting_at_requested_latitude(const TransferRequest& request,
                                                engine::Schedule schedule) {
  const double start_rad = *request.initial_argument_of_latitude_deg * kRadPerDeg;
  const double target_rad = schedule.start[5];  // on a circle with Ω = 0: the argument of latitude
  const double ahead_rad = std::remainder(target_rad - start_rad, 2.0 * kPi);
  if (std::abs(ahead_rad) <= kSameStartRad || schedule.phases.empty()) return schedule;
  const std::optional<engine::PhaseSpec> first = schedule.phases.front()(
      engine::orbit_point(schedule.start, schedule.start_time_s));
  engine::PhaseSpec coast;
  coast.phase = first ? first->phase : Phase::kFirstBurn;
  coast.fire_at_start = false;
  // sin(λ − λ_start) rises through zero as the spacecraft passes the schedule's start.
  coast.end = engine::EventDetector{
      [target_rad](const engine::OrbitPoint& pt) { return std::sin(pt.el.lambda_rad - target_rad); },
      engine::Crossing::kRising,
      {}};
  schedule.start[5] = wrap_pi(start_rad);
  schedule.phases.insert(schedule.phases.begin(),
                         [coast](const engine::OrbitPoint&) { return coast; });
  return schedule;
}

Expected<TransferPlan> plan(const TransferRequest& original, const CancelCheck& cancelled,
                            HistorySink* sink) {
  if (auto violations = validate(original); !violations.empty()) {
    std::string message = "invalid transfer request:";
    for (const auto& v : violations) message += " " + v.field + " (" + v.description + ")";
    return Error{ErrorCode::kInvalidArgument, message, std::move(violations)};
  }
  if (sink != nullptr && !original.history_step_s) {
    return invalid_argument("history_step_s", "required: the history is what is streamed");
  }
  // The strategies see T/m0, however the request gave the thrust.
  TransferRequest request = original;
  request.thrust_to_mass_n_per_kg = initial_thrust_to_mass_n_per_kg(original);
  if (resolved_fidelity(request) == Fidelity::kAveraged) {
    return plan_averaged(request, cancelled, sink);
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
      {opt.integrator_abs_tol, opt.integrator_rel_tol, opt.max_arcs, opt.max_revolutions, &work,
       engine::ForceModel{request.j2 ? kJ2Earth : 0.0}},
      cancelled,
      engine::make_state(initial, 1.0)};

  const auto definition =
      std::find_if(strategies().begin(), strategies().end(),
                   [&](const StrategyDefinition& s) { return s.id == request.strategy; });
  if (definition == strategies().end()) return invalid_argument("strategy", "unknown strategy");
  auto solved = definition->solve(ctx);
  if (!solved) return solved.error();
  if (request.initial_argument_of_latitude_deg) {
    solved->schedule = starting_at_requested_latitude(request, std::move(solved->schedule));
    solved->flown.reset();  // the solver flew it from its own start
  }

  std::optional<engine::PhaseRun> flown = std::move(solved->flown);
  if (sink != nullptr) {
    // The plan before its history: the schedule flown once without a recorder, as the history
    // flight below will fly it (the recorder only reads the dense output). The solver's own
    // flight of the answer may differ in the last bits (it can fly the tail from a mid-state).
    auto once = engine::fly(solved->schedule, ctx.propulsion, ctx.integrator, cancelled, nullptr);
    if (!once) return once.error();
    auto answer = checked(request, plan_of_flight(request, *solved, *std::move(once), work));
    if (!answer) return answer;
    const double step_s = *request.history_step_s;
    const std::int64_t samples = engine::history_sample_count(answer->transfer_time_s, step_s);
    if (samples > kMaxStreamedHistorySamples) {
      return history_too_long(samples, kMaxStreamedHistorySamples);
    }
    if (!sink->begin(*answer, samples)) {
      return engine::history_receiver_stopped();
    }
    engine::HistoryRecorder recorder(step_s, kMaxStreamedHistorySamples,
                                     [sink](const HistorySample& s) { return sink->add(s); });
    auto again = engine::fly(solved->schedule, ctx.propulsion, ctx.integrator, cancelled, &recorder);
    if (!again) return again.error();
    if (recorder.recorded() != samples || again->t_s != answer->transfer_time_s) {
      return Error{ErrorCode::kInternal,
                   "the history's flight gave " + std::to_string(recorder.recorded()) +
                       " samples over " + format_number(again->t_s) + " s, not the " +
                       std::to_string(samples) + " announced over " +
                       format_number(answer->transfer_time_s) + " s",
                   {}};
    }
    return answer;
  }
  std::vector<HistorySample> history;
  if (request.history_step_s || !flown) {
    std::optional<engine::HistoryRecorder> recorder;
    if (request.history_step_s) recorder.emplace(*request.history_step_s, history);
    auto again = engine::fly(solved->schedule, ctx.propulsion, ctx.integrator, cancelled,
                             recorder ? &*recorder : nullptr);
    if (!again) return again.error();
    flown = std::move(again).value();
  }
  TransferPlan answer = plan_of_flight(request, *solved, *std::move(flown), work);
  answer.history = std::move(history);
  return checked(request, std::move(answer));
}

}  // namespace

Expected<TransferPlan> plan_transfer(const TransferRequest& request, const CancelCheck& cancelled) {
  return plan(request, cancelled, nullptr);
}

Expected<TransferPlan> plan_transfer(const TransferRequest& request, const CancelCheck& cancelled,
                                     HistorySink& sink) {
  return plan(request, cancelled, &sink);
}

}  // namespace apsis
