// A whole low-thrust plan propagated again in Cartesian coordinates (r, v, η) with the same
// steering laws and the plan's burn/coast schedule must end in the same state: an end-to-end
// check of the equinoctial dynamics, the laws and the event bookkeeping.
#include <gtest/gtest.h>

#include <cmath>

#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"
#include "apsis/steering.hpp"
#include "apsis/transfer.hpp"
#include "history_replay.hpp"

namespace apsis {
namespace {

Vector3 steering_for(const Arc& arc, const Equinoctial& el, double normal_sign) {
  const double f = eccentric_longitude_rad(el);
  switch (arc.kind) {
    case ArcKind::kRaiseApogee:
      return max_semi_major_axis_rate_direction(el, f);
    case ArcKind::kPlaneChange:
      return {0.0, 0.0, normal_sign};
    case ArcKind::kRecircularize:
      return apogee_holding_direction(el, f);
    case ArcKind::kCoast:
    case ArcKind::kEclipse:
      break;
    case ArcKind::kSpiral:  // other strategies' laws: strategy_test flies them from the history
    case ArcKind::kCombined:
      ADD_FAILURE() << "not an arc of the paper's strategy: " << to_string(arc.kind);
      break;
  }
  return Vector3::Zero();
}

Equinoctial propagate_cartesian(const TransferRequest& request, const TransferPlan& plan) {
  return testing::fly_arcs_cartesian(request, plan,
                                     [&](std::size_t arc, const Equinoctial& el, double) {
                                       return steering_for(plan.arcs[arc], el,
                                                           plan.plane_change.normal_thrust_sign);
                                     })
      .final_elements;
}

TEST(CartesianCrossCheck, LowThrustPlanEndsInTheSameStateInCartesianCoordinates) {
  for (double level : {1.0, 0.1, 0.01}) {
    TransferRequest request;
    request.thrust_to_mass_n_per_kg = level;
    const auto plan = plan_transfer(request);
    ASSERT_TRUE(plan.ok()) << plan.error().message;
    const Equinoctial cart = propagate_cartesian(request, *plan);
    const Equinoctial& eq = plan->final_elements;
    const double da_km = std::abs(cart.a_km - eq.a_km);
    const double de = std::abs(eccentricity(cart) - eccentricity(eq));
    const double di_deg = std::abs(inclination_rad(cart) - inclination_rad(eq)) * kDegPerRad;
    const double dlambda = std::abs(std::remainder(cart.lambda_rad - eq.lambda_rad, 2 * kPi));
    RecordProperty("level", std::to_string(level));
    RecordProperty("da_km", std::to_string(da_km));
    RecordProperty("de", std::to_string(de));
    RecordProperty("di_deg", std::to_string(di_deg));
    RecordProperty("dlambda_rad", std::to_string(dlambda));
    // Both propagations run at 1e-11 (equinoctial) and 1e-13 (Cartesian) local tolerance over
    // 1e4..1e6 s, and the schedule's switch times are exact to ~1e-14 relative. Measured:
    // |Δa| ≤ 1e-6 km, |Δe| ≤ 1e-11, |Δi| ≤ 2e-8°, |Δλ| ≤ 1e-9 rad; the bounds below keep
    // two orders of magnitude over that, and are five or more below any modelling error (a
    // wrong M entry moves a by kilometres).
    EXPECT_LT(da_km, 1e-4) << level;
    EXPECT_LT(de, 1e-9) << level;
    EXPECT_LT(di_deg, 1e-6) << level;
    EXPECT_LT(dlambda, 1e-7) << level;
    std::printf("T/m0 %.3g N/kg: |Δa| %.3e km, |Δe| %.3e, |Δi| %.3e deg, |Δλ| %.3e rad\n", level,
                da_km, de, di_deg, dlambda);
  }
}

}  // namespace
}  // namespace apsis
