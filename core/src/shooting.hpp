#pragma once

// What the indirect solvers (averaged_minimum_time.cpp, indirect_minimum_time.cpp) share:
// Powell's hybrid method (Eigen's HybridNonLinearSolver, its Broyden update corrected in
// hybrid_nonlinear_solver.hpp) on shooting residuals, with a forward-difference Jacobian and the
// flights' integration tolerance (Precision), stepped to a residual goal; and the cubic Hermite
// interpolation of their solutions' samples.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "hybrid_nonlinear_solver.hpp"

namespace apsis::shooting {

// Forward differences with steps `relative_step`·max(1, |z_j|): the unknowns are O(1) by
// construction (scaled costates and final times), and a component that sits at zero needs a
// step that is not relative to its own rounding noise. `residual(z, out)` as Eigen's functors.
template <class Residual>
void forward_difference_jacobian(const Residual& residual, const Eigen::VectorXd& z, double relative_step,
                                 Eigen::MatrixXd& jac) {
  Eigen::VectorXd f0;
  residual(z, f0);
  jac.resize(f0.size(), z.size());
  for (Eigen::Index j = 0; j < z.size(); ++j) {
    Eigen::VectorXd zp = z;
    const double step = relative_step * std::max(1.0, std::abs(z[j]));
    zp[j] += step;
    Eigen::VectorXd fp;
    residual(zp, fp);
    jac.col(j) = (fp - f0) / step;
  }
}

// How accurately the shooting's flights are integrated. Far from the root a flight need only
// be accurate to a small fraction of the residual it measures (an inexact Newton method), so
// the integrator's tolerance follows the smallest residual the solve has reached:
// per_residual × that residual, within [finest, coarsest], tightening only. The goal is tested
// at `finest` alone: an iterate within the goal at a coarser tolerance is flown again at it.
// The Jacobian's forward differences step by `finest_step` × tolerance/finest (relative, see
// forward_difference_jacobian), so their integration noise stays the same fraction of a column
// at every tolerance. coarsest = finest is a fixed tolerance.
struct Precision {
  double finest = 1e-9;
  double coarsest = 1e-9;
  double per_residual = 1e-3;
  double finest_step = 1e-6;
  [[nodiscard]] double step_at(double tolerance) const { return finest_step * (tolerance / finest); }
  // The same at the finest tolerance throughout: for a start already at (or next to) the root.
  [[nodiscard]] Precision at_finest() const { return {finest, finest, per_residual, finest_step}; }
};

// The residuals already computed in one solve, by their unknowns and the tolerance they were
// flown at (exact equality). Powell's method asks for some again: the Jacobian's base point is
// the iterate it has just evaluated, and after two unsuccessful steps it recomputes the
// Jacobian at the same iterate and retries the same steps. Measured on the averaged GTO → GEO
// solve: 11 of its 50 trajectories were repeats.
class ResidualMemo {
 public:
  const Eigen::VectorXd* find(const Eigen::VectorXd& z, double tolerance) const {
    for (const Entry& entry : entries_) {
      if (entry.tolerance == tolerance && entry.z.size() == z.size() && entry.z == z) return &entry.f;
    }
    return nullptr;
  }
  void add(const Eigen::VectorXd& z, double tolerance, const Eigen::VectorXd& f) {
    if (entries_.size() == kCapacity) entries_.erase(entries_.begin());
    entries_.push_back({z, tolerance, f});
  }

