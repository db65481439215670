#pragma once

// The Gauss variational equations for the slow equinoctial elements (a, h, k, p, q) averaged
// over one revolution, for many-revolution low-thrust transfers.
//
// Quadrature: Gauss–Legendre in the eccentric longitude F over each arc on which the engine
// fires (the whole revolution, or the lit arcs when the Earth's shadow is modelled), each cut
// into panels at perigee and, for the optimal steering, where its normal component changes
// sign (the near-singular points of the integrands; see averaged_dynamics.cpp). Time
// averages use dt = (r / (n a)) dF, so ⟨g⟩ = (1/2π) ∫ g (r/a) dF: the weight r/a is smooth in
// F, where in the true longitude the integrand would carry (r/a)² and peak at apogee. The
// steering is evaluated at the nodes. With the Earth's shadow the thrust is scaled by the
// fraction ν of the Sun's disk seen (solar-electric power): 1 outside the penumbra, 0 in the
// umbra. Their boundaries (cones tangent to the Sun and the Earth) are found exactly, as roots
// of degree-2 trigonometric polynomials in F, and the penumbra's arcs get panels of their own,
// so the quadrature is exact up to its order on every arc.
//
// Thrust directions are unit vectors in the local RTN frame (radial, transverse = along the
// orbit normal × radial, normal = orbit normal). The Gauss equations are written in RTN form
// with the true longitude L (modified equinoctial elements, Betts 2010 §6.3, converted to a):
// an implementation independent of `gauss_matrix` in dynamics.hpp, which the tests compare.

#include <Eigen/Core>
#include <concepts>
#include <optional>
#include <vector>

#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"
#include "apsis/equinoctial.hpp"

