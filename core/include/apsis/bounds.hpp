#pragma once

// What every plan between two circular orbits is measured against: the impulsive optimum (a
// lower bound at any thrust level), the many-revolution minimum-time optimum (the averaged
// optimal-control problem with the yaw law tan β = k cos u) and Edelbaum's constant-yaw
// formula. Closed forms and one-dimensional solves; no propagation.

#include <optional>
#include <vector>

#include "apsis/error.hpp"
#include "apsis/transfer.hpp"

namespace apsis {

struct ImpulsiveOptimum {
  double delta_v_mps = 0.0;
  int impulses = 2;  // 2: Hohmann with the plane change split; 3: through a higher apoapsis
  // Two impulses: the plane change done at the first (perigee) impulse; the rest at the second.
  double first_impulse_plane_change_deg = 0.0;
  // Three impulses: the intermediate apoapsis radius; empty when the infimum lies at infinity.
  std::optional<double> intermediate_apoapsis_km;
};
ImpulsiveOptimum impulsive_optimum(const CircularOrbit& initial, const CircularOrbit& target);

// Edelbaum (1961), constant yaw switched at the antinodes:
// Δv = sqrt(V1² − 2 V1 V2 cos(π Δi / 2) + V2²).
double edelbaum_delta_v_mps(const CircularOrbit& initial, const CircularOrbit& target);

// The averaged minimum-time (= minimum-Δv, at constant acceleration) transfer between circular
// orbits with the yaw law tan β = k cos u, as a function of the circular speed V along it.
struct AveragedMinimumTime {
  double delta_v_mps = 0.0;
  // Samples along the optimal path, V decreasing from V1 to V2: the yaw gain k and the
  // inclination reached.
  std::vector<double> speed_kmps;
  std::vector<double> yaw_gain;
  std::vector<double> inclination_rad;
  // k at circular speed V (interpolated; clamped to the ends).
  double yaw_gain_at(double speed_kmps) const;
};
Expected<AveragedMinimumTime> averaged_minimum_time(const CircularOrbit& initial,
                                                    const CircularOrbit& target);

// The three bounds and the gap of a plan of `delta_v_mps` to the impulsive optimum.
TransferBounds transfer_bounds(const CircularOrbit& initial, const CircularOrbit& target,
                               double delta_v_mps);

}  // namespace apsis
