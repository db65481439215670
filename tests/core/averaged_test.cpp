// The averaged many-revolution bounds (core/src/averaged.cpp) against oracles that share none
// of its code: Edelbaum's closed form against a direct minimization of his constant-yaw
// averaged equations, and the costate shooting of the optimal yaw tan β = k cos u against a
// direct method (control on a grid, revolution averages by quadrature over u instead of
// elliptic integrals, no costates), both minimized with NLopt's SLSQP.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <nlopt.hpp>
#include <vector>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"

namespace apsis {
namespace {

double circular_speed_kmps(double r_km) { return std::sqrt(kMuEarthKm3PerS2 / r_km); }

// Which within-revolution yaw the direct method applies for a control angle θ: the thrust
// direction ∝ (cos θ, sin θ·w(u)) in (along-track, normal), w = cos u for the optimal family,
// w = sign(cos u) for Edelbaum's constant yaw switched at the antinodes.
enum class YawFamily { kCosU, kEdelbaum };

// Revolution averages ⟨in-plane⟩ and ⟨normal · cos u⟩ by the trapezoid rule over u (spectrally
// accurate for the smooth periodic kCosU integrand; Edelbaum's has closed averages).
std::array<double, 2> averages(YawFamily family, double theta) {
  const double a = std::cos(theta);
  const double b = std::sin(theta);
  if (family == YawFamily::kEdelbaum) return {a, 2.0 / kPi * b};
  constexpr int kNodes = 128;
  double c = 0.0;
  double s = 0.0;
  for (int n = 0; n < kNodes; ++n) {
    const double u = 2.0 * kPi * n / kNodes;
    const double w = std::cos(u);
    const double norm = std::hypot(a, b * w);
    c += a / norm;
    s += b * w * w / norm;
  }
  return {c / kNodes, s / kNodes};
}

// Direct method: θ piecewise linear on kControlNodes nodes over normalized Δv τ = s/s_f, s_f
// free; dV/ds = −⟨cos β⟩, di/ds = ⟨sin β cos u⟩/V by fixed-step RK4; minimize s_f subject to
// V(s_f) = V2 and i(s_f) = Δi.
struct DirectProblem {
  YawFamily family;
  double v1, v2, di;
  int control_nodes;
  static constexpr int kSteps = 200;

