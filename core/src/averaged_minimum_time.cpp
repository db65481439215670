// Indirect minimum-time solver on the orbit-averaged system.
//
// Scaled variables: a/a_T, h, k, p, q, mass ratio η = m/m0, and τ = t f0/V_T (f0 = T/m0, V_T
// the target's circular speed), so a LEO–GEO transfer lasts τ ≈ 0.7 and every state rate is
// O(1) at any thrust level. State (15): x (5), η, λ_x (5), λ_η, Δv/V_T, eclipse time/t_ref,
// revolutions.
//
// Costate equations: H_τ = t_ref·(λᵀ⟨ẋ⟩ + λ_η η̇), with ⟨ẋ⟩ and ∂⟨ẋ⟩/∂x under u* from the AD
// kernel (optimal_averaged_rates), and η̇ = −f0·lit/c: in shadow the lit fraction depends on
// the orbit, so λ_η feeds back into λ_x. The thrust part of H is (f0/η)·primer, hence
// λ̇_η = t_ref f0 primer/η².
//
// Shooting: unknowns λ_x(0) (5), τ_f and, with shadow, λ_η(0); residuals a/a_T − 1, h, k, p,
// q at τ_f, |λ_x(0)|² − 1 (the costates are defined up to a positive scale, and the free final
// time's transversality H(τ_f) = λ0 > 0 then holds for some scale), and λ_η(τ_f) = 0 (the
// final mass is free). Without shadow λ_η does not act on anything; λ_η(0) = −λ_η(τ_f)|_{λ_η(0)=0}
// is set after convergence so the reported costates satisfy the transversality condition. The
// answer is sampled from the shooting's last flight, its converged one, not flown again.
//
// Continuation: the circular start of the same semi-major axis and inclination is solved from
// the exact circular averaged optimum (averaged.cpp: tan β = k cos u maps to λ_a = 1/(2 a k),
// λ_i = −1, λ_h = λ_k = 0), then the eccentricity is raised to the requested one with J2 on
// (or, if that fails, two-body and J2 scaled in after), then the shadow cylinder's radius is
// grown from zero (arcs appear continuously).
// Each step starts from a secant prediction of the last two solutions and halves on failure.
#include "apsis/averaged_minimum_time.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <utility>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/sun.hpp"
#include "format_number.hpp"
#include "shooting.hpp"
#include "step_control.hpp"

