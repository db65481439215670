#pragma once

// A strategy is data over the phase engine (phase_engine.hpp): it solves its free parameters
// (window widths, burn splits, steering gains) and returns the Schedule that flies the
// transfer. plan_transfer() validates the request, picks the strategy's solver from
// strategies(), flies the schedule (again, only when a history is wanted), checks the orbit it
// reached and attaches the bounds. Adding a strategy: an enum value in Strategy, a solver, a
// row in strategies(), one proto enum value and a test.

#include <optional>
#include <span>

#include "apsis/error.hpp"
#include "apsis/phase_engine.hpp"
#include "apsis/transfer.hpp"

namespace apsis {

struct StrategyContext {
  const TransferRequest& request;
  engine::Propulsion propulsion;
  engine::IntegratorSettings integrator;
  const CancelCheck& cancelled;
  // The initial circular orbit with its ascending node on the f axis (Ω = 0) at λ = 0, mass
  // ratio 1, t = 0. A strategy may start elsewhere on it (Schedule::start).
  engine::StateVector start{};

  // Flies a schedule without recording history (the solvers' trial flights).
  Expected<engine::PhaseRun> fly(const engine::Schedule& schedule) const {
    return engine::fly(schedule, propulsion, integrator, cancelled, nullptr);
  }
};

struct SolvedStrategy {
  engine::Schedule schedule;
  // The strategy's own flight of `schedule`, when it made one; plan_transfer flies the schedule
  // again only to record a history.
  std::optional<engine::PhaseRun> flown;
  // Spencer & Culp: how the plane-change windows were solved (empty for other strategies).
  PlaneChangeSolution plane_change;
};

using StrategySolver = Expected<SolvedStrategy> (*)(const StrategyContext&);

struct StrategyDefinition {
  Strategy id;
  const char* name;  // as to_string(Strategy) and the CLI's --strategy
  StrategySolver solve;
};

// The request's Earth shadow for the engine: nothing unless earth_shadow (validated with an
// epoch).
std::optional<engine::EarthShadow> earth_shadow_of(const TransferRequest& request);

// Every strategy the planner knows, one row each.
std::span<const StrategyDefinition> strategies();

Expected<SolvedStrategy> solve_spencer_culp(const StrategyContext& ctx);
Expected<SolvedStrategy> solve_minimum_time(const StrategyContext& ctx);
Expected<SolvedStrategy> solve_minimum_propellant(const StrategyContext& ctx);

}  // namespace apsis
