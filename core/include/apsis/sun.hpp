#pragma once

// A low-precision solar ephemeris: the Astronomical Almanac's formula (section C, "Sun,
// low-precision formulas"), stated accuracy 0.01° in the Sun's direction from 1950 to 2050.
//
// Time scale: the input is days since J2000.0 = JD 2451545.0 in TT. A UTC epoch may be passed
// as is: TT − UTC = 69.184 s since 2017 (32.184 s + leap seconds), during which the Sun moves
// 0.0008° along the ecliptic, a tenth of the formula's error.

#include "apsis/dynamics.hpp"

namespace apsis {

// Days since J2000.0 (JD 2451545.0) for a Gregorian calendar date and time of day in the same
// time scale as the result (Meeus, Astronomical Algorithms, eq. 7.1).
double days_since_j2000(int year, int month, int day, int hour, int minute, double second);

// The formula as published: the apparent direction of the Sun (aberration included; nutation,
// ≤ 0.005°, is not) referred to the mean equator and equinox of date. Unit vector.
Vector3 sun_direction_of_date(double days_since_j2000_tt);

// The same rotated to the mean equator and equinox of J2000 (EME2000, the frame of the
// planner's inertial coordinates) by the general precession in longitude, p_A = 5029.0966″ per
// Julian century, with the obliquity held at its J2000 value ε0 = 23.4392911°. Neglected: the
// motion of the ecliptic itself (π_A ≈ 47″ per century), ≤ 0.008° over 1950–2050 against the IAU 1976 precession matrix; without
// the rotation the error would be 0.014° per year from 2000 (0.36° in 2026).
Vector3 sun_direction_eme2000(double days_since_j2000_tt);

// The formula's stated accuracy, for tests and for stating it to callers.
inline constexpr double kSunDirectionAccuracyDeg = 0.01;

}  // namespace apsis