 private:
  struct Entry {
    Eigen::VectorXd z;
    double tolerance;
    Eigen::VectorXd f;
  };
  // A Jacobian's n + 1 points and the steps tried from it, for the n ≤ 8 unknowns here.
  static constexpr std::size_t kCapacity = 24;
  std::vector<Entry> entries_;
};

// Where a solve's tolerance stands: the current one and the smallest residual so far.
struct Progress {
  double tolerance = 0.0;
  double smallest_residual = std::numeric_limits<double>::infinity();
};

// Eigen's functor for HybridNonLinearSolver over `residual(z, tolerance, out)`, n unknowns and
// n residuals, each distinct (z, tolerance) evaluated once. It ends Powell's run (a negative
// return, Eigen's "user asked") at the first iterate within `goal` at the finest tolerance,
// kept in `reached`, and when `stop()` holds. Eigen's
// solveOneStep tries several steps between Jacobians, and would otherwise go on past the goal
// (measured: four more trajectories per averaged solve, to residuals of 1e-14).
template <class Residual, class Stop>
struct Functor {
  using Scalar = double;
  Residual residual;
  int size;
  Precision precision;
  Progress* progress;
  ResidualMemo* memo;
  double goal;
  const Stop* stop;
  std::optional<std::pair<Eigen::VectorXd, Eigen::VectorXd>>* reached;
  // Gives the method's first Jacobian instead of differences, then is cleared.
  std::function<Eigen::MatrixXd()>* first_jacobian;
  int values() const { return size; }
  void evaluate(const Eigen::VectorXd& z, Eigen::VectorXd& out) const {
    if (const Eigen::VectorXd* known = memo->find(z, progress->tolerance)) {
      out = *known;
      return;
    }
    residual(z, progress->tolerance, out);
    memo->add(z, progress->tolerance, out);
  }
  int operator()(const Eigen::VectorXd& z, Eigen::VectorXd& out) const {
    evaluate(z, out);
    double largest = out.cwiseAbs().maxCoeff();
    if (largest < goal && progress->tolerance > precision.finest) {
      progress->tolerance = precision.finest;
      evaluate(z, out);
      largest = out.cwiseAbs().maxCoeff();
    }
    if (largest < goal) {
      *reached = std::pair{z, out};
      return -1;
    }
    if (largest < progress->smallest_residual) {
      progress->smallest_residual = largest;
      progress->tolerance = std::clamp(precision.per_residual * largest, precision.finest, progress->tolerance);
    }
    return (*stop)() ? -1 : 0;
  }
  int df(const Eigen::VectorXd& z, Eigen::MatrixXd& jac) const {
    if (*first_jacobian) {
      jac = (*first_jacobian)();
      *first_jacobian = nullptr;
      return 0;
    }
    forward_difference_jacobian([this](const Eigen::VectorXd& x, Eigen::VectorXd& out) { evaluate(x, out); }, z,
                                precision.step_at(progress->tolerance), jac);
    return 0;
  }
};

struct Result {
  bool converged = false;
  double residual = 0.0;  // largest component at the last iterate
};

// Powell's method on `residual(z, tolerance, out)` from `z` (updated in place), the flights'
// tolerance and the Jacobian's forward differences as `precision` says, until every residual
// is below `goal` at the finest tolerance, the method stops (step below `xtol`,
// `max_evaluations` spent) or `stop()` holds. Stopped at the goal by the
// functor: the method's own test (the step below xtol) is not reached once integration noise
// dominates the residual, and it would then spend its whole budget there.
// `first_jacobian`: gives the Jacobian at (or near) z from elsewhere, for the method's first
// step instead of z.size() differenced residuals, called only if z itself misses the goal;
// Powell's method then updates it by Broyden steps, and differences again only where those
// steps fail.
template <class Residual, class Stop>
Result solve(const Residual& residual, const Precision& precision, Eigen::VectorXd& z, double xtol,
             int max_evaluations, double goal, const Stop& stop,
             std::function<Eigen::MatrixXd()> first_jacobian = nullptr) {
  ResidualMemo memo;
  Progress progress;
  progress.tolerance = precision.coarsest;
  std::optional<std::pair<Eigen::VectorXd, Eigen::VectorXd>> reached;
  Functor<Residual, Stop> functor{residual, static_cast<int>(z.size()), precision, &progress, &memo, goal, &stop,
                                  &reached, &first_jacobian};
  Eigen::HybridNonLinearSolver<Functor<Residual, Stop>> solver(functor);
  solver.parameters.xtol = xtol;
  solver.parameters.maxfev = max_evaluations;
  auto status = solver.solveInit(z);
  while (status == Eigen::HybridNonLinearSolverSpace::Running) status = solver.solveOneStep(z);
  if (reached) {
    z = reached->first;
    return {true, reached->second.cwiseAbs().maxCoeff()};
  }
  return {false, solver.fvec.cwiseAbs().maxCoeff()};
}

}  // namespace apsis::shooting

namespace apsis {

// The cubic Hermite interpolant at `t` of samples y_i with derivatives dy_i at increasing
// times t_i (an integrator's steps), `t` clamped to [t_0, t_n]; `times` not empty.
template <class Value>
Value cubic_hermite(const std::vector<double>& times, const std::vector<Value>& values,
                    const std::vector<Value>& rates, double t) {
  const double tc = std::clamp(t, times.front(), times.back());
  auto it = std::upper_bound(times.begin(), times.end(), tc);
  if (it == times.end()) return values.back();
  const auto hi = static_cast<std::size_t>(it - times.begin());
  const std::size_t lo = hi - 1;
  const double h = times[hi] - times[lo];
  const double s = (tc - times[lo]) / h;
  const double s2 = s * s;
  const double s3 = s2 * s;
  return (2.0 * s3 - 3.0 * s2 + 1.0) * values[lo] + (s3 - 2.0 * s2 + s) * h * rates[lo] +
         (-2.0 * s3 + 3.0 * s2) * values[hi] + (s3 - s2) * h * rates[hi];
}

}  // namespace apsis
