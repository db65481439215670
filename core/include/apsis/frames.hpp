#pragma once

// Standard frames for a plan's states and steering.
//
// Inertial frame: the planner's inertial axes are those of equinoctial_frame() (dynamics.hpp),
// with z the Earth's pole; exports label them EME2000. With two-body gravity and no Earth
// orientation model the planner cannot distinguish EME2000 from GCRF (they differ by a fixed
// frame bias of ~23 mas, 0.1 m at GEO radius, far below anything the planner models), so the
// same numbers stand for either.
//
// RAAN: the planner places the initial orbit's ascending node on the inertial x axis (Ω = 0;
// transfer.cpp); two-body motion is invariant under a rotation about z, so a plan for another
// initial RAAN Ω0 is the same plan with every inertial vector rotated by Ω0 about z.
//
// Thrust direction: HistorySample::yaw_rad (α) and pitch_rad (β) are the angles of eqs. 6-8,
// u = (cos α cos β, sin α cos β, sin β) in the equinoctial f, g, w frame of the osculating orbit
// (α from the f axis in the orbit plane, β out of it towards w). The inertial direction is
// u_f·f + u_g·g + u_w·w.
//
// RTN: R = r/|r|, N = (r × v)/|r × v|, T = N × R (CCSDS "RTN", also called RSW/RIC).

#include <Eigen/Core>

#include "apsis/dynamics.hpp"
#include "apsis/equinoctial.hpp"

namespace apsis {

using Matrix3 = Eigen::Matrix3d;

// Unit vectors of the RTN frame in inertial coordinates.
struct RtnBasis {
  Vector3 r;
  Vector3 t;
  Vector3 n;
};
// Requires r ≠ 0 and r not parallel to v.
RtnBasis rtn_basis(const CartesianState& state);
// Rows R, T, N: multiplies an inertial vector into RTN components.
Matrix3 inertial_to_rtn_matrix(const RtnBasis& basis);
Vector3 inertial_to_rtn(const RtnBasis& basis, const Eigen::Ref<const Vector3>& inertial);
Vector3 rtn_to_inertial(const RtnBasis& basis, const Eigen::Ref<const Vector3>& rtn);

// The unit thrust direction of eqs. 6-8 for the planner's yaw/pitch, in the f, g, w frame
// (the same vector as guidance.hpp's thrust_direction()).
Vector3 thrust_direction_fgw(double yaw_rad, double pitch_rad);
// The same direction in inertial coordinates for the osculating elements `el`.
Vector3 thrust_direction_inertial(const Equinoctial& el, double yaw_rad, double pitch_rad);
// A vector given by its f, g, w components, in inertial coordinates.
Vector3 fgw_to_inertial(const EquinoctialFrame& frame, const Eigen::Ref<const Vector3>& fgw);

// Rotation by `angle_rad` about the inertial z axis (positive counter-clockwise seen from +z):
// the planner's frame turned to put the initial ascending node at RAAN = angle.
Matrix3 rotation_about_z(double angle_rad);
CartesianState rotated_about_z(const CartesianState& state, double angle_rad);
// The orbit rotated the same way: Ω and ϖ = ω + Ω advance by the angle, and so does λ.
Equinoctial rotated_about_z(const Equinoctial& el, double angle_rad);

}  // namespace apsis
