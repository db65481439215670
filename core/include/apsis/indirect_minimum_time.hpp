#pragma once

// Minimum-time transfer between circular orbits by the indirect method on the osculating
// dynamics: Pontryagin's principle on the Gauss equations in modified equinoctial elements
// (Walker, Ireland & Owens 1985: p, f, g, h, k, L), the thrust along the primer Bᵀλ, costates
// from ∂H/∂x by forward-mode automatic differentiation, J2 optional. It is the thrust levels of
// a few to a few tens of revolutions (T/m0 above ~0.01 N/kg from LEO), where the averaged
// optimum's yaw law arrives too eccentric (minimum_time.cpp). The shooting starts from the
// circular averaged optimum (bounds.hpp) at kIndirectContinuationStartsNPerKg and follows the
// solution up in thrust by continuation.

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "apsis/dynamics.hpp"
#include "apsis/equinoctial.hpp"
#include "apsis/error.hpp"
#include "apsis/transfer.hpp"

namespace apsis {

// STRATEGY_MINIMUM_TIME from a circular start: up to kIndirectMinimumTimeAboveNPerKg the
// averaged optimum's yaw law with a solved last stretch (minimum_time.cpp: the many-revolution
// regime, within 1 % of the averaged optimum); above kTailMinimumTimeToNPerKg this solver's
// extremal; between them both, the faster taken. Measured on the paper's orbits (Isp 1000 s):
// at 1e-2 N/kg this solver's best extremal is 5580.0 m/s, 1.0 % below the averaged optimum,
// against the yaw law's 5645.0; at 1.5e-2 5546.8.
inline constexpr double kIndirectMinimumTimeAboveNPerKg = 1e-2;
inline constexpr double kTailMinimumTimeToNPerKg = 2e-2;
// Where the continuations in thrust begin, from the circular averaged optimum as the first guess
// of the osculating costates: at the requested level itself and at each of these below it.
// Each ends on an extremal (or fails), and the fastest is the answer. Many-revolution
// minimum time has many extremals, their Δv apart by O(T/m0 over gravity); which one a
// continuation ends on depends on where it began. Measured (paper's orbits, Isp 1000 s), the
// extremals reached at 0.1 N/kg from 1e-2 and 5e-3 N/kg: 7345 and 6272 m/s; at 0.015 N/kg from
// 1e-2 and from the level itself: 5748 and 5547 m/s. A start at 2.5e-3 N/kg found no better
// extremal at 0.02–0.15 N/kg (three orbit pairs) and 0.2 % better from 60° at 0.05, for
// 30 % more work. (From 60° the shooting converges from 5e-3 N/kg, not from 1e-2.)
inline constexpr std::array<double, 3> kIndirectContinuationStartsNPerKg = {1e-2, 5e-3, 2e-2};

struct IndirectMinimumTimeOptions {
  double thrust_to_mass_n_per_kg = 0.0;
  double specific_impulse_s = kDefaultSpecificImpulseS;
  double j2 = 0.0;  // kJ2Earth, or 0 (two-body)
  // Every trial trajectory of the continuation counts; out of them: kBudgetExceeded.
  // Shared evenly among the continuations.
  int max_trajectories = 2400;
};

// The costates (p, f, g, h, k, L) of the optimal flight, in the solver's scaled units (lengths
// in the target radius), as functions of the transfer time: cubic Hermite on the integrator's
// steps.
class CostateHistory {
 public:
  using Costates = Eigen::Matrix<double, 6, 1>;
  CostateHistory() = default;
  CostateHistory(std::vector<double> t_s, std::vector<Costates> costates,
                 std::vector<Costates> rates_per_s);
  [[nodiscard]] Costates at(double t_s) const;
  [[nodiscard]] double duration_s() const { return t_s_.empty() ? 0.0 : t_s_.back(); }

 private:
  std::vector<double> t_s_;
  std::vector<Costates> costates_;
  std::vector<Costates> rates_per_s_;
};

struct IndirectMinimumTime {
  double time_s = 0.0;
  double delta_v_mps = 0.0;
  Equinoctial final_elements;  // as the solver flew it
  CostateHistory costates;
  double target_radius_km = 0.0;
  int trajectories = 0;        // every trial trajectory, Jacobian columns included
  int continuation_steps = 0;  // shooting solves of the continuations that reached the goal
  int extremals = 0;           // continuations that reached the goal (the best is this one)
  // The thrust levels this extremal's continuation solved on the way, the last the request's.
  std::vector<double> continuation_n_per_kg;

  // The optimal thrust direction (RTN) at an osculating state and time: the primer Bᵀλ(t),
  // normalized; nothing where it vanishes.
  [[nodiscard]] std::optional<Vector3> thrust_direction_rtn(const Equinoctial& el,
                                                            double true_longitude_rad,
                                                            double t_s) const;
};

// From `start` (circular, its ascending node on the f axis, at the node: the planner's start
// state) to the circular `target` of any node. Errors: kNotConverged (the shooting or the
// continuation failed, with the level reached), kBudgetExceeded, kCancelled.
Expected<IndirectMinimumTime> solve_indirect_minimum_time(const CircularOrbit& start,
                                                          const CircularOrbit& target,
                                                          const IndirectMinimumTimeOptions& options,
                                                          const CancelCheck& cancelled = {});

}  // namespace apsis
