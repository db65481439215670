// Indirect minimum time on the osculating Gauss equations (indirect_minimum_time.hpp).
//
// Scaled units: length a_T (target radius), speed V_T = √(μ/a_T), so μ = 1 and the time unit
// is 1/n_T; the independent variable is τ = ε0·t with ε0 = (T/m0)/(μ/a_T²), so that a LEO–GEO
// transfer lasts τ ≈ Δv/V_T ≈ 0.6 at every thrust level and the continuation's unknowns stay
// O(1). Mass ratio η(τ) = 1 − τ V_T/c (thrust all the way).
//
// State x = (p, f, g, h, k, L), costates λ (6). With B(x) the Gauss matrix (RTN columns),
//   dx/dτ = B (u/η + a_J2/ε0) + e_L n_L(x)/ε0,   H = |Bᵀλ|/η + λᵀB a_J2/ε0 + λ_L n_L/ε0,
//   u = Bᵀλ/|Bᵀλ| (H is maximal), dλ/dτ = −∂H/∂x (forward-mode AD over H).
//
// Shooting (Powell's hybrid method, forward-difference Jacobian): the costates are defined up
// to a positive scale (the free final time's H(τ_f) = λ0 > 0 then holds for some multiplier),
// fixed by λ_p(0) = ±1 (+1 raising: thrust along the flight direction raises p); unknowns
// λ_f, λ_g, λ_h, λ_k (0), λ_L(0)/ε0 and τ_f; residuals p − 1, f, g, the plane (h, k = 0 for
// an equatorial target; else h² + k² = tan²(i_T/2) with the free node's transversality
// λ_h k − λ_k h = 0) and λ_L(τ_f) = 0 (the final longitude is free). Coplanar: λ_h, λ_k stay
// 0 and the plane's rows and unknowns drop. Fixing λ_p, not |λ| = 1, keeps the solver off the
// λ → −λ flip (measured: with the norm as a residual it wandered there coplanar at 0.03 N/kg).
//
// Continuation: from the circular averaged optimum (tan β = k cos u: λ_a = 1/(2a), λ_i = ∓k,
// λ_f = λ_g = λ_L = 0) at the requested level and at each of kIndirectContinuationStartsNPerKg
// below it, then up in ln(T/m0) by steps that double on success and halve on failure, each
// from a secant or a co-rotating prediction (ContinuationPoint); the fastest extremal wins.
#include "apsis/indirect_minimum_time.hpp"

#include <algorithm>
#include <array>
#include <boost/numeric/odeint.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <Eigen/Geometry>
#include <unsupported/Eigen/AutoDiff>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "format_number.hpp"
#include "shooting.hpp"