namespace apsis {

namespace {

using State = AveragedTrajectory::State;
// odeint's state: a std::array (Eigen fixed-size vectors trip GCC's maybe-uninitialized analysis
// inside the dopri5 stepper's copies).
using OdeState = std::array<double, AveragedTrajectory::kStateSize>;
State to_state(const OdeState& x) { return Eigen::Map<const State>(x.data()); }

// The averaged ODE's tolerance (relative and absolute, on O(1) scaled states). The Jacobian's
// forward differences (steps kJacobianStep) see integration noise of ~kOdeTol/kJacobianStep =
// 1e-3 of a column, which Powell's method absorbs (it updates the Jacobian by Broyden steps);
// measured: tightening to 1e-11 changes no Δv of the tests in the fourth decimal (m/s) and
// costs 2.3x the right-hand sides.
constexpr double kOdeTol = 1e-9;
constexpr double kJacobianStep = 1e-6;
// Far from the root the flights are integrated more coarsely (shooting::Precision): at
// kTolerancePerResidual times the smallest residual reached, from kCoarsestOdeTol down to
// kOdeTol, at which alone the goal is tested. Measured over bench/averaged_sweep_bench.cpp's
// BM_StartGrid (270 starts, two-body and J2): the same 262 solved, 1.93M right-hand sides instead of
// 4.78M, and the bench's two-body GTO in 2,619 instead of 7,124 with the same Δv to 1e-4 m/s.
constexpr double kCoarsestOdeTol = 1e-6;
constexpr double kTolerancePerResidual = 1e-3;
// Converged when every residual is below this: a within 1e-8 relative, e and i within 1e-8 rad,
// far inside the 0.05 % / 1e-3 / 0.01° the transfer is checked against.
constexpr double kShootingTol = 1e-8;
// With the shadow the residuals carry more integration noise (the steps shrink at every
// eclipse season's edge, see the header), and Powell's iterates stall above kShootingTol: with
// the cylindrical shadow this model had before its penumbra, at 1.55e-8 for 43 trajectories
// from the GTO at 1e-4 N/kg, 2017-06-08 (317,145 right-hand sides, 4.4 s); with the penumbra,
// on the longer transfers (3e-5 N/kg: more seasons) and from LEO with J2 (the node turns the
// shadow through the orbit every few weeks), at 5e-8 to 8e-7. Measured over 48 solves (GTO at
// 6° and 27°, super-synchronous at 28°, LEO 7000 km at 28.5°; epochs in January, April, August
// and November 2021, J2 in April and August; 3e-5, 1e-4 and 5e-4 N/kg; all with shadow:
// bench/averaged_sweep_bench.cpp, BM_ShadowedSolves): 6 failed with a goal of 3e-8, 2 with this
// one (LEO at 3e-5 N/kg with J2 from April and from August, their work budgets spent), 60 s for
// the 48 against 136 s. With it the final a is within 42 m, e and i within 1e-6 (6e-5°): three
// orders inside the target checks; the Δv of the bench's shadow-and-J2 case moves by less than
// 1e-3 m/s.
constexpr double kShadowShootingTol = 1e-6;
// With the shadow a flight's error is a larger multiple of its tolerance (the steps at the
// eclipse seasons' edges, over thousands of revolutions), and the coarse flights must be finer
// to guide Powell's method. Measured over BM_ShadowedSolves (48 solves): with 1e-6 and 1e-3 as
// two-body, 11 failed (the shadow's continuation stalled at residuals of 3e-6 to 4e-5, mostly at
// 3e-5 N/kg); with 1e-8 and 1e-3, 4; with these, the same 2 as at a fixed 1e-9 (LEO at 3e-5
// N/kg with J2), 695k right-hand sides instead of 1.26M. LEO at 1e-4 N/kg with J2 from August
// sits at its noise floor: with the quadrature's derivatives in five AD slots it stalled at
// 1.1e-6 against the goal of 1e-6; with two (averaged_dynamics.cpp) it converges.
constexpr double kShadowCoarsestOdeTol = 1e-7;
constexpr double kShadowTolerancePerResidual = 1e-4;
// For the same reason the shadow's forward differences step 1e4 times the tolerance, not 1e3
// (1e-5 at kOdeTol). The shadow's first Jacobian is differenced on the shadowless problem
// (shadowless_jacobian), so this step matters only where Powell's method differences a new
// one, after its Broyden updates stall. Measured: LEO 7000 km at 1e-4 N/kg with J2 from
// 2021-08-15 sits at its noise floor; after the shadow's roots came from a real quartic
// (averaged_dynamics.cpp: the same roots, the rates changed in their last bits) it stalled in
// the shadow's continuation at residuals of 1e-5 to 1e-4 with steps of 1e-6, and with this it
// converges at the continuation's first step, in 55k right-hand sides. Over BM_ShadowedSolves
// the same 46 of 48 solve as before both changes: 694.8k right-hand sides before, 689.6k after,
// 707k with the quadrature's nodes taken by pairs (averaged_dynamics.cpp, Angle).
constexpr double kShadowJacobianStep = 1e-5;
constexpr int kMaxTrajectoriesPerSolve = 60;
// Continuation: first step (the whole way: it converges for every case tested, and a failure
// only halves it), smallest step, growth after a success.
constexpr double kFirstStep = 1.0;
constexpr double kMinStep = 1.0 / 256.0;
constexpr double kStepGrowth = 2.0;
// Thrust-to-mass above this is not many-revolution at LEO (f/g ~ 1e-3): refused.
constexpr double kMaxThrustToMassNPerKg = 1e-2;
// A trial costate that drives the orbit below this perigee (or e ≥ 1) has left the physical
// domain; the trajectory is stopped there and the residual capped.
constexpr double kMinPerigeeKm = kEarthEquatorialRadiusKm;
constexpr double kMaxEccentricity = 0.98;
constexpr double kFailedResidual = 10.0;
// How often (in integrator steps) the caller's cancellation hook is polled.
constexpr int kCancelPollSteps = 16;

// How the start's eccentricity is scaled in from a circular orbit: the apsides moved apart
// about the start's semi-major axis, or the apogee raised from its perigee radius.
enum class EccentricityPath { kAboutSemiMajorAxis, kFromPerigee };

struct Homotopy {
  double eccentricity_scale = 0.0;
  double j2_scale = 0.0;
  double shadow_scale = 0.0;
  EccentricityPath eccentricity_path = EccentricityPath::kAboutSemiMajorAxis;
  // The start's inclination while it is continued in (solve_averaged_minimum_time's last path).
  std::optional<double> inclination_deg;
};

class Problem {
 public:
  Problem(const EllipticalStartOrbit& start, const AveragedTransferOptions& options,
          const CancelCheck& cancelled)
      : start_(start), options_(options), cancelled_(cancelled) {
    a_target_ = options.target_radius_km;
    v_target_ = std::sqrt(kMuEarthKm3PerS2 / a_target_);
    f0_ = options.thrust_to_mass_n_per_kg * 1e-3;
    t_ref_ = v_target_ / f0_;
    if (options.specific_impulse_s) exhaust_kmps_ = kStandardGravityMps2 * 1e-3 * *options.specific_impulse_s;
  }

  void set_homotopy(const Homotopy& h) { homotopy_ = h; }
  // The flights' integration: the shooting's precision for the current homotopy, and the
  // tolerance the shooting has set for the flights from now on (its finest when none).
  [[nodiscard]] shooting::Precision precision() const {
    if (shadow_active()) return {kOdeTol, kShadowCoarsestOdeTol, kShadowTolerancePerResidual, kShadowJacobianStep};
    return {kOdeTol, kCoarsestOdeTol, kTolerancePerResidual, kJacobianStep};
  }
  void set_tolerance(std::optional<double> tolerance) { tolerance_ = tolerance; }
  [[nodiscard]] double tolerance() const { return tolerance_.value_or(precision().finest); }
  [[nodiscard]] const Homotopy& homotopy() const { return homotopy_; }
  // Whether two homotopies give the same right-hand side: the scale of a force not modelled is
  // moot, and the eccentricity's acts only through the initial state.
  [[nodiscard]] bool same_dynamics(const Homotopy& a, const Homotopy& b) const {
    return (!options_.j2 || a.j2_scale == b.j2_scale) &&
           (!options_.earth_shadow || a.shadow_scale == b.shadow_scale);
  }
  [[nodiscard]] bool shadow_active() const { return options_.earth_shadow && homotopy_.shadow_scale > 0.0; }
  [[nodiscard]] double t_ref() const { return t_ref_; }
  [[nodiscard]] double a_target() const { return a_target_; }
  [[nodiscard]] double v_target() const { return v_target_; }
  [[nodiscard]] std::optional<double> exhaust_kmps() const { return exhaust_kmps_; }
  [[nodiscard]] long rhs_evaluations() const { return rhs_evaluations_; }
  [[nodiscard]] long rhs_budget() const { return options_.max_rhs_evaluations; }

