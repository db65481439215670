// `apsis trade`'s renderings on hand-built points: the table, the CSV and the SVG curve.

#include "apsis/client/trade.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "text_lines.hpp"
#include "xml_summary.hpp"

namespace apsis::client {
namespace {

namespace v1 = apsis::v1;
using testing::lines_of;
using testing::parse_xml;

v1::PlanTransferResponse plan_of(double total_mps, double time_s, v1::Strategy strategy) {
  v1::PlanTransferResponse plan;
  plan.set_strategy(strategy);
  plan.mutable_effective_delta_v()->set_total_mps(total_mps);
  plan.set_transfer_time_s(time_s);
  plan.mutable_bounds()->set_impulsive_optimum_mps(4121.5);
  plan.mutable_bounds()->set_gap_to_impulsive_optimum_percent((total_mps - 4121.5) / 41.215);
  plan.set_served_by("srv/1");
  return plan;
}

// Three points at 6, 9 and 12 h; the first infeasible.
TradePoints sample_points() {
  TradePoints points;
  for (int i = 0; i < 3; ++i) {
    v1::TradePropellantAgainstTimeResponse p;
    p.set_point_index(i);
    p.set_max_transfer_time_s(3600.0 * (6.0 + 3.0 * i));
    if (i == 0) {
      p.mutable_failure()->set_type("INFEASIBLE");
      p.mutable_failure()->set_subject("max_transfer_time_s");
      p.mutable_failure()->set_message("below the minimum transfer time 6.1 h");
      *p.mutable_reference() = plan_of(4746.7, 21960.0, v1::STRATEGY_SPENCER_CULP);
      p.mutable_bounds()->set_impulsive_optimum_mps(4121.5);
      p.mutable_bounds()->set_low_thrust_limit_mps(5636.5);
      p.mutable_bounds()->set_edelbaum_mps(5784.9);
    } else {
      *p.mutable_plan() =
          plan_of(4400.0 - 100.0 * i, 3600.0 * (5.5 + 3.0 * i), v1::STRATEGY_MINIMUM_PROPELLANT);
    }
    points.push_back(p);
  }
  return points;
}

TEST(TradeTable, OneRowPerPointThenThePapersStrategyAndTheBounds) {
  TradePoints points = sample_points();
  std::reverse(points.begin(), points.end());  // arrival order does not matter
  const std::string table = trade_table(points);
  const auto lines = lines_of(table);
  ASSERT_GE(lines.size(), 7u) << table;
  EXPECT_NE(lines[1].find("Limit (h)"), std::string::npos) << table;
  EXPECT_NE(lines[2].find("INFEASIBLE, max_transfer_time_s"), std::string::npos) << table;
  EXPECT_NE(lines[3].find("4300.0"), std::string::npos) << table;
  EXPECT_NE(lines[3].find("8.500"), std::string::npos) << table;  // its transfer time in h
  EXPECT_NE(lines[4].find("4200.0"), std::string::npos) << table;
  EXPECT_NE(table.find("Paper's strategy  4746.7 m/s in 6.100 h (spencer-culp"), std::string::npos)
      << table;
  EXPECT_NE(table.find("impulsive optimum 4121.5 m/s, low-thrust limit 5636.5 m/s, Edelbaum "
                       "5784.9 m/s"),
            std::string::npos)
      << table;
}

TEST(TradeCsv, RowsMatchTheHeaderAndCarryTheReferenceAndBounds) {
  const auto lines = lines_of(trade_csv(sample_points()));
  ASSERT_EQ(lines.size(), 4u);
  const auto columns = [](const std::string& line) {
    return std::count(line.begin(), line.end(), ',');
  };
  for (const auto& line : lines) EXPECT_EQ(columns(line), columns(lines[0])) << line;
  EXPECT_EQ(lines[1].rfind("0,21600,0,,,,INFEASIBLE,max_transfer_time_s,", 0), 0u) << lines[1];
  EXPECT_NE(lines[2].find(",4746.7,21960,4121.5,5636.5,5784.9"), std::string::npos) << lines[2];
}

TEST(TradeSvg, IsWellFormedWithTheCurveReferenceBoundsLegendAndAxisLabels) {
  const std::string svg = trade_svg(sample_points());
  const auto xml = parse_xml(svg);
  ASSERT_TRUE(xml.well_formed) << xml.error;
  const auto count = [&](const std::string& name) {
    return std::count(xml.classes.begin(), xml.classes.end(), name);
  };
  EXPECT_EQ(count("trade-curve"), 1);
  EXPECT_EQ(count("trade-point"), 2);  // the infeasible point has none
  EXPECT_EQ(count("reference-point"), 1);
  EXPECT_EQ(count("bound impulsive-optimum"), 1);
  EXPECT_EQ(count("bound low-thrust-limit"), 1);
  EXPECT_EQ(count("legend"), 1);
  EXPECT_EQ(count("axis-label"), 2);
  EXPECT_NE(svg.find("Transfer time (h)"), std::string::npos);
  EXPECT_NE(svg.find("impulsive optimum 4121.5 m/s"), std::string::npos);
  EXPECT_NE(svg.find("paper's strategy 4746.7 m/s"), std::string::npos);
}

TEST(TradeSvg, LongTransfersAreInDaysAndNoPointsStillGiveADocument) {
  TradePoints points = sample_points();
  for (auto& p : points) p.set_max_transfer_time_s(p.max_transfer_time_s() * 40.0);
  points[1].mutable_plan()->set_transfer_time_s(86400.0 * 10.0);
  EXPECT_NE(trade_svg(points).find("Transfer time (days)"), std::string::npos);
  EXPECT_TRUE(parse_xml(trade_svg({})).well_formed);
}

}  // namespace
}  // namespace apsis::client