namespace apsis {

namespace {

namespace odeint = boost::numeric::odeint;

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Ad = Eigen::AutoDiffScalar<Vec6>;
using OdeState = std::array<double, 12>;

// The ODE's tolerance on the O(1) scaled state. The Jacobian's steps (kJacobianStep) see its
// noise as ~kOdeTol/kJacobianStep = 1e-3 of a column, which Powell's Broyden updates absorb.
// Measured against 1e-11: the same extremals to the m/s at 0.015–0.2 N/kg, 35 % less work.
constexpr double kOdeTol = 1e-10;
constexpr double kJacobianStep = 1e-7;
// Converged when every residual is below this: a and e within 1e-9, i within 1e-9 rad.
constexpr double kShootingTol = 1e-9;
constexpr int kMaxEvaluationsPerSolve = 80;
// Continuation in ln(T/m0): first step (a doubling), smallest, growth after a success.
constexpr double kLn2 = 0.69314718055994531;
constexpr double kFirstLogStep = kLn2;
constexpr double kMinLogStep = kLn2 / 64.0;
constexpr double kLogStepGrowth = 2.0;
// A trial costate that takes the orbit where the elements fail has left their domain: the
// flight stops, the residual is capped. That is p below kMinSemilatusRatio target radii (an
// orbit nearly rectilinear through the centre: measured, a coplanar trial at 0.2 N/kg reached
// p = 1e-9 with e → 1 and took 4 million steps), w = p/r → 0 (the radius beyond
// kMaxRadiusRatio target radii), or more than kMaxStepsPerTrajectory steps (the longest
// trajectory of a solve at 0.01 N/kg takes 2253). Trial orbits may pass through the Earth (a
// point mass to the dynamics: cutting them off there would give Powell's method a flat residual
// to step on); the solution's own perigee is checked on its final flight.
constexpr double kMinSemilatusRatio = 1e-2;
constexpr double kMaxRadiusRatio = 100.0;
constexpr long kMaxStepsPerTrajectory = 100000;
constexpr double kFailedResidual = 10.0;
constexpr int kCancelPollSteps = 64;

template <class T>
using Mee = Eigen::Matrix<T, 6, 1>;

template <class T>
Eigen::Matrix<T, 6, 3> gauss_matrix(const Mee<T>& x) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T& p = x(0);
  const T& f = x(1);
  const T& g = x(2);
  const T& h = x(3);
  const T& k = x(4);
  const T sl = sin(x(5));
  const T cl = cos(x(5));
  const T w = 1.0 + f * cl + g * sl;
  const T sq = sqrt(p);
  const T s2 = 1.0 + h * h + k * k;
  const T z = h * sl - k * cl;
  Eigen::Matrix<T, 6, 3> b;
  b.setZero();
  b(0, 1) = 2.0 * p * sq / w;
  b(1, 0) = sq * sl;
  b(1, 1) = sq * ((w + 1.0) * cl + f) / w;
  b(1, 2) = -sq * z * g / w;
  b(2, 0) = -sq * cl;
  b(2, 1) = sq * ((w + 1.0) * sl + g) / w;
  b(2, 2) = sq * z * f / w;
  b(3, 2) = sq * s2 * cl / (2.0 * w);
  b(4, 2) = sq * s2 * sl / (2.0 * w);
  b(5, 2) = sq * z / w;
  return b;
}

// dL/dt of the Kepler motion, √(μp)(w/p)².
template <class T>
T kepler_rate(const Mee<T>& x) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T w = 1.0 + x(1) * cos(x(5)) + x(2) * sin(x(5));
  return sqrt(x(0)) * w * w / (x(0) * x(0));
}

// J2 acceleration (RTN) in these units, c = J2 (R_E/a_T)² (Betts, Practical Methods, 2nd ed.,
// eq. 6.56: the zonal gradient resolved on the MEE frame).
template <class T>
Eigen::Matrix<T, 3, 1> j2_acceleration_rtn(const Mee<T>& x, double c) {
  using std::cos;
  using std::sin;
  const T& h = x(3);
  const T& k = x(4);
  const T sl = sin(x(5));
  const T cl = cos(x(5));
  const T w = 1.0 + x(1) * cl + x(2) * sl;
  const T r = x(0) / w;
  const T r4 = r * r * r * r;
  const T s2 = 1.0 + h * h + k * k;
  const T z = h * sl - k * cl;
  Eigen::Matrix<T, 3, 1> a;
  a(0) = -1.5 * c / r4 * (1.0 - 12.0 * z * z / (s2 * s2));
  a(1) = -12.0 * c / r4 * z * (h * cl + k * sl) / (s2 * s2);
  a(2) = -6.0 * c / r4 * (1.0 - h * h - k * k) * z / (s2 * s2);
  return a;
}

Mee<double> mee_of(const Equinoctial& el, double true_longitude_rad, double length_unit_km) {
  const double e2 = el.h * el.h + el.k * el.k;
  Mee<double> x;
  x << el.a_km * (1.0 - e2) / length_unit_km, el.k, el.h, el.q, el.p, true_longitude_rad;
  return x;
}

// λ at true longitude L: F from tan((F − ϖ)/2) = √((1 − e)/(1 + e)) tan((L − ϖ)/2), then
// Kepler's equation.
double mean_longitude_of_true(const Equinoctial& el, double true_longitude_rad) {
  const double e = eccentricity(el);
  const double varpi = longitude_of_perigee_rad(el);
  const double half = 0.5 * wrap_pi(true_longitude_rad - varpi);
  const double eccentric = varpi + 2.0 * std::atan(std::sqrt((1.0 - e) / (1.0 + e)) * std::tan(half));
  return mean_longitude_from_eccentric_rad(el.h, el.k, eccentric);
}

