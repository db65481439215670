// Output formats of the `apsis` command on hand-built responses.

#include "apsis/client/format.hpp"

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include "text_lines.hpp"

namespace apsis::client {
namespace {

namespace v1 = apsis::v1;
using testing::lines_of;

void set_delta_v(v1::PhaseDeltaV* dv, double first, double plane, double recirc) {
  dv->set_first_burn_mps(first);
  dv->set_plane_change_mps(plane);
  dv->set_recircularization_mps(recirc);
  dv->set_total_mps(first + plane + recirc);
}

v1::PlanTransferResponse sample_plan() {
  v1::PlanTransferResponse plan;
  auto* burn = plan.add_arcs();
  burn->set_kind(v1::ARC_KIND_RAISE_APOGEE);
  burn->set_phase(v1::PHASE_FIRST_BURN);
  burn->set_duration_s(1500.0);
  burn->set_delta_v_mps(2338.25);
  burn->mutable_end_orbit()->set_semi_major_axis_km(24620.5);
  burn->mutable_end_orbit()->set_eccentricity(0.715678);
  auto* coast = plan.add_arcs();
  coast->set_kind(v1::ARC_KIND_COAST);
  coast->set_phase(v1::PHASE_FIRST_BURN);
  coast->set_start_time_s(1500.0);
  coast->set_duration_s(19000.0);
  auto* plane = plan.add_arcs();
  plane->set_kind(v1::ARC_KIND_PLANE_CHANGE);
  plane->set_phase(v1::PHASE_PLANE_CHANGE);
  auto* recirc = plan.add_arcs();
  recirc->set_kind(v1::ARC_KIND_RECIRCULARIZE);
  recirc->set_phase(v1::PHASE_RECIRCULARIZATION);
  set_delta_v(plan.mutable_effective_delta_v(), 2338.25, 810.5, 1420.0);
  set_delta_v(plan.mutable_impulsive_delta_v(), 2337.9, 805.1, 1425.3);
  plan.set_transfer_time_s(45000.0);
  plan.mutable_final_orbit()->set_semi_major_axis_km(42241.0);
  plan.mutable_final_orbit()->set_eccentricity(0.0099);
  plan.set_final_mass_ratio(0.6277);
  plan.mutable_plane_change()->set_window_count(1);
  plan.set_served_by("host-a/101");
  plan.set_strategy(v1::STRATEGY_SPENCER_CULP);
  plan.mutable_bounds()->set_impulsive_optimum_mps(4121.5);
  plan.mutable_bounds()->set_low_thrust_limit_mps(5636.5);
  plan.mutable_bounds()->set_edelbaum_mps(5784.9);
  plan.mutable_bounds()->set_gap_to_impulsive_optimum_percent(10.85);
  return plan;
}

v1::SweepThrustLevelsResponse sample_level(int index, double thrust, double first_burn_mps,
                                           const std::string& served_by) {
  v1::SweepThrustLevelsResponse level;
  level.set_level_index(index);
  level.set_thrust_to_mass_n_per_kg(thrust);
  *level.mutable_plan() = sample_plan();
  set_delta_v(level.mutable_plan()->mutable_effective_delta_v(), first_burn_mps, 810.0, 1420.0);
  level.mutable_plan()->set_served_by(served_by);
  return level;
}

std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.push_back(field);
      field.clear();
    } else {
      field += c;
    }
  }
  fields.push_back(field);
  return fields;
}

TEST(FormatTest, ThrustLevelsPrintAsThePaperWritesThem) {
  EXPECT_EQ(format_thrust_level(1e5), "100000");
  EXPECT_EQ(format_thrust_level(1.0), "1");
  EXPECT_EQ(format_thrust_level(0.01), "0.01");
}

TEST(FormatTest, UnknownOutputFormatIsRejected) {
  EXPECT_EQ(parse_output_format("csv"), OutputFormat::kCsv);
  EXPECT_THROW(parse_output_format("yaml"), std::invalid_argument);
}

