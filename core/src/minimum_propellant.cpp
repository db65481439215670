#include "apsis/strategy.hpp"

namespace apsis {

Expected<SolvedStrategy> solve_minimum_propellant(const StrategyContext&) {
  return Error{ErrorCode::kInfeasible, "minimum propellant: not built yet", {}};
}

}  // namespace apsis