struct Level {
  double epsilon;         // ε0, thrust over gravity at the target radius
  double speed_over_c;    // V_T/c: η = 1 − τ·speed_over_c
  double j2_coefficient;  // J2 (R_E/a_T)²
};

class Problem {
 public:
  Problem(const CircularOrbit& start, const CircularOrbit& target, const IndirectMinimumTimeOptions& options,
          const CancelCheck& cancelled)
      : options_(options), cancelled_(cancelled) {
    a_t_ = target.radius_km;
    v_t_ = std::sqrt(kMuEarthKm3PerS2 / a_t_);
    x0_ << start.radius_km / a_t_, 0.0, 0.0, std::tan(0.5 * start.inclination_deg * kRadPerDeg), 0.0, 0.0;
    rho_target_ = std::tan(0.5 * target.inclination_deg * kRadPerDeg);
    planar_ = start.inclination_deg == target.inclination_deg;
    raising_ = target.radius_km >= start.radius_km ? 1.0 : -1.0;
    equatorial_target_ = target.inclination_deg == 0.0;
  }

  void set_level(double thrust_to_mass_n_per_kg) {
    const double gravity_kmps2 = kMuEarthKm3PerS2 / (a_t_ * a_t_);
    level_.epsilon = thrust_to_mass_n_per_kg * 1e-3 / gravity_kmps2;
    level_.speed_over_c = v_t_ / (kStandardGravityMps2 * 1e-3 * options_.specific_impulse_s);
    const double re = kEarthEquatorialRadiusKm / a_t_;
    level_.j2_coefficient = options_.j2 * re * re;
  }
  [[nodiscard]] bool planar() const { return planar_; }
  [[nodiscard]] double a_target() const { return a_t_; }
  [[nodiscard]] double v_target() const { return v_t_; }
  [[nodiscard]] const Mee<double>& start() const { return x0_; }
  [[nodiscard]] int unknowns() const { return planar_ ? 4 : 6; }
  [[nodiscard]] int trajectories() const { return trajectories_; }
  [[nodiscard]] bool stopped() const { return stopped_; }
  [[nodiscard]] bool over_budget() const { return stopped_ || trajectories_ >= options_.max_trajectories; }
  [[nodiscard]] double mass_ratio(double tau) const { return 1.0 - tau * level_.speed_over_c; }

  // Unknowns z: λ_f, λ_g, [λ_h, λ_k,] λ_L/ε0, τ_f.
  [[nodiscard]] Vec6 costates_of(const Eigen::VectorXd& z) const {
    Vec6 lambda = Vec6::Zero();
    lambda(0) = raising_;
    lambda.segment<2>(1) = z.head<2>();
    if (!planar_) lambda.segment<2>(3) = z.segment<2>(2);
    lambda(5) = z(z.size() - 2) * level_.epsilon;
    return lambda;
  }
  [[nodiscard]] static double final_tau(const Eigen::VectorXd& z) { return z(z.size() - 1); }

  void rhs(const OdeState& y, OdeState& dy, double tau) const {
    Mee<Ad> x;
    for (int i = 0; i < 6; ++i) x(i) = Ad(y[i], 6, i);
    const Eigen::Map<const Vec6> lambda(y.data() + 6);
    const Eigen::Matrix<Ad, 6, 3> b = gauss_matrix(x);
    const Eigen::Matrix<Ad, 3, 1> primer = b.transpose() * lambda.cast<Ad>();
    const Ad primer_norm = primer.norm();
    const double eta = mass_ratio(tau);
    const Ad longitude_rate = kepler_rate(x);
    Ad hamiltonian = primer_norm / eta + lambda(5) * longitude_rate / level_.epsilon;
    Eigen::Matrix<Ad, 3, 1> j2;
    if (level_.j2_coefficient != 0.0) {
      j2 = j2_acceleration_rtn(x, level_.j2_coefficient) / level_.epsilon;
      hamiltonian += primer.dot(j2);
    }
    Eigen::Vector3d accel = Eigen::Vector3d::Zero();
    if (primer_norm.value() > 0.0) {
      for (int i = 0; i < 3; ++i) accel(i) = primer(i).value() / (primer_norm.value() * eta);
    }
    if (level_.j2_coefficient != 0.0) {
      for (int i = 0; i < 3; ++i) accel(i) += j2(i).value();
    }
    for (int i = 0; i < 6; ++i) {
      double rate = 0.0;
      for (int j = 0; j < 3; ++j) rate += b(i, j).value() * accel(j);
      dy[i] = rate;
      dy[6 + i] = -hamiltonian.derivatives()(i);
    }
    dy[5] += longitude_rate.value() / level_.epsilon;
  }

