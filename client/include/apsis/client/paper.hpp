#pragma once

// Spencer & Culp's Table 1 ("Three-Dimensional, LEO-GEO Transfer Cost") and the transfer it is
// for, so the client can print the paper's values beside the service's.

#include <array>
#include <optional>

namespace apsis::client {

struct PaperOrbit {
  double radius_km;
  double inclination_deg;
};

// The paper's transfer: the server's defaults for an absent initial/target orbit.
inline constexpr PaperOrbit kPaperInitialOrbit{7000.0, 28.5};
inline constexpr PaperOrbit kPaperTargetOrbit{42241.0, 0.0};

struct PaperDeltaV {
  double first_burn_mps;
  double plane_change_mps;
  double recircularization_mps;
  double total_mps;
};

struct PaperRow {
  double thrust_to_mass_n_per_kg;
  PaperDeltaV delta_v;
};

// Table 1 as printed (m/s, rounded to 1 m/s), highest thrust first: the sweep's default levels.
inline constexpr std::array<PaperRow, 8> kPaperTable1{{
    {1e5, {2338, 810, 1420, 4568}},
    {1e4, {2339, 811, 1419, 4569}},
    {1e3, {2339, 814, 1419, 4572}},
    {1e2, {2339, 817, 1419, 4575}},
    {1e1, {2341, 819, 1418, 4578}},
    {1e0, {2543, 853, 1352, 4748}},
    {1e-1, {3785, 1237, 856, 5878}},
    {1e-2, {4307, 4549, 153, 9009}},
}};

// Table 1's "3 Impulse Approx." row.
inline constexpr PaperDeltaV kPaperImpulsive{2338, 805, 1425, 4568};

// The paper's row for a thrust level (relative match to 1e-9), if it has one.
std::optional<PaperDeltaV> paper_row(double thrust_to_mass_n_per_kg);

}  // namespace apsis::client
