// Orbit-averaged Gauss equations: quadrature nodes, exact shadow boundaries, J2 secular drift,
// and the optimal-control kernel with its derivatives.
//
// Why automatic differentiation: the costate equation λ̇ = −∂H̄/∂x must be the derivative of
// the same quadrature that gives the state rates, or the shooting converges to a point that is
// not a stationary point of the discretized problem. Forward mode (Eigen's AutoDiffScalar: h and k
// through the node formulas, a, p and q in closed form) gives it with the nodes held fixed. The
// nodes move with the shadow's boundaries, but the thrust is continuous across them (ν is 1 on
// the penumbra's surface and 0 on the umbra's), so the Leibniz boundary terms of adjacent arcs
// cancel and the fixed-node derivative is the quadrature's own to its accuracy: against central
// differences 3e-9 of the lit fraction's gradient at 16 nodes (the penumbra's arcs integrated
// in a variable that removes ν's square-root ends, for_each_node), checked in
// averaged_dynamics_test. The cylinder this model had before needed dF_b/dx = −S_x/S_F on its
// boundaries, which diverges as the orbit grazes it.
#include "apsis/averaged_dynamics.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <mutex>
#include <type_traits>
#include <utility>
#include <boost/math/tools/toms748_solve.hpp>
#include <optional>
#include <unsupported/Eigen/AutoDiff>