  struct Flight {
    OdeState end{};
    bool ok = false;
  };

  // Integrates from τ = 0 to tau_f; `observe(tau, y)` sees the start and every step's end.
  template <class Observer>
  Flight fly(const Vec6& lambda0, double tau_f, Observer&& observe) {
    ++trajectories_;
    OdeState y{};
    for (int i = 0; i < 6; ++i) {
      y[i] = x0_(i);
      y[6 + i] = lambda0(i);
    }
    observe(0.0, y);
    if (!(tau_f > 0.0) || !(mass_ratio(tau_f) > kMinimumMassRatioForThrust)) return {y, false};
    auto stepper = odeint::make_dense_output(kOdeTol, kOdeTol, odeint::runge_kutta_dopri5<OdeState>());
    auto f = [this](const OdeState& s, OdeState& ds, double t) { rhs(s, ds, t); };
    stepper.initialize(y, 0.0, 1e-4 * tau_f);
    for (long steps = 1; stepper.current_time() < tau_f; ++steps) {
      stepper.do_step(f);
      if (cancelled_ && ++steps_since_poll_ >= kCancelPollSteps) {
        steps_since_poll_ = 0;
        stopped_ = cancelled_();
      }
      const OdeState& s = stepper.current_state();
      const double w = 1.0 + s[1] * std::cos(s[5]) + s[2] * std::sin(s[5]);
      const bool in_domain = std::all_of(s.begin(), s.end(), [](double v) { return std::isfinite(v); }) &&
                             s[0] > kMinSemilatusRatio && w * kMaxRadiusRatio > s[0] &&
                             steps < kMaxStepsPerTrajectory;
      if (!in_domain || stopped_) return {s, false};
      if (stepper.current_time() >= tau_f) {
        stepper.calc_state(tau_f, y);
        observe(tau_f, y);
        return {y, true};
      }
      observe(stepper.current_time(), s);
    }
    return {stepper.current_state(), true};
  }
  Flight fly(const Vec6& lambda0, double tau_f) {
    return fly(lambda0, tau_f, [](double, const OdeState&) {});
  }

  // The shooting residuals at the end of a flight.
  [[nodiscard]] Eigen::VectorXd residual(const Flight& flight) const {
    Eigen::VectorXd out(unknowns());
    if (!flight.ok) {
      out.setConstant(kFailedResidual);
      return out;
    }
    const OdeState& y = flight.end;
    int row = 0;
    out(row++) = y[0] - 1.0;
    out(row++) = y[1];
    out(row++) = y[2];
    if (!planar_) {
      if (equatorial_target_) {
        out(row++) = y[3];
        out(row++) = y[4];
      } else {
        out(row++) = y[3] * y[3] + y[4] * y[4] - rho_target_ * rho_target_;
        out(row++) = y[9] * y[4] - y[10] * y[3];
      }
    }
    out(row++) = y[11] / level_.epsilon;
    return out;
  }

  // η below which the thrust-all-the-way flight is refused (the engine's own floor).
  static constexpr double kMinimumMassRatioForThrust = 0.05;

 private:
  IndirectMinimumTimeOptions options_;
  const CancelCheck& cancelled_;
  Level level_{};
  Mee<double> x0_;
  double a_t_ = 0.0;
  double v_t_ = 0.0;
  double rho_target_ = 0.0;
  bool planar_ = false;
  double raising_ = 1.0;
  bool equatorial_target_ = false;
  bool stopped_ = false;
  int steps_since_poll_ = 0;
  int trajectories_ = 0;
};

using ShootingResult = shooting::Result;

