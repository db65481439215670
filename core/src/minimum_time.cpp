#include "apsis/strategy.hpp"

namespace apsis {

Expected<SolvedStrategy> solve_minimum_time(const StrategyContext&) {
  return Error{ErrorCode::kInfeasible, "minimum time: not built yet", {}};
}

}  // namespace apsis
