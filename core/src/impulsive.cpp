#include <cmath>

#include "apsis/constants.hpp"
#include "apsis/transfer.hpp"

namespace apsis {

PhaseDeltaV impulsive_reference(const CircularOrbit& initial, const CircularOrbit& target) {
  const double mu = kMuEarthKm3PerS2;
  const double rp = initial.radius_km;
  const double ra = target.radius_km;
  const double ratio = ra / rp;
  PhaseDeltaV dv;
  // Eq. 31: perigee burn of the Hohmann transfer.
  dv.first_burn_mps = 1000.0 * std::sqrt(mu / rp) * (std::sqrt(2.0 * ratio / (1.0 + ratio)) - 1.0);
  // Eq. 34 at the transfer orbit's apogee speed v_a = sqrt(μ/ra)·sqrt(2/(1 + ra/rp)).
  const double v_apogee = std::sqrt(mu / ra) * std::sqrt(2.0 / (1.0 + ratio));
  const double di = std::abs(target.inclination_deg - initial.inclination_deg) * kRadPerDeg;
  dv.plane_change_mps = 1000.0 * 2.0 * v_apogee * std::sin(di / 2.0);
  // Eq. 32: apogee circularization.
  dv.recircularization_mps = 1000.0 * std::sqrt(mu / ra) * (1.0 - std::sqrt(2.0 / (1.0 + ratio)));
  dv.total_mps = dv.first_burn_mps + dv.plane_change_mps + dv.recircularization_mps;
  return dv;
}

}  // namespace apsis