  [[nodiscard]] Equinoctial start_elements() const {
    const double rp = start_.perigee_radius_km;
    double ra = start_.apogee_radius_km;
    double a = 0.5 * (rp + ra);
    double e = homotopy_.eccentricity_scale * (ra - rp) / (ra + rp);
    if (homotopy_.eccentricity_path == EccentricityPath::kFromPerigee) {
      ra = rp + homotopy_.eccentricity_scale * (ra - rp);
      a = 0.5 * (rp + ra);
      e = (ra - rp) / (ra + rp);
    }
    const double raan = start_.raan_deg * kRadPerDeg;
    const double varpi = raan + start_.argument_of_perigee_deg * kRadPerDeg;
    const double rho = std::tan(0.5 * homotopy_.inclination_deg.value_or(start_.inclination_deg) * kRadPerDeg);
    return {a, e * std::sin(varpi), e * std::cos(varpi), rho * std::sin(raan), rho * std::cos(raan), 0.0};
  }

  [[nodiscard]] State initial_state(const Eigen::Matrix<double, 5, 1>& costates, double mass_costate) const {
    const Equinoctial el = start_elements();
    State y = State::Zero();
    y << el.a_km / a_target_, el.h, el.k, el.p, el.q, 1.0, costates, mass_costate, 0.0, 0.0, 0.0;
    return y;
  }

  // The averaged right-hand side in τ. Leaves `domain_error_` set (and the state frozen) when
  // the trial orbit leaves the physical domain.
  void operator()(const State& y, State& dy, double tau) {
    ++rhs_evaluations_;
    evaluate(y, dy, tau);
  }
  // Out of work budget, or stopped by the caller: every loop of the solve ends on this.
  [[nodiscard]] bool over_budget() const {
    return stopped_ || rhs_evaluations_ > options_.max_rhs_evaluations;
  }
  [[nodiscard]] bool stopped() const { return stopped_; }
  void operator()(const OdeState& y, OdeState& dy, double tau) {
    ++rhs_evaluations_;
    evaluate(Eigen::Map<const State>(y.data()), Eigen::Map<State>(dy.data()), tau);
  }

 private:
  void evaluate(const Eigen::Ref<const State>& y, Eigen::Ref<State> dy, double tau) {
    dy.setZero();
    const Equinoctial el{y[0] * a_target_, y[1], y[2], y[3], y[4], 0.0};
    const double e = std::hypot(el.h, el.k);
    if (!(el.a_km > 0.0) || !(e < kMaxEccentricity) || !(el.a_km * (1.0 - e) > kMinPerigeeKm) ||
        !(y[5] > 0.0) || !y.allFinite()) {
      domain_error_ = true;
      return;
    }
    AveragingOptions avg;
    avg.quadrature_nodes = options_.quadrature_nodes;
    avg.j2 = options_.j2 && homotopy_.j2_scale > 0.0;
    avg.j2_scale = homotopy_.j2_scale;
    avg.earth_shadow = shadow_active();
    if (avg.earth_shadow) {
      avg.shadow_radius_km = homotopy_.shadow_scale * kEarthEquatorialRadiusKm;
      avg.sun_angular_radius_rad = homotopy_.shadow_scale * kSunAngularRadiusRad;
      avg.sun_direction = sun_direction_eme2000(options_.epoch_days_since_j2000_tt + tau * t_ref_ / kSecondsPerDay);
    }
    SlowVector lambda = y.segment<5>(6);
    lambda(0) /= a_target_;
    const double eta = y[5];
    const double f = f0_ / eta;
    const OptimalAveragedRates r = optimal_averaged_rates(el, lambda, f, avg);
    dy.segment<5>(0) = t_ref_ * r.elements_per_s;
    dy[0] /= a_target_;
    const double mass_flow = exhaust_kmps_ ? f0_ / *exhaust_kmps_ : 0.0;  // −η̇ per lit second
    dy[5] = -t_ref_ * mass_flow * r.lit_fraction;
    SlowVector grad = r.hamiltonian_gradient - y[11] * mass_flow * r.lit_fraction_gradient;
    grad(0) *= a_target_;
    dy.segment<5>(6) = -t_ref_ * grad;
    dy[11] = t_ref_ * f0_ * r.primer / (eta * eta);
    dy[12] = t_ref_ * f * r.lit_fraction / v_target_;
    // Σ weights is 1 to rounding on a fully lit revolution: no eclipse time from it.
    dy[13] = avg.earth_shadow ? std::max(0.0, 1.0 - r.lit_fraction) : 0.0;
    dy[14] = t_ref_ * mean_motion_rad_per_s(el.a_km) / (2.0 * kPi);
  }

 public:

  struct Flight {
    State end;
    bool ok;
  };

