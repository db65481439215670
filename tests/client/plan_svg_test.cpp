// `apsis plan --plot`: the SVG of a plan's history (client/src/plan_plot.cpp).
#include <gtest/gtest.h>

#include <string>

#include "apsis/client/format.hpp"

namespace apsis::client {
namespace {

namespace v1 = apsis::v1;

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// A burn, a coast and a burn; samples every 100 s, thrusting on the burns only.
v1::PlanTransferResponse three_arc_plan() {
  v1::PlanTransferResponse plan;
  plan.set_transfer_time_s(3000.0);
  const v1::ArcKind kinds[] = {v1::ARC_KIND_RAISE_APOGEE, v1::ARC_KIND_COAST, v1::ARC_KIND_RECIRCULARIZE};
  for (int i = 0; i < 3; ++i) {
    auto* arc = plan.add_arcs();
    arc->set_kind(kinds[i]);
    arc->set_start_time_s(1000.0 * i);
    arc->set_duration_s(1000.0);
  }
  for (int n = 0; n <= 30; ++n) {
    auto* s = plan.add_history();
    s->set_time_s(100.0 * n);
    s->mutable_elements()->set_semi_major_axis_km(7000.0 + 10.0 * n);
    s->set_eccentricity(0.001 * n);
    s->set_inclination_deg(28.5 - 0.5 * n);
    s->set_mass_ratio(1.0 - 0.001 * n);
    const bool burning = n < 10 || n > 20;
    s->set_thrusting(burning);
    if (burning) s->mutable_thrust_direction_rtn()->set_y(1.0);
  }
  return plan;
}

TEST(PlanSvg, FivePanelsWithEveryArcShadedAndTheThrustBrokenByTheCoast) {
  const std::string svg = plan_svg(three_arc_plan());
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_EQ(count(svg, "<g class=\"panel\""), 5u);
  // Every arc behind every panel, classed by its kind.
  EXPECT_EQ(count(svg, "class=\"arc ARC_KIND_COAST\""), 5u);
  EXPECT_EQ(count(svg, "class=\"arc ARC_KIND_RAISE_APOGEE\""), 5u);
  // One line each for a, e, i and mass; the thrust angles stop over the coast: two pieces each.
  EXPECT_EQ(count(svg, "class=\"series a\""), 1u);
  EXPECT_EQ(count(svg, "class=\"series in-plane\""), 2u);
  EXPECT_EQ(count(svg, "class=\"series out-of-plane\""), 2u);
  // 3000 s is under two days: the axis is in hours.
  EXPECT_NE(svg.find("Time (hours)"), std::string::npos);
  EXPECT_EQ(svg.back(), '\n');
}

TEST(PlanSvg, LongTransfersAreInDays) {
  v1::PlanTransferResponse plan = three_arc_plan();
  plan.set_transfer_time_s(200.0 * 86400.0);
  EXPECT_NE(plan_svg(plan).find("Time (days)"), std::string::npos);
}

}  // namespace
}  // namespace apsis::client
