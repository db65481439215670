#pragma once

// Minimum-time many-revolution transfer from an elliptical (or circular) start orbit to a
// circular equatorial target, by the indirect method on the orbit-averaged system
// (averaged_dynamics.hpp): Pontryagin's maximum principle with the steering u* = Bᵀλ/|Bᵀλ| at
// every quadrature node, the averaged state and costate equations integrated together, and a
// shooting on the initial costates and the final time (Powell's hybrid method, Eigen).
//
// Constant thrust with mass flow: f = T/m grows as propellant is spent, and the engine is off
// in the Earth's shadow when that is modelled. Without shadow and J2 the minimum-time path is
// also the minimum-Δv path at any specific impulse (the dynamics in the variable s = ∫ f dt do
// not depend on f), so the Δv of a two-body transfer is independent of the thrust level and Isp.
//
// Continuation (solve_averaged_minimum_time): from the circular optimum at the start's a and
// inclination, in e (about a, then from the perigee's circle), then J2, then the shadow; where
// e's or J2's fails, from the start at half its inclination, continued in the inclination.
//
// Cost (bench/averaged_bench.cpp): two-body solves take 4e2 to ~1e4 averaged right-hand sides
// (the bench's GTO 2,619 in 14–18 ms; the 262 of BM_StartGrid's 270 starts that solve without
// the inclination's path 7,300 on average, the 6 that need it ~500k each). With
// the shadow (averaged_dynamics.hpp: conical, the thrust following the Sun's
// visible fraction through the penumbra) the steps still shrink near every eclipse season's
// end (the lit fraction goes as the square root of the umbra's depth there, smoothed over the
// penumbra's width) and to ~1e-6 of the transfer where the umbra or the penumbra first touches
// the orbit, and each right-hand side costs ~2 times a shadowless one: the bench's GTO at
// 1.5e-4 N/kg with shadow and J2 (162 days) takes 9,256 right-hand sides, 79.6–82.1 ms
// here (medians of 5 repetitions, three runs), the shadow's first Jacobian differenced on the
// shadowless problem, the flights far from the root integrated coarsely (shooting.hpp,
// Precision).

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "apsis/averaged_dynamics.hpp"
#include "apsis/equinoctial.hpp"
#include "apsis/error.hpp"
#include "apsis/transfer.hpp"

namespace apsis {

struct AveragedTransferOptions {
  // Target: circular, equatorial, of this radius (GEO is 42164.17 km; the paper's is 42241).
  double target_radius_km = 42164.0;
  // Initial thrust-to-mass ratio T/m0 (N/kg = m/s²); the solver accepts (0, 1e-2].
  double thrust_to_mass_n_per_kg = 1e-4;
  // Empty: no mass flow (constant acceleration).
  std::optional<double> specific_impulse_s = 1500.0;
  // The Earth's shadow (AveragingOptions: engine off in the umbra, thrust following the Sun's
  // visible fraction in the penumbra); the Sun's direction is that of the low-precision
  // ephemeris (sun.hpp) at epoch + t, held constant over each revolution.
  bool earth_shadow = false;
  double epoch_days_since_j2000_tt = 0.0;
  bool j2 = false;
  int quadrature_nodes = kDefaultQuadratureNodes;
  // Work budget in averaged right-hand sides (~10 µs each); beyond it the solve stops with
  // kBudgetExceeded. Two-body solves take 4e2 to ~1e4, with shadow ~1e4 from a GTO (bench).
  long max_rhs_evaluations = 2'000'000;
  // The shooting unknowns of a solved transfer (AveragedTransfer::shooting_unknowns) to start
  // from instead of the continuation from the circular optimum. Without shadow and J2 the
  // scaled problem depends on the geometry and the exhaust speed only, not on T/m0, so the
  // unknowns of one thrust level solve every other level at the same Isp in one shooting. A
  // guess that does not converge falls back to the continuation.
  std::optional<Eigen::VectorXd> warm_start;
};

// One point of the optimal averaged trajectory.
struct AveragedPoint {
  double time_s = 0.0;
  Equinoctial elements;        // slow elements; lambda_rad is not tracked (0)
  double mass_ratio = 1.0;     // m/m0
  SlowVector costates = SlowVector::Zero();  // conjugate to (a km, h, k, p, q); scale arbitrary
  double mass_costate = 0.0;   // conjugate to m/m0, on the costates' scale
  double delta_v_mps = 0.0;    // ∫ f dt so far
  double eclipse_time_s = 0.0;
  double revolutions = 0.0;    // ∫ n dt / 2π
};

// The optimal averaged trajectory, sampled at every integrator step and interpolated between
// them by cubic Hermite polynomials (states and rates at both ends: fourth-order accurate).
class AveragedTrajectory {
 public:
  static constexpr int kStateSize = 15;
  using State = Eigen::Matrix<double, kStateSize, 1>;
  struct Scales {
    double target_radius_km = 1.0;
    double time_s = 1.0;     // t = τ · time_s
    double speed_kmps = 1.0; // Δv = s · speed_kmps
  };