TEST(FormatTest, PlanTableListsEveryArcAndTheDeltaVSummary) {
  const std::string table = plan_table(sample_plan());
  EXPECT_NE(table.find("Arcs (4)"), std::string::npos) << table;
  for (const char* kind : {"RAISE_APOGEE", "COAST", "PLANE_CHANGE", "RECIRCULARIZE"}) {
    EXPECT_NE(table.find(kind), std::string::npos) << kind << "\n" << table;
  }
  EXPECT_NE(table.find("Effective"), std::string::npos);
  EXPECT_NE(table.find("3 Impulse Approx."), std::string::npos);
  EXPECT_NE(table.find("2338.2"), std::string::npos) << table;   // 2338.25 to one decimal
  EXPECT_NE(table.find("4568.8"), std::string::npos) << table;   // the total
  EXPECT_NE(table.find("12.50 h"), std::string::npos) << table;  // 45000 s
  EXPECT_NE(table.find("Served by         host-a/101"), std::string::npos) << table;
}

TEST(FormatTest, PlanTableSaysWhereOnTheInitialOrbitTheTransferStarts) {
  v1::PlanTransferResponse plan = sample_plan();
  plan.set_initial_argument_of_latitude_deg(295.1334);
  const std::string table = plan_table(plan);
  EXPECT_NE(table.find("Start             argument of latitude 295.133 deg on the initial orbit"),
            std::string::npos)
      << table;
}

TEST(FormatTest, PlanTableNamesTheStrategyAndPrintsTheBoundsUnderTheDeltaVTable) {
  const std::string table = plan_table(sample_plan());
  const auto lines = lines_of(table);
  EXPECT_EQ(lines[0], "Strategy          spencer-culp") << table;
  const auto row = [&](const std::string& label) {
    for (const auto& line : lines) {
      if (line.rfind(label, 0) == 0) return line;
    }
    return std::string();
  };
  // Under the delta-v rows, in the Total column.
  const auto at = [&](const std::string& label) {
    return std::find(lines.begin(), lines.end(), row(label)) - lines.begin();
  };
  EXPECT_GT(at("Impulsive optimum"), at("3 Impulse Approx."));
  EXPECT_NE(row("Impulsive optimum").find("4121.5"), std::string::npos) << table;
  EXPECT_NE(row("Low-thrust limit").find("5636.5"), std::string::npos) << table;
  EXPECT_NE(row("Edelbaum").find("5784.9"), std::string::npos) << table;
  EXPECT_NE(row("Gap to optimum").find("+10.85 %"), std::string::npos) << table;
  EXPECT_EQ(row("Impulsive optimum").size(), row("Effective").size()) << "aligned with Total";
  EXPECT_EQ(table.find("Spiral"), std::string::npos) << "no spiral column without a spiral";
}

TEST(FormatTest, PlanTableOfAMinimumTimePlanHasASpiralColumn) {
  auto plan = sample_plan();
  plan.set_strategy(v1::STRATEGY_MINIMUM_TIME);
  plan.mutable_effective_delta_v()->set_spiral_mps(5650.25);
  const std::string table = plan_table(plan);
  EXPECT_NE(table.find("Strategy          minimum-time"), std::string::npos) << table;
  EXPECT_NE(table.find("Spiral"), std::string::npos) << table;
  EXPECT_NE(table.find("5650.2"), std::string::npos) << table;
}

TEST(FormatTest, PlanArcsCsvCarriesTheStrategyAndBoundsOnEveryRow) {
  const auto lines = lines_of(plan_arcs_csv(sample_plan()));
  const auto header = csv_fields(lines[0]);
  const auto row = csv_fields(lines[1]);
  ASSERT_EQ(row.size(), header.size());
  EXPECT_EQ(header[13], "strategy");
  EXPECT_EQ(row[13], "spencer-culp");
  EXPECT_EQ(header[14], "impulsive_optimum_mps");
  EXPECT_EQ(std::stod(row[14]), 4121.5);
  EXPECT_EQ(header[17], "gap_to_impulsive_optimum_percent");
  EXPECT_EQ(std::stod(row[17]), 10.85);
}

TEST(FormatTest, SweepTableEndsWithTheStrategyAndTheBoundsAndHasAGapColumn) {
  const std::string table = sweep_table({sample_level(0, 1.0, 2543.0, "a")}, {});
  EXPECT_NE(table.find("Gap"), std::string::npos) << table;
  EXPECT_NE(table.find("10.85"), std::string::npos) << table;
  EXPECT_NE(table.find("Strategy: spencer-culp"), std::string::npos) << table;
  EXPECT_NE(table.find("impulsive optimum 4121.5 m/s"), std::string::npos) << table;
}