  // Integrates from τ = 0 to tau_f; `observe(tau, y)` sees the start and every step's end.
  template <class Observer>
  Flight fly(const State& y0, double tau_f, Observer&& observe) {
    domain_error_ = false;
    ++trajectories_;
    observe(0.0, y0);
    if (!(tau_f > 0.0)) return {y0, false};
    OdeState y{};
    std::copy(y0.begin(), y0.end(), y.begin());
    auto stepper = ode::make_dense_dopri5<OdeState>(tolerance(), tolerance());
    auto rhs = [this](const OdeState& x, OdeState& dx, double t) { (*this)(x, dx, t); };
    stepper.initialize(y, 0.0, tau_f * 1e-3);
    while (stepper.current_time() < tau_f) {
      stepper.do_step(rhs);
      if (cancelled_ && ++steps_since_poll_ >= kCancelPollSteps) {
        steps_since_poll_ = 0;
        stopped_ = cancelled_();
      }
      if (domain_error_ || over_budget()) return {to_state(stepper.current_state()), false};
      if (stepper.current_time() >= tau_f) {
        stepper.calc_state(tau_f, y);
        observe(tau_f, to_state(y));
        return {to_state(y), true};
      }
      observe(stepper.current_time(), to_state(stepper.current_state()));
    }
    return {to_state(stepper.current_state()), !domain_error_};
  }
  // The states at every step of the last flight flown by `fly(y0, tau_f)`, the start and end
  // included: the shooting's last flight is its converged one, which `finish` then need not fly
  // again to sample it.
  struct Samples {
    Homotopy homotopy;
    double tolerance = 0.0;
    State y0 = State::Zero();
    double tau_f = 0.0;
    bool ok = false;
    std::vector<double> tau;
    std::vector<State> states;
  };
  Flight fly(const State& y0, double tau_f) {
    last_.homotopy = homotopy_;
    last_.tolerance = tolerance();
    last_.y0 = y0;
    last_.tau_f = tau_f;
    last_.tau.clear();
    last_.states.clear();
    const Flight flight = fly(y0, tau_f, [this](double t, const State& y) {
      last_.tau.push_back(t);
      last_.states.push_back(y);
    });
    last_.ok = flight.ok;
    return flight;
  }
  [[nodiscard]] const Samples& last_flight() const { return last_; }
  [[nodiscard]] int trajectories() const { return trajectories_; }