  AveragedTrajectory() = default;
  AveragedTrajectory(Scales scales, std::vector<double> tau, std::vector<State> states,
                     std::vector<State> rates);

  [[nodiscard]] double duration_s() const;
  [[nodiscard]] std::size_t size() const { return tau_.size(); }
  [[nodiscard]] AveragedPoint sample(std::size_t index) const;
  // Clamped to [0, duration].
  [[nodiscard]] AveragedPoint at(double time_s) const;
  // The optimal thrust direction (RTN) for an osculating engine: u* = Bᵀλ/|Bᵀλ| with B at the
  // current osculating elements and eccentric longitude, λ the costates interpolated at t.
  [[nodiscard]] std::optional<Vector3> steering_rtn(const Equinoctial& osculating,
                                                    double time_s) const;

 private:
  [[nodiscard]] AveragedPoint point_of(const State& y, double tau) const;
  Scales scales_;
  std::vector<double> tau_;
  std::vector<State> states_;
  std::vector<State> rates_;
};

struct AveragedTransfer {
  double delta_v_mps = 0.0;        // g0 Isp ln(m0/mf); ∫ f dt without mass flow
  double time_s = 0.0;
  double revolutions = 0.0;
  double eclipse_time_s = 0.0;
  double final_mass_ratio = 1.0;
  Equinoctial final_elements;
  // atan2(p, q) of the final pole: the node of the residual inclination (undefined at i = 0).
  double final_raan_deg = 0.0;
  // The mean longitude at t = 0 of the orbit the solve started from, which the averaged model
  // itself does not carry: the origin of the eclipses' clock (averaged_arcs). Set by
  // solve_averaged.
  double start_mean_longitude_rad = 0.0;
  // Scaled initial costates, conjugate to (a/a_T, h, k, p, q, m/m0) in τ = t f0 / V_T, with
  // |(λ_a, λ_h, λ_k, λ_p, λ_q)| = 1.
  Eigen::Matrix<double, 6, 1> initial_costates = Eigen::Matrix<double, 6, 1>::Zero();
  // The shooting's unknowns as solved: (λ_a, λ_h, λ_k, λ_p, λ_q, τ_f[, λ_η]), for
  // AveragedTransferOptions::warm_start.
  Eigen::VectorXd shooting_unknowns;
  // Work: averaged right-hand sides evaluated (all shootings and continuation steps), trial
  // trajectories flown, continuation steps taken.
  long rhs_evaluations = 0;
  int trajectories = 0;
  int continuation_steps = 0;
  AveragedTrajectory trajectory;
};

// `cancelled` is polled every few integrator steps; when it returns true the solve stops with
// ErrorCode::kCancelled.
Expected<AveragedTransfer> solve_averaged_minimum_time(const EllipticalStartOrbit& start,
                                                       const AveragedTransferOptions& options,
                                                       const CancelCheck& cancelled = {});

}  // namespace apsis