TEST(FormatTest, PlanJsonIsOneLineWithProtoFieldNamesThatParsesBackToTheSameMessage) {
  const auto plan = sample_plan();
  const std::string json = to_json_line(plan);
  ASSERT_FALSE(json.empty());
  EXPECT_EQ(json.back(), '\n');
  EXPECT_EQ(json.find('\n'), json.size() - 1) << "one line only";
  EXPECT_NE(json.find("\"effective_delta_v\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"served_by\":\"host-a/101\""), std::string::npos) << json;
  EXPECT_EQ(json.find("effectiveDeltaV"), std::string::npos) << "lowerCamelCase names leaked";
  EXPECT_NE(json.find("\"kind\":\"ARC_KIND_COAST\""), std::string::npos) << json;
  // The coast's delta-v of 0 is printed, not omitted.
  EXPECT_NE(json.find("\"delta_v_mps\":0"), std::string::npos) << json;

  v1::PlanTransferResponse parsed;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &parsed).ok());
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(parsed, plan));
}

TEST(FormatTest, PlanArcsCsvHasAHeaderAndOneRowPerArcWithExactValues) {
  const auto plan = sample_plan();
  const auto lines = lines_of(plan_arcs_csv(plan));
  ASSERT_EQ(lines.size(), 1u + static_cast<std::size_t>(plan.arcs_size()));
  const auto header = csv_fields(lines[0]);
  EXPECT_EQ(header[0], "index");
  EXPECT_EQ(header[5], "delta_v_mps");
  for (std::size_t i = 1; i < lines.size(); ++i) {
    EXPECT_EQ(csv_fields(lines[i]).size(), header.size()) << lines[i];
  }
  const auto first = csv_fields(lines[1]);
  EXPECT_EQ(first[1], "RAISE_APOGEE");
  EXPECT_EQ(first[2], "FIRST_BURN");
  EXPECT_EQ(std::stod(first[5]), 2338.25);  // shortest round-trip text: no precision lost
  EXPECT_EQ(std::stod(first[9]), 0.715678);
}

TEST(FormatTest, PlanHistoryCsvHasOneRowPerSample) {
  auto plan = sample_plan();
  for (int i = 0; i < 3; ++i) {
    auto* sample = plan.add_history();
    sample->set_time_s(60.0 * i);
    sample->set_thrusting(i == 0);
    sample->set_eccentricity(0.1 * i);
  }
  const auto lines = lines_of(plan_history_csv(plan));
  ASSERT_EQ(lines.size(), 4u);
  const auto header = csv_fields(lines[0]);
  EXPECT_EQ(header[0], "time_s");
  const auto last = csv_fields(lines[3]);
  ASSERT_EQ(last.size(), header.size());
  EXPECT_EQ(std::stod(last[0]), 120.0);
  EXPECT_EQ(last[2], "0");  // not thrusting
}

TEST(FormatTest, SweepTableHasTable1ColumnsRowsInLevelOrderAndTheImpulsiveRow) {
  // Out of arrival order on purpose: the table sorts by level_index.
  const std::vector<v1::SweepThrustLevelsResponse> levels{sample_level(2, 0.01, 4307.0, "b/2"),
                                                          sample_level(0, 1e5, 2338.0, "a/1"),
                                                          sample_level(1, 1.0, 2543.0, "a/1")};
  const std::string table = sweep_table(levels, {});
  const auto lines = lines_of(table);
  ASSERT_GE(lines.size(), 6u) << table;
  for (const char* column :
       {"T/m0 (N/kg)", "First burn", "Plane change", "Recircularization", "Total"}) {
    EXPECT_NE(lines[0].find(column), std::string::npos) << column << "\n" << table;
  }
  EXPECT_EQ(lines[2].rfind("100000 ", 0), 0u) << table;
  EXPECT_EQ(lines[3].rfind("1 ", 0), 0u) << table;
  EXPECT_EQ(lines[4].rfind("0.01 ", 0), 0u) << table;
  EXPECT_EQ(lines[5].rfind("3 Impulse Approx.", 0), 0u) << table;
  EXPECT_NE(lines[5].find("2337.9"), std::string::npos) << table;  // from impulsive_delta_v
  EXPECT_NE(table.find("Served by: a/1 (2 levels), b/2 (1 level)"), std::string::npos) << table;
  EXPECT_EQ(table.find("Paper"), std::string::npos) << "no comparison unless asked";
}

