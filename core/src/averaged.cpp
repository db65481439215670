// Edelbaum's closed form and the averaged minimum-time transfer between circular orbits.
//
// Derivation (constant acceleration f, s = ∫ f dt the accumulated Δv, so minimum time is
// minimum s). On a circular orbit of speed V the Gauss equations give dV/ds = −cos β (the
// along-track component raises the orbit and slows it) and di/ds = sin β cos u / V (u the
// argument of latitude, β the yaw out of the plane). Over one revolution V and i barely move,
// so we average over u with the yaw free within the revolution. Write j ≥ 0 for the plane
// change done so far, λ_j ≡ 1 its costate (j is cyclic, so λ_j is constant; its scale is
// free) and A = −λ_V. The Hamiltonian A cos β + (1/V) sin β cos u is maximised pointwise by
// the direction (A, B cos u) with B = 1/V, i.e. tan β = k cos u with k = B/|A| (the in-plane
// sign is that of A: prograde while raising). Put ρ = √(A² + B²), modulus κ = B/ρ. Then
//   ⟨cos β⟩        = C = (2/π)(A/ρ) K(κ)
//   ⟨sin β cos u⟩  = S = (2/π) κ (K(κ) − D(κ)),   D = (K − E)/κ²
// (the K − D form avoids the cancellation of the textbook qE − K/q at small k). The costate
// equation is dA/ds = −∂H/∂V·(−1) = −S/V² (envelope theorem). Because S > 0 whenever a plane
// change is wanted, j rises monotonically and serves as the independent variable:
//   dV/dj = −C V / S,   dA/dj = −1/V,   ds/dj = V / S,
// integrated from j = 0 to j = Δi. The only unknown is A0, parametrized as the angle
// θ0 = atan(A0/B0) ∈ (−π/2, π/2); V(Δi) falls monotonically as θ0 rises (more in-plane
// thrust), so "V(Δi) = V2" has one root, bracketed and solved with TOMS 748. This also covers
// paths on which V is not monotone (a large plane change is cheaper done beyond the target
// radius: A changes sign and the in-plane thrust turns retrograde) and lowering transfers.
#include <algorithm>
#include <boost/math/special_functions/ellint_1.hpp>
#include <boost/math/special_functions/ellint_d.hpp>
#include <boost/math/tools/toms748_solve.hpp>
#include <boost/numeric/odeint.hpp>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"