ShootingResult shoot(Problem& problem, Eigen::VectorXd& z) {
  auto residual = [&problem](const Eigen::VectorXd& x, double, Eigen::VectorXd& out) {
    out = problem.residual(problem.fly(problem.costates_of(x), Problem::final_tau(x)));
  };
  // Every flight at kOdeTol. Coarse flights far from the root (shooting::Precision, as the
  // averaged solver has them) made 0.1 N/kg 5.7 times faster to the same extremal, but from the
  // averaged optimum at 2e-3 to 7e-3 N/kg (~100 revolutions, the error there ~1000 times the
  // tolerance) every shot stalled at 1e-5 to 2e-4, where these converge in 20–31 flights.
  constexpr shooting::Precision kPrecision{kOdeTol, kOdeTol, 1.0, kJacobianStep};
  return shooting::solve(residual, kPrecision, z, 1e-13, kMaxEvaluationsPerSolve, kShootingTol,
                         [&] { return problem.over_budget(); });
}

// The circular averaged optimum at the start, as unknowns.
Expected<Eigen::VectorXd> averaged_guess(const Problem& problem, const CircularOrbit& start,
                                         const CircularOrbit& target, double specific_impulse_s) {
  const auto averaged = averaged_minimum_time(start, target);
  if (!averaged) return averaged.error();
  const double gain = averaged->yaw_gain.front();
  if (!std::isfinite(gain)) {
    return Error{ErrorCode::kNotConverged,
                 "indirect minimum time: the averaged optimum begins with pure normal thrust; no costate guess", {}};
  }
  const double rho = problem.start()(3);
  const double a_ratio = problem.start()(0);
  const double plane_sign = target.inclination_deg < start.inclination_deg ? -1.0 : 1.0;
  Eigen::VectorXd z(problem.unknowns());
  z.setZero();
  // λ_h = λ_i di/dh with h = tan(i/2) at Ω = 0 (di/dh = 2/(1 + h²)), over λ_p = 1/(2a).
  if (!problem.planar()) z(2) = plane_sign * gain * 2.0 / (1.0 + rho * rho) * 2.0 * a_ratio;
  const double dv_kmps = averaged->delta_v_mps * 1e-3;
  const double c_kmps = kStandardGravityMps2 * 1e-3 * specific_impulse_s;
  z(z.size() - 1) = c_kmps * (1.0 - std::exp(-dv_kmps / c_kmps)) / problem.v_target();
  return z;
}

// A solved point of the continuation, as its unknowns z and in co-rotating form w. Coplanar,
// the eccentricity costates (λ_f, λ_g) at the start turn with the final true longitude L_f
// (measured at 0.01 N/kg: their angle minus L_f stays within 0.2° while L_f moves by 6 rad), and
// L_f ∝ 1/(T/m0): a 1 % step in thrust turns them by ~2 rad from LEO. The co-rotating predictor
// extrapolates w = (λ_fg turned by −L_f, the other unknowns, L_f·T/m0), whose parts move
// slowly there, and turns λ_fg back. With a plane change the node's costates dominate and the
// plain secant on z does better (measured: from 50° the co-rotating one fails at 0.02 N/kg),
// so each step tries the predictor that served last, then the other.
struct ContinuationPoint {
  double log_level;
  Eigen::VectorXd z;
  Eigen::VectorXd w;
};
enum class Predictor { kSecant, kCorotating };

Eigen::Vector2d turned(const Eigen::Vector2d& v, double angle_rad) {
  return Eigen::Rotation2Dd(angle_rad) * v;
}

ContinuationPoint corotating(Problem& problem, const Eigen::VectorXd& z, double level) {
  const double final_longitude = problem.fly(problem.costates_of(z), Problem::final_tau(z)).end[5];
  Eigen::VectorXd w(z.size() + 1);
  w.head(z.size()) = z;
  w.head<2>() = turned(z.head<2>(), -final_longitude);
  w(z.size()) = final_longitude * level;
  return {std::log(level), z, w};
}

// Unknowns predicted at `level` from the last one or two points (secant in ln T/m0).
Eigen::VectorXd predicted(const std::vector<ContinuationPoint>& path, double level, Predictor predictor) {
  const ContinuationPoint& last = path.back();
  const bool corotating = predictor == Predictor::kCorotating;
  Eigen::VectorXd w = corotating ? last.w : last.z;
  if (path.size() > 1) {
    const ContinuationPoint& before = path[path.size() - 2];
    const double s = (std::log(level) - last.log_level) / (last.log_level - before.log_level);
    w += (corotating ? last.w - before.w : last.z - before.z) * s;
  }
  if (!corotating) return w;
  const Eigen::Index n = w.size() - 1;
  Eigen::VectorXd z = w.head(n);
  z.head<2>() = turned(w.head<2>(), w(n) / level);
  return z;
}