TEST(FormatTest, SweepTableComparedWithThePaperShowsPaperValuesAndSignedDifferences) {
  const std::vector<v1::SweepThrustLevelsResponse> levels{sample_level(0, 1e5, 2340.0, "a"),
                                                          sample_level(1, 3.0, 2400.0, "a")};
  const auto lines = lines_of(sweep_table(levels, {.compare_paper = true}));
  ASSERT_GE(lines.size(), 5u);
  EXPECT_NE(lines[1].find("Paper"), std::string::npos);
  EXPECT_NE(lines[1].find("Diff"), std::string::npos);
  // 1e5: ours 2340.0, paper 2338 -> +2.0; plane change 810.0 vs 810 -> +0.0
  EXPECT_NE(lines[2].find("2340.0   2338     +2.0"), std::string::npos) << lines[2];
  EXPECT_NE(lines[2].find("810.0    810     +0.0"), std::string::npos) << lines[2];
  // 3 N/kg is not in the paper's table.
  EXPECT_NE(lines[3].find("2400.0      -        -"), std::string::npos) << lines[3];
  // The impulsive row against the paper's 2338 805 1425 4568.
  EXPECT_EQ(lines[4].rfind("3 Impulse Approx.", 0), 0u);
  EXPECT_NE(lines[4].find("2337.9   2338     -0.1"), std::string::npos) << lines[4];
}

TEST(FormatTest, SweepCsvRowsMatchTheHeaderAndQuoteServerNamesWithCommas) {
  const SweepTableOptions options{.compare_paper = true};
  const auto header =
      csv_fields(sweep_csv_header(options).substr(0, sweep_csv_header(options).size() - 1));
  auto level = sample_level(0, 0.1, 3785.5, "pod,with\"comma");
  level.mutable_plan()->set_strategy(v1::STRATEGY_MINIMUM_TIME);
  std::string row = sweep_csv_row(level, options);
  ASSERT_EQ(row.back(), '\n');
  row.pop_back();
  const auto fields = csv_fields(row);
  ASSERT_EQ(fields.size(), header.size()) << row;
  EXPECT_EQ(header[1], "thrust_to_mass_n_per_kg");
  EXPECT_EQ(std::stod(fields[1]), 0.1);
  EXPECT_EQ(std::stod(fields[2]), 3785.5);
  EXPECT_EQ(fields[13], "pod,with\"comma");
  EXPECT_EQ(header[14], "strategy");
  EXPECT_EQ(fields[14], "minimum-time");
  EXPECT_EQ(header[16], "impulsive_optimum_mps");
  EXPECT_EQ(std::stod(fields[16]), 4121.5);
  EXPECT_EQ(header[19], "gap_to_impulsive_optimum_percent");
  EXPECT_EQ(header[20], "paper_first_burn_mps");
  EXPECT_EQ(fields[20], "3785");
}

TEST(FormatTest, SweepCsvLeavesPaperColumnsEmptyForLevelsNotInThePaper) {
  const SweepTableOptions options{.compare_paper = true};
  std::string row = sweep_csv_row(sample_level(0, 5.0, 2400.0, "a"), options);
  row.pop_back();
  const auto fields = csv_fields(row);
  ASSERT_EQ(fields.size(), 24u);
  for (std::size_t i = 20; i < 24; ++i) EXPECT_EQ(fields[i], "");
}

TEST(FormatTest, SweepLevelJsonCarriesLevelIndexAndThrust) {
  const std::string json = to_json_line(sample_level(3, 10.0, 2341.0, "a"));
  EXPECT_NE(json.find("\"level_index\":3"), std::string::npos) << json;
  EXPECT_NE(json.find("\"thrust_to_mass_n_per_kg\":10"), std::string::npos) << json;
}

}  // namespace
}  // namespace apsis::client
