#pragma once

// The physics of the planner as free functions over value types: the equinoctial frame,
// Cartesian conversions, and the Gauss variational equations in equinoctial form (eq. 1).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "apsis/equinoctial.hpp"

namespace apsis {

using Vector3 = Eigen::Vector3d;
using GaussMatrix = Eigen::Matrix<double, 6, 3>;

struct CartesianState {
  Vector3 r_km;
  Vector3 v_kmps;
};

// Unit vectors f, g, w of the equinoctial frame in inertial coordinates (w is the orbit normal).
struct EquinoctialFrame {
  Vector3 f;
  Vector3 g;
  Vector3 w;
};
EquinoctialFrame equinoctial_frame(double p, double q);

CartesianState to_cartesian(const Equinoctial& el);
Equinoctial to_equinoctial(const CartesianState& state);

// Position (X, Y) and velocity (Ẋ, Ẏ) in the f–g plane at eccentric longitude F.
struct InPlaneState {
  double x_km, y_km, xdot_kmps, ydot_kmps;
};
InPlaneState in_plane_state(const Equinoctial& el, double eccentric_longitude_rad);

// The 6x3 matrix M of eq. 1 (appendix), with the ERRATA item 1 correction to Ẏ. Row order
// (a, h, k, p, q, λ); columns are the f, g, w components of a unit thrust direction. Units:
// row 1 in km per (km/s²)·s, i.e. da/dt = a_T·M.row(0)·u with a_T in km/s².
GaussMatrix gauss_matrix(const Equinoctial& el, double eccentric_longitude_rad);

// Element rates dX/dt = a_T·M·u + n·ζ for thrust acceleration a_T (km/s²) along the unit
// vector u given in the f, g, w frame.
Eigen::Matrix<double, 6, 1> element_rates(const Equinoctial& el,
                                          const Eigen::Ref<const Vector3>& u_fgw,
                                          double thrust_accel_kmps2);

// Unit vectors of the local orbital frame (radial, along-track, normal) in f, g, w components.
struct LocalFrame {
  Vector3 radial;
  Vector3 transverse;
  Vector3 normal;
};
LocalFrame local_frame_fgw(double true_longitude_rad);

// The acceleration of the Earth's J2 zonal harmonic (coefficient `j2`, reference radius
// kEarthEquatorialRadiusKm, the equator the inertial x–y plane) at eccentric longitude F, in
// f, g, w components, km/s²: a = −(3/2) J2 μ R²/r⁴ [(1 − 5 (z/r)²) r̂ + 2 (z/r) ẑ].
Vector3 j2_acceleration_fgw(const Equinoctial& el, double eccentric_longitude_rad, double j2);

// How deep a position lies in the Earth's cylindrical shadow, where the osculating flight
// switches the engine: the cylinder of `shadow_radius_km` about the anti-Sun axis through the
// Earth's centre (the averaged model's conical shadow has the middle of its penumbra there, to
// |D|·R/AU: averaged_dynamics.hpp). Positive inside, negative outside, in km: the smaller of the
// depth inside the cylinder's wall, R − |r⊥|, and the distance behind the terminator plane,
// −r·ŝ. Zero only on the night side's wall (at r·ŝ = 0, |r⊥| = |r| > R). `sun_direction`: unit
// vector to the Sun in the same inertial frame as `r_km`.
double shadow_depth_km(const Eigen::Ref<const Vector3>& r_km,
                       const Eigen::Ref<const Vector3>& sun_direction, double shadow_radius_km);

}  // namespace apsis
