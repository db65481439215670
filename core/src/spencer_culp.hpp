#pragma once

// The phases of the paper's strategy, each a steering law plus its triggers and end
// (apsis/phase_engine.hpp); solve_spencer_culp (strategy.hpp) assembles them. Other strategies
// may reuse them; the engine is unchanged.

#include "apsis/phase_engine.hpp"

namespace apsis::engine {

struct PlaneChangeWindows {
  int count = 1;
  double half_width_rad = 0.0;     // eccentric anomaly from apogee
  double centre_offset_rad = 0.0;  // common shift of the window centres (ERRATA 9)
  double normal_sign = 1.0;        // thrust along +w or −w
};

// Raise apogee: flight-direction thrust (eq. 21) until r_a reaches the target radius.
PhaseSpec first_burn_phase(double target_radius_km);
// Coast, then `count` burns normal to the plane in windows about apogee. A speed threshold is
// the same rule (normal thrust leaves r(t) and |v|(t) alone, ERRATA 9); the window is
// parametrized by its anomaly half-width because a millisecond window at 1e5 N/kg is a
// threshold within 1e-12 of the apogee speed.
PhaseSpec plane_change_phase(const PlaneChangeWindows& windows);
// Raise perigee holding apogee (eq. 29, perigee-raising root), coasting while r/rp < ratio on
// the way in to perigee, until e falls to stop_eccentricity.
PhaseSpec recircularization_phase(double stop_eccentricity, double coast_radius_ratio,
                                  const OrbitPoint& start);
// Trim: the same law in windows about apogee, until e falls to final_eccentricity.
PhaseSpec trim_phase(double final_eccentricity, double half_window_rad, const OrbitPoint& start);

// Analytic inclination change of one window of normal thrust centred on an apogee that lies on
// the line of nodes, at constant acceleration: the initial guess for the plane-change solve.
double window_inclination_change_rad(const Equinoctial& el, double accel_kmps2,
                                     double half_width_rad);

}  // namespace apsis::engine
