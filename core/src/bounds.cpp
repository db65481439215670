// The impulsive optimum between two circular orbits and the bounds attached to every plan.
#include "apsis/bounds.hpp"

#include <algorithm>
#include <boost/math/tools/minima.hpp>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>

#include "apsis/constants.hpp"

namespace apsis {

namespace {

// Brent's bracket is located on a grid first: the split costs are sums of terms
// sqrt(A − B cos s), convex where A ≫ B but concave where A ≈ B (a pure plane change at one
// speed costs 2v sin(s/2)), so a sum of them can have a minimum at either end or inside. A grid
// of this many intervals puts Brent in the right basin; Brent then resolves it.
constexpr int kSplitGridIntervals = 12;
constexpr int kApoapsisGridIntervals = 48;
// Brent's precision: half the mantissa, the best a minimiser can do on a smooth minimum
// (f(x* + δ) − f(x*) ~ δ², so δ below √ε is invisible in f).
constexpr int kBrentBits = std::numeric_limits<double>::digits / 2;
constexpr std::uintmax_t kBrentMaxIterations = 100;

struct Minimum1d {
  double x = 0.0;
  double f = 0.0;
};

// Global minimum of f on [lo, hi]: best grid point (ends included), then Brent between its
// neighbours.
Minimum1d minimise_on_interval(const std::function<double(double)>& f, double lo, double hi,
                               int intervals) {
  if (!(hi > lo)) return {lo, f(lo)};
  Minimum1d best{lo, f(lo)};
  int best_j = 0;
  for (int j = 1; j <= intervals; ++j) {
    const double x = lo + (hi - lo) * j / intervals;
    const double fx = f(x);
    if (fx < best.f) {
      best = {x, fx};
      best_j = j;
    }
  }
  const double a = lo + (hi - lo) * std::max(0, best_j - 1) / intervals;
  const double b = lo + (hi - lo) * std::min(intervals, best_j + 1) / intervals;
  std::uintmax_t iterations = kBrentMaxIterations;
  const auto [x, fx] = boost::math::tools::brent_find_minima(f, a, b, kBrentBits, iterations);
  if (fx < best.f) best = {x, fx};
  return best;
}

// Magnitude of the impulse that turns speed v0 into v1 with the plane turned by angle s.
double impulse_kmps(double v0, double v1, double s_rad) {
  return std::sqrt(std::max(0.0, v0 * v0 + v1 * v1 - 2.0 * v0 * v1 * std::cos(s_rad)));
}

// Speed at radius r on the conic with periapsis and apoapsis radii r and r_other.
double conic_speed_kmps(double r_km, double r_other_km) {
  return std::sqrt(kMuEarthKm3PerS2 * (2.0 / r_km - 2.0 / (r_km + r_other_km)));
}

struct ThreeImpulse {
  double delta_v_kmps = 0.0;
  double first_split_rad = 0.0;
};

// Three impulses through apoapsis r_a ≥ max(r1, r2): out of the initial circle onto the ellipse
// (r1, r_a), at r_a onto the ellipse (r2, r_a), at r2 into the target circle. The plane change
// is split s1, s2, Δi − s1 − s2 over the three and minimised, s2 outer, s1 inner.
ThreeImpulse three_impulse(double r1, double r2, double di_rad, double r_a) {
  const double v_circ1 = std::sqrt(kMuEarthKm3PerS2 / r1);
  const double v_circ2 = std::sqrt(kMuEarthKm3PerS2 / r2);
  const double v1 = conic_speed_kmps(r1, r_a);
  const double va1 = conic_speed_kmps(r_a, r1);
  const double va2 = conic_speed_kmps(r_a, r2);
  const double v2 = conic_speed_kmps(r2, r_a);
  double best_s1 = 0.0;
  auto inner = [&](double s2) {
    const double dv2 = impulse_kmps(va1, va2, s2);
    const Minimum1d m = minimise_on_interval(
        [&](double s1) {
          return impulse_kmps(v_circ1, v1, s1) + dv2 + impulse_kmps(v2, v_circ2, di_rad - s1 - s2);
        },
        0.0, di_rad - s2, kSplitGridIntervals);
    best_s1 = m.x;
    return m.f;
  };
  const Minimum1d outer = minimise_on_interval(inner, 0.0, di_rad, kSplitGridIntervals);
  inner(outer.x);  // leaves best_s1 at the outer optimum
  return {outer.f, best_s1};
}

}  // namespace

ImpulsiveOptimum impulsive_optimum(const CircularOrbit& initial, const CircularOrbit& target) {
  const double r1 = initial.radius_km;
  const double r2 = target.radius_km;
  const double di = std::abs(target.inclination_deg - initial.inclination_deg) * kRadPerDeg;
  const double v_circ1 = std::sqrt(kMuEarthKm3PerS2 / r1);
  const double v_circ2 = std::sqrt(kMuEarthKm3PerS2 / r2);

  // Two impulses (Hohmann), the plane change split s at the first, Δi − s at the second.
  const double v1 = conic_speed_kmps(r1, r2);
  const double v2 = conic_speed_kmps(r2, r1);
  const Minimum1d two = minimise_on_interval(
      [&](double s) { return impulse_kmps(v_circ1, v1, s) + impulse_kmps(v2, v_circ2, di - s); },
      0.0, di, kSplitGridIntervals);

  ImpulsiveOptimum best;
  best.delta_v_mps = 1000.0 * two.f;
  best.impulses = 2;
  best.first_impulse_plane_change_deg = two.x * kDegPerRad;

  // Three impulses, over x = max(r1, r2)/r_a in (0, 1]: x = 1 is the Hohmann transfer again
  // (the third impulse vanishes), x → 0 the bi-elliptic limit, where the middle impulse turns
  // the plane for nothing and the first and last cost (√2 − 1)·V each.
  const double r_max = std::max(r1, r2);
  const double limit_kmps = (std::sqrt(2.0) - 1.0) * (v_circ1 + v_circ2);
  auto three_at = [&](double x) {
    return x <= 0.0 ? limit_kmps : three_impulse(r1, r2, di, r_max / x).delta_v_kmps;
  };
  const Minimum1d three = minimise_on_interval(three_at, 0.0, 1.0, kApoapsisGridIntervals);
  // Only a real improvement counts as three impulses: x = 1 is the two-impulse transfer, and
  // next to it the three-impulse cost is flat to within the minimisers' resolution, so an
  // apoapsis a few metres above r2 can "win" by micrometres per second. Below 1e-6 of the
  // total (4 mm/s for LEO–GEO, under the 0.1 m/s the planner reports) it is the same transfer.
  constexpr double kThreeImpulseMinGain = 1e-6;
  const double improvement_kmps = two.f - three.f;
  if (improvement_kmps > kThreeImpulseMinGain * two.f && three.x < 1.0) {
    best.delta_v_mps = 1000.0 * three.f;
    best.impulses = 3;
    if (three.x > 0.0) {
      best.intermediate_apoapsis_km = r_max / three.x;
      best.first_impulse_plane_change_deg =
          three_impulse(r1, r2, di, r_max / three.x).first_split_rad * kDegPerRad;
    } else {
      best.first_impulse_plane_change_deg = 0.0;
    }
  }
  return best;
}

TransferBounds transfer_bounds(const CircularOrbit& initial, const CircularOrbit& target,
                               double delta_v_mps) {
  TransferBounds bounds;
  bounds.impulsive_optimum_mps = impulsive_optimum(initial, target).delta_v_mps;
  // The averaged solution can fail to converge for orbits outside its model; the bound is then
  // reported as 0 ("not available") rather than failing the plan it is attached to.
  auto averaged = averaged_minimum_time(initial, target);
  bounds.low_thrust_limit_mps = averaged ? averaged->delta_v_mps : 0.0;
  bounds.edelbaum_mps = edelbaum_delta_v_mps(initial, target);
  if (bounds.impulsive_optimum_mps > 0.0) {
    bounds.gap_to_impulsive_optimum_percent =
        (delta_v_mps - bounds.impulsive_optimum_mps) / bounds.impulsive_optimum_mps * 100.0;
  }
  return bounds;
}

}  // namespace apsis