namespace apsis {

// Gauss–Legendre nodes per quadrature panel (a revolution is cut into up to three panels: at
// perigee and at the two points where the optimal normal thrust changes sign, see
// averaged_dynamics.cpp). Convergence (averaged_dynamics_test), max relative error of the rates
// and costate rates against 128 nodes for a GTO (e = 0.73) and a super-synchronous orbit
// (e = 0.82) under costate-optimal steering: 16 nodes 5e-9 with a costate near the GTO's
// optimum, ≤ 5e-4 in the worst case tested; 32 nodes ≤ 3e-8. The solver's Δv for GTO → GEO is
// the same to 1e-4 m/s from 12 to 32 nodes, so 16 it is: the cost is linear in the node count.
inline constexpr int kDefaultQuadratureNodes = 16;
inline constexpr int kMaxQuadratureNodes = 256;

// The Earth–Sun distance taken for the shadow's cones, 1 AU (IAU 2012; the ±1.7 % of the
// Earth's orbital eccentricity moves the penumbra's width by as much), and the Sun's angular
// radius there from its nominal radius, 695,700 km (IAU 2015 B3): 959.2″.
inline constexpr double kAstronomicalUnitKm = 149597870.7;
inline constexpr double kSunAngularRadiusRad = 695700.0 / kAstronomicalUnitKm;

// Rates of (a km, h, k, p, q) in the Gauss equations' row order.
using SlowVector = Eigen::Matrix<double, 5, 1>;
using RtnGaussMatrix = Eigen::Matrix<double, 5, 3>;

// A quadrature node: where on the orbit the steering is asked for.
struct OrbitNode {
  double eccentric_longitude_rad = 0.0;
  double true_longitude_rad = 0.0;
  double radius_km = 0.0;
};

// Steering law evaluated at the nodes: (elements, node) → unit thrust direction in RTN. A law
// that depends on costates captures them (see `optimal_direction_rtn`).
template <class Law>
concept RtnSteeringLaw = requires(const Law& law, const Equinoctial& el, const OrbitNode& node) {
  { law(el, node) } -> std::convertible_to<Vector3>;
};

// An arc of eccentric longitude, begin < end ≤ begin + 2π (end may exceed 2π).
struct LongitudeArc {
  double begin_rad = 0.0;
  double end_rad = 0.0;
};

struct AveragingOptions {
  int quadrature_nodes = kDefaultQuadratureNodes;  // per panel, 1 … kMaxQuadratureNodes
  // The Earth's shadow, conical with its penumbra: the thrust is the Sun's disk's visible
  // fraction ν times full, ν from the Earth's limb taken as a straight edge across the disk. The
  // umbra's and penumbra's cones are tangent to the Earth (a sphere of `shadow_radius_km`) and to
  // the Sun (of angular radius `sun_angular_radius_rad` at 1 AU) along the anti-Sun axis; the
  // cylinder of the same radius, where the osculating flight switches the engine
  // (shadow_depth_km), runs through the middle of the penumbra to |D|·R/AU (1.8 km at GEO).
  // Why the penumbra and not that cylinder here: averaged over a revolution, the cylinder's
  // lit fraction has a square-root onset at every eclipse season's edge (the shadow arc grows
  // as √ of the depth the orbit dips into it), where the integrator's steps collapsed to 1e-12
  // of the transfer; with ν the lost thrust grows as the depth squared. The two agree on the
  // eclipse time to ~1e-3 of it (averaged_dynamics_test). `sun_direction` is the unit vector to
  // the Sun in the elements' inertial frame (EME2000), held constant over the revolution (it
  // moves ~1° a day; the caller updates it between revolutions, i.e. per evaluation).
  bool earth_shadow = false;
  Vector3 sun_direction = Vector3::UnitX();
  double shadow_radius_km = kEarthEquatorialRadiusKm;
  double sun_angular_radius_rad = kSunAngularRadiusRad;
  // Secular J2 drift of Ω, ω and the mean anomaly (first-order closed forms), scaled by
  // `j2_scale` (1 = Earth; continuation uses values in between).
  bool j2 = false;
  double j2_scale = 1.0;
  // Mass flow while firing, (dm/dt)/m = −f/(g0 Isp); none when empty (infinite Isp).
  std::optional<double> specific_impulse_s;
  // The engine fires only on this arc of eccentric longitude (a burn window, e.g. about a node),
  // intersected with the lit arcs; the whole revolution when empty. Its ends are panel ends, so
  // the quadrature stays exact to its order; they are held fixed under differentiation.
  std::optional<LongitudeArc> firing_window;
};

struct AveragedRates {
  SlowVector elements_per_s = SlowVector::Zero();  // ⟨d(a, h, k, p, q)/dt⟩, a in km
  // ⟨dλ/dt⟩ including the mean motion and the J2 drift of M + ω + Ω.
  double mean_longitude_rad_per_s = 0.0;
  double lit_fraction = 1.0;           // fraction of the period with the engine on
  double mass_rate_per_s = 0.0;        // ⟨dm/dt⟩/m
};

// Averaged rates under thrust acceleration `thrust_accel_kmps2` (f = T/m, km/s²) steered by
// `law` at the nodes. e < 1 and a > 0 required.
template <RtnSteeringLaw Law>
AveragedRates averaged_rates(const Equinoctial& el, double thrust_accel_kmps2, const Law& law,
                             const AveragingOptions& options);

// The optimal-control kernel for a costate λ conjugate to (a km, h, k, p, q): the steering at
// every node is u* = Bᵀλ / |Bᵀλ| (B the RTN Gauss matrix there), which maximizes the averaged
// Hamiltonian H = λᵀ⟨ẋ⟩ = f·⟨|Bᵀλ|⟩ + λᵀ ẋ_J2. Derivatives by forward-mode automatic
// differentiation through the node formulas, the nodes held fixed: the thrust is continuous
// across the shadow's boundaries, so their motion adds nothing beyond the quadrature's error
// (averaged_dynamics.cpp).
struct OptimalAveragedRates {
  SlowVector elements_per_s = SlowVector::Zero();  // ⟨ẋ⟩ under u*, thrust and J2
  double primer = 0.0;                             // ⟨|Bᵀλ|⟩ over the lit arcs (s⁻¹ units of λ)
  SlowVector hamiltonian_gradient = SlowVector::Zero();  // ∂H/∂(a, h, k, p, q), f held fixed
  double lit_fraction = 1.0;
  SlowVector lit_fraction_gradient = SlowVector::Zero();
};
OptimalAveragedRates optimal_averaged_rates(const Equinoctial& el, const SlowVector& costates,
                                            double thrust_accel_kmps2,
                                            const AveragingOptions& options);

// The RTN Gauss matrix at eccentric longitude F: d(a, h, k, p, q)/dt = f·B·u.
RtnGaussMatrix rtn_gauss_matrix(const Equinoctial& el, double eccentric_longitude_rad);
// u* = Bᵀλ/|Bᵀλ| at F; empty when Bᵀλ vanishes (no preferred direction).
std::optional<Vector3> optimal_direction_rtn(const Equinoctial& el, double eccentric_longitude_rad,
                                             const SlowVector& costates);
// RTN components to f, g, w components at true longitude L (the frame of `gauss_matrix`), and
// back.
Vector3 rtn_to_fgw(const Vector3& u_rtn, double true_longitude_rad);
Vector3 fgw_to_rtn(const Vector3& u_fgw, double true_longitude_rad);

// The arcs of the orbit inside the cylindrical shadow, entry to exit, sorted by entry in
// [0, 2π): where the osculating flight coasts (shadow_depth_km). Perigee above the cylinder
// radius required (then r·ŝ < 0 on every arc inside it).
std::vector<LongitudeArc> shadow_arcs(const Equinoctial& el, const Vector3& sun_direction,
                                      double shadow_radius_km);
// Fraction of the period's thrust the shadow takes, ⟨1 − ν⟩ in time (AveragingOptions'
// conical shadow with its penumbra, by quadrature over the arcs).
double eclipse_fraction(const Equinoctial& el, const Vector3& sun_direction,
                        double shadow_radius_km);

// Secular first-order J2 rates (Brouwer/Kozai closed forms, p = a(1 − e²), n two-body):
//   Ω̇ = −3/2 n J2 (R/p)² cos i,  ω̇ = 3/4 n J2 (R/p)² (5 cos² i − 1),
//   Ṁ − n = 3/4 n J2 (R/p)² √(1 − e²) (3 cos² i − 1).
struct J2SecularRates {
  double raan_rad_per_s = 0.0;
  double argument_of_perigee_rad_per_s = 0.0;
  double mean_anomaly_drift_rad_per_s = 0.0;  // beyond n
};
J2SecularRates j2_secular_rates(const Equinoctial& el, double j2 = kJ2Earth);

namespace detail {
// The non-template core of `averaged_rates`: the nodes of the firing arcs (in order) and their
// time weights (r/a)/(2π)·w_quadrature, so that ⟨g⟩ = Σ weight·g(node).
struct FiringNodes {
  std::vector<OrbitNode> nodes;
  std::vector<double> weights;
  double lit_fraction = 1.0;
};
FiringNodes firing_nodes(const Equinoctial& el, const AveragingOptions& options);
// Adds the mean-longitude, J2 and mass-flow parts given the thrust part of the rates.
AveragedRates finish_rates(const Equinoctial& el, double thrust_accel_kmps2,
                           const SlowVector& thrust_rates, double thrust_mean_longitude_rate,
                           double lit_fraction, const AveragingOptions& options);
// λ row of the Gauss equations in RTN at a node (from `gauss_matrix`).
Vector3 mean_longitude_row_rtn(const Equinoctial& el, const OrbitNode& node);
}  // namespace detail

template <RtnSteeringLaw Law>
AveragedRates averaged_rates(const Equinoctial& el, double thrust_accel_kmps2, const Law& law,
                             const AveragingOptions& options) {
  const detail::FiringNodes firing = detail::firing_nodes(el, options);
  SlowVector thrust = SlowVector::Zero();
  double lambda_rate = 0.0;
  for (std::size_t j = 0; j < firing.nodes.size(); ++j) {
    const OrbitNode& node = firing.nodes[j];
    const Vector3 u = law(el, node);
    thrust += firing.weights[j] * (rtn_gauss_matrix(el, node.eccentric_longitude_rad) * u);
    lambda_rate += firing.weights[j] * detail::mean_longitude_row_rtn(el, node).dot(u);
  }
  return detail::finish_rates(el, thrust_accel_kmps2, thrust_accel_kmps2 * thrust,
                              thrust_accel_kmps2 * lambda_rate, firing.lit_fraction, options);
}

}  // namespace apsis
