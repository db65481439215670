#pragma once
// Step-size control for odeint's Dormand–Prince 5(4) with dense output, where odeint's own
// controller loses work on the averaged model's eclipse seasons.
//
// odeint's default_step_adjuster grows a step only when its error is below 0.5 and never
// shrinks an accepted one. Where the error per step rises steadily (the averaged lit fraction
// near an eclipse season's end goes as the square root of the umbra's depth, smoothed only on
// the penumbra's width, so the admissible step falls by ~20 % a step over tens of steps), every
// step is then tried once too long and rejected: 12 right-hand sides a step instead of 6.
//
// This adjuster is Hairer & Wanner's (Solving ODEs II, §IV.8, eq. 8.21; their RADAU5): the
// standard factor err^(1/5) on each accepted step, up or down, and Gustafsson's predictive
// factor (h_{n−1}/h_n)·(err_n²/err_{n−1})^(1/5), which extrapolates the trend of the last two
// accepted steps; the more cautious of the two is taken. After a rejection the next step does
// not grow. Measured on the averaged bench's GTO with shadow and J2: 16,955 right-hand sides
// instead of 23,353, the same Δv to 1e-4 m/s.
#include <algorithm>
#include <boost/numeric/odeint.hpp>
#include <cmath>

namespace apsis::ode {

class PredictiveStepAdjuster {
 public:
  using time_type = double;
  using value_type = double;

  // `error` is odeint's scaled error (1 = the tolerance), `dt` the step just tried.
  double decrease_step(double dt, double error, int /*error_order*/) const {
    rejected_ = true;
    return dt / std::min(1.0 / kMinFactor, std::pow(error, kExponent) / kSafety);
  }
  double increase_step(double dt, double error, int /*stepper_order*/) const {
    const double err = std::max(error, kErrorFloor);
    double divisor = std::pow(err, kExponent) / kSafety;
    if (previous_step_ > 0.0) {
      divisor = std::max(divisor, previous_step_ / dt * std::pow(err * err / previous_error_, kExponent) / kSafety);
    }
    double next = dt / std::clamp(divisor, 1.0 / kMaxFactor, 1.0 / kMinFactor);
    if (rejected_) next = std::min(next, dt);
    rejected_ = false;
    previous_step_ = dt;
    previous_error_ = std::max(err, kPreviousErrorFloor);
    return next;
  }
  // No step-size cap.
  bool check_step_size_limit(double /*dt*/) const { return true; }
  double get_max_dt() const { return 0.0; }

 private:
  static constexpr double kExponent = 0.2;  // 1/(q + 1), q = 4 the error estimate's order
  static constexpr double kSafety = 0.9;
  static constexpr double kMinFactor = 0.2;
  static constexpr double kMaxFactor = 10.0;
  static constexpr double kErrorFloor = 1e-10;
  // RADAU5's floor on the remembered error, so one near-exact step does not make the next
  // prediction reckless.
  static constexpr double kPreviousErrorFloor = 1e-2;
  // odeint keeps the adjuster by value inside the controlled stepper and calls it through
  // const member functions: the history lives in mutable members, one stepper per integration.
  mutable double previous_step_ = 0.0;
  mutable double previous_error_ = kPreviousErrorFloor;
  mutable bool rejected_ = false;
};

template <class State>
using Dopri5 = boost::numeric::odeint::runge_kutta_dopri5<State>;

template <class State>
using DenseDopri5 = boost::numeric::odeint::dense_output_runge_kutta<boost::numeric::odeint::controlled_runge_kutta<
    Dopri5<State>,
    boost::numeric::odeint::default_error_checker<double, typename Dopri5<State>::algebra_type,
                                                  typename Dopri5<State>::operations_type>,
    PredictiveStepAdjuster>>;

// The error test of odeint's make_dense_output(abs_tol, rel_tol, ...): per component
// |err| ≤ abs_tol + rel_tol (|x| + dt |ẋ|).
template <class State>
DenseDopri5<State> make_dense_dopri5(double abs_tol, double rel_tol) {
  using Controlled = typename DenseDopri5<State>::controlled_stepper_type;
  return DenseDopri5<State>(
      Controlled(typename Controlled::error_checker_type(abs_tol, rel_tol), PredictiveStepAdjuster(), Dopri5<State>()));
}

}  // namespace apsis::ode