namespace apsis {

namespace {

using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 5, 1>>;
// Derivatives in h and k only (optimal_averaged_rates).
using AdEccentricity = Eigen::AutoDiffScalar<Eigen::Vector2d>;

double value_of(double x) { return x; }
double value_of(const Ad& x) { return x.value(); }

template <class T>
struct Slow {
  T a, h, k, p, q;
};

Slow<double> slow_of(const Equinoctial& el) { return {el.a_km, el.h, el.k, el.p, el.q}; }

// The elements as independent variables: derivative slot i is d/dx_i.
Slow<Ad> seeded(const Equinoctial& el) {
  using D = Eigen::Matrix<double, 5, 1>;
  return {Ad(el.a_km, D::Unit(0)), Ad(el.h, D::Unit(1)), Ad(el.k, D::Unit(2)),
          Ad(el.p, D::Unit(3)), Ad(el.q, D::Unit(4))};
}

// h and k as the independent variables, a, p and q constants.
Slow<AdEccentricity> seeded_eccentricity(const Equinoctial& el) {
  using D = Eigen::Vector2d;
  return {AdEccentricity(el.a_km, D::Zero()), AdEccentricity(el.h, D::Unit(0)), AdEccentricity(el.k, D::Unit(1)),
          AdEccentricity(el.p, D::Zero()), AdEccentricity(el.q, D::Zero())};
}

// An eccentric longitude F with its cosine and sine: the quadrature's nodes come in pairs
// symmetric about their panel's middle m, F = m ± d, whose cosines and sines follow from those of
// m and d (for_each_node: one sincos per pair and one per panel, not one per node, and none for
// the penumbral nodes' own variable). With the shadow's real quartic (trig_quadratic_roots),
// bench/averaged_bench.cpp's BM_OptimalAveragedRates, medians alternated with a build of
// b76de8c on one core: GTO two-body 5.5–6.0 → 5.0–5.1 µs, in an eclipse season with J2
// 13.4–15.3 → 9.6–10.1 µs.
struct Angle {
  double rad, cos, sin;
};

Angle angle_of(double rad) { return {rad, std::cos(rad), std::sin(rad)}; }

// m + d and m − d from m and d.
std::pair<Angle, Angle> sum_and_difference(const Angle& m, const Angle& d) {
  return {{m.rad + d.rad, m.cos * d.cos - m.sin * d.sin, m.sin * d.cos + m.cos * d.sin},
          {m.rad - d.rad, m.cos * d.cos + m.sin * d.sin, m.sin * d.cos - m.cos * d.sin}};
}

// Geometry at eccentric longitude F (Broucke & Cefola): position (x, y) in the f–g plane.
template <class T>
struct NodeTerms {
  T x, y;
  T r;
  T cos_l, sin_l;
  T one_minus_e2;
  T r_over_a;  // dM/dF: the time weight
};

template <class T>
NodeTerms<T> node_terms(const Slow<T>& s, const Angle& f_ecc) {
  using std::sqrt;
  NodeTerms<T> t;
  t.one_minus_e2 = 1.0 - s.h * s.h - s.k * s.k;
  const T beta = 1.0 / (1.0 + sqrt(t.one_minus_e2));
  const double cf = f_ecc.cos;
  const double sf = f_ecc.sin;
  t.x = s.a * ((1.0 - s.h * s.h * beta) * cf + s.h * s.k * beta * sf - s.k);
  t.y = s.a * (s.h * s.k * beta * cf + (1.0 - s.k * s.k * beta) * sf - s.h);
  t.r_over_a = 1.0 - s.k * cf - s.h * sf;
  t.r = s.a * t.r_over_a;
  t.cos_l = t.x / t.r;
  t.sin_l = t.y / t.r;
  return t;
}

// RTN Gauss equations (modified equinoctial form with MEE f = k, g = h, h = q, k = p, and
// da/dt = 2a²/h_ang · (e sin ν a_r + (p/r) a_t), e sin ν = k sin L − h cos L).
template <class T>
Eigen::Matrix<T, 5, 3> rtn_rows(const Slow<T>& s, const NodeTerms<T>& t) {
  using std::sqrt;
  const T semi_latus = s.a * t.one_minus_e2;
  const T sq = sqrt(semi_latus / kMuEarthKm3PerS2);
  const T w = 1.0 + s.k * t.cos_l + s.h * t.sin_l;
  const T a2_over_hang = s.a * s.a / (kMuEarthKm3PerS2 * sq);
  const T s2 = 1.0 + s.p * s.p + s.q * s.q;
  const T node_term = (s.q * t.sin_l - s.p * t.cos_l) / w;
  Eigen::Matrix<T, 5, 3> b;
  b(0, 0) = 2.0 * a2_over_hang * (s.k * t.sin_l - s.h * t.cos_l);
  b(0, 1) = 2.0 * a2_over_hang * w;
  b(0, 2) = T(0.0);
  b(1, 0) = -sq * t.cos_l;
  b(1, 1) = sq * ((w + 1.0) * t.sin_l + s.h) / w;
  b(1, 2) = sq * s.k * node_term;
  b(2, 0) = sq * t.sin_l;
  b(2, 1) = sq * ((w + 1.0) * t.cos_l + s.k) / w;
  b(2, 2) = -sq * s.h * node_term;
  b(3, 0) = T(0.0);
  b(3, 1) = T(0.0);
  b(3, 2) = sq * s2 * t.sin_l / (2.0 * w);
  b(4, 0) = T(0.0);
  b(4, 1) = T(0.0);
  b(4, 2) = sq * s2 * t.cos_l / (2.0 * w);
  return b;
}

template <class T>
std::array<T, 5> j2_rates(const Slow<T>& s, double j2) {
  using std::sqrt;
  const T n = sqrt(kMuEarthKm3PerS2 / (s.a * s.a * s.a));
  const T one_minus_e2 = 1.0 - s.h * s.h - s.k * s.k;
  const T semi_latus = s.a * one_minus_e2;
  const T rho2 = s.p * s.p + s.q * s.q;
  const T cos_i = (1.0 - rho2) / (1.0 + rho2);
  const T ratio = kEarthEquatorialRadiusKm / semi_latus;
  const T factor = 1.5 * j2 * n * ratio * ratio;
  const T raan_rate = -factor * cos_i;
  const T perigee_rate = 0.5 * factor * (5.0 * cos_i * cos_i - 1.0);
  const T varpi_rate = raan_rate + perigee_rate;
  return {T(0.0), s.k * varpi_rate, -s.h * varpi_rate, s.q * raan_rate, -s.p * raan_rate};
}

// A shadow boundary behind the Earth: the surface at distance R − slope·D from the axis (D < 0):
// slope 0 the cylinder, and the penumbra's and umbra's cones (shadow_cones).
// S = (R − slope·D)² − ρ² is positive inside it and, since R − slope·D is affine in
// (cos F, sin F), a trigonometric polynomial of degree 2 in F.
struct ShadowSurface {
  double radius_km;
  double slope;
};

// The cones of the lines tangent to the Sun and the Earth (the Sun at kAstronomicalUnitKm along
// the shadow's axis): crossing between them, the penumbra's, sin α_p = sin α + R/AU; not
// crossing, the umbra's, sin α_u = sin α − R/AU (α the Sun's angular radius, R the Earth's). The
// tangent points are at D = ∓R sin α_{p,u}, so at D the cones' radii are R/cos α_p − D tan α_p
// and R/cos α_u + D tan α_u. R/AU = 4.3e-5 rad moves the middle of the penumbra out from the
// cylinder by |D|·R/AU (1.8 km at GEO), which lengthens an eclipse by ~2e-4.
struct ShadowCones {
  ShadowSurface penumbra;
  ShadowSurface umbra;
};

ShadowCones shadow_cones(const AveragingOptions& options) {
  const double parallax = options.shadow_radius_km / kAstronomicalUnitKm;
  const double sin_alpha = std::sin(options.sun_angular_radius_rad);
  const double alpha_p = std::asin(sin_alpha + parallax);
  const double alpha_u = std::asin(std::max(0.0, sin_alpha - parallax));
  return {{options.shadow_radius_km / std::cos(alpha_p), std::tan(alpha_p)},
          {options.shadow_radius_km / std::cos(alpha_u), -std::tan(alpha_u)}};
}


// Gauss–Legendre rules on [−1, 1], computed once per node count (Newton on P_n from the
// Chebyshev-like initial guesses, to machine precision).
struct Rule {
  std::vector<double> x, w;
  // cos πσ and sin πσ at σ = (1 + x)/2, for the penumbral arcs' variable (for_each_node).
  std::vector<double> cos_pi_sigma, sin_pi_sigma;
};

Rule compute_rule(int n) {
  Rule rule;
  rule.x.resize(n);
  rule.w.resize(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double dp = 1.0;
    for (int iteration = 0; iteration < 100; ++iteration) {
      double p0 = 1.0;
      double p1 = z;
      for (int j = 2; j <= n; ++j) {
        const double p2 = ((2.0 * j - 1.0) * z * p1 - (j - 1.0) * p0) / j;
        p0 = p1;
        p1 = p2;
      }
      if (n == 1) p0 = 1.0;
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      const double step = p1 / dp;
      z -= step;
      if (std::abs(step) < 1e-16) break;
    }
    rule.x[i] = z;
    rule.w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
  for (const double x : rule.x) {
    rule.cos_pi_sigma.push_back(std::cos(0.5 * kPi * (1.0 + x)));
    rule.sin_pi_sigma.push_back(std::sin(0.5 * kPi * (1.0 + x)));
  }
  return rule;
}

const Rule& gauss_legendre(int n) {
  static std::array<Rule, kMaxQuadratureNodes + 1> rules;
  static std::array<std::once_flag, kMaxQuadratureNodes + 1> once;
  const int clamped = std::clamp(n, 1, kMaxQuadratureNodes);
  std::call_once(once[clamped], [clamped] { rules[clamped] = compute_rule(clamped); });
  return rules[clamped];
}


// S(F) = c0 + a1 cos F + b1 sin F + a2 cos 2F + b2 sin 2F.
struct TrigQuadratic {
  double c0 = 0.0;
  std::array<double, 3> ac{}, bc{};  // [1], [2] used
  // Adds u², u = u0 + uc cos F + us sin F.
  void add_square(double u0, double uc, double us, double sign) {
    c0 += sign * (u0 * u0 + 0.5 * (uc * uc + us * us));
    ac[1] += sign * 2.0 * u0 * uc;
    bc[1] += sign * 2.0 * u0 * us;
    ac[2] += sign * 0.5 * (uc * uc - us * us);
    bc[2] += sign * uc * us;
  }
  [[nodiscard]] double operator()(double f) const { return (*this)(angle_of(f)); }
  [[nodiscard]] double operator()(const Angle& f) const {
    const double c = f.cos;
    const double s = f.sin;
    return c0 + ac[1] * c + bc[1] * s + ac[2] * (c * c - s * s) + bc[2] * 2.0 * s * c;
  }
  [[nodiscard]] double slope(double f) const {
    const double c = std::cos(f);
    const double s = std::sin(f);
    return -ac[1] * s + bc[1] * c - 4.0 * ac[2] * s * c + 2.0 * bc[2] * (c * c - s * s);
  }
  [[nodiscard]] double curvature(double f) const {
    const double c = std::cos(f);
    const double s = std::sin(f);
    return -ac[1] * c - bc[1] * s - 4.0 * ac[2] * (c * c - s * s) - 8.0 * bc[2] * s * c;
  }
};

// r = r0 + rc cos F + rs sin F and D = r·ŝ = d0 + dc cos F + ds sin F: x and y of node_terms
// are affine in (cos F, sin F), and r = a(1 − k cos F − h sin F).
template <class T>
struct AxisCoefficients {
  T r0, rc, rs;
  T d0, dc, ds;
  [[nodiscard]] T radius(const Angle& f_ecc) const { return r0 + rc * f_ecc.cos + rs * f_ecc.sin; }
  [[nodiscard]] T along_sun(const Angle& f_ecc) const { return d0 + dc * f_ecc.cos + ds * f_ecc.sin; }
};

template <class T>
AxisCoefficients<T> axis_coefficients(const Slow<T>& s, const Vector3& sun) {
  using std::sqrt;
  const T scale = 1.0 / (1.0 + s.p * s.p + s.q * s.q);
  const T sun_f = scale * ((1.0 - s.p * s.p + s.q * s.q) * sun.x() + 2.0 * s.p * s.q * sun.y() - 2.0 * s.p * sun.z());
  const T sun_g = scale * (2.0 * s.p * s.q * sun.x() + (1.0 + s.p * s.p - s.q * s.q) * sun.y() + 2.0 * s.q * sun.z());
  const T beta = 1.0 / (1.0 + sqrt(1.0 - s.h * s.h - s.k * s.k));
  return {s.a, -s.a * s.k, -s.a * s.h, -s.a * (s.k * sun_f + s.h * sun_g),
          s.a * ((1.0 - s.h * s.h * beta) * sun_f + s.h * s.k * beta * sun_g),
          s.a * (s.h * s.k * beta * sun_f + (1.0 - s.k * s.k * beta) * sun_g)};
}

// S of a shadow surface in closed form: S = (R − slope·D)² − r² + D².
TrigQuadratic shadow_polynomial(const Slow<double>& s, const Vector3& sun, const ShadowSurface& surface) {
  const AxisCoefficients<double> c = axis_coefficients(s, sun);
  TrigQuadratic out;
  out.add_square(surface.radius_km - surface.slope * c.d0, -surface.slope * c.dc, -surface.slope * c.ds, 1.0);
  out.add_square(c.r0, c.rc, c.rs, -1.0);
  out.add_square(c.d0, c.dc, c.ds, 1.0);
  return out;
}

// Roots in [0, 2π) of S. With F = F0 + 2 atan t, (1 + t²)² S is a real quartic in t whose real
// roots are S's, but for a root at F0 + π (t = ∞): its leading coefficient is S(F0 + π), so F0
// is the point of the eight multiples of π/4 opposite the largest |S| among them (S, of degree
// 2, vanishes at no more than four, and its coefficients are recovered from the eight, so that
// |S| is of the order of S's scale). The quartic's roots are the eigenvalues of its real
// companion matrix (Eigen's real Schur form). It replaced the complex quartic in z = e^{iF},
// whose leading coefficient vanishes for a circular orbit with the Sun normal to it (a branch of
// its own): over bench/averaged_bench.cpp's GTO with shadow and J2, 11 % fewer instructions per
// right-hand side (cachegrind). Each root is polished by Newton on S itself, so a root's
// accuracy does not depend on the eigenvalue solver's.
std::vector<double> trig_quadratic_roots(const TrigQuadratic& poly) {
  const double c0 = poly.c0;
  const std::array<double, 3>& ac = poly.ac;
  const std::array<double, 3>& bc = poly.bc;
  const double scale = std::abs(c0) + std::hypot(ac[1], bc[1]) + std::hypot(ac[2], bc[2]);
  constexpr double kHalfRoot2 = 0.70710678118654752440;
  static constexpr std::array<Angle, 8> kEighths{{{0.0, 1.0, 0.0},
                                                  {kPi / 4.0, kHalfRoot2, kHalfRoot2},
                                                  {kPi / 2.0, 0.0, 1.0},
                                                  {3.0 * kPi / 4.0, -kHalfRoot2, kHalfRoot2},
                                                  {kPi, -1.0, 0.0},
                                                  {5.0 * kPi / 4.0, -kHalfRoot2, -kHalfRoot2},
                                                  {3.0 * kPi / 2.0, 0.0, -1.0},
                                                  {7.0 * kPi / 4.0, kHalfRoot2, -kHalfRoot2}}};
  std::size_t largest_at = 0;
  double largest = -1.0;
  for (std::size_t j = 0; j < kEighths.size(); ++j) {
    const double value = std::abs(poly(kEighths[j]));
    if (value > largest) {
      largest = value;
      largest_at = j;
    }
  }
  const Angle& origin = kEighths[(largest_at + 4) % 8];
  const double f0 = origin.rad;
  // S's coefficients in G = F − F0.
  const double c1 = origin.cos;
  const double s1 = origin.sin;
  const double c2 = c1 * c1 - s1 * s1;
  const double s2 = 2.0 * s1 * c1;
  const double a1 = ac[1] * c1 + bc[1] * s1;
  const double b1 = bc[1] * c1 - ac[1] * s1;
  const double a2 = ac[2] * c2 + bc[2] * s2;
  const double b2 = bc[2] * c2 - ac[2] * s2;
  // (1 + t²)² S = q4 t⁴ + q3 t³ + q2 t² + q1 t + q0, from cos G = (1 − t²)/(1 + t²),
  // sin G = 2t/(1 + t²), cos 2G = (1 − 6t² + t⁴)/(1 + t²)², sin 2G = 4t(1 − t²)/(1 + t²)².
  const double q4 = c0 - a1 + a2;
  const std::array<double, 4> q{c0 + a1 + a2, 2.0 * b1 + 4.0 * b2, 2.0 * c0 - 6.0 * a2, 2.0 * b1 - 4.0 * b2};
  std::vector<double> guesses;
  if (q4 != 0.0) {
    Eigen::Matrix4d companion = Eigen::Matrix4d::Zero();
    for (int i = 1; i < 4; ++i) companion(i, i - 1) = 1.0;
    for (int i = 0; i < 4; ++i) companion(i, 3) = -q[i] / q4;
    const Eigen::EigenSolver<Eigen::Matrix4d> solver(companion, false);
    for (int i = 0; i < 4; ++i) {
      const std::complex<double> t = solver.eigenvalues()(i);
      // Im F = atanh(2 Im t/(1 + |t|²)). A near-double root (a grazing arc) can sit off the
      // real axis by ~√ε; Newton decides.
      if (std::abs(2.0 * t.imag()) < 1e-3 * (1.0 + std::norm(t))) guesses.push_back(f0 + 2.0 * std::atan(t.real()));
    }
  }
  auto eval = [&](double f) {
    return c0 + ac[1] * std::cos(f) + bc[1] * std::sin(f) + ac[2] * std::cos(2.0 * f) +
           bc[2] * std::sin(2.0 * f);
  };
  auto slope = [&](double f) {
    return -ac[1] * std::sin(f) + bc[1] * std::cos(f) - 2.0 * ac[2] * std::sin(2.0 * f) +
           2.0 * bc[2] * std::cos(2.0 * f);
  };
  std::vector<double> roots;
  for (double f : guesses) {
    bool converged = false;
    for (int iteration = 0; iteration < 20; ++iteration) {
      const double d = slope(f);
      if (d == 0.0) break;
      const double step = eval(f) / d;
      f -= step;
      if (std::abs(step) < 1e-15) {
        converged = true;
        break;
      }
    }
    if (!converged && std::abs(eval(f)) > 1e-12 * scale) continue;
    f = std::fmod(f, kTwoPi);
    if (f < 0.0) f += kTwoPi;
    roots.push_back(f);
  }
  std::sort(roots.begin(), roots.end());
  roots.erase(std::unique(roots.begin(), roots.end(),
                          [](double x, double y) { return std::abs(x - y) < 1e-9; }),
              roots.end());
  if (roots.size() > 1 && roots.back() - roots.front() > kTwoPi - 1e-9) roots.pop_back();
  return roots;
}

// The arcs of the orbit inside `surface` behind the Earth (D < 0, and R − slope·D > 0: short of
// the umbra's apex), entry to exit, sorted by entry in [0, 2π).
std::vector<LongitudeArc> arcs_inside(const Slow<double>& s, const Vector3& sun, const ShadowSurface& surface) {
  const TrigQuadratic poly = shadow_polynomial(s, sun, surface);
  const AxisCoefficients<double> axis = axis_coefficients(s, sun);
  const std::vector<double> roots = trig_quadratic_roots(poly);
  std::vector<LongitudeArc> arcs;
  if (roots.size() < 2) return arcs;  // never crosses the surface (perigee above it: outside)
  for (std::size_t i = 0; i < roots.size(); ++i) {
    const double begin = roots[i];
    const double end = i + 1 < roots.size() ? roots[i + 1] : roots.front() + kTwoPi;
    const double middle = 0.5 * (begin + end);
    const double d = axis.along_sun(angle_of(middle));
    if (poly(middle) > 0.0 && d < 0.0 && surface.radius_km - surface.slope * d > 0.0) arcs.push_back({begin, end});
  }
  return arcs;
}

// Fraction of the Sun's disk seen at F in the penumbra, the Earth's limb taken as a straight
// edge across the disk (the Earth's apparent radius is 17 times the Sun's at GEO, and hundreds
// of times near a GTO's perigee): x = (ρ − ρ_u)/(ρ_p − ρ_u) ∈ [0, 1] is where the edge crosses the disk's
// diameter, and the lit segment's area fraction is ν = (acos s − s√(1 − s²))/π with s = 1 − 2x,
// dν/dx = (8/π)√(x(1 − x)). ν is 0 at the umbra's surface and 1 at the penumbra's, so the thrust
// is continuous across both, and the lit fraction has no square-root onset at an eclipse
// season's edge (see AveragingOptions).
template <class T>
T visible_fraction(const AxisCoefficients<T>& axis, const Angle& f_ecc, const ShadowCones& cones) {
  using std::sqrt;
  const T r = axis.radius(f_ecc);
  const T d = axis.along_sun(f_ecc);
  const T umbra_radius = cones.umbra.radius_km - cones.umbra.slope * d;
  const T penumbra_radius = cones.penumbra.radius_km - cones.penumbra.slope * d;
  const T x = (sqrt(r * r - d * d) - umbra_radius) / (penumbra_radius - umbra_radius);
  const double xv = std::clamp(value_of(x), 0.0, 1.0);
  const double sv = 1.0 - 2.0 * xv;
  const double nu = (std::acos(sv) - sv * std::sqrt(1.0 - sv * sv)) / kPi;
  if constexpr (std::is_same_v<T, double>) {
    return nu;
  } else {
    const double slope_nu = (xv > 0.0 && xv < 1.0) ? 8.0 / kPi * std::sqrt(xv * (1.0 - xv)) : 0.0;
    return T(nu, slope_nu * x.derivatives());
  }
}

// The umbra within one penumbral arc, S_u its polynomial. S_u < 0 at the arc's ends (there
// ρ = ρ_p > ρ_u), so there is an umbra where S_u is positive somewhere on the arc: at its
// middle, or at its maximum (Newton on S_u' from there, while S_u is concave); its entry and
// exit are then bracketed by the arc's ends and that point (TOMS 748). One arc of umbra per
// arc of penumbra: two would need S_u's two maxima inside one penumbral arc, an orbit grazing
// the umbra twice within one penumbral pass. A grazing umbra too shallow for the test to find
// is integrated as penumbra, where ν is then 0 (visible_fraction clamps x), to the same integral.
// Where the penumbra is thinner than its ends' accuracy (the roots of S_p, found as
// eigenvalues: a trial orbit's or the continuation's thin shadow), S_u can be found non-negative
// at an end: the umbra then starts at that end, and the penumbral panel there has no width.
std::optional<LongitudeArc> umbra_within(const TrigQuadratic& su, const LongitudeArc& arc) {
  double f = 0.5 * (arc.begin_rad + arc.end_rad);
  for (int iteration = 0; iteration < 20 && !(su(f) > 0.0); ++iteration) {
    const double curvature = su.curvature(f);
    if (!(curvature < 0.0)) break;
    const double next = std::clamp(f - su.slope(f) / curvature, arc.begin_rad, arc.end_rad);
    if (next == f) break;
    f = next;
  }
  if (!(su(f) > 0.0)) return std::nullopt;
  // The umbra's boundary between an end of the arc and f.
  auto boundary = [&](double end) {
    if (!(su(end) < 0.0)) return end;
    const auto [lo, hi] = std::minmax(end, f);
    boost::uintmax_t iterations = 60;
    const auto [a, b] = boost::math::tools::toms748_solve([&](double x) { return su(x); }, lo, hi,
                                                          boost::math::tools::eps_tolerance<double>(), iterations);
    return 0.5 * (a + b);
  };
  return LongitudeArc{boundary(arc.begin_rad), boundary(arc.end_rad)};
}

// Where the engine fires on one revolution: the lit arcs (outside the penumbra) at full thrust,
// and the penumbra's arcs outside the umbra at the visible fraction; both empty when the orbit
// misses the penumbra. The thrust is continuous across every boundary (ν is 1 on the
// penumbra's surface and 0 on the umbra's), so the boundaries' motion with the elements adds
// nothing to the derivatives of the integral: they are held fixed under differentiation.
struct FiringArcs {
  std::vector<LongitudeArc> lit;
  std::vector<LongitudeArc> penumbral;
};

FiringArcs firing_arcs(const Slow<double>& s, const AveragingOptions& options) {
  const ShadowCones cones = shadow_cones(options);
  const std::vector<LongitudeArc> penumbra = arcs_inside(s, options.sun_direction, cones.penumbra);
  FiringArcs out;
  if (penumbra.empty()) return out;
  for (std::size_t i = 0; i < penumbra.size(); ++i) {
    const LongitudeArc& next = penumbra[(i + 1) % penumbra.size()];
    const double wrap = i + 1 < penumbra.size() ? 0.0 : kTwoPi;
    if (next.begin_rad + wrap > penumbra[i].end_rad) out.lit.push_back({penumbra[i].end_rad, next.begin_rad + wrap});
  }
  const TrigQuadratic umbra = shadow_polynomial(s, options.sun_direction, cones.umbra);
  for (const LongitudeArc& arc : penumbra) {
    if (const std::optional<LongitudeArc> u = umbra_within(umbra, arc)) {
      out.penumbral.push_back({arc.begin_rad, u->begin_rad});
      out.penumbral.push_back({u->end_rad, arc.end_rad});
    } else {
      out.penumbral.push_back(arc);
    }
  }
  return out;
}

// Eccentric longitude of true longitude L.
double eccentric_of_true(const Slow<double>& s, double true_longitude_rad) {
  const double e2 = s.h * s.h + s.k * s.k;
  const double varpi = std::atan2(s.h, s.k);
  const double nu = true_longitude_rad - varpi;
  return varpi + std::atan2(std::sqrt(1.0 - e2) * std::sin(nu), std::sqrt(e2) + std::cos(nu));
}

// Where the quadrature panels are cut (eccentric longitudes). Why cuts: the integrands are
// analytic in F but for complex singularities near the real axis — the poles where r = 0, at
// F = ϖ ± i·acosh(1/e) (0.82 from the axis for a GTO), and, under the optimal steering, the
// branch points of |Bᵀλ| where the normal component of Bᵀλ changes sign while the in-plane
// part is small (δ ≈ 1/k off the axis for the yaw law tan β = k cos u). Inside a Gauss–Legendre
// panel such a point limits convergence to ~(1 + δ)^(−2N); at a panel's end, where the nodes
// cluster, it does far better. The cuts move smoothly with the state (a cut that jumped would
// make the rates jump by the quadrature error and stall the integrator); the perigee cut is
// used only above kPerigeeCutEccentricity, where the pole is close enough to matter. The
// normal component's cuts are used only where its amplitude is above kNormalCutFraction of
// the costates' (dimensionless, λ_a·a): below, the branch points lie ≳ 1/kNormalCutFraction
// off the axis, and the cuts' place, atan2 of two near-zeros, would jump with the state. At a
// coplanar transfer the normal costates are 0 and the shooting's finite differences made them
// ±1e-7, which cut the panels at random places; measured over the 54 coplanar starts of
// BM_StartGrid, the continuation then stalled at residuals of 1e-7 to 4e-6 in 31.
constexpr double kPerigeeCutEccentricity = 0.05;
constexpr double kNormalCutFraction = 1e-3;

std::vector<double> panel_cuts(const Slow<double>& s, const SlowVector* costates) {
  std::vector<double> cuts;
  const bool eccentric = std::hypot(s.h, s.k) > kPerigeeCutEccentricity;
  if (eccentric) cuts.push_back(std::atan2(s.h, s.k));
  // A caller's law has no known switch points: the apogee cut halves the panels instead, so
  // each panel has the pole at one end.
  if (eccentric && costates == nullptr) cuts.push_back(std::atan2(s.h, s.k) + kPi);
  if (costates != nullptr) {
    // Normal component of Bᵀλ ∝ C1 sin L + C2 cos L (rows h, k, p, q of the w column).
    const SlowVector& l = *costates;
    const double s2 = 1.0 + s.p * s.p + s.q * s.q;
    const double eh = l(1) * s.k - l(2) * s.h;
    const double c1 = eh * s.q + 0.5 * s2 * l(3);
    const double c2 = -eh * s.p + 0.5 * s2 * l(4);
    const double costate_scale =
        std::hypot(std::hypot(l(0) * s.a, l(1)), std::hypot(l(2), std::hypot(l(3), l(4))));
    if (std::hypot(c1, c2) > kNormalCutFraction * costate_scale) {
      const double l_switch = std::atan2(-c2, c1);
      cuts.push_back(eccentric_of_true(s, l_switch));
      cuts.push_back(eccentric_of_true(s, l_switch + kPi));
    }
  }
  for (double& c : cuts) {
    c = std::fmod(c, kTwoPi);
    if (c < 0.0) c += kTwoPi;
  }
  std::sort(cuts.begin(), cuts.end());
  return cuts;
}

// The parts of `arcs` (each at most a revolution long) inside `window`, whichever turn of 2π the
// window is written in.
std::vector<LongitudeArc> intersection(const std::vector<LongitudeArc>& arcs,
                                       const LongitudeArc& window) {
  std::vector<LongitudeArc> out;
  for (const LongitudeArc& arc : arcs) {
    // The window's turns that can overlap the arc: the one beginning in (arc.begin − 2π,
    // arc.begin] and the next.
    const double shift = kTwoPi * std::floor((arc.begin_rad - window.begin_rad) / kTwoPi);
    for (int turn = 0; turn < 2; ++turn) {
      const double begin = std::max(arc.begin_rad, window.begin_rad + shift + turn * kTwoPi);
      const double end = std::min(arc.end_rad, window.end_rad + shift + turn * kTwoPi);
      if (end > begin) out.push_back({begin, end});
    }
  }
  return out;
}

// Calls visit(F as an Angle, time weight) at every node of the firing arcs, cut into panels at
// `cuts`; weights sum to the lit fraction (up to the quadrature error). The nodes are held
// fixed under differentiation: the cuts move the nodes, not the integral, and the thrust is
// continuous across the shadow's boundaries (firing_arcs). A lit arc's weight is a double, a
// penumbral arc's a T (ν carries the elements' derivatives).
template <class T, class Visit>
void for_each_node(const Slow<T>& s, const AveragingOptions& options, const SlowVector* costates,
                   Visit&& visit) {
  const int nodes = std::clamp(options.quadrature_nodes, 1, kMaxQuadratureNodes);
  const Slow<double> v{value_of(s.a), value_of(s.h), value_of(s.k), value_of(s.p), value_of(s.q)};
  std::vector<double> cuts = panel_cuts(v, costates);
  if (cuts.empty()) cuts.push_back(0.0);
  // The same node count on every panel, whatever its length: a count that followed the length
  // would jump, and the rates with it.
  const Rule& rule = gauss_legendre(nodes);
  // The rules' nodes are symmetric about 0 (x[n − 1 − j] = −x[j], w[n − 1 − j] = w[j]): each
  // pair is visited from the first half's node, and an odd rule's middle node (x = 0) alone.
  auto panel = [&](double begin, double end) {
    const double half = 0.5 * (end - begin);
    const Angle middle = angle_of(0.5 * (end + begin));
    const std::size_t n = rule.x.size();
    for (std::size_t j = 0; j < n / 2; ++j) {
      const auto [plus, minus] = sum_and_difference(middle, angle_of(half * rule.x[j]));
      const double w = half * (rule.w[j] / kTwoPi);
      visit(plus, w);
      visit(minus, w);
    }
    if (n % 2 == 1) visit(middle, half * (rule.w[n / 2] / kTwoPi));
  };
  // A penumbral arc's integrand is ν times the lit one, and ν's derivative (8/π)√(x(1 − x))
  // goes as the square root of the distance to either end, where x is 0 or 1: in
  // F = mid − half·cos(πσ), σ ∈ [0, 1], that distance goes as σ², and the integrand and its
  // derivatives are smooth in σ, so Gauss–Legendre in σ converges as on a lit arc (in F the
  // derivatives' error fell only as N⁻³: 1.5e-3 of the lit fraction's gradient at 8 nodes).
  // The arcs are short (the penumbra's half-width is 0.27° of the distance behind the Earth):
  // half the lit arcs' nodes.
  const Rule& penumbral_rule = gauss_legendre(std::max(2, nodes / 2));
  std::optional<AxisCoefficients<T>> axis;
  const ShadowCones cones = shadow_cones(options);
  // σ and 1 − σ give F = mid ∓ half·cos(πσ), with the same dF/dσ.
  auto penumbral_panel = [&](double begin, double end) {
    if (!axis) axis = axis_coefficients(s, options.sun_direction);
    const double half = 0.5 * (end - begin);
    const Angle middle = angle_of(0.5 * (end + begin));
    const std::size_t n = penumbral_rule.x.size();
    auto weight = [&](std::size_t j) {
      const double df_dsigma = half * kPi * penumbral_rule.sin_pi_sigma[j];
      return 0.5 * penumbral_rule.w[j] * df_dsigma / kTwoPi;
    };
    for (std::size_t j = 0; j < n / 2; ++j) {
      const auto [plus, minus] = sum_and_difference(middle, angle_of(half * penumbral_rule.cos_pi_sigma[j]));
      const double w = weight(j);
      visit(minus, T(w) * visible_fraction(*axis, minus, cones));
      visit(plus, T(w) * visible_fraction(*axis, plus, cones));
    }
    if (n % 2 == 1) visit(middle, T(weight(n / 2)) * visible_fraction(*axis, middle, cones));
  };
  std::vector<LongitudeArc> arcs{{cuts.front(), cuts.front() + kTwoPi}};
  if (options.earth_shadow) {
    FiringArcs firing = firing_arcs(v, options);
    if (!firing.penumbral.empty()) {
      const std::vector<LongitudeArc> penumbral =
          options.firing_window ? intersection(firing.penumbral, *options.firing_window)
                                : std::move(firing.penumbral);
      for (const LongitudeArc& arc : penumbral) penumbral_panel(arc.begin_rad, arc.end_rad);
      arcs = std::move(firing.lit);
    }
  }
  if (options.firing_window) arcs = intersection(arcs, *options.firing_window);
  for (const LongitudeArc& arc : arcs) {
    const double begin = arc.begin_rad;
    const double end = arc.end_rad;
    std::vector<double> inner;
    for (double c : cuts) {
      for (double x = c + kTwoPi * std::ceil((begin - c) / kTwoPi); x < end; x += kTwoPi) {
        if (x > begin) inner.push_back(x);
      }
    }
    std::sort(inner.begin(), inner.end());
    double from = begin;
    for (double x : inner) {
      panel(from, x);
      from = x;
    }
    panel(from, end);
  }
}

}  // namespace

RtnGaussMatrix rtn_gauss_matrix(const Equinoctial& el, double eccentric_longitude_rad) {
  const Slow<double> s = slow_of(el);
  return rtn_rows(s, node_terms(s, angle_of(eccentric_longitude_rad)));
}

std::optional<Vector3> optimal_direction_rtn(const Equinoctial& el, double eccentric_longitude_rad,
                                             const SlowVector& costates) {
  const Vector3 v = rtn_gauss_matrix(el, eccentric_longitude_rad).transpose() * costates;
  const double norm = v.norm();
  if (!(norm > 0.0)) return std::nullopt;
  return Vector3(v / norm);
}

Vector3 rtn_to_fgw(const Vector3& u_rtn, double true_longitude_rad) {
  const LocalFrame frame = local_frame_fgw(true_longitude_rad);
  return u_rtn.x() * frame.radial + u_rtn.y() * frame.transverse + u_rtn.z() * frame.normal;
}

Vector3 fgw_to_rtn(const Vector3& u_fgw, double true_longitude_rad) {
  const LocalFrame frame = local_frame_fgw(true_longitude_rad);
  return {u_fgw.dot(frame.radial), u_fgw.dot(frame.transverse), u_fgw.dot(frame.normal)};
}

std::vector<LongitudeArc> shadow_arcs(const Equinoctial& el, const Vector3& sun_direction,
                                      double shadow_radius_km) {
  return arcs_inside(slow_of(el), sun_direction.normalized(), {shadow_radius_km, 0.0});
}

double eclipse_fraction(const Equinoctial& el, const Vector3& sun_direction,
                        double shadow_radius_km) {
  AveragingOptions options;
  options.earth_shadow = true;
  options.sun_direction = sun_direction.normalized();
  options.shadow_radius_km = shadow_radius_km;
  double lit = 0.0;
  const Slow<double> s = slow_of(el);
  for_each_node(s, options, nullptr, [&](const Angle& f, double w) { lit += w * node_terms(s, f).r_over_a; });
  return 1.0 - lit;
}

J2SecularRates j2_secular_rates(const Equinoctial& el, double j2) {
  const double n = mean_motion_rad_per_s(el.a_km);
  const double one_minus_e2 = 1.0 - el.h * el.h - el.k * el.k;
  const double ratio = kEarthEquatorialRadiusKm / (el.a_km * one_minus_e2);
  const double cos_i = std::cos(inclination_rad(el));
  const double factor = 1.5 * j2 * n * ratio * ratio;
  return {-factor * cos_i, 0.5 * factor * (5.0 * cos_i * cos_i - 1.0),
          0.5 * factor * std::sqrt(one_minus_e2) * (3.0 * cos_i * cos_i - 1.0)};
}

namespace detail {

FiringNodes firing_nodes(const Equinoctial& el, const AveragingOptions& options) {
  FiringNodes out;
  const Slow<double> s = slow_of(el);
  out.lit_fraction = 0.0;
  for_each_node(s, options, nullptr, [&](const Angle& f, double w) {
    const NodeTerms<double> t = node_terms(s, f);
    out.nodes.push_back({f.rad, std::atan2(t.sin_l, t.cos_l), t.r});
    out.weights.push_back(w * t.r_over_a);
    out.lit_fraction += w * t.r_over_a;
  });
  return out;
}

Vector3 mean_longitude_row_rtn(const Equinoctial& el, const OrbitNode& node) {
  const GaussMatrix m = gauss_matrix(el, node.eccentric_longitude_rad);
  const LocalFrame frame = local_frame_fgw(node.true_longitude_rad);
  const Eigen::RowVector3d row = m.row(5);
  return {row.dot(frame.radial), row.dot(frame.transverse), row.dot(frame.normal)};
}

AveragedRates finish_rates(const Equinoctial& el, double thrust_accel_kmps2,
                           const SlowVector& thrust_rates, double thrust_mean_longitude_rate,
                           double lit_fraction, const AveragingOptions& options) {
  AveragedRates out;
  out.elements_per_s = thrust_rates;
  out.mean_longitude_rad_per_s = mean_motion_rad_per_s(el.a_km) + thrust_mean_longitude_rate;
  out.lit_fraction = lit_fraction;
  if (options.j2) {
    const double j2 = kJ2Earth * options.j2_scale;
    const std::array<double, 5> drift = j2_rates(slow_of(el), j2);
    for (int i = 0; i < 5; ++i) out.elements_per_s(i) += drift[i];
    const J2SecularRates secular = j2_secular_rates(el, j2);
    out.mean_longitude_rad_per_s += secular.mean_anomaly_drift_rad_per_s +
                                    secular.argument_of_perigee_rad_per_s +
                                    secular.raan_rad_per_s;
  }
  if (options.specific_impulse_s) {
    const double exhaust_kmps = kStandardGravityMps2 * 1e-3 * *options.specific_impulse_s;
    out.mass_rate_per_s = -thrust_accel_kmps2 * lit_fraction / exhaust_kmps;
  }
  return out;
}

}  // namespace detail

OptimalAveragedRates optimal_averaged_rates(const Equinoctial& el, const SlowVector& costates,
                                            double thrust_accel_kmps2,
                                            const AveragingOptions& options) {
  // The nodes' geometry depends on a, p and q in closed form (below), so forward mode carries
  // only h and k through it; a penumbral node's weight ν depends on all five elements and
  // carries them all (for_each_node). Measured against five slots throughout, instructions
  // counted by valgrind (cachegrind) over bench/averaged_bench.cpp's solves: GTO two-body
  // 241.7M → 166.8M (2,619 right-hand sides both), with shadow and J2 1.297G → 0.955G.
  const Slow<Ad> s = seeded(el);
  const Slow<AdEccentricity> se = seeded_eccentricity(el);
  double primer = 0.0;
  SlowVector primer_gradient = SlowVector::Zero();
  double lit = 0.0;
  SlowVector lit_gradient = SlowVector::Zero();
  OptimalAveragedRates out;
  for_each_node(s, options, &costates, [&](const Angle& f_ecc, const auto& w) {
    const NodeTerms<AdEccentricity> t = node_terms(se, f_ecc);
    const Eigen::Matrix<AdEccentricity, 5, 3> b = rtn_rows(se, t);
    Eigen::Matrix<double, 5, 3> b_value;
    for (int i = 0; i < 5; ++i) {
      for (int c = 0; c < 3; ++c) b_value(i, c) = b(i, c).value();
    }
    // v = Bᵀλ and dv/d(a, h, k, p, q). At fixed F, h, k: B's row a goes as a^(3/2), its other
    // rows as a^(1/2) (√p and a²/h_ang), and only the normal column depends on p and q: through
    // (q sin L − p cos L)/w in the rows h, k and 1 + p² + q² in the rows p, q.
    const Eigen::Vector3d v = b_value.transpose() * costates;
    Eigen::Matrix<double, 3, 5> dv = Eigen::Matrix<double, 3, 5>::Zero();
    for (int c = 0; c < 3; ++c) {
      Eigen::Vector2d d_hk = Eigen::Vector2d::Zero();
      for (int i = 0; i < 5; ++i) d_hk += b(i, c).derivatives() * costates(i);
      dv(c, 1) = d_hk(0);
      dv(c, 2) = d_hk(1);
      double d_a = 1.5 * b_value(0, c) * costates(0);
      for (int i = 1; i < 5; ++i) d_a += 0.5 * b_value(i, c) * costates(i);
      dv(c, 0) = d_a / el.a_km;
    }
    const double cos_l = t.cos_l.value();
    const double sin_l = t.sin_l.value();
    const double sq_over_w = std::sqrt(el.a_km * t.one_minus_e2.value() / kMuEarthKm3PerS2) /
                             (1.0 + el.k * cos_l + el.h * sin_l);
    dv(2, 3) = sq_over_w * (-el.k * cos_l * costates(1) + el.h * cos_l * costates(2) +
                            el.p * (sin_l * costates(3) + cos_l * costates(4)));
    dv(2, 4) = sq_over_w * (el.k * sin_l * costates(1) - el.h * sin_l * costates(2) +
                            el.q * (sin_l * costates(3) + cos_l * costates(4)));
    // The node's weight w·(r/a): r/a depends on h and k; a penumbral w on all five.
    SlowVector ratio_gradient = SlowVector::Zero();
    ratio_gradient(1) = t.r_over_a.derivatives()(0);
    ratio_gradient(2) = t.r_over_a.derivatives()(1);
    const double ratio = t.r_over_a.value();
    double weight = 0.0;
    SlowVector weight_gradient;
    if constexpr (std::is_same_v<std::decay_t<decltype(w)>, double>) {
      weight = w * ratio;
      weight_gradient = w * ratio_gradient;
    } else {
      weight = w.value() * ratio;
      weight_gradient = w.value() * ratio_gradient + ratio * w.derivatives();
    }
    lit += weight;
    lit_gradient += weight_gradient;
    const double norm = v.norm();
    if (!(norm > 0.0)) return;
    primer += weight * norm;
    primer_gradient += norm * weight_gradient + (weight / norm) * (dv.transpose() * v);
    out.elements_per_s += (weight / norm) * (b_value * v);
  });
  out.elements_per_s *= thrust_accel_kmps2;
  out.primer = primer;
  out.hamiltonian_gradient = thrust_accel_kmps2 * primer_gradient;
  out.lit_fraction = lit;
  out.lit_fraction_gradient = lit_gradient;
  if (options.j2) {
    const std::array<Ad, 5> drift = j2_rates(s, kJ2Earth * options.j2_scale);
    for (int i = 0; i < 5; ++i) {
      out.elements_per_s(i) += drift[i].value();
      out.hamiltonian_gradient += costates(i) * drift[i].derivatives();
    }
  }
  return out;
}

}  // namespace apsis