 private:
  EllipticalStartOrbit start_;
  AveragedTransferOptions options_;
  Homotopy homotopy_;
  std::optional<double> tolerance_;
  double a_target_ = 0.0;
  double v_target_ = 0.0;
  double f0_ = 0.0;
  double t_ref_ = 0.0;
  std::optional<double> exhaust_kmps_;
  const CancelCheck& cancelled_;
  bool stopped_ = false;
  int steps_since_poll_ = 0;
  bool domain_error_ = false;
  long rhs_evaluations_ = 0;
  int trajectories_ = 0;
  Samples last_;
};

// Shooting unknowns: λ_x(0) (5), τ_f, λ_η(0) (with shadow only).
using Unknowns = Eigen::VectorXd;

using ShootingResult = shooting::Result;

// Residuals: a/a_T − 1, h, k, p, q at τ_f, |λ_x(0)|² − 1 and, with shadow, λ_η(τ_f).
void shooting_residual(Problem& problem, const Eigen::VectorXd& x, double tolerance, Eigen::VectorXd& out) {
  const bool with_mass_costate = x.size() == 7;
  problem.set_tolerance(tolerance);
  out.resize(x.size());
  const double mass_costate = with_mass_costate ? x[6] : 0.0;
  const Problem::Flight flight = problem.fly(problem.initial_state(x.head<5>(), mass_costate), x[5]);
  if (!flight.ok) {
    out.setConstant(kFailedResidual);
    return;
  }
  const State& y = flight.end;
  out[0] = y[0] - 1.0;
  out.segment<4>(1) = y.segment<4>(1);
  out[5] = x.head<5>().squaredNorm() - 1.0;
  if (with_mass_costate) out[6] = y[11];
}

ShootingResult shoot(Problem& problem, Eigen::VectorXd& z, const shooting::Precision& precision,
                     std::function<Eigen::MatrixXd()> first_jacobian = nullptr) {
  auto residual = [&problem](const Eigen::VectorXd& x, double tolerance, Eigen::VectorXd& out) {
    shooting_residual(problem, x, tolerance, out);
  };
  const double goal = problem.shadow_active() ? kShadowShootingTol : kShootingTol;
  const ShootingResult result = shooting::solve(residual, precision, z, 1e-12, kMaxTrajectoriesPerSolve, goal,
                         [&] { return problem.over_budget(); }, std::move(first_jacobian));
  problem.set_tolerance(std::nullopt);
  return result;
}

// The shooting Jacobian at z (7 unknowns, the last λ_η(0)) of the same problem without the shadow, for a shadow
// solve's first step: its trajectories cost ~1/15 of the shadow's, whose steps shrink at the
// eclipse seasons' edges (see the header) and whose right-hand sides have the shadow's arcs to
// find and integrate, and the shadow moves it by about the eclipse fraction, which Powell's
// Broyden updates absorb. Measured on the bench's GTO with shadow and J2 (with the cylindrical
// shadow of before): 45,512 right-hand sides instead of 64,886, the same Δv.
std::function<Eigen::MatrixXd()> shadowless_jacobian(Problem& problem, const Unknowns& z) {
  return [&problem, z] {
    const Homotopy homotopy = problem.homotopy();
    Homotopy shadowless = homotopy;
    shadowless.shadow_scale = 0.0;
    problem.set_homotopy(shadowless);
    // Without the shadow λ_η(0) acts on nothing but λ_η(τ_f), one for one: its column is the
    // last unit vector, and only the other six are differenced.
    const Eigen::Index n = z.size();
    Eigen::MatrixXd differenced;
    shooting::forward_difference_jacobian(
        [&problem, &z, n](const Eigen::VectorXd& head, Eigen::VectorXd& out) {
          Eigen::VectorXd x(n);
          x << head, z[n - 1];
          shooting_residual(problem, x, problem.precision().coarsest, out);
        },
        z.head(n - 1), problem.precision().step_at(problem.precision().coarsest), differenced);
    problem.set_homotopy(homotopy);
    problem.set_tolerance(std::nullopt);
    Eigen::MatrixXd jacobian(n, n);
    jacobian << differenced, Eigen::VectorXd::Unit(n, n - 1);
    return jacobian;
  };
}

// Continuation of `z` in one homotopy parameter from its current value to 1; the first shot
// starts from `first_jacobian` when given (shooting::solve).
template <class Set>
bool continue_to_one(Problem& problem, Unknowns& z, Homotopy& homotopy, Set&& set, int& steps,
                     double& last_residual, std::function<Eigen::MatrixXd()> first_jacobian = nullptr) {
  double s = 0.0;
  double step = kFirstStep;
  Unknowns z_prev = z;
  double s_prev = s;
  bool have_prev = false;
  while (s < 1.0) {
    const double s_next = std::min(1.0, s + step);
    Unknowns trial = z;
    if (have_prev) trial += (z - z_prev) * ((s_next - s) / (s - s_prev));
    set(homotopy, s_next);
    problem.set_homotopy(homotopy);
    const ShootingResult result = shoot(problem, trial, problem.precision(), std::exchange(first_jacobian, nullptr));
    ++steps;
    last_residual = result.residual;
    if (problem.over_budget()) return false;
    if (result.converged) {
      z_prev = z;
      s_prev = s;
      have_prev = true;
      z = trial;
      s = s_next;
      step *= kStepGrowth;
    } else {
      // Half the step that failed: after a growth the step can reach past 1, and half of it
      // would try the same s_next again.
      step = 0.5 * (s_next - s);
      if (step < kMinStep) {
        set(homotopy, s);
        problem.set_homotopy(homotopy);
        return false;
      }
    }
  }
  return true;
}

Error over_budget(const Problem& problem) {
  if (problem.stopped()) return Error{ErrorCode::kCancelled, "averaged minimum time: cancelled", {}};
  return Error{ErrorCode::kBudgetExceeded,
               "averaged minimum time: the work budget of " + std::to_string(problem.rhs_budget()) +
                   " averaged right-hand sides ran out (after " + std::to_string(problem.trajectories()) +
                   " trial trajectories)",
               {}};
}

Error not_converged(const Problem& problem, const std::string& stage, double residual) {
  if (problem.over_budget()) return over_budget(problem);
  return Error{ErrorCode::kNotConverged,
               "averaged minimum time: the shooting did not converge " + stage +
                   " (largest residual " + format_number(residual) + ")",
               {}};
}

Expected<int> validate(const EllipticalStartOrbit& start, const AveragedTransferOptions& options) {
  auto finite = [](double x) { return std::isfinite(x); };
  if (!finite(start.perigee_radius_km) || start.perigee_radius_km < kMinimumOrbitRadiusKm) {
    return invalid_argument("initial_elliptical_orbit.perigee_radius_km",
                            "must be finite and at least " + format_number(kMinimumOrbitRadiusKm) + " km");
  }
  if (!finite(start.apogee_radius_km) || start.apogee_radius_km < start.perigee_radius_km) {
    return invalid_argument("initial_elliptical_orbit.apogee_radius_km", "must be finite and at least the perigee radius");
  }
  if (!finite(start.inclination_deg) || start.inclination_deg < 0.0 || start.inclination_deg >= 180.0) {
    return invalid_argument("initial_elliptical_orbit.inclination_deg", "must be in [0, 180)");
  }
  if (!finite(start.raan_deg)) return invalid_argument("initial_elliptical_orbit.raan_deg", "must be finite");
  if (!finite(start.argument_of_perigee_deg)) {
    return invalid_argument("initial_elliptical_orbit.argument_of_perigee_deg", "must be finite");
  }
  if (!finite(options.target_radius_km) || options.target_radius_km < kMinimumOrbitRadiusKm) {
    return invalid_argument("target_orbit.radius_km", "must be finite and at least " + format_number(kMinimumOrbitRadiusKm) + " km");
  }
  if (!(options.thrust_to_mass_n_per_kg > 0.0) || options.thrust_to_mass_n_per_kg > kMaxThrustToMassNPerKg) {
    return invalid_argument("thrust_to_mass_n_per_kg", "the averaged model needs (0, " + format_number(kMaxThrustToMassNPerKg) + "] N/kg");
  }
  if (options.specific_impulse_s && !(*options.specific_impulse_s > 0.0 && finite(*options.specific_impulse_s))) {
    return invalid_argument("specific_impulse_s", "must be positive and finite");
  }
  if (options.quadrature_nodes < 1 || options.quadrature_nodes > kMaxQuadratureNodes) {
    return invalid_argument("quadrature_nodes", "must be in [1, " + std::to_string(kMaxQuadratureNodes) + "]");
  }
  if (!finite(options.epoch_days_since_j2000_tt)) return invalid_argument("epoch", "must be finite");
  if (options.max_rhs_evaluations < 1) return invalid_argument("max_rhs_evaluations", "must be positive");
  return 0;
}

// The circular averaged optimum at the start's semi-major axis and inclination, as costates of
// the element formulation, and its transfer time.
Expected<Unknowns> circular_guess(const Problem& problem, const EllipticalStartOrbit& start,
                                  const AveragedTransferOptions& options) {
  const Equinoctial el = problem.start_elements();
  const auto circular = averaged_minimum_time(CircularOrbit{el.a_km, start.inclination_deg},
                                              CircularOrbit{options.target_radius_km, 0.0});
  if (!circular) return circular.error();
  const double gain = circular->yaw_gain.front();
  if (!std::isfinite(gain)) {
    return Error{ErrorCode::kNotConverged,
                 "averaged minimum time: the circular start's optimum begins with pure normal thrust; no costate guess",
                 {}};
  }
  // λ_a = ±1/(2 a k) and λ_ρ = −2/(1 + ρ²) (λ_i = −1, ρ = tan(i/2)), all times k ≥ 0, so that
  // a coplanar start (k = 0) is the pure along-track costate. λ_a's sign is the in-plane
  // thrust's, prograde where the circular speed falls at first (raising), retrograde where it
  // rises (lowering, as from a start whose a is above the target's).
  const std::vector<double>& speed = circular->speed_kmps;
  const double in_plane_sign = speed.size() > 1 && speed[1] > speed[0] ? -1.0 : 1.0;
  const double rho2 = el.p * el.p + el.q * el.q;
  const double raan = start.raan_deg * kRadPerDeg;
  Eigen::Matrix<double, 5, 1> lambda;
  lambda << in_plane_sign * problem.a_target() / (2.0 * el.a_km), 0.0, 0.0, -2.0 * gain * std::sin(raan) / (1.0 + rho2),
      -2.0 * gain * std::cos(raan) / (1.0 + rho2);
  lambda.normalize();
  const double dv_kmps = circular->delta_v_mps * 1e-3;
  const std::optional<double> c = problem.exhaust_kmps();
  // f = f0/η with η = 1 − f0 t/c: Δv = c ln(1/η), so t = c (1 − e^{−Δv/c}) / f0.
  const double tau_f = (c ? *c * (1.0 - std::exp(-dv_kmps / *c)) : dv_kmps) / problem.v_target();
  Unknowns z(6);
  z << lambda, tau_f;
  return z;
}

// The flight of the current problem from y0 to τ_f, `sample(τ, y)` at every step's end: the
// last one flown when it is that flight (the shooting's last flight is its converged one), else
// flown now. Without the shadow λ_η acts on nothing (its own rate is the primer's), so a flight
// from another λ_η(0) is this one with λ_η moved by a constant. False when it left the domain.
template <class Sample>
bool fly_or_reuse(Problem& problem, const State& y0, double tau_f, Sample&& sample) {
  const Problem::Samples& last = problem.last_flight();
  State shift = State::Zero();
  if (!problem.shadow_active()) shift[11] = y0[11] - last.y0[11];
  if (problem.same_dynamics(last.homotopy, problem.homotopy()) && last.ok &&
      last.tolerance == problem.precision().finest && last.tau_f == tau_f && last.y0 + shift == y0) {
    for (std::size_t j = 0; j < last.tau.size(); ++j) sample(last.tau[j], last.states[j] + shift);
    return true;
  }
  return problem.fly(y0, tau_f, sample).ok;
}

// The solution sampled at every step. Without the shadow (6 unknowns) λ_η(0) is the one that
// makes λ_η(τ_f) = 0, the free final mass's transversality condition.
Expected<AveragedTransfer> finish(Problem& problem, const Unknowns& z, int steps) {
  const bool with_mass_costate = z.size() == 7;
  std::vector<double> tau;
  std::vector<State> states;
  const State y0 = problem.initial_state(z.head<5>(), with_mass_costate ? z[6] : 0.0);
  if (!fly_or_reuse(problem, y0, z[5], [&](double t, const State& y) {
        tau.push_back(t);
        states.push_back(y);
      })) {
    return not_converged(problem, "on the final flight (left the physical domain)", kFailedResidual);
  }
  if (!with_mass_costate) {
    const double shift = -states.back()[11];
    for (State& y : states) y[11] += shift;
  }
  const double mass_costate = states.front()[11];
  std::vector<State> rates(states.size());
  for (std::size_t j = 0; j < states.size(); ++j) problem(states[j], rates[j], tau[j]);

  AveragedTransfer out;
  const State& end = states.back();
  out.time_s = z[5] * problem.t_ref();
  out.final_mass_ratio = end[5];
  const std::optional<double> c = problem.exhaust_kmps();
  out.delta_v_mps = 1000.0 * (c ? *c * std::log(1.0 / end[5]) : end[12] * problem.v_target());
  out.revolutions = end[14];
  out.eclipse_time_s = end[13] * problem.t_ref();
  out.final_elements = {end[0] * problem.a_target(), end[1], end[2], end[3], end[4], 0.0};
  out.final_raan_deg = std::atan2(end[3], end[4]) * kDegPerRad;
  out.initial_costates << z.head<5>(), mass_costate;
  out.rhs_evaluations = problem.rhs_evaluations();
  out.trajectories = problem.trajectories();
  out.continuation_steps = steps;
  out.shooting_unknowns = z;
  out.trajectory = AveragedTrajectory({problem.a_target(), problem.t_ref(), problem.v_target()},
                                      std::move(tau), std::move(states), std::move(rates));
  return out;
}

}  // namespace

AveragedTrajectory::AveragedTrajectory(Scales scales, std::vector<double> tau,
                                       std::vector<State> states, std::vector<State> rates)
    : scales_(scales), tau_(std::move(tau)), states_(std::move(states)), rates_(std::move(rates)) {}

double AveragedTrajectory::duration_s() const {
  return tau_.empty() ? 0.0 : tau_.back() * scales_.time_s;
}

AveragedPoint AveragedTrajectory::point_of(const State& y, double tau) const {
  AveragedPoint pt;
  pt.time_s = tau * scales_.time_s;
  pt.elements = {y[0] * scales_.target_radius_km, y[1], y[2], y[3], y[4], 0.0};
  pt.mass_ratio = y[5];
  pt.costates = y.segment<5>(6);
  pt.costates(0) /= scales_.target_radius_km;
  pt.mass_costate = y[11];
  pt.delta_v_mps = 1000.0 * y[12] * scales_.speed_kmps;
  pt.eclipse_time_s = y[13] * scales_.time_s;
  pt.revolutions = y[14];
  return pt;
}

AveragedPoint AveragedTrajectory::sample(std::size_t index) const {
  return point_of(states_.at(index), tau_.at(index));
}

AveragedPoint AveragedTrajectory::at(double time_s) const {
  if (tau_.empty()) return {};
  const double tau = std::clamp(time_s / scales_.time_s, tau_.front(), tau_.back());
  return point_of(cubic_hermite(tau_, states_, rates_, tau), tau);
}

std::optional<Vector3> AveragedTrajectory::steering_rtn(const Equinoctial& osculating,
                                                        double time_s) const {
  const AveragedPoint pt = at(time_s);
  return optimal_direction_rtn(osculating, eccentric_longitude_rad(osculating), pt.costates);
}

namespace {

// Shoots the full problem from a solved transfer's unknowns; false when it does not converge.
bool shoot_from_warm_start(Problem& problem, const Eigen::VectorXd& warm, bool with_shadow,
                           Unknowns& z) {
  if (warm.size() != (with_shadow ? 7 : 6) || !warm.allFinite()) return false;
  Homotopy full;
  full.eccentricity_scale = 1.0;
  full.j2_scale = 1.0;
  full.shadow_scale = 1.0;
  problem.set_homotopy(full);
  z = warm;
  // At the finest tolerance from the first flight: a solved transfer's unknowns are within the
  // goal of the root, or (the shadow's, from another level) next to it.
  const shooting::Precision precision = problem.precision().at_finest();
  if (with_shadow) return shoot(problem, z, precision, shadowless_jacobian(problem, z)).converged;
  return shoot(problem, z, precision).converged;
}

}  // namespace

Expected<AveragedTransfer> solve_averaged_minimum_time(const EllipticalStartOrbit& start,
                                                       const AveragedTransferOptions& options,
                                                       const CancelCheck& cancelled) {
  if (auto valid = validate(start, options); !valid) return valid.error();
  Problem problem(start, options, cancelled);
  Unknowns z;
  if (options.warm_start && shoot_from_warm_start(problem, *options.warm_start, options.earth_shadow, z)) {
    return finish(problem, z, 1);
  }
  if (problem.stopped()) return over_budget(problem);
  Homotopy homotopy;
  problem.set_homotopy(homotopy);
  auto guess = circular_guess(problem, start, options);
  if (!guess) return guess.error();
  const Unknowns guess_z = std::move(guess).value();
  z = guess_z;
  int steps = 0;
  double residual = 0.0;

  const double e_start = (start.apogee_radius_km - start.perigee_radius_km) /
                         (start.apogee_radius_km + start.perigee_radius_km);
  auto eccentricity_continuation = [&] {
    return continue_to_one(problem, z, homotopy, [](Homotopy& h, double s) { h.eccentricity_scale = s; }, steps,
                           residual);
  };
  // The circular optimum is exact for the circular start, so the continuation first starts from
  // it unshot (saving a Jacobian), with J2 already on: J2 moves the solution by less than the
  // eccentricity's continuation does, and a stage of its own costs a Jacobian and its steps
  // (measured on the bench's GTO with shadow and J2: 53 trajectories instead of 62, 35,237
  // right-hand sides instead of 38,229, the same Δv). Only if that fails is the circular
  // start shot first, two-body, and J2 then continued on its own.
  if (options.j2) homotopy.j2_scale = 1.0;
  problem.set_homotopy(homotopy);
  bool reached = e_start > 0.0 && eccentricity_continuation();
  // Else from the circular start shot two-body, and where the eccentricity's continuation from
  // it fails, from the circular orbit at the start's perigee radius with the apogee raised to
  // the start's (measured over BM_StartGrid: the coplanar 10,000 × 60,000 km starts, whose
  // circular start of the same a is 786 km below GEO, fail at the first step of the first path).
  std::optional<Error> failure;
  for (const EccentricityPath path : {EccentricityPath::kAboutSemiMajorAxis, EccentricityPath::kFromPerigee}) {
    if (reached || problem.over_budget()) break;
    if (path == EccentricityPath::kFromPerigee && e_start == 0.0) break;  // the same circle
    homotopy = Homotopy{};
    homotopy.eccentricity_path = path;
    // A circular start's two-body optimum is its J2 optimum too. The target is equatorial, so the
    // problem is symmetric about the pole: on the two-body extremal λ_(p,q) ∥ (p, q) and
    // λ_h = λ_k = h = k = 0, where J2's secular terms in the Hamiltonian, Ω̇ (λ_p q − λ_q p) and
    // ϖ̇ (λ_h k − λ_k h), vanish with their derivatives in a and i, and what is left of them
    // turns the costates with the node. So J2 is on from this shot (at the finest tolerance, one
    // flight when it holds) rather than continued in after it, which differences a Jacobian of J2
    // flights to find the same unknowns. Measured (LEO 7000 km, 28.5°, 1e-4 N/kg, Isp 1000 s,
    // J2): one flight of 1,206 right-hand sides instead of 15 of 10,112, the same Δv to 1e-3 m/s.
    if (e_start == 0.0 && options.j2) homotopy.j2_scale = 1.0;
    problem.set_homotopy(homotopy);
    if (path == EccentricityPath::kAboutSemiMajorAxis) {
      z = guess_z;
    } else {
      auto perigee_guess = circular_guess(problem, start, options);
      if (!perigee_guess) break;
      z = std::move(perigee_guess).value();
    }
    // At the finest tolerance throughout: the guess is the circular start's own optimum.
    const ShootingResult circular = shoot(problem, z, problem.precision().at_finest());
    ++steps;
    if (!circular.converged) {
      if (!failure) failure = not_converged(problem, "for the circular start", circular.residual);
      continue;
    }
    reached = e_start == 0.0 || eccentricity_continuation();
    if (!reached && !failure) {
      failure = not_converged(problem, "in the continuation from the circular start to e = " + format_number(e_start) +
                                  " (reached e = " + format_number(homotopy.eccentricity_scale * e_start) + ")",
                              residual);
    }
  }
  if (reached) {
    homotopy.eccentricity_scale = 1.0;
    problem.set_homotopy(homotopy);
    if (options.j2 && homotopy.j2_scale < 1.0 &&
        !continue_to_one(problem, z, homotopy, [](Homotopy& h, double s) { h.j2_scale = s; }, steps, residual)) {
      reached = false;
      failure = not_converged(
          problem, "in the continuation on J2 (reached " + format_number(homotopy.j2_scale) + " of it)", residual);
    }
  }
  // Last, from the same start at half its inclination (J2 on, if asked), continued in the
  // inclination. Measured over BM_StartGrid: of its 8 failures, the 6 10,000 × 35,786 km starts
  // at 51.6° and 63.4° (stalled in e's continuation on both paths) now solve, in ~500k
  // right-hand sides each, most of it spent on the paths that failed first; the 250 and
  // 1,000 km perigees at 51.6°, ω = 90°, with J2 (stalled in J2's) still fail.
  if (!reached && !problem.over_budget() && start.inclination_deg > 0.0) {
    const double low_deg = 0.5 * start.inclination_deg;
    homotopy = Homotopy{};
    homotopy.j2_scale = options.j2 ? 1.0 : 0.0;
    homotopy.inclination_deg = low_deg;
    problem.set_homotopy(homotopy);
    EllipticalStartOrbit low = start;
    low.inclination_deg = low_deg;
    std::string outcome = "no circular guess there";
    if (auto low_guess = circular_guess(problem, low, options)) {
      z = std::move(low_guess).value();
      const bool low_solved = e_start == 0.0 || eccentricity_continuation();
      reached = low_solved &&
                continue_to_one(
                    problem, z, homotopy,
                    [&](Homotopy& h, double s) { h.inclination_deg = low_deg + s * (start.inclination_deg - low_deg); },
                    steps, residual);
      outcome = low_solved ? "reached " + format_number(homotopy.inclination_deg.value_or(low_deg)) + " deg"
                           : "its continuation in e reached e = " +
                                 format_number(homotopy.eccentricity_scale * e_start);
    }
    if (!reached && failure) {
      failure->message += "; nor from the start at " + format_number(low_deg) +
                          " deg continued in the inclination (" + outcome + ")";
    }
  }
  if (!reached) return failure ? *failure : over_budget(problem);
  homotopy.eccentricity_scale = 1.0;
  homotopy.j2_scale = 1.0;
  homotopy.inclination_deg.reset();
  problem.set_homotopy(homotopy);

  if (options.earth_shadow) {
    // λ_η(0) that makes λ_η(τ_f) = 0 on the shadowless solution.
    double lambda_eta_end = 0.0;
    if (!fly_or_reuse(problem, problem.initial_state(z.head<5>(), 0.0), z[5],
                      [&](double, const State& y) { lambda_eta_end = y[11]; })) {
      return not_converged(problem, "on the shadowless solution's flight", kFailedResidual);
    }
    Unknowns z7(7);
    z7 << z, -lambda_eta_end;
    z = z7;
    if (!continue_to_one(problem, z, homotopy, [](Homotopy& h, double s) { h.shadow_scale = s; }, steps,
                         residual, shadowless_jacobian(problem, z))) {
      return not_converged(problem, "in the continuation on the shadow radius (reached " +
                               format_number(homotopy.shadow_scale) + " of the Earth's)",
                           residual);
    }
  }
  homotopy.shadow_scale = 1.0;
  problem.set_homotopy(homotopy);

  return finish(problem, z, steps);
}

}  // namespace apsis
