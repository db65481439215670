// The impulsive optimum (core/src/bounds.cpp) against an independent numerical minimisation:
// impulses computed as differences of 3-D velocity vectors (not the law of cosines the planner
// uses) and minimised by a dense grid (two impulses) or NLopt's Nelder–Mead from a lattice of
// starts (three impulses, over the apoapsis and both free splits).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <vector>

#include "apsis/bounds.hpp"
#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"

namespace apsis {
namespace {

// Velocity on an orbit of inclination i (about the x axis, the line of nodes) at the node
// on +x (sign +1) or −x (sign −1), for speed v.
Vector3 node_velocity(double v_kmps, double inclination_rad, double node_sign) {
  return node_sign * v_kmps * Vector3(0.0, std::cos(inclination_rad), std::sin(inclination_rad));
}

double conic_speed(double r, double r_other) {
  const double a = 0.5 * (r + r_other);
  return std::sqrt(kMuEarthKm3PerS2 * (2.0 / r - 1.0 / a));
}

// Two impulses at the two nodes, the transfer orbit inclined at i1 − s (toward i2).
double two_impulse_vector_kmps(const CircularOrbit& o1, const CircularOrbit& o2, double s_rad) {
  const double i1 = o1.inclination_deg * kRadPerDeg;
  const double i2 = o2.inclination_deg * kRadPerDeg;
  const double sign = i2 >= i1 ? 1.0 : -1.0;
  const double it = i1 + sign * s_rad;
  const double v1c = std::sqrt(kMuEarthKm3PerS2 / o1.radius_km);
  const double v2c = std::sqrt(kMuEarthKm3PerS2 / o2.radius_km);
  const double vp = conic_speed(o1.radius_km, o2.radius_km);
  const double va = conic_speed(o2.radius_km, o1.radius_km);
  return (node_velocity(vp, it, 1.0) - node_velocity(v1c, i1, 1.0)).norm() +
         (node_velocity(v2c, i2, -1.0) - node_velocity(va, it, -1.0)).norm();
}

// Three impulses through apoapsis r_a: planes i1 + s1 (first ellipse), i1 + s1 + s2 (second).
double three_impulse_vector_kmps(const CircularOrbit& o1, const CircularOrbit& o2, double r_a,
                                 double s1, double s2) {
  const double i1 = o1.inclination_deg * kRadPerDeg;
  const double i2 = o2.inclination_deg * kRadPerDeg;
  const double sign = i2 >= i1 ? 1.0 : -1.0;
  const double ia = i1 + sign * s1;
  const double ib = ia + sign * s2;
  const double r1 = o1.radius_km;
  const double r2 = o2.radius_km;
  return (node_velocity(conic_speed(r1, r_a), ia, 1.0) -
          node_velocity(std::sqrt(kMuEarthKm3PerS2 / r1), i1, 1.0))
             .norm() +
         (node_velocity(conic_speed(r_a, r2), ib, -1.0) -
          node_velocity(conic_speed(r_a, r1), ia, -1.0))
             .norm() +
         (node_velocity(std::sqrt(kMuEarthKm3PerS2 / r2), i2, 1.0) -
          node_velocity(conic_speed(r2, r_a), ib, 1.0))
             .norm();
}

struct GridMinimum {
  double s_rad;
  double dv_kmps;
};

// Dense grid over s in [−10°, Δi + 10°] (a split outside [0, Δi] is allowed and never wins).
GridMinimum two_impulse_grid(const CircularOrbit& o1, const CircularOrbit& o2) {
  const double di = std::abs(o2.inclination_deg - o1.inclination_deg) * kRadPerDeg;
  const double lo = -10.0 * kRadPerDeg;
  const double hi = di + 10.0 * kRadPerDeg;
  constexpr int kPoints = 400001;
  GridMinimum best{0.0, std::numeric_limits<double>::infinity()};
  for (int j = 0; j < kPoints; ++j) {
    const double s = lo + (hi - lo) * j / (kPoints - 1);
    const double dv = two_impulse_vector_kmps(o1, o2, s);
    if (dv < best.dv_kmps) best = {s, dv};
  }
  return best;
}

struct ThreeMinimum {
  double x;  // max(r1, r2)/r_a
  double s1_rad;
  double dv_kmps;
};

// Nelder–Mead on (x, s1, s2) from a lattice of starts; x is kept ≥ kMinX (r_a ≤ r_max/kMinX).
constexpr double kMinX = 1e-7;
ThreeMinimum three_impulse_nlopt(const CircularOrbit& o1, const CircularOrbit& o2) {
  const double di = std::abs(o2.inclination_deg - o1.inclination_deg) * kRadPerDeg;
  const double r_max = std::max(o1.radius_km, o2.radius_km);
  struct Data {
    const CircularOrbit* o1;
    const CircularOrbit* o2;
    double r_max;
  } data{&o1, &o2, r_max};
  auto objective = [](unsigned, const double* z, double*, void* d) {
    const auto* dd = static_cast<const Data*>(d);
    return three_impulse_vector_kmps(*dd->o1, *dd->o2, dd->r_max / z[0], z[1], z[2]);
  };
  ThreeMinimum best{1.0, 0.0, std::numeric_limits<double>::infinity()};
  const double split_hi = std::max(di, 1e-6) + 0.2;
  for (double x0 : {1e-4, 0.01, 0.1, 0.3, 0.6, 0.95}) {
    for (double f1 : {0.0, 0.25, 0.5}) {
      for (double f2 : {0.1, 0.5, 0.9}) {
        nlopt::opt opt(nlopt::LN_NELDERMEAD, 3);
        opt.set_lower_bounds({kMinX, -0.2, -0.2});
        opt.set_upper_bounds({1.0, split_hi, split_hi});
        opt.set_min_objective(objective, &data);
        opt.set_xtol_abs(1e-13);
        opt.set_ftol_abs(1e-15);
        opt.set_maxeval(20000);
        std::vector<double> z{x0, f1 * di, f2 * di};
        double f = 0.0;
        try {
          opt.optimize(z, f);
        } catch (const nlopt::roundoff_limited&) {
          f = objective(3, z.data(), nullptr, &data);
        }
        if (f < best.dv_kmps) best = {z[0], z[1], f};
      }
    }
  }
  return best;
}

// The closed form and the oracle minimise the same function to within machine precision on
// different paths: the grid's error is f''·h²/2 with h = 2.4e-6 rad (f'' ≲ 10 km/s per rad²:
// 3e-11 km/s), Nelder–Mead's its ftol; 1e-5 m/s is far above both and far below anything that
// matters (the planner reports Δv to 0.1 m/s).
constexpr double kAgreementMps = 1e-5;
// The splits agree to √(2·kAgreement/f''): a flat minimum pins the angle only that well.
constexpr double kSplitAgreementDeg = 2e-3;
// Where the oracle's apoapsis is capped (x ≥ kMinX) and the infimum lies at infinity, the
// oracle stays above it by the O(x) term: the first impulse falls short of √2·V1 by V1·x/2.
constexpr double kInfinityGapMps = 1e3 * 8.0 * kMinX;

struct Case {
  const char* name;
  CircularOrbit initial;
  CircularOrbit target;
};

class ImpulsiveOptimumAgainstOracle : public ::testing::TestWithParam<Case> {};

TEST_P(ImpulsiveOptimumAgainstOracle, MatchesIndependentMinimisation) {
  const Case& c = GetParam();
  const ImpulsiveOptimum opt = impulsive_optimum(c.initial, c.target);
  const GridMinimum two = two_impulse_grid(c.initial, c.target);
  const ThreeMinimum three = three_impulse_nlopt(c.initial, c.target);
  const double oracle_mps = 1000.0 * std::min(two.dv_kmps, three.dv_kmps);
  RecordProperty("delta_v_mps", std::to_string(opt.delta_v_mps));
  std::printf("%s: optimum %.4f m/s, %d impulses, first split %.4f deg%s; oracle two %.4f "
              "(split %.4f deg), three %.4f (x %.3g)\n",
              c.name, opt.delta_v_mps, opt.impulses, opt.first_impulse_plane_change_deg,
              opt.intermediate_apoapsis_km
                  ? (", r_a " + std::to_string(*opt.intermediate_apoapsis_km) + " km").c_str()
                  : "",
              1000.0 * two.dv_kmps, two.s_rad * kDegPerRad, 1000.0 * three.dv_kmps, three.x);
  // The closed form is an infimum: never above the oracle, never below it by more than the
  // oracle's own error (at infinite apoapsis, the capped apoapsis).
  const bool at_infinity = opt.impulses == 3 && !opt.intermediate_apoapsis_km;
  EXPECT_LE(opt.delta_v_mps, oracle_mps + kAgreementMps);
  EXPECT_GE(opt.delta_v_mps, oracle_mps - kAgreementMps - (at_infinity ? kInfinityGapMps : 0.0));
  if (opt.impulses == 2) {
    EXPECT_LE(1000.0 * two.dv_kmps, 1000.0 * three.dv_kmps + kAgreementMps);
    EXPECT_NEAR(opt.first_impulse_plane_change_deg, two.s_rad * kDegPerRad, kSplitAgreementDeg);
  } else {
    EXPECT_LT(1000.0 * three.dv_kmps, 1000.0 * two.dv_kmps);
    if (at_infinity) {
      EXPECT_LT(three.x, 1e-3) << "the oracle's best apoapsis should run off to the cap";
    } else {
      const double r_max = std::max(c.initial.radius_km, c.target.radius_km);
      EXPECT_NEAR(*opt.intermediate_apoapsis_km, r_max / three.x,
                  1e-2 * *opt.intermediate_apoapsis_km);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    SmallPaperLargeAndCoplanar, ImpulsiveOptimumAgainstOracle,
    ::testing::Values(Case{"small_1deg", {7000.0, 1.0}, {42241.0, 0.0}},
                      Case{"paper", {7000.0, 28.5}, {42241.0, 0.0}},
                      Case{"large_60deg", {7000.0, 60.0}, {42241.0, 0.0}},
                      Case{"large_50deg_from_6678", {6678.137, 50.0}, {42164.0, 0.0}},
                      Case{"plane_change_only_60deg", {7000.0, 0.0}, {7000.0, 60.0}},
                      Case{"coplanar_hohmann", {7178.0, 98.0}, {20000.0, 98.0}},
                      Case{"coplanar_bielliptic_ratio_20", {7000.0, 0.0}, {140000.0, 0.0}}),
    [](const ::testing::TestParamInfo<Case>& p) { return p.param.name; });

// The two-impulse optimum satisfies the stationarity condition of the split
// V1 vp sin s / Δv1 = va V2 sin(Δi − s) / Δv2 (equal marginal cost of plane change at both).
TEST(ImpulsiveOptimum, PaperSplitIsStationary) {
  const CircularOrbit o1{7000.0, 28.5};
  const CircularOrbit o2{42241.0, 0.0};
  const ImpulsiveOptimum opt = impulsive_optimum(o1, o2);
  ASSERT_EQ(opt.impulses, 2);
  const double s = opt.first_impulse_plane_change_deg * kRadPerDeg;
  const double di = 28.5 * kRadPerDeg;
  const double v1 = std::sqrt(kMuEarthKm3PerS2 / o1.radius_km);
  const double v2 = std::sqrt(kMuEarthKm3PerS2 / o2.radius_km);
  const double vp = conic_speed(o1.radius_km, o2.radius_km);
  const double va = conic_speed(o2.radius_km, o1.radius_km);
  const double dv1 = std::sqrt(v1 * v1 + vp * vp - 2 * v1 * vp * std::cos(s));
  const double dv2 = std::sqrt(va * va + v2 * v2 - 2 * va * v2 * std::cos(di - s));
  // Brent places s to √ε·|s| relative; the marginal costs then agree to f''·δs ~ 1e-7 km/s.
  EXPECT_NEAR(v1 * vp * std::sin(s) / dv1, va * v2 * std::sin(di - s) / dv2, 1e-6);
  // Never worse than doing the whole plane change at apogee (the paper's three-impulse row
  // keeps the Hohmann burns separate and is dearer still).
  EXPECT_LT(opt.delta_v_mps, 1000.0 * (vp - v1 + std::sqrt(va * va + v2 * v2 -
                                                          2 * va * v2 * std::cos(di))));
  EXPECT_LT(opt.delta_v_mps, impulsive_reference(o1, o2).total_mps);
}

// Where three impulses start to win from a 300 km LEO to GEO: the literature's "about 38.5°"
// (Zondervan et al. 1984) is a claim this test checks against our own bisection.
TEST(ImpulsiveOptimum, ThreeImpulsesWinAboveAbout38DegFromLowOrbitToGeo) {
  auto impulses_at = [](double di_deg) {
    return impulsive_optimum({6678.137, di_deg}, {42164.0, 0.0}).impulses;
  };
  EXPECT_EQ(impulses_at(30.0), 2);
  EXPECT_EQ(impulses_at(50.0), 3);
  double lo = 30.0;
  double hi = 50.0;
  while (hi - lo > 0.01) {
    const double mid = 0.5 * (lo + hi);
    (impulses_at(mid) == 2 ? lo : hi) = mid;
  }
  std::printf("three impulses win above %.2f deg from 6678.137 km to 42164 km\n", lo);
  EXPECT_NEAR(lo, 38.5, 1.0);
}

TEST(TransferBounds, GapIsRelativeToTheImpulsiveOptimum) {
  const CircularOrbit o1{7000.0, 28.5};
  const CircularOrbit o2{42241.0, 0.0};
  const double optimum = impulsive_optimum(o1, o2).delta_v_mps;
  const TransferBounds b = transfer_bounds(o1, o2, 1.1 * optimum);
  EXPECT_DOUBLE_EQ(b.impulsive_optimum_mps, optimum);
  EXPECT_NEAR(b.gap_to_impulsive_optimum_percent, 10.0, 1e-9);
  EXPECT_DOUBLE_EQ(b.edelbaum_mps, edelbaum_delta_v_mps(o1, o2));
  auto averaged = averaged_minimum_time(o1, o2);
  EXPECT_DOUBLE_EQ(b.low_thrust_limit_mps, averaged ? averaged->delta_v_mps : 0.0);
}

}  // namespace
}  // namespace apsis