Predictor other(Predictor p) {
  return p == Predictor::kSecant ? Predictor::kCorotating : Predictor::kSecant;
}

Error failure(const Problem& problem, const std::string& what) {
  if (problem.stopped()) return Error{ErrorCode::kCancelled, "indirect minimum time: cancelled", {}};
  if (problem.over_budget()) {
    return Error{ErrorCode::kBudgetExceeded,
                 "indirect minimum time: the budget of " + std::to_string(problem.trajectories()) +
                     " trial trajectories ran out " + what,
                 {}};
  }
  return Error{ErrorCode::kNotConverged, "indirect minimum time: the shooting did not converge " + what, {}};
}

}  // namespace

CostateHistory::CostateHistory(std::vector<double> t_s, std::vector<Costates> costates,
                               std::vector<Costates> rates_per_s)
    : t_s_(std::move(t_s)), costates_(std::move(costates)), rates_per_s_(std::move(rates_per_s)) {}

CostateHistory::Costates CostateHistory::at(double t_s) const {
  if (t_s_.empty()) return Costates::Zero();
  return cubic_hermite(t_s_, costates_, rates_per_s_, t_s);
}

std::optional<Vector3> IndirectMinimumTime::thrust_direction_rtn(const Equinoctial& el,
                                                                 double true_longitude_rad,
                                                                 double t_s) const {
  const Vector3 primer = gauss_matrix(mee_of(el, true_longitude_rad, target_radius_km)).transpose() * costates.at(t_s);
  const double norm = primer.norm();
  if (!(norm > 0.0)) return std::nullopt;
  return Vector3(primer / norm);
}

namespace {

// An extremal reached by one continuation.
struct Extremal {
  Eigen::VectorXd z;
  std::vector<double> levels_n_per_kg;
  int solves = 0;
};

// From the averaged guess at `first_level` up to `goal`, within `max_trajectories` of this
// continuation's own. Errors: kNotConverged (with where it stopped), and the problem's
// budget and cancel.
Expected<Extremal> continue_to(Problem& problem, const CircularOrbit& start, const CircularOrbit& target,
                               double specific_impulse_s, double first_level, double goal,
                               int max_trajectories) {
  const int trajectories_before = problem.trajectories();
  auto over_share = [&] { return problem.trajectories() - trajectories_before >= max_trajectories; };
  double level = first_level;
  problem.set_level(level);
  auto guess = averaged_guess(problem, start, target, specific_impulse_s);
  if (!guess) return guess.error();
  Extremal out;
  out.z = std::move(guess).value();
  const ShootingResult first = shoot(problem, out.z);
  ++out.solves;
  if (problem.over_budget()) return failure(problem, "from the averaged optimum");
  if (!first.converged) {
    return failure(problem, "at " + format_number(level) + " N/kg from the averaged optimum (largest residual " +
                                format_number(first.residual) + ")");
  }
  out.levels_n_per_kg.push_back(level);

  std::vector<ContinuationPoint> path{corotating(problem, out.z, level)};
  double step = kFirstLogStep;
  Predictor preferred = problem.planar() ? Predictor::kCorotating : Predictor::kSecant;
  while (level < goal) {
    step = std::min(step, std::log(goal / level));
    const double next = level * std::exp(step);
    problem.set_level(next);
    Eigen::VectorXd trial;
    ShootingResult result;
    for (const Predictor predictor : {preferred, other(preferred)}) {
      trial = predicted(path, next, predictor);
      result = shoot(problem, trial);
      ++out.solves;
      if (result.converged || problem.over_budget()) {
        preferred = predictor;
        break;
      }
    }
    if (problem.over_budget()) {
      return failure(problem, "in the continuation in thrust (reached " + format_number(level) + " N/kg)");
    }
    if (result.converged) {
      out.z = trial;
      level = next;
      path.push_back(corotating(problem, out.z, level));
      out.levels_n_per_kg.push_back(level);
      step *= kLogStepGrowth;
    } else {
      step *= 0.5;
      if (step < kMinLogStep || over_share()) {
        return failure(problem, "in the continuation in thrust from " + format_number(first_level) +
                                    " N/kg (reached " + format_number(level) + " N/kg of " +
                                    format_number(goal) + "; largest residual " +
                                    format_number(result.residual) + ")");
      }
    }
  }
  return out;
}

}  // namespace

