// The indirect averaged minimum-time solver against the circular averaged optimum (averaged.cpp),
// the issue's figures, a direct (NLopt) oracle on the same averaged dynamics, and the effects of
// shadow, J2 and mass flow.
#include "apsis/averaged_minimum_time.hpp"

#include <gtest/gtest.h>

#include <array>
#include <boost/numeric/odeint.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlopt.hpp>
#include <ostream>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/sun.hpp"

namespace apsis {
namespace {

constexpr double kGeoRadiusKm = 42164.0;
constexpr double kPaperGeoRadiusKm = 42241.0;

// The checks on the final averaged orbit (the issue's): 1e-3 in e, 0.01° in i, 0.05 % in a.
void expect_on_target(const AveragedTransfer& t, double target_radius_km) {
  EXPECT_LT(eccentricity(t.final_elements), 1e-3);
  EXPECT_LT(inclination_rad(t.final_elements) * kDegPerRad, 0.01);
  EXPECT_NEAR(t.final_elements.a_km, target_radius_km, 5e-4 * target_radius_km);
}

AveragedTransfer solve_or_fail(const EllipticalStartOrbit& start, const AveragedTransferOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  auto result = solve_averaged_minimum_time(start, options);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_TRUE(result.ok()) << (result.ok() ? "" : result.error().message);
  if (!result.ok()) return {};
  const AveragedTransfer& t = *result;
  std::printf("rp %.0f ra %.0f i %.1f -> %.0f km at %.2g N/kg: dv %.3f m/s, %.2f days, %.1f revs, eclipse %.2f days, "
              "final e %.2e i %.2e deg a %.3f km, %ld rhs, %d flights, %d steps, %.1f ms\n",
              start.perigee_radius_km, start.apogee_radius_km, start.inclination_deg, options.target_radius_km,
              options.thrust_to_mass_n_per_kg, t.delta_v_mps, t.time_s / 86400.0, t.revolutions,
              t.eclipse_time_s / 86400.0, eccentricity(t.final_elements), inclination_rad(t.final_elements) * kDegPerRad,
              t.final_elements.a_km, t.rhs_evaluations, t.trajectories, t.continuation_steps, ms);
  return std::move(result).value();
}

EllipticalStartOrbit circular(double radius_km, double i_deg) { return {radius_km, radius_km, i_deg, 0.0, 0.0}; }

TEST(AveragedMinimumTime, CircularLeoReproducesTheCircularOptimum) {
  AveragedTransferOptions options;
  options.target_radius_km = kPaperGeoRadiusKm;
  const AveragedTransfer t = solve_or_fail(circular(7000.0, 28.5), options);
  const auto reference = averaged_minimum_time({7000.0, 28.5}, {kPaperGeoRadiusKm, 0.0});
  ASSERT_TRUE(reference.ok());
  std::printf("circular optimum (averaged.cpp) %.3f m/s\n", reference->delta_v_mps);
  EXPECT_NEAR(t.delta_v_mps, reference->delta_v_mps, 1e-3 * reference->delta_v_mps);
  EXPECT_NEAR(t.delta_v_mps, 5636.461, 1e-3 * 5636.461);
  expect_on_target(t, kPaperGeoRadiusKm);
}

// The issue's figures (from its authors' indirect averaged solver), reproduced with the target
// at 42164 km: Ariane-type GTO 250 × 35786 km altitude at 6° and 27° (argument of perigee 180°),
// super-synchronous 410 × 63000 km at 28°.
struct IssueCase {
  const char* name;
  EllipticalStartOrbit start;
  double delta_v_mps;
};

void PrintTo(const IssueCase& c, std::ostream* os) { *os << c.name; }

class IssueFigures : public ::testing::TestWithParam<IssueCase> {};

TEST_P(IssueFigures, WithinOnePercent) {
  const IssueCase& c = GetParam();
  AveragedTransferOptions options;
  options.target_radius_km = kGeoRadiusKm;
  const AveragedTransfer t = solve_or_fail(c.start, options);
  std::printf("%s: %.1f m/s vs the issue's %.0f m/s (%+.2f %%)\n", c.name, t.delta_v_mps, c.delta_v_mps,
              100.0 * (t.delta_v_mps / c.delta_v_mps - 1.0));
  EXPECT_NEAR(t.delta_v_mps, c.delta_v_mps, 0.01 * c.delta_v_mps);
  expect_on_target(t, kGeoRadiusKm);
}

constexpr double kRe = kEarthEquatorialRadiusKm;
INSTANTIATE_TEST_SUITE_P(
    AveragedMinimumTime, IssueFigures,
    ::testing::Values(IssueCase{"GTO 6 deg", {kRe + 250.0, kRe + 35786.0, 6.0, 0.0, 180.0}, 2202.0},
                      IssueCase{"GTO 27 deg", {kRe + 250.0, kRe + 35786.0, 27.0, 0.0, 180.0}, 2611.0},
                      IssueCase{"SSTO 28 deg", {kRe + 410.0, kRe + 63000.0, 28.0, 0.0, 180.0}, 2303.0}),
    [](const ::testing::TestParamInfo<IssueCase>& param) {
      return std::string(param.param.name[0] == 'G' ? "Gto" : "SuperSynchronous") +
             std::to_string(static_cast<int>(param.param.start.inclination_deg));
    });

EllipticalStartOrbit gto(double i_deg) {
  return {kEarthEquatorialRadiusKm + 250.0, kEarthEquatorialRadiusKm + 35786.0, i_deg, 0.0, 180.0};
}

// A solve is a function of its inputs alone: the same one again, after another, flies the same
// trajectories to the same answer. Eigen 3.4's Broyden update (r1updt) read uninitialised heap
// memory where an element of its spike was exactly zero, and this case answered 4442.106 m/s
// first and 4507.390 m/s after the other solve (core/src/hybrid_nonlinear_solver.hpp).
TEST(AveragedMinimumTime, TheSameSolveAfterAnotherGivesTheSameAnswer) {
  AveragedTransferOptions options;
  options.target_radius_km = kGeoRadiusKm;
  options.specific_impulse_s = 1800.0;
  const EllipticalStartOrbit start{kRe + 1000.0, kRe + 100000.0, 63.4, 40.0, 90.0};
  EllipticalStartOrbit other = start;
  other.argument_of_perigee_deg = 0.0;
  const AveragedTransfer first = solve_or_fail(start, options);
  AveragedTransferOptions with_j2 = options;
  with_j2.j2 = true;
  solve_or_fail(other, with_j2);
  const AveragedTransfer again = solve_or_fail(start, options);
  EXPECT_EQ(again.delta_v_mps, first.delta_v_mps);
  EXPECT_EQ(again.rhs_evaluations, first.rhs_evaluations);
  EXPECT_EQ(again.trajectories, first.trajectories);
}

// Coplanar starts, raising and lowering. Circular to circular the averaged optimum is along the
// flight direction (or against it) throughout, Δv = |V1 − V2| exactly; from an elliptical start
// no closed form, but the same start with a plane change costs more. The 56,500 km circle and
// the 250 × 100,000 km and 10,000 × 60,000 km starts did not converge before the circular guess
// took the in-plane sign of lowering, the quadrature stopped cutting its panels where the
// (zero) normal thrust changes sign (averaged_dynamics.cpp, kNormalCutFraction) and the
// perigee path was added: 31 of the 54 coplanar starts of BM_StartGrid failed.
TEST(AveragedMinimumTime, CoplanarStartsConvergeRaisingAndLowering) {
  AveragedTransferOptions options;
  options.target_radius_km = kGeoRadiusKm;
  for (const double radius_km : {30000.0, 56500.0}) {
    const AveragedTransfer t = solve_or_fail(circular(radius_km, 0.0), options);
    const double v1 = std::sqrt(kMuEarthKm3PerS2 / radius_km);
    const double v2 = std::sqrt(kMuEarthKm3PerS2 / kGeoRadiusKm);
    EXPECT_NEAR(t.delta_v_mps, 1000.0 * std::abs(v1 - v2), 1e-4 * t.delta_v_mps) << radius_km;
    expect_on_target(t, kGeoRadiusKm);
  }
  // Apogee below, above and far above GEO (a above it: a lowering of a).
  for (const double apogee_altitude_km : {35786.0, 60000.0, 100000.0}) {
    EllipticalStartOrbit start{kRe + 250.0, kRe + apogee_altitude_km, 0.0, 0.0, 178.0};
    const AveragedTransfer coplanar = solve_or_fail(start, options);
    expect_on_target(coplanar, kGeoRadiusKm);
    start.inclination_deg = 7.0;
    const AveragedTransfer inclined = solve_or_fail(start, options);
    EXPECT_LT(coplanar.delta_v_mps, inclined.delta_v_mps) << apogee_altitude_km;
  }
  // The circular start of the same a as 10,000 × 60,000 km altitude is 786 km below GEO, and the
  // continuation in e from it fails at its first step; from the circle at its perigee, with the
  // apogee raised to the start's, it converges (EccentricityPath::kFromPerigee).
  EllipticalStartOrbit high{kRe + 10000.0, kRe + 60000.0, 0.0, 0.0, 178.0};
  const AveragedTransfer coplanar = solve_or_fail(high, options);
  expect_on_target(coplanar, kGeoRadiusKm);
  high.inclination_deg = 7.0;
  EXPECT_LT(coplanar.delta_v_mps, solve_or_fail(high, options).delta_v_mps);
}

// From 10,000 × 35,786 km altitude at 51.6° with the perigee at the ascending node (ω = 0), the
// continuation in e stalls on both of its paths (at e = 0.20 of 0.44); the solver then solves the
// start at half the inclination and continues in the inclination. The oracle is the start's
// mirror image in the equator, ω = 180° (and the node turned by 180°, which two-body dynamics and
// GEO ignore): the same transfer, which the continuation in e solves directly.
TEST(AveragedMinimumTime, HighInclinationStartContinuesInInclination) {
  AveragedTransferOptions options;
  options.target_radius_km = kGeoRadiusKm;
  const EllipticalStartOrbit ascending{kRe + 10000.0, kRe + 35786.0, 51.6, 40.0, 0.0};
  EllipticalStartOrbit descending = ascending;
  descending.argument_of_perigee_deg = 180.0;
  const AveragedTransfer a = solve_or_fail(ascending, options);
  const AveragedTransfer b = solve_or_fail(descending, options);
  expect_on_target(a, kGeoRadiusKm);
  // Each Δv is the integral of the thrust over τ_f, which the shooting fixes to its goal
  // (kShootingTol, 1e-8 of the target's a, e and i) and the flight to its tolerance (1e-9 per
  // step, over the transfer's steps): 1e-6 of the Δv bounds both with room.
  constexpr double kSameTransferRelTol = 1e-6;
  EXPECT_NEAR(a.delta_v_mps, b.delta_v_mps, kSameTransferRelTol * b.delta_v_mps);
  EXPECT_NEAR(a.time_s, b.time_s, kSameTransferRelTol * b.time_s);
}

// Without shadow and J2 the Δv does not depend on the thrust level or the mass flow (the
// dynamics in s = ∫ f dt do not contain f), and with mass flow Δv = g0 Isp ln(m0/mf) equals the
// integral of f; the time does depend on both.
TEST(AveragedMinimumTime, DeltaVIndependentOfThrustAndIsp) {
  AveragedTransferOptions options;
  const AveragedTransfer base = solve_or_fail(gto(27.0), options);
  options.thrust_to_mass_n_per_kg = 1e-3;
  const AveragedTransfer high = solve_or_fail(gto(27.0), options);
  options.specific_impulse_s.reset();
  const AveragedTransfer constant = solve_or_fail(gto(27.0), options);
  EXPECT_NEAR(high.delta_v_mps, base.delta_v_mps, 1e-6 * base.delta_v_mps);
  EXPECT_NEAR(constant.delta_v_mps, base.delta_v_mps, 1e-6 * base.delta_v_mps);
  EXPECT_NEAR(high.time_s, base.time_s / 10.0, 1e-6 * base.time_s);
  // Constant acceleration: t = Δv / f0; with mass flow f grows, so the time is shorter.
  EXPECT_NEAR(constant.time_s, constant.delta_v_mps / 1e-3, 1e-6 * constant.time_s);
  EXPECT_LT(high.time_s, constant.time_s);
  const AveragedPoint end = base.trajectory.at(base.time_s);
  EXPECT_NEAR(end.delta_v_mps, base.delta_v_mps, 1e-6 * base.delta_v_mps);
  EXPECT_NEAR(base.final_mass_ratio, std::exp(-base.delta_v_mps / (kStandardGravityMps2 * 1500.0)), 1e-12);
}

// The trajectory: interpolated samples agree with the nodes, elements move monotonically toward
// the target, and the steering for an osculating engine is the node law at the costates there.
TEST(AveragedMinimumTime, TrajectoryAndSteering) {
  AveragedTransferOptions options;
  const AveragedTransfer t = solve_or_fail(gto(6.0), options);
  const AveragedTrajectory& path = t.trajectory;
  ASSERT_GT(path.size(), 10U);
  EXPECT_DOUBLE_EQ(path.duration_s(), t.time_s);
  const AveragedPoint start = path.at(0.0);
  EXPECT_NEAR(perigee_radius_km(start.elements), kEarthEquatorialRadiusKm + 250.0, 1e-9);
  // Between two samples the Hermite interpolant is within the integration tolerance of the
  // samples' own accuracy: compare a midpoint against the average of its neighbours' values
  // loosely, and a sample exactly.
  const std::size_t mid = path.size() / 2;
  const AveragedPoint node = path.sample(mid);
  const AveragedPoint again = path.at(node.time_s);
  EXPECT_NEAR(again.elements.a_km, node.elements.a_km, 1e-9 * node.elements.a_km);
  EXPECT_NEAR(again.costates(4), node.costates(4), 1e-9 * node.costates.norm());
  double previous_e = 1.0;
  for (double frac = 0.0; frac <= 1.0; frac += 0.05) {
    const AveragedPoint pt = path.at(frac * t.time_s);
    EXPECT_LE(eccentricity(pt.elements), previous_e + 1e-12);
    previous_e = eccentricity(pt.elements);
  }
  Equinoctial osculating = node.elements;
  osculating.lambda_rad = 1.0;
  const auto u = path.steering_rtn(osculating, node.time_s);
  ASSERT_TRUE(u.has_value());
  const auto expected = optimal_direction_rtn(osculating, eccentric_longitude_rad(osculating), node.costates);
  ASSERT_TRUE(expected.has_value());
  EXPECT_LT((*u - *expected).norm(), 1e-6);
  EXPECT_NEAR(u->norm(), 1.0, 1e-12);
}

// An independent oracle: a direct method on the same averaged dynamics. The steering at each
// node is u = Bᵀμ/|Bᵀμ| with μ(τ) linear in time (10 parameters) and the final time free,
// optimised by NLopt COBYLA with the final orbit as equality constraints, started from the
// circular (Edelbaum-like) costates — no costate equation. Its law family contains no better
// law than the optimum, so its Δv is ≥ the indirect one (up to its constraint tolerance), and a
// good parametrization comes within a fraction of a percent.
TEST(AveragedMinimumTime, DirectOracleIsNotBetter) {
  AveragedTransferOptions options;
  options.specific_impulse_s.reset();  // constant f: Δv = f t, the objective
  const EllipticalStartOrbit start = gto(27.0);
  const AveragedTransfer indirect = solve_or_fail(start, options);
  const double a_t = kGeoRadiusKm;
  const double v_t = std::sqrt(kMuEarthKm3PerS2 / a_t);
  const double f = options.thrust_to_mass_n_per_kg * 1e-3;
  const Equinoctial el0 = indirect.trajectory.at(0.0).elements;
  using State = std::array<double, 5>;
  auto fly = [&](const std::vector<double>& x) {
    const double t_f = x[10] * v_t / f;  // x[10] = Δv / V_T
    State y{el0.a_km / a_t, el0.h, el0.k, el0.p, el0.q};
    AveragingOptions avg;
    auto rhs = [&](const State& s, State& ds, double t) {
      SlowVector mu;
      const double w = t / t_f;
      for (int i = 0; i < 5; ++i) mu(i) = x[i] + w * x[5 + i];
      mu(0) /= a_t;
      const Equinoctial el{s[0] * a_t, s[1], s[2], s[3], s[4], 0.0};
      const auto law = [&](const Equinoctial& e, const OrbitNode& node) {
        return optimal_direction_rtn(e, node.eccentric_longitude_rad, mu).value_or(Vector3::UnitY());
      };
      const AveragedRates r = averaged_rates(el, f, law, avg);
      ds[0] = r.elements_per_s(0) / a_t;
      for (int i = 1; i < 5; ++i) ds[i] = r.elements_per_s(i);
    };
    boost::numeric::odeint::integrate_adaptive(
        boost::numeric::odeint::make_controlled(1e-9, 1e-9, boost::numeric::odeint::runge_kutta_dopri5<State>()),
        rhs, y, 0.0, t_f, t_f / 100.0);
    return y;
  };
  // Start: the circular optimum's costates at the GTO's semi-major axis (λ_h = λ_k = 0).
  const auto circular_start = averaged_minimum_time({el0.a_km, 27.0}, {a_t, 0.0});
  ASSERT_TRUE(circular_start.ok());
  const double gain = circular_start->yaw_gain.front();
  const double rho2 = el0.p * el0.p + el0.q * el0.q;
  std::vector<double> x(11, 0.0);
  x[0] = a_t / (2.0 * el0.a_km);
  x[4] = -2.0 * gain / (1.0 + rho2);
  x[10] = 1.1 * indirect.delta_v_mps * 1e-3 / v_t;
  nlopt::opt opt(nlopt::LN_COBYLA, 11);
  int evaluations = 0;
  opt.set_min_objective([](const std::vector<double>& z, std::vector<double>&, void*) { return z[10]; }, nullptr);
  // The final orbit as 5 equality constraints (a/a_T − 1, h, k, p, q), tolerance 1e-4.
  using Fly = decltype(fly);
  struct Ctx {
    Fly* flight;
    int* evaluations;
  } ctx{&fly, &evaluations};
  opt.add_equality_mconstraint(
      [](unsigned m, double* result, unsigned n, const double* z, double*, void* data) {
        auto* c = static_cast<Ctx*>(data);
        ++*c->evaluations;
        const State y = (*c->flight)(std::vector<double>(z, z + n));
        result[0] = y[0] - 1.0;
        for (unsigned i = 1; i < m; ++i) result[i] = y[i];
      },
      &ctx, std::vector<double>(5, 1e-4));
  opt.set_initial_step(std::vector<double>{0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 0.01});
  opt.set_xtol_rel(1e-6);
  opt.set_maxeval(3000);
  double tau = 0.0;
  try {
    opt.optimize(x, tau);
  } catch (const nlopt::roundoff_limited&) {
  }
  const State end = fly(x);
  const double direct_mps = 1000.0 * x[10] * v_t;
  std::printf("direct (COBYLA, %d flights): %.1f m/s, final a %.1f km e %.1e i %.4f deg; indirect %.1f m/s (%+.2f %%)\n",
              evaluations, direct_mps, end[0] * a_t, std::hypot(end[1], end[2]),
              2.0 * std::atan(std::hypot(end[3], end[4])) * kDegPerRad, indirect.delta_v_mps,
              100.0 * (direct_mps / indirect.delta_v_mps - 1.0));
  // Constraint slack 1e-4 in e and i is worth ≤ ~1e-4 V ≈ 0.5 m/s of Δv.
  EXPECT_GE(direct_mps, indirect.delta_v_mps - 1.0);
  EXPECT_LT(direct_mps, 1.01 * indirect.delta_v_mps);
}

// With the Earth's shadow (2017-06-08, GTO at 6°): longer, the same final orbit, eclipse time
// reported; with J2 the final node is reported and the Δv moves by a few m/s.
TEST(AveragedMinimumTime, ShadowAndJ2) {
  AveragedTransferOptions options;
  options.epoch_days_since_j2000_tt = days_since_j2000(2017, 6, 8, 0, 0, 0.0);
  const AveragedTransfer two_body = solve_or_fail(gto(6.0), options);
  options.earth_shadow = true;
  const AveragedTransfer shadow = solve_or_fail(gto(6.0), options);
  EXPECT_GT(shadow.time_s, two_body.time_s);
  EXPECT_GT(shadow.eclipse_time_s, 0.0);
  EXPECT_DOUBLE_EQ(two_body.eclipse_time_s, 0.0);
  expect_on_target(shadow, kGeoRadiusKm);
  // The lit time is what thrusts: at least the two-body transfer's worth of it.
  EXPECT_GE(shadow.time_s - shadow.eclipse_time_s, 0.99 * two_body.time_s);
  options.j2 = true;
  const AveragedTransfer both = solve_or_fail(gto(6.0), options);
  expect_on_target(both, kGeoRadiusKm);
  EXPECT_TRUE(std::isfinite(both.final_raan_deg));
  EXPECT_NEAR(both.delta_v_mps, shadow.delta_v_mps, 0.01 * shadow.delta_v_mps);
  std::printf("shadow: +%.2f days (eclipse %.2f days); with J2: dv %.1f m/s, final RAAN %.1f deg\n",
              (shadow.time_s - two_body.time_s) / 86400.0, shadow.eclipse_time_s / 86400.0, both.delta_v_mps,
              both.final_raan_deg);
}

// J2 on a circular start: the equatorial target makes the problem symmetric about the pole, and
// on the two-body extremal J2's secular terms in the Hamiltonian vanish with their derivatives
// in a and i (averaged_minimum_time.cpp), so the two-body unknowns are the J2 solve's too, found
// in as many flights (one where the circular optimum is the start's, 28.5°; at 51.6° the shot
// from it takes 8 either way). J2 turns the node (the final RAAN) and changes the revolutions,
// not the Δv or the transfer time. Work counted: flights.
TEST(AveragedMinimumTime, CircularStartsJ2OptimumIsItsTwoBodyOne) {
  // Both solves meet the shooting goal (kShootingTol, 1e-8) on unknowns that are O(1).
  constexpr double kUnknownsTolerance = 1e-7;
  AveragedTransferOptions options;
  options.specific_impulse_s = 1000.0;
  for (const double i_deg : {28.5, 51.6}) {
    SCOPED_TRACE(i_deg);
    options.j2 = false;
    const AveragedTransfer two_body = solve_or_fail(circular(7000.0, i_deg), options);
    options.j2 = true;
    const AveragedTransfer j2 = solve_or_fail(circular(7000.0, i_deg), options);
    EXPECT_EQ(j2.trajectories, two_body.trajectories);
    ASSERT_EQ(j2.shooting_unknowns.size(), two_body.shooting_unknowns.size());
    EXPECT_LT((j2.shooting_unknowns - two_body.shooting_unknowns).cwiseAbs().maxCoeff(), kUnknownsTolerance);
    EXPECT_NEAR(j2.delta_v_mps, two_body.delta_v_mps, 1e-6 * two_body.delta_v_mps);
    EXPECT_NEAR(j2.time_s, two_body.time_s, 1e-6 * two_body.time_s);
    expect_on_target(j2, kGeoRadiusKm);
    EXPECT_GT(std::abs(j2.final_raan_deg - two_body.final_raan_deg), 1.0);
    EXPECT_NE(j2.revolutions, two_body.revolutions);
  }
}

// A warm start from a solved transfer's own unknowns is within the shooting's goal at once: one
// trajectory, sampled for the answer rather than flown again (solve and finish share it), so
// the same transfer to the last bit. Without the shadow it was shot with λ_η(0) = 0 and the
// answer's λ_η is moved to its transversality value, λ_η(τ_f) = 0; with it λ_η(τ_f) is a
// residual, within the shadow's shooting goal (kShadowShootingTol, 1e-6).
TEST(AveragedMinimumTime, WarmStartFromItsOwnUnknownsFliesOnce) {
  constexpr double kShootingGoal = 1e-6;
  for (const bool shadow_and_j2 : {false, true}) {
    SCOPED_TRACE(shadow_and_j2);
    AveragedTransferOptions options;
    options.epoch_days_since_j2000_tt = days_since_j2000(2017, 6, 8, 0, 0, 0.0);
    options.earth_shadow = shadow_and_j2;
    options.j2 = shadow_and_j2;
    const AveragedTransfer cold = solve_or_fail(gto(6.0), options);
    options.warm_start = cold.shooting_unknowns;
    const AveragedTransfer warm = solve_or_fail(gto(6.0), options);
    EXPECT_EQ(warm.trajectories, 1);
    EXPECT_EQ(warm.delta_v_mps, cold.delta_v_mps);
    EXPECT_EQ(warm.time_s, cold.time_s);
    for (const AveragedTransfer* t : {&cold, &warm}) {
      const AveragedPoint end = t->trajectory.at(t->time_s);
      EXPECT_LT(std::abs(end.mass_costate), kShootingGoal);
    }
  }
}

// The shadow's shooting goal sits above its residuals' integration noise (kShadowShootingTol in
// averaged_minimum_time.cpp): with the two-body goal this solve stalled at 1.55e-8, the
// continuation halved its step and solved again, 317,145 right-hand sides; measured with it
// 38,408 (the goal then 3e-8), 15,308 at 7a6c102. Work counted, not time: the bound is 2.6
// times the first of these, a third of the stall's.
TEST(AveragedMinimumTime, ShadowSolveDoesNotStallAtItsNoiseFloor) {
  constexpr long kMaxRhsEvaluations = 100'000;
  AveragedTransferOptions options;
  options.earth_shadow = true;
  options.epoch_days_since_j2000_tt = days_since_j2000(2017, 6, 8, 0, 0, 0.0);
  const AveragedTransfer t = solve_or_fail(gto(6.0), options);
  expect_on_target(t, kGeoRadiusKm);
  EXPECT_LT(t.rhs_evaluations, kMaxRhsEvaluations);
}

// Solves that failed with a shadow goal of 3e-8 (kShadowShootingTol), stalled above it: at
// 3e-5 N/kg, a transfer of a year and more through several eclipse seasons, from the GTO at 27°
// (epoch 2021-04-15, RAAN 30°, with J2: the continuation ran out of steps at 1.2 % of the
// Earth's shadow) and the super-synchronous orbit at 28° (2021-11-15, RAAN 100°: its work
// budget spent, 860 trajectories). Measured with BM_ShadowedSolves at 3e-8.
TEST(AveragedMinimumTime, LongShadowedTransfersConverge) {
  struct Case {
    EllipticalStartOrbit start;
    int month;
    bool j2;
  };
  const Case cases[] = {{{kRe + 250.0, kRe + 35786.0, 27.0, 30.0, 180.0}, 4, true},
                        {{kRe + 410.0, kRe + 63000.0, 28.0, 100.0, 180.0}, 11, false}};
  for (const Case& c : cases) {
    AveragedTransferOptions options;
    options.thrust_to_mass_n_per_kg = 3e-5;
    options.specific_impulse_s = 1800.0;
    options.epoch_days_since_j2000_tt = days_since_j2000(2021, c.month, 15, 0, 0, 0.0);
    options.j2 = c.j2;
    const AveragedTransfer unshadowed = solve_or_fail(c.start, options);
    options.earth_shadow = true;
    const AveragedTransfer shadowed = solve_or_fail(c.start, options);
    expect_on_target(shadowed, kGeoRadiusKm);
    EXPECT_GT(shadowed.time_s, unshadowed.time_s);
    EXPECT_GT(shadowed.eclipse_time_s, 0.0);
  }
}

TEST(AveragedMinimumTime, BadInputNamesTheField) {
  AveragedTransferOptions options;
  auto field_of = [&](const EllipticalStartOrbit& start, const AveragedTransferOptions& o) {
    const auto r = solve_averaged_minimum_time(start, o);
    EXPECT_FALSE(r.ok());
    if (r.ok()) return std::string();
    EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
    return r.error().violations.empty() ? std::string() : r.error().violations.front().field;
  };
  EXPECT_EQ(field_of({20000.0, 10000.0, 6.0, 0.0, 0.0}, options), "initial_elliptical_orbit.apogee_radius_km");
  EXPECT_EQ(field_of({6400.0, 42164.0, 6.0, 0.0, 0.0}, options), "initial_elliptical_orbit.perigee_radius_km");
  AveragedTransferOptions strong = options;
  strong.thrust_to_mass_n_per_kg = 0.5;
  EXPECT_EQ(field_of(gto(6.0), strong), "thrust_to_mass_n_per_kg");
  AveragedTransferOptions isp = options;
  isp.specific_impulse_s = -1.0;
  EXPECT_EQ(field_of(gto(6.0), isp), "specific_impulse_s");
}

// The work budget stops a solve with kBudgetExceeded, naming the budget.
TEST(AveragedMinimumTime, WorkBudget) {
  AveragedTransferOptions options;
  options.max_rhs_evaluations = 2000;
  const auto r = solve_averaged_minimum_time(gto(6.0), options);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kBudgetExceeded);
  EXPECT_NE(r.error().message.find("2000"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace apsis