  double theta_at(const std::vector<double>& x, double tau) const {
    const double pos = tau * (control_nodes - 1);
    const int k = std::min(static_cast<int>(pos), control_nodes - 2);
    const double w = pos - k;
    return (1.0 - w) * x[static_cast<std::size_t>(k)] + w * x[static_cast<std::size_t>(k) + 1];
  }
  // Final (V, i) for the decision vector x = (θ_0 .. θ_{N−1}, s_f).
  std::array<double, 2> fly(const std::vector<double>& x) const {
    const double sf = x.back();
    const double h = 1.0 / kSteps;
    auto rhs = [&](double tau, const std::array<double, 2>& y) {
      const auto avg = averages(family, theta_at(x, tau));
      return std::array<double, 2>{-sf * avg[0], sf * avg[1] / y[0]};
    };
    std::array<double, 2> y{v1, 0.0};
    for (int n = 0; n < kSteps; ++n) {
      const double t = n * h;
      auto add = [](const std::array<double, 2>& a, const std::array<double, 2>& b, double c) {
        return std::array<double, 2>{a[0] + c * b[0], a[1] + c * b[1]};
      };
      const auto k1 = rhs(t, y);
      const auto k2 = rhs(t + h / 2, add(y, k1, h / 2));
      const auto k3 = rhs(t + h / 2, add(y, k2, h / 2));
      const auto k4 = rhs(t + h, add(y, k3, h));
      for (int c = 0; c < 2; ++c) {
        const auto cc = static_cast<std::size_t>(c);
        y[cc] += h / 6 * (k1[cc] + 2 * k2[cc] + 2 * k3[cc] + k4[cc]);
      }
    }
    return y;
  }
};

// Forward-difference gradients: the RK4 grid is fixed, so the flight is smooth in x.
void fd_gradient(const std::vector<double>& x, std::vector<double>& grad, double f0,
                 const std::function<double(const std::vector<double>&)>& f) {
  std::vector<double> xp = x;
  for (std::size_t n = 0; n < x.size(); ++n) {
    const double step = 1e-7 * std::max(1.0, std::abs(x[n]));
    xp[n] = x[n] + step;
    grad[n] = (f(xp) - f0) / step;
    xp[n] = x[n];
  }
}

// theta_end: the initial guess's last control angle (past π/2 for paths that must come back in).
double direct_minimum_delta_v_mps(YawFamily family, const CircularOrbit& from,
                                  const CircularOrbit& to, int control_nodes,
                                  double theta_end = 1.3) {
  DirectProblem problem{family, circular_speed_kmps(from.radius_km),
                        circular_speed_kmps(to.radius_km),
                        std::abs(to.inclination_deg - from.inclination_deg) * kRadPerDeg,
                        control_nodes};
  const auto n = static_cast<unsigned>(control_nodes + 1);
  nlopt::opt opt(nlopt::LD_SLSQP, n);
  std::vector<double> lower(n, -kPi / 2);
  std::vector<double> upper(n, kPi);
  lower.back() = 1e-3;
  upper.back() = 30.0;
  opt.set_lower_bounds(lower);
  opt.set_upper_bounds(upper);
  auto objective = [](const std::vector<double>& x, std::vector<double>& grad, void*) {
    if (!grad.empty()) {
      std::fill(grad.begin(), grad.end(), 0.0);
      grad.back() = 1.0;
    }
    return x.back();
  };
  opt.set_min_objective(objective, nullptr);
  struct Constraint {
    DirectProblem* problem;
    int which;
  };
  auto constraint = [](const std::vector<double>& x, std::vector<double>& grad, void* data) {
    const auto* c = static_cast<Constraint*>(data);
    auto f = [c](const std::vector<double>& y) {
      const auto end = c->problem->fly(y);
      return c->which == 0 ? end[0] - c->problem->v2 : end[1] - c->problem->di;
    };
    const double f0 = f(x);
    if (!grad.empty()) fd_gradient(x, grad, f0, f);
    return f0;
  };
  Constraint speed{&problem, 0};
  Constraint plane{&problem, 1};
  opt.add_equality_constraint(constraint, &speed, 1e-12);
  opt.add_equality_constraint(constraint, &plane, 1e-12);
  opt.set_xtol_rel(1e-12);
  opt.set_maxeval(2000);
  // Start: a yaw growing along the path (more plane change where V is low), Δv = the
  // Edelbaum value, both only roughly right.
  std::vector<double> x(n);
  for (int k = 0; k < control_nodes; ++k) {
    x[static_cast<std::size_t>(k)] = 0.3 + (theta_end - 0.3) * k / (control_nodes - 1);
  }
  x.back() = edelbaum_delta_v_mps(from, to) / 1000.0;
  double best = 0.0;
  try {
    opt.optimize(x, best);
  } catch (const nlopt::roundoff_limited&) {
    // SLSQP ends this way when it cannot improve further; x is its last iterate.
  }
  const auto end = problem.fly(x);
  EXPECT_NEAR(end[0], problem.v2, 1e-9);
  EXPECT_NEAR(end[1], problem.di, 1e-9);
  return 1000.0 * x.back();
}

// The direct method's Δv is that of a feasible control, so it can only exceed the optimum,
// by its discretization error: with θ piecewise linear on N = 12 nodes the control error is
// O(h²/8·θ'') ≈ 1e-3 rad, and the cost, stationary at the optimum, moves by its square times
// the ~6 km/s scale: ~1e-2 m/s; RK4 with 200 steps adds ~1e-5 m/s. A shooting error of more
// than kOracleAgreementMps would show as a direct value below the shooting value.
constexpr int kOracleNodes = 12;  // the h of the bound above is 1/11
constexpr double kOracleAgreementMps = 0.05;

void expect_shooting_matches_direct(const CircularOrbit& from, const CircularOrbit& to,
                                    double theta_end = 1.3) {
  const auto shot = averaged_minimum_time(from, to);
  ASSERT_TRUE(shot.ok()) << shot.error().message;
  const double direct =
      direct_minimum_delta_v_mps(YawFamily::kCosU, from, to, kOracleNodes, theta_end);
  std::printf("direct %.6f m/s, shooting %.6f m/s, difference %.2e m/s\n", direct,
              shot->delta_v_mps, direct - shot->delta_v_mps);
  EXPECT_GE(direct, shot->delta_v_mps - 1e-6);
  EXPECT_LE(direct, shot->delta_v_mps + kOracleAgreementMps);
  ::testing::Test::RecordProperty("direct_mps", std::to_string(direct));
  ::testing::Test::RecordProperty("shooting_mps", std::to_string(shot->delta_v_mps));
}

const CircularOrbit kPaperLeo{7000.0, 28.5};
const CircularOrbit kPaperGeo{42241.0, 0.0};

TEST(AveragedMinimumTime, PaperOrbitsMatchDirectMethod) {
  expect_shooting_matches_direct(kPaperLeo, kPaperGeo);
}

TEST(AveragedMinimumTime, SmallPlaneChangeMatchesDirectMethod) {
  expect_shooting_matches_direct({7000.0, 2.0}, kPaperGeo);
}

TEST(AveragedMinimumTime, LargePlaneChangeMatchesDirectMethod) {
  // 60°: the optimal path overshoots the target radius (V not monotone, the in-plane thrust
  // turns retrograde at the end), which the shooting in j and the direct method in s both allow.
  expect_shooting_matches_direct({7000.0, 60.0}, kPaperGeo);
}

TEST(AveragedMinimumTime, ReferenceFiguresCrossCheck) {
  // Cross-check only (the oracle above is the test): /work/shared/anchors/OPTIMALITY.md,
  // "Minimum time, continuous thrust, many revolutions", quotes 5636.5 m/s (7000 km/28.5° →
  // 42241 km/0°), 5635.3 (→ 42166 km), 5801.1 (6678.137 km), 5855.3 (6578.137 km), rounded to
  // 0.1 m/s, hence the 0.05 m/s half-unit tolerance.
  const struct {
    double r1, r2, reference_mps;
  } cases[] = {{7000.0, 42241.0, 5636.5},
               {7000.0, 42166.0, 5635.3},
               {6678.137, 42164.0, 5801.1},
               {6578.137, 42164.0, 5855.3}};
  for (const auto& c : cases) {
    const auto shot = averaged_minimum_time({c.r1, 28.5}, {c.r2, 0.0});
    ASSERT_TRUE(shot.ok());
    EXPECT_NEAR(shot->delta_v_mps, c.reference_mps, 0.05 + 1e-9) << c.r1 << " -> " << c.r2;
  }
}

TEST(AveragedMinimumTime, CoplanarIsTheSpeedDifference) {
  const auto up = averaged_minimum_time({7000.0, 28.5}, {42241.0, 28.5});
  ASSERT_TRUE(up.ok());
  const double dv = 1000.0 * (circular_speed_kmps(7000.0) - circular_speed_kmps(42241.0));
  EXPECT_NEAR(up->delta_v_mps, dv, 1e-9);
  EXPECT_EQ(up->yaw_gain_at(5.0), 0.0);
  const auto down = averaged_minimum_time({42241.0, 0.0}, {7000.0, 0.0});
  ASSERT_TRUE(down.ok());
  EXPECT_NEAR(down->delta_v_mps, dv, 1e-9);
}

TEST(AveragedMinimumTime, LoweringIsTheReverseOfRaising) {
  // The averaged problem is reversible: the same path flown backwards with the thrust reversed.
  const auto up = averaged_minimum_time(kPaperLeo, kPaperGeo);
  const auto down = averaged_minimum_time(kPaperGeo, kPaperLeo);
  ASSERT_TRUE(up.ok() && down.ok());
  EXPECT_NEAR(up->delta_v_mps, down->delta_v_mps, 1e-6);
  EXPECT_NEAR(up->yaw_gain.front(), down->yaw_gain.back(), 1e-6);
}

TEST(AveragedMinimumTime, SamplesRunFromInitialToTargetAndInterpolate) {
  const auto sol = averaged_minimum_time(kPaperLeo, kPaperGeo);
  ASSERT_TRUE(sol.ok());
  ASSERT_EQ(sol->speed_kmps.size(), sol->yaw_gain.size());
  ASSERT_EQ(sol->speed_kmps.size(), sol->inclination_rad.size());
  EXPECT_NEAR(sol->speed_kmps.front(), circular_speed_kmps(7000.0), 1e-12);
  EXPECT_NEAR(sol->speed_kmps.back(), circular_speed_kmps(42241.0), 1e-9);
  EXPECT_NEAR(sol->inclination_rad.front(), 28.5 * kRadPerDeg, 1e-12);
  EXPECT_NEAR(sol->inclination_rad.back(), 0.0, 1e-12);
  EXPECT_TRUE(std::is_sorted(sol->speed_kmps.rbegin(), sol->speed_kmps.rend()));
  // The yaw gain grows as the orbit rises: plane change is cheaper where V is low.
  EXPECT_TRUE(std::is_sorted(sol->yaw_gain.begin(), sol->yaw_gain.end()));
  // Clamped at the ends, exact at samples, between neighbours elsewhere.
  EXPECT_EQ(sol->yaw_gain_at(100.0), sol->yaw_gain.front());
  EXPECT_EQ(sol->yaw_gain_at(0.1), sol->yaw_gain.back());
  EXPECT_DOUBLE_EQ(sol->yaw_gain_at(sol->speed_kmps[100]), sol->yaw_gain[100]);
  const double mid = 0.5 * (sol->speed_kmps[200] + sol->speed_kmps[201]);
  EXPECT_GT(sol->yaw_gain_at(mid), sol->yaw_gain[200]);
  EXPECT_LT(sol->yaw_gain_at(mid), sol->yaw_gain[201]);
}

TEST(AveragedMinimumTime, BelowEdelbaumAlways) {
  // Edelbaum's constant yaw is one admissible within-revolution law, so the optimum is lower.
  for (const double di : {1.0, 10.0, 28.5, 45.0, 60.0}) {
    const auto sol = averaged_minimum_time({7000.0, di}, kPaperGeo);
    ASSERT_TRUE(sol.ok());
    EXPECT_LT(sol->delta_v_mps, edelbaum_delta_v_mps({7000.0, di}, kPaperGeo)) << di;
  }
}

// ---------------------------------------------------------------- Edelbaum

// Where Edelbaum's closed form is valid (the optimal constant yaw never passes 90°, i.e. V is
// monotone), a direct minimization of his averaged equations dV/ds = −cos β,
// di/ds = (2/π) sin β / V must reproduce it; the discretization argument of
// kOracleAgreementMps applies unchanged.
void expect_edelbaum_matches_direct(const CircularOrbit& from, const CircularOrbit& to) {
  const double closed = edelbaum_delta_v_mps(from, to);
  const double direct = direct_minimum_delta_v_mps(YawFamily::kEdelbaum, from, to, kOracleNodes);
  EXPECT_GE(direct, closed - 1e-6);
  EXPECT_LE(direct, closed + kOracleAgreementMps);
}

TEST(Edelbaum, ClosedFormMatchesDirectMinimization) {
  expect_edelbaum_matches_direct(kPaperLeo, kPaperGeo);
  expect_edelbaum_matches_direct({7000.0, 5.0}, kPaperGeo);
  expect_edelbaum_matches_direct({7000.0, 0.0}, {7000.0, 20.0});
}

TEST(Edelbaum, PoliastroRegressionCrossCheck) {
  // OPTIMALITY.md quotes poliastro's regression 5.78378 km/s for 7000 → 42166 km, 28.5°
  // to 1e-5 km/s; ours is 5783.7746, 5.4 mm/s (9e-7) below the rounded figure, which is what
  // a 2e-6 relative difference in μ gives (poliastro's own constant). Cross-check to 1e-5.
  EXPECT_NEAR(edelbaum_delta_v_mps({7000.0, 28.5}, {42166.0, 0.0}), 5783.78, 1e-5 * 5783.78);
}

TEST(Edelbaum, CoplanarIsTheSpeedDifference) {
  EXPECT_NEAR(edelbaum_delta_v_mps({7000.0, 10.0}, {42241.0, 10.0}),
              1000.0 * (circular_speed_kmps(7000.0) - circular_speed_kmps(42241.0)), 1e-9);
}

}  // namespace
}  // namespace apsis
