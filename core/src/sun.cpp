#include "apsis/sun.hpp"

#include <cmath>

#include "apsis/constants.hpp"

namespace apsis {

namespace {

constexpr double kDaysPerJulianCentury = 36525.0;
constexpr double kJulianDayJ2000 = 2451545.0;
// General precession in longitude, IAU 1976 (Lieske et al. 1977): 5029.0966″ per century.
constexpr double kPrecessionDegPerCentury = 5029.0966 / 3600.0;
constexpr double kObliquityJ2000Deg = 23.4392911;

struct EclipticDirection {
  double longitude_rad;
  double obliquity_rad;
};

// Astronomical Almanac low-precision formula; n in days from J2000.0.
EclipticDirection almanac_sun(double n) {
  const double mean_longitude_deg = 280.460 + 0.9856474 * n;
  const double mean_anomaly_rad = (357.528 + 0.9856003 * n) * kRadPerDeg;
  const double longitude_deg = mean_longitude_deg + 1.915 * std::sin(mean_anomaly_rad) +
                               0.020 * std::sin(2.0 * mean_anomaly_rad);
  const double obliquity_deg = 23.439 - 0.0000004 * n;
  return {std::remainder(longitude_deg, 360.0) * kRadPerDeg, obliquity_deg * kRadPerDeg};
}

// Ecliptic latitude is zero in the formula: the direction from longitude and obliquity.
Vector3 equatorial(double longitude_rad, double obliquity_rad) {
  const double c = std::cos(longitude_rad);
  const double s = std::sin(longitude_rad);
  return {c, std::cos(obliquity_rad) * s, std::sin(obliquity_rad) * s};
}

}  // namespace

double days_since_j2000(int year, int month, int day, int hour, int minute, double second) {
  int y = year;
  int m = month;
  if (m <= 2) {
    y -= 1;
    m += 12;
  }
  const int century = y / 100;
  const int gregorian = 2 - century + century / 4;
  const double day_fraction = (hour + (minute + second / 60.0) / 60.0) / 24.0;
  const double jd = std::floor(365.25 * (y + 4716)) + std::floor(30.6001 * (m + 1)) + day +
                    day_fraction + gregorian - 1524.5;
  return jd - kJulianDayJ2000;
}

Vector3 sun_direction_of_date(double days_since_j2000_tt) {
  const EclipticDirection sun = almanac_sun(days_since_j2000_tt);
  return equatorial(sun.longitude_rad, sun.obliquity_rad);
}

Vector3 sun_direction_eme2000(double days_since_j2000_tt) {
  const EclipticDirection sun = almanac_sun(days_since_j2000_tt);
  const double centuries = days_since_j2000_tt / kDaysPerJulianCentury;
  return equatorial(sun.longitude_rad - kPrecessionDegPerCentury * centuries * kRadPerDeg,
                    kObliquityJ2000Deg * kRadPerDeg);
}

}  // namespace apsis
