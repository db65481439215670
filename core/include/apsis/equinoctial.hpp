#pragma once

// Equinoctial orbital elements (Broucke & Cefola 1972, prograde factor I = +1) and the
// quantities the planner derives from them. Plain value types and free functions.
//   h = e sin(ω+Ω), k = e cos(ω+Ω), p = tan(i/2) sin Ω, q = tan(i/2) cos Ω,
//   λ = mean longitude = M + ω + Ω.

namespace apsis {

struct Equinoctial {
  double a_km = 0.0;
  double h = 0.0;
  double k = 0.0;
  double p = 0.0;
  double q = 0.0;
  double lambda_rad = 0.0;
};

double eccentricity(const Equinoctial& el);
double inclination_rad(const Equinoctial& el);
double apogee_radius_km(const Equinoctial& el);
double perigee_radius_km(const Equinoctial& el);
double mean_motion_rad_per_s(double a_km);
double orbital_period_s(double a_km);
// Longitude of perigee ω+Ω, measured from the equinoctial f axis.
double longitude_of_perigee_rad(const Equinoctial& el);

// Solves Kepler's equation in equinoctial form, λ = F + h cos F − k sin F, for the
// eccentric longitude F (Newton's method to machine precision; e < 1 required).
double eccentric_longitude_rad(const Equinoctial& el);
// The same inverted: λ for a given F.
double mean_longitude_from_eccentric_rad(double h, double k, double eccentric_longitude_rad);

double radius_km(const Equinoctial& el, double eccentric_longitude_rad);
// True longitude L = ω + Ω + ν at eccentric longitude F.
double true_longitude_rad(const Equinoctial& el, double eccentric_longitude_rad);
// Speed from vis-viva at radius r.
double speed_kmps(double a_km, double r_km);

// Rotates the orbit within its own plane by `angle_rad` about the orbit normal: (k, h) turn by
// the angle and λ advances by it. Two-body motion with in-plane steering that depends only on
// the in-plane geometry commutes with this rotation (used to place the line of apsides).
Equinoctial rotated_in_plane(const Equinoctial& el, double angle_rad);

// Wraps an angle to (−π, π].
double wrap_pi(double angle_rad);

}  // namespace apsis