Expected<IndirectMinimumTime> solve_indirect_minimum_time(const CircularOrbit& start,
                                                          const CircularOrbit& target,
                                                          const IndirectMinimumTimeOptions& options,
                                                          const CancelCheck& cancelled) {
  Problem problem(start, target, options, cancelled);
  const double goal = options.thrust_to_mass_n_per_kg;
  // The goal itself, then every start level below it.
  std::vector<double> firsts{goal};
  for (const double level : kIndirectContinuationStartsNPerKg) {
    if (level < goal) firsts.push_back(level);
  }
  const int share = options.max_trajectories / static_cast<int>(firsts.size());
  IndirectMinimumTime out;
  std::optional<Extremal> best;
  std::string first_failure;
  for (const double first_level : firsts) {
    auto extremal = continue_to(problem, start, target, options.specific_impulse_s, first_level, goal, share);
    if (!extremal) {
      if (extremal.error().code != ErrorCode::kNotConverged) return extremal.error();
      if (first_failure.empty()) first_failure = extremal.error().message;
      continue;
    }
    out.continuation_steps += extremal->solves;
    ++out.extremals;
    if (!best || Problem::final_tau(extremal->z) < Problem::final_tau(best->z)) best = std::move(extremal).value();
  }
  if (!best) return Error{ErrorCode::kNotConverged, first_failure, {}};
  const Eigen::VectorXd z = best->z;
  out.continuation_n_per_kg = best->levels_n_per_kg;
  problem.set_level(goal);

  // The solution flown once more, its costates kept at every step (per second of transfer).
  const double seconds_per_tau = problem.v_target() / (goal * 1e-3);
  std::vector<double> t_s;
  std::vector<Vec6> lambdas;
  std::vector<Vec6> rates;
  double lowest_radius_km = std::numeric_limits<double>::infinity();
  const Problem::Flight flight =
      problem.fly(problem.costates_of(z), Problem::final_tau(z), [&](double tau, const OdeState& y) {
        const double w = 1.0 + y[1] * std::cos(y[5]) + y[2] * std::sin(y[5]);
        lowest_radius_km = std::min(lowest_radius_km, y[0] / w * problem.a_target());
        OdeState dy{};
        problem.rhs(y, dy, tau);
        t_s.push_back(tau * seconds_per_tau);
        lambdas.push_back(Eigen::Map<const Vec6>(y.data() + 6));
        rates.push_back(Eigen::Map<const Vec6>(dy.data() + 6) / seconds_per_tau);
      });
  if (!flight.ok) return failure(problem, "on the final flight");
  if (lowest_radius_km < kMinimumOrbitRadiusKm) {
    return Error{ErrorCode::kInfeasible,
                 "indirect minimum time: the extremal found passes " + format_number(lowest_radius_km) +
                     " km from the Earth's centre, below the " + format_number(kMinimumOrbitRadiusKm) +
                     " km floor",
                 {}};
  }
  const double tau_f = Problem::final_tau(z);
  out.time_s = tau_f * seconds_per_tau;
  out.delta_v_mps = -1000.0 * kStandardGravityMps2 * 1e-3 * options.specific_impulse_s *
                    std::log(problem.mass_ratio(tau_f));
  const OdeState& y = flight.end;
  const double p_km = y[0] * problem.a_target();
  const double e2 = y[1] * y[1] + y[2] * y[2];
  out.final_elements = {p_km / (1.0 - e2), y[2], y[1], y[4], y[3], 0.0};
  out.final_elements.lambda_rad = mean_longitude_of_true(out.final_elements, y[5]);
  out.costates = CostateHistory(std::move(t_s), std::move(lambdas), std::move(rates));
  out.target_radius_km = problem.a_target();
  out.trajectories = problem.trajectories();
  return out;
}

}  // namespace apsis