namespace apsis {

namespace {

namespace odeint = boost::numeric::odeint;

// Plane changes below this are treated as none (k = 0): the shooting's bracket on θ0 would sit
// within 1e-12 of π/2.
constexpr double kCoplanarRad = 1e-10;
// The averaged ODE is integrated to this tolerance; the shooting converges V(Δi) to a few
// times it, so the Δv is good to ~1e-9 km/s, far below any figure compared against it.
constexpr double kOdeTol = 1e-12;
constexpr double kShootingRelTol = 1e-14;
constexpr std::uintmax_t kShootingMaxIterations = 200;
// A trial θ0 that sends V beyond this multiple of the larger speed has left the physical
// range (retrograde thrust spiralling down without bound); the residual is capped there.
constexpr double kSpeedCapFactor = 50.0;
// Samples of the optimal path handed to the steering law; k(V) is smooth, and 512 points keep
// linear interpolation error below 1e-5 relative.
constexpr int kPathSamples = 512;

struct Averages {
  double cos_beta;          // C
  double sin_beta_cos_u;    // S
};

// Revolution averages of the optimal yaw for costate weights A (in-plane) and B > 0 (normal).
Averages revolution_averages(double a, double b) {
  const double rho = std::hypot(a, b);
  const double kappa_c = std::abs(a) / rho;  // complementary modulus
  // Near pure normal thrust K and D diverge logarithmically while K − D → 1 and (A/ρ)K → 0;
  // the asymptotic forms (error O(κ'² ln κ') < 1e-13) avoid ellint overflow where κ rounds to 1.
  if (kappa_c < 1e-7) {
    const double k_log = std::log(4.0 / std::max(kappa_c, 1e-300));
    return {std::copysign(2.0 / kPi * kappa_c * k_log, a), 2.0 / kPi};
  }
  const double kappa = b / rho;
  const double k_ell = boost::math::ellint_1(kappa);
  const double d_ell = boost::math::ellint_d(kappa);
  return {2.0 / kPi * (a / rho) * k_ell, 2.0 / kPi * kappa * (k_ell - d_ell)};
}

// State along j: V (km/s), A (s/km, costate scale λ_j = 1), s (km/s).
using PathState = std::array<double, 3>;

struct PathRhs {
  void operator()(const PathState& x, PathState& dxdj, double /*j*/) const {
    const double v = x[0];
    const Averages avg = revolution_averages(x[1], 1.0 / v);
    dxdj[0] = -avg.cos_beta * v / avg.sin_beta_cos_u;
    dxdj[1] = -1.0 / v;
    dxdj[2] = v / avg.sin_beta_cos_u;
  }
};

struct Endpoint {
  PathState x;
  bool escaped;  // V ran past the cap (a non-physical trial)
};

// Integrates from j = 0 to plane_change_rad; the observer (if any) sees every accepted step.
template <class Observer>
Endpoint integrate_path(double v1, double theta0, double plane_change_rad, double speed_cap,
                        Observer&& observe) {
  PathState x{v1, std::tan(theta0) / v1, 0.0};
  auto stepper = odeint::make_dense_output(kOdeTol, kOdeTol, odeint::runge_kutta_dopri5<PathState>());
  stepper.initialize(x, 0.0, plane_change_rad * 1e-6);
  for (;;) {
    if (stepper.current_time() >= plane_change_rad) break;
    const auto [j0, j1] = stepper.do_step(PathRhs{});
    (void)j0;
    const PathState& xc = stepper.current_state();
    if (!std::isfinite(xc[0]) || xc[0] > speed_cap || xc[0] <= 0.0) {
      return {xc, true};
    }
    if (j1 >= plane_change_rad) {
      stepper.calc_state(plane_change_rad, x);
      observe(stepper, plane_change_rad);
      return {x, false};
    }
    observe(stepper, j1);
  }
  return {stepper.current_state(), false};
}

Endpoint integrate_path(double v1, double theta0, double plane_change_rad, double speed_cap) {
  return integrate_path(v1, theta0, plane_change_rad, speed_cap, [](const auto&, double) {});
}

}  // namespace

double edelbaum_delta_v_mps(const CircularOrbit& initial, const CircularOrbit& target) {
  const double v1 = std::sqrt(kMuEarthKm3PerS2 / initial.radius_km);
  const double v2 = std::sqrt(kMuEarthKm3PerS2 / target.radius_km);
  const double di = std::abs(target.inclination_deg - initial.inclination_deg) * kRadPerDeg;
  const double dv2 = v1 * v1 - 2.0 * v1 * v2 * std::cos(kPi * di / 2.0) + v2 * v2;
  return 1000.0 * std::sqrt(std::max(dv2, 0.0));
}

double AveragedMinimumTime::yaw_gain_at(double speed) const {
  if (speed_kmps.empty()) return 0.0;
  if (speed_kmps.size() == 1) return yaw_gain.front();
  // Samples run from V1 to V2, in either order; the caller only looks up monotone paths.
  const bool decreasing = speed_kmps.front() > speed_kmps.back();
  auto before = [decreasing](double a, double b) { return decreasing ? a > b : a < b; };
  if (!before(speed_kmps.front(), speed)) return yaw_gain.front();
  if (!before(speed, speed_kmps.back())) return yaw_gain.back();
  const auto it = std::lower_bound(speed_kmps.begin(), speed_kmps.end(), speed, before);
  const auto hi = static_cast<std::size_t>(it - speed_kmps.begin());
  const std::size_t lo = hi - 1;
  const double w = (speed - speed_kmps[lo]) / (speed_kmps[hi] - speed_kmps[lo]);
  return yaw_gain[lo] + w * (yaw_gain[hi] - yaw_gain[lo]);
}

Expected<AveragedMinimumTime> averaged_minimum_time(const CircularOrbit& initial,
                                                    const CircularOrbit& target) {
  if (!(initial.radius_km > 0.0) || !(target.radius_km > 0.0) ||
      !std::isfinite(initial.radius_km) || !std::isfinite(target.radius_km)) {
    return invalid_argument("initial_orbit.radius_km", "radii must be positive and finite");
  }
  const double v1 = std::sqrt(kMuEarthKm3PerS2 / initial.radius_km);
  const double v2 = std::sqrt(kMuEarthKm3PerS2 / target.radius_km);
  const double i1 = initial.inclination_deg * kRadPerDeg;
  const double i2 = target.inclination_deg * kRadPerDeg;
  const double di = std::abs(i2 - i1);
  const double i_sign = i2 >= i1 ? 1.0 : -1.0;

  AveragedMinimumTime out;
  if (di < kCoplanarRad) {
    // No plane change: thrust along (or against) the flight direction throughout, k = 0.
    out.delta_v_mps = 1000.0 * std::abs(v1 - v2);
    out.speed_kmps = {v1, v2};
    out.yaw_gain = {0.0, 0.0};
    out.inclination_rad = {i1, i2};
    return out;
  }

  const double speed_cap = kSpeedCapFactor * std::max(v1, v2);
  auto residual = [&](double theta0) {
    const Endpoint end = integrate_path(v1, theta0, di, speed_cap);
    return (end.escaped ? speed_cap : end.x[0]) - v2;
  };

  // Bracket θ0: the residual falls from positive (retrograde start, V grows) to negative
  // (nearly all in-plane, V runs far below V2 before Δi is done).
  double hi = 0.0;
  double f_hi = 0.0;
  for (double delta = 1e-2;; delta *= 1e-2) {
    hi = kPi / 2.0 - delta;
    f_hi = residual(hi);
    if (f_hi < 0.0) break;
    if (delta < 1e-13) {
      return Error{ErrorCode::kNotConverged,
                   "averaged minimum time: no in-plane costate reaches the target speed", {}};
    }
  }
  double lo = 0.0;
  double f_lo = residual(lo);
  for (double delta = 1e-1; f_lo <= 0.0; delta *= 1e-2) {
    if (delta < 1e-13) {
      return Error{ErrorCode::kNotConverged,
                   "averaged minimum time: no retrograde costate reaches the target speed", {}};
    }
    hi = lo;
    f_hi = f_lo;
    lo = -kPi / 2.0 + delta;
    f_lo = residual(lo);
  }
  std::uintmax_t iterations = kShootingMaxIterations;
  auto tol = [](double a, double b) {
    return std::abs(b - a) <= kShootingRelTol * std::max(std::abs(a), std::abs(b));
  };
  const auto [r_lo, r_hi] =
      boost::math::tools::toms748_solve(residual, lo, hi, f_lo, f_hi, tol, iterations);
  if (iterations >= kShootingMaxIterations) {
    return Error{ErrorCode::kNotConverged,
                 "averaged minimum time: shooting on the costate did not converge in " +
                     std::to_string(kShootingMaxIterations) + " iterations",
                 {}};
  }
  const double theta0 = 0.5 * (r_lo + r_hi);

  // The solution, sampled on a uniform grid in j (the dense output between steps).
  std::vector<double> grid;
  grid.reserve(kPathSamples + 1);
  for (int n = 0; n <= kPathSamples; ++n) grid.push_back(di * n / kPathSamples);
  std::size_t next = 0;
  auto push = [&](const PathState& x, double j) {
    out.speed_kmps.push_back(x[0]);
    out.yaw_gain.push_back(std::abs(x[1]) > 0.0 ? 1.0 / (std::abs(x[1]) * x[0])
                                                : std::numeric_limits<double>::infinity());
    out.inclination_rad.push_back(i1 + i_sign * j);
  };
  push(PathState{v1, std::tan(theta0) / v1, 0.0}, 0.0);
  next = 1;
  const Endpoint end = integrate_path(
      v1, theta0, di, speed_cap, [&](const auto& stepper, double j_step) {
        PathState x;
        while (next < grid.size() && grid[next] <= j_step) {
          stepper.calc_state(std::min(grid[next], stepper.current_time()), x);
          push(x, grid[next]);
          ++next;
        }
      });
  if (end.escaped || std::abs(end.x[0] - v2) > 1e-9 * v2) {
    return Error{ErrorCode::kNotConverged,
                 "averaged minimum time: the converged costate misses the target speed by " +
                     std::to_string(end.x[0] - v2) + " km/s",
                 {}};
  }
  while (next < grid.size()) {
    push(end.x, grid[next]);
    ++next;
  }
  out.delta_v_mps = 1000.0 * end.x[2];
  return out;
}

}  // namespace apsis
