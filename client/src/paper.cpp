#include "apsis/client/paper.hpp"

#include <cmath>

namespace apsis::client {

std::optional<PaperDeltaV> paper_row(double thrust_to_mass_n_per_kg) {
  constexpr double kLevelMatchRelTol = 1e-9;
  for (const auto& row : kPaperTable1) {
    if (std::abs(thrust_to_mass_n_per_kg - row.thrust_to_mass_n_per_kg) <=
        kLevelMatchRelTol * row.thrust_to_mass_n_per_kg) {
      return row.delta_v;
    }
  }
  return std::nullopt;
}

}  // namespace apsis::client
