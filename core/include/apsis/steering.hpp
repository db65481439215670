#pragma once

// The steering laws of the paper's strategy, as free functions of the osculating state
// (elements plus eccentric longitude F). Each returns a unit thrust direction in the f, g, w frame.

#include "apsis/dynamics.hpp"

namespace apsis {

// Eq. 21 with the two-argument arctangent (ERRATA 4): α = atan2(M12, M11), β = 0. This is the
// flight direction, which maximizes da/dt (and dE/dt, eq. 19).
Vector3 max_semi_major_axis_rate_direction(const Equinoctial& el, double eccentric_longitude_rad);

// Recircularization (eqs. 25-30, rederived): the in-plane direction with dr_a/dt = 0 and
// da/dt > 0 (ERRATA 5, 6). In the radial/transverse frame, dr_a/dt = K·(a_r sin ν +
// a_t (1+cos ν)(2−e+e cos ν)/(1+e cos ν)) with K = a²(1+e)²/h. Dividing the gradient by
// 2 cos(ν/2) gives (sin(ν/2), cos(ν/2)(2−e+e cos ν)/(1+e cos ν)), which is regular at apogee
// (where it is radial, so the law thrusts along track) and at perigee (where the only
// apogee-holding direction is radial and da/dt = 0: the coast rule avoids it).
Vector3 apogee_holding_direction(const Equinoctial& el, double eccentric_longitude_rad);

// Eccentric anomaly measured from apogee, wrapped to (−π, π] (negative before apogee).
double anomaly_from_apogee_rad(const Equinoctial& el, double eccentric_longitude_rad);

// r·v / sqrt(μa) = e sin E: negative while the spacecraft approaches perigee.
double radial_motion(const Equinoctial& el, double eccentric_longitude_rad);

}  // namespace apsis
