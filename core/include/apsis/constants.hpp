#pragma once

namespace apsis {

// Earth's gravitational parameter (EGM96/WGS-84 value used by the paper's ERRATA check).
inline constexpr double kMuEarthKm3PerS2 = 398600.4418;
// Standard gravity, exact by definition (CGPM 1901), converts specific impulse to exhaust speed.
inline constexpr double kStandardGravityMps2 = 9.80665;
// Equatorial radius (WGS-84); radii below kMinimumOrbitRadiusKm are rejected as sub-orbital.
inline constexpr double kEarthEquatorialRadiusKm = 6378.137;
inline constexpr double kMinimumOrbitRadiusKm = kEarthEquatorialRadiusKm + 100.0;
// Earth's second zonal harmonic (EGM2008, unnormalized) with kEarthEquatorialRadiusKm as its
// reference radius.
inline constexpr double kJ2Earth = 1.08262668e-3;

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegPerRad = 180.0 / kPi;
inline constexpr double kRadPerDeg = kPi / 180.0;
inline constexpr double kTwoPi = 2.0 * kPi;
inline constexpr double kSecondsPerDay = 86400.0;

}  // namespace apsis
