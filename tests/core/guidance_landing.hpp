#pragma once

// Landing tolerances of issue 12 (flown − planned final orbit) and the per-arc resampling the
// guidance tests fit at.

namespace apsis::landing {

inline constexpr double kInclinationDeg = 0.01;
inline constexpr double kEccentricity = 1e-3;
inline constexpr double kSemiMajorAxisRelative = 1e-3;
// Every arc is resampled at this many points (the plan's uniform history has no sample in a
// 23 ms first burn at 1e5 N/kg); twice the paper's largest count.
inline constexpr int kSamplesPerArc = 1126;

}  // namespace apsis::landing
