// Exports read back by a reader written from the standard (ccsds_reader.hpp): the OEM and OCM
// keyword by keyword (mandatory list, order, values, units), every data line parsed, epochs
// monotone within a segment, OEM states at arc boundaries equal to the plan's arc elements in
// Cartesian form; the GMAT script's structure; the CSV's columns; export_from_plan's errors.
#include "apsis/ccsds.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "apsis/constants.hpp"
#include "apsis/frames.hpp"
#include "apsis/time_scales.hpp"
#include "apsis/transfer.hpp"
#include "ccsds_reader.hpp"

namespace apsis {
namespace {

using testing::entry;
using testing::has;
using testing::keys_of;
using testing::KvnBlock;
using testing::to_number;

constexpr double kRaanDeg = 30.0;
constexpr double kMassKg = 1500.0;

struct Fixture {
  TransferRequest request;
  TransferPlan plan;
  EphemerisExport ephemeris;
  Epoch epoch;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture out;
    out.request.thrust_to_mass_n_per_kg = 1.0;
    out.request.history_step_s = 60.0;
    auto plan = plan_transfer(out.request);
    if (!plan) throw std::runtime_error(plan.error().message);
    out.plan = plan.value();
    out.epoch = parse_iso8601("2017-06-08T00:00:00Z", TimeSystem::kUtc).value();
    ExportOptions options;
    options.epoch = out.epoch;
    options.time_system = TimeSystem::kUtc;
    options.initial_raan_deg = kRaanDeg;
    options.initial_mass_kg = kMassKg;
    options.message_id = "APSIS-TEST-1";
    options.creation_date = parse_iso8601("2026-12-16T00:00:00Z", TimeSystem::kUtc).value();
    options.comments = {"apsis test stamp"};
    auto e = export_from_plan(out.request, out.plan, options);
    if (!e) throw std::runtime_error(e.error().message);
    out.ephemeris = e.value();
    return out;
  }();
  return f;
}

std::vector<const Arc*> arcs_with_duration(const TransferPlan& plan) {
  std::vector<const Arc*> out;
  for (const Arc& a : plan.arcs) {
    if (a.duration_s > 0.0) out.push_back(&a);
  }
  return out;
}

// `keys` hold every mandatory key and appear as a subsequence of the standard's ordered list.
void expect_keys_in_order(const std::vector<std::string>& keys,
                          const std::vector<std::string>& standard_order,
                          const std::vector<std::string>& mandatory, const std::string& where) {
  std::size_t at = 0;
  for (const std::string& k : keys) {
    const auto it = std::find(standard_order.begin() + static_cast<std::ptrdiff_t>(at),
                              standard_order.end(), k);
    ASSERT_NE(it, standard_order.end())
        << where << ": " << k << " is out of the standard's order or not one of its keywords";
    at = static_cast<std::size_t>(it - standard_order.begin()) + 1;
  }
  for (const std::string& k : mandatory) {
    EXPECT_NE(std::find(keys.begin(), keys.end(), k), keys.end()) << where << " lacks " << k;
  }
}

Epoch epoch_of(const std::string& text) {
  auto e = parse_iso8601(text, TimeSystem::kUtc);
  if (!e) throw std::runtime_error(e.error().message);
  return e.value();
}

CartesianState planned_state(const Equinoctial& el) {
  return rotated_about_z(to_cartesian(el), kRaanDeg * kRadPerDeg);
}

TEST(CcsdsOem, HeaderAndMetadataCarryTheMandatoryKeywordsInTheStandardsOrder) {
  const auto& f = fixture();
  const testing::OemMessage oem = testing::read_oem(write_oem(f.ephemeris));
  // 502.0-B-3 table 5-2 (header) and 5-3 (metadata).
  expect_keys_in_order(
      keys_of(oem.header),
      {"CCSDS_OEM_VERS", "CLASSIFICATION", "CREATION_DATE", "ORIGINATOR", "MESSAGE_ID"},
      {"CCSDS_OEM_VERS", "CREATION_DATE", "ORIGINATOR"}, "OEM header");
  EXPECT_EQ(entry(oem.header, "CCSDS_OEM_VERS").value, "3.0");
  EXPECT_EQ(entry(oem.header, "ORIGINATOR").value, "APSIS");
  EXPECT_EQ(entry(oem.header, "MESSAGE_ID").value, "APSIS-TEST-1");
  EXPECT_TRUE(parse_iso8601(entry(oem.header, "CREATION_DATE").value, TimeSystem::kUtc).ok());
  EXPECT_NE(std::find(oem.header.comments.begin(), oem.header.comments.end(), "apsis test stamp"),
            oem.header.comments.end());
  const std::vector<std::string> order{"OBJECT_NAME", "OBJECT_ID",          "CENTER_NAME",
                                       "REF_FRAME",   "REF_FRAME_EPOCH",    "TIME_SYSTEM",
                                       "START_TIME",  "USEABLE_START_TIME", "USEABLE_STOP_TIME",
                                       "STOP_TIME",   "INTERPOLATION",      "INTERPOLATION_DEGREE"};
  const std::vector<std::string> mandatory{"OBJECT_NAME", "OBJECT_ID",  "CENTER_NAME", "REF_FRAME",
                                           "TIME_SYSTEM", "START_TIME", "STOP_TIME"};
  ASSERT_EQ(oem.segments.size(), arcs_with_duration(f.plan).size());
  for (std::size_t s = 0; s < oem.segments.size(); ++s) {
    const KvnBlock& meta = oem.segments[s].metadata;
    expect_keys_in_order(keys_of(meta), order, mandatory, "OEM segment " + std::to_string(s));
    EXPECT_EQ(entry(meta, "CENTER_NAME").value, "EARTH");
    EXPECT_EQ(entry(meta, "REF_FRAME").value, "EME2000");
    EXPECT_EQ(entry(meta, "TIME_SYSTEM").value, "UTC");
    EXPECT_EQ(entry(meta, "INTERPOLATION").value, "HERMITE");
    const double degree = to_number(entry(meta, "INTERPOLATION_DEGREE").value);
    EXPECT_GE(degree, 1.0);
    EXPECT_LE(degree, 2.0 * static_cast<double>(oem.segments[s].data.rows.size()) - 1.0);
  }
}

TEST(CcsdsOem, EveryDataLineParsesAndEpochsRiseWithinAndJoinAcrossSegments) {
  const auto& f = fixture();
  const testing::OemMessage oem = testing::read_oem(write_oem(f.ephemeris));
  std::size_t lines = 0;
  for (std::size_t s = 0; s < oem.segments.size(); ++s) {
    const auto& seg = oem.segments[s];
    ASSERT_GE(seg.data.rows.size(), 2u);
    std::optional<Epoch> previous;
    for (const auto& row : seg.data.rows) {
      ASSERT_EQ(row.size(), 7u);
      const Epoch t = epoch_of(row[0]);
      if (previous) {
        EXPECT_GT(seconds_between(*previous, t), 0.0) << row[0];
      }
      previous = t;
      Vector3 r;
      Vector3 v;
      for (int i = 0; i < 3; ++i) {
        r(i) = to_number(row[static_cast<std::size_t>(1 + i)]);
        v(i) = to_number(row[static_cast<std::size_t>(4 + i)]);
      }
      // Units: km and km/s (a metre or m/s file would be 1000 times out of these ranges).
      EXPECT_GT(r.norm(), kEarthEquatorialRadiusKm);
      EXPECT_LT(r.norm(), 1.0e5);
      EXPECT_GT(v.norm(), 1.0);
      EXPECT_LT(v.norm(), 12.0);
      ++lines;
    }
    EXPECT_EQ(seg.data.rows.front()[0], entry(seg.metadata, "START_TIME").value);
    EXPECT_EQ(seg.data.rows.back()[0], entry(seg.metadata, "STOP_TIME").value);
    if (s > 0) {
      EXPECT_EQ(entry(seg.metadata, "START_TIME").value,
                entry(oem.segments[s - 1].metadata, "STOP_TIME").value);
    }
  }
  std::size_t samples = 0;
  for (const auto& seg : f.ephemeris.segments) samples += seg.samples.size();
  EXPECT_EQ(lines, samples);
}

TEST(CcsdsOem, StatesAtArcBoundariesAreThePlansElementsInCartesianForm) {
  const auto& f = fixture();
  const testing::OemMessage oem = testing::read_oem(write_oem(f.ephemeris));
  const auto arcs = arcs_with_duration(f.plan);
  ASSERT_EQ(oem.segments.size(), arcs.size());
  double worst_km = 0.0;
  double worst_kmps = 0.0;
  for (std::size_t s = 0; s < arcs.size(); ++s) {
    const auto& rows = oem.segments[s].data.rows;
    for (const auto& [row, el, t_s] :
         {std::tuple{rows.front(), arcs[s]->start.elements, arcs[s]->start_time_s},
          std::tuple{rows.back(), arcs[s]->end.elements,
                     arcs[s]->start_time_s + arcs[s]->duration_s}}) {
      // The epoch is the arc's boundary to the microsecond the label keeps.
      EXPECT_NEAR(seconds_between(f.epoch, epoch_of(row[0])), t_s, 0.5e-6 + 1e-9);
      const CartesianState expected = planned_state(el);
      for (int i = 0; i < 3; ++i) {
        const double dr =
            std::abs(to_number(row[static_cast<std::size_t>(1 + i)]) - expected.r_km(i));
        const double dv =
            std::abs(to_number(row[static_cast<std::size_t>(4 + i)]) - expected.v_kmps(i));
        worst_km = std::max(worst_km, dr);
        worst_kmps = std::max(worst_kmps, dv);
      }
    }
  }
  EXPECT_LT(worst_km, 1e-6);
  EXPECT_LT(worst_kmps, 1e-9);
  std::printf("OEM boundary states vs plan: worst %.3g km, %.3g km/s over %zu arcs\n", worst_km,
              worst_kmps, arcs.size());
}

TEST(CcsdsOcm, KeywordsBlocksUnitsAndRowsFollowTheStandard) {
  const auto& f = fixture();
  const testing::OcmMessage ocm = testing::read_ocm(write_ocm(f.ephemeris));
  expect_keys_in_order(
      keys_of(ocm.header),
      {"CCSDS_OCM_VERS", "CLASSIFICATION", "CREATION_DATE", "ORIGINATOR", "MESSAGE_ID"},
      {"CCSDS_OCM_VERS", "CREATION_DATE", "ORIGINATOR"}, "OCM header");
  EXPECT_EQ(entry(ocm.header, "CCSDS_OCM_VERS").value, "3.0");
  ASSERT_FALSE(ocm.blocks.empty());
  // Blocks: META first, then the data blocks in the standard's order.
  EXPECT_EQ(ocm.blocks.front().name, "META");
  const std::vector<std::string> block_order{"TRAJ", "PHYS", "COV", "MAN", "PERT", "OD", "USER"};
  std::size_t rank = 0;
  std::map<std::string, int> count;
  for (std::size_t b = 1; b < ocm.blocks.size(); ++b) {
    const auto it = std::find(block_order.begin(), block_order.end(), ocm.blocks[b].name);
    ASSERT_NE(it, block_order.end()) << ocm.blocks[b].name;
    const auto r = static_cast<std::size_t>(it - block_order.begin());
    EXPECT_GE(r, rank) << ocm.blocks[b].name << " out of order";
    rank = r;
    ++count[ocm.blocks[b].name];
  }
  const auto arcs = arcs_with_duration(f.plan);
  const auto burns = std::count_if(arcs.begin(), arcs.end(),
                                   [](const Arc* a) { return a->kind != ArcKind::kCoast; });
  EXPECT_EQ(count["TRAJ"], static_cast<int>(arcs.size()));
  EXPECT_EQ(count["MAN"], static_cast<int>(burns));
  EXPECT_EQ(count["PERT"], 1);

  // Metadata (table 6-3, in order).
  const KvnBlock& meta = ocm.blocks.front();
  expect_keys_in_order(keys_of(meta),
                       {"OBJECT_NAME",
                        "INTERNATIONAL_DESIGNATOR",
                        "CATALOG_NAME",
                        "OBJECT_DESIGNATOR",
                        "ALTERNATE_NAMES",
                        "ORIGINATOR_POC",
                        "ORIGINATOR_POSITION",
                        "ORIGINATOR_PHONE",
                        "ORIGINATOR_EMAIL",
                        "ORIGINATOR_ADDRESS",
                        "TECH_ORG",
                        "TECH_POC",
                        "TECH_POSITION",
                        "TECH_PHONE",
                        "TECH_EMAIL",
                        "TECH_ADDRESS",
                        "PREVIOUS_MESSAGE_ID",
                        "NEXT_MESSAGE_ID",
                        "ADM_MSG_LINK",
                        "CDM_MSG_LINK",
                        "PRM_MSG_LINK",
                        "RDM_MSG_LINK",
                        "TDM_MSG_LINK",
                        "OPERATOR",
                        "OWNER",
                        "COUNTRY",
                        "CONSTELLATION",
                        "OBJECT_TYPE",
                        "TIME_SYSTEM",
                        "EPOCH_TZERO",
                        "OPS_STATUS",
                        "ORBIT_CATEGORY",
                        "OCM_DATA_ELEMENTS",
                        "SCLK_OFFSET_AT_EPOCH",
                        "SCLK_SEC_PER_SI_SEC",
                        "PREVIOUS_MESSAGE_EPOCH",
                        "NEXT_MESSAGE_EPOCH",
                        "START_TIME",
                        "STOP_TIME",
                        "TIME_SPAN",
                        "TAIMUTC_AT_TZERO",
                        "NEXT_LEAP_EPOCH",
                        "NEXT_LEAP_TAIMUTC",
                        "UT1MUTC_AT_TZERO",
                        "EOP_SOURCE",
                        "INTERP_METHOD_EOP",
                        "CELESTIAL_SOURCE"},
                       {"TIME_SYSTEM", "EPOCH_TZERO"}, "OCM metadata");
  EXPECT_EQ(entry(meta, "TIME_SYSTEM").value, "UTC");
  EXPECT_NEAR(seconds_between(f.epoch, epoch_of(entry(meta, "EPOCH_TZERO").value)), 0.0, 1e-9);
  EXPECT_EQ(entry(meta, "TAIMUTC_AT_TZERO").unit.value_or(""), "s");
  EXPECT_EQ(to_number(entry(meta, "TAIMUTC_AT_TZERO").value), 37.0);
  EXPECT_EQ(entry(meta, "TIME_SPAN").unit.value_or(""), "d");
  EXPECT_NEAR(to_number(entry(meta, "TIME_SPAN").value) * 86400.0, f.plan.transfer_time_s, 1e-3);

  double delta_mass_kg = 0.0;
  for (std::size_t b = 1; b < ocm.blocks.size(); ++b) {
    const KvnBlock& block = ocm.blocks[b];
    const std::string where = block.name + " block " + std::to_string(b);
    if (block.name == "TRAJ") {
      expect_keys_in_order(
          keys_of(block),
          {"TRAJ_ID", "TRAJ_PREV_ID", "TRAJ_NEXT_ID", "TRAJ_BASIS", "TRAJ_BASIS_ID",
           "INTERPOLATION", "INTERPOLATION_DEGREE", "PROPAGATOR", "CENTER_NAME", "TRAJ_REF_FRAME",
           "TRAJ_FRAME_EPOCH", "USEABLE_START_TIME", "USEABLE_STOP_TIME", "ORB_REVNUM",
           "ORB_REVNUM_BASIS", "TRAJ_TYPE", "ORB_AVERAGING", "TRAJ_UNITS"},
          {"CENTER_NAME", "TRAJ_REF_FRAME", "TRAJ_TYPE"}, where);
      EXPECT_EQ(entry(block, "CENTER_NAME").value, "EARTH");
      EXPECT_EQ(entry(block, "TRAJ_REF_FRAME").value, "EME2000");
      EXPECT_EQ(entry(block, "TRAJ_TYPE").value, "CARTPV");
      EXPECT_EQ(testing::split_list(entry(block, "TRAJ_UNITS").value),
                (std::vector<std::string>{"km", "km", "km", "km/s", "km/s", "km/s"}));
      double previous = -1.0;
      for (const auto& row : block.rows) {
        ASSERT_EQ(row.size(), 7u) << where;
        const double t = to_number(row[0]);
        EXPECT_GT(t, previous) << where;
        previous = t;
        for (std::size_t i = 1; i < 7; ++i) (void)to_number(row[i]);
      }
    } else if (block.name == "MAN") {
      expect_keys_in_order(keys_of(block),
                           {"MAN_ID",
                            "MAN_PREV_ID",
                            "MAN_NEXT_ID",
                            "MAN_BASIS",
                            "MAN_BASIS_ID",
                            "MAN_DEVICE_ID",
                            "MAN_PREV_EPOCH",
                            "MAN_NEXT_EPOCH",
                            "MAN_PURPOSE",
                            "MAN_PRED_SOURCE",
                            "MAN_REF_FRAME",
                            "MAN_FRAME_EPOCH",
                            "GRAV_ASSIST_NAME",
                            "DC_TYPE",
                            "DC_WIN_OPEN",
                            "DC_WIN_CLOSE",
                            "DC_MIN_CYCLES",
                            "DC_MAX_CYCLES",
                            "DC_EXEC_START",
                            "DC_EXEC_STOP",
                            "DC_REF_TIME",
                            "DC_TIME_PULSE_DURATION",
                            "DC_TIME_PULSE_PERIOD",
                            "DC_REF_DIR",
                            "DC_BODY_FRAME",
                            "DC_BODY_TRIGGER",
                            "DC_PA_START_ANGLE",
                            "DC_PA_STOP_ANGLE",
                            "MAN_COMPOSITION",
                            "MAN_UNITS"},
                           {"MAN_ID", "MAN_DEVICE_ID", "MAN_COMPOSITION"}, where);
      EXPECT_EQ(entry(block, "MAN_REF_FRAME").value, "EME2000");
      EXPECT_EQ(entry(block, "DC_TYPE").value, "CONTINUOUS");
      const auto composition = testing::split_list(entry(block, "MAN_COMPOSITION").value);
      const auto units = testing::split_list(entry(block, "MAN_UNITS").value);
      ASSERT_FALSE(composition.empty());
      EXPECT_TRUE(composition[0] == "TIME_RELATIVE" || composition[0] == "TIME_ABSOLUTE");
      // Units name every non-time field, in order, with the standard's unit for it.
      ASSERT_EQ(units.size(), composition.size() - 1) << where;
      const std::map<std::string, std::string> standard_unit{{"ACC_X", "km/s**2"},
                                                             {"ACC_Y", "km/s**2"},
                                                             {"ACC_Z", "km/s**2"},
                                                             {"ACC_INTERP", "n/a"},
                                                             {"DELTA_MASS", "kg"}};
      std::map<std::string, std::size_t> column;
      for (std::size_t i = 1; i < composition.size(); ++i) {
        ASSERT_TRUE(standard_unit.count(composition[i])) << composition[i];
        EXPECT_EQ(units[i - 1], standard_unit.at(composition[i])) << composition[i];
        column[composition[i]] = i;
      }
      ASSERT_TRUE(column.count("ACC_X") && column.count("ACC_Y") && column.count("ACC_Z"));
      ASSERT_TRUE(column.count("DELTA_MASS"));  // the fixture's mass is known
      const double low = f.request.thrust_to_mass_n_per_kg / 1000.0;
      const double high = low / f.plan.final_mass_ratio;
      double previous = -1.0;
      for (const auto& row : block.rows) {
        ASSERT_EQ(row.size(), composition.size()) << where;
        const double t = to_number(row[0]);
        EXPECT_GT(t, previous);
        previous = t;
        const Vector3 acc(to_number(row[column["ACC_X"]]), to_number(row[column["ACC_Y"]]),
                          to_number(row[column["ACC_Z"]]));
        EXPECT_GE(acc.norm(), low * (1.0 - 1e-12));
        EXPECT_LE(acc.norm(), high * (1.0 + 1e-12));
        EXPECT_TRUE(row[column["ACC_INTERP"]] == "ON" || row[column["ACC_INTERP"]] == "OFF");
        const double dm = to_number(row[column["DELTA_MASS"]]);
        EXPECT_LE(dm, 0.0);
        delta_mass_kg += dm;
      }
    } else if (block.name == "PERT") {
      EXPECT_EQ(entry(block, "GM").unit.value_or(""), "km**3/s**2");
      EXPECT_EQ(to_number(entry(block, "GM").value), kMuEarthKm3PerS2);
    }
  }
  // The propellant the maneuvers burn is the plan's: m0 (η_final − 1).
  EXPECT_NEAR(delta_mass_kg, kMassKg * (f.plan.final_mass_ratio - 1.0), 1e-6);
}

// Rotating an RTN acceleration back is a product of unit vectors and the acceleration; a few
// roundings of 1.1e-16 each, so 1e-12 relative leaves room and still catches a wrong axis or
// sign. Through the text: the rows keep 16 significant digits of the acceleration, positions to
// 1e-9 km of 7000 km and velocities to 1e-12 km/s of 7 km/s, so the axes rebuilt from the TRAJ
// rows are off by 2e-13 rad at most: 1e-12 holds there too.
constexpr double kRtnRoundTripRelative = 1e-12;

TEST(CcsdsOcm, RtnAccelerationsTurnedBackWithTheExportsOwnStatesAreTheInertialOnes) {
  const auto& f = fixture();
  double worst = 0.0;
  int checked = 0;
  for (const EphemerisSegment& s : f.ephemeris.segments) {
    for (const EphemerisSample& p : s.samples) {
      if (!s.thrusting) {
        EXPECT_EQ(p.thrust_accel_rtn_kmps2, Vector3::Zero());
        continue;
      }
      const Vector3 back =
          testing::inertial_of_rtn(p.thrust_accel_rtn_kmps2, p.position_km, p.velocity_kmps);
      worst = std::max(worst, (back - p.thrust_accel_kmps2).norm() / p.thrust_accel_kmps2.norm());
      ++checked;
    }
  }
  EXPECT_GT(checked, 50);  // 69 burn samples at the fixture's 60 s step
  EXPECT_LT(worst, kRtnRoundTripRelative);

  // The same through the two OCM texts: the RTN message's rows turned with its own TRAJ states at
  // the same instants are the EME2000 message's rows; everything else is the same but the frame.
  EphemerisExport rtn_export = f.ephemeris;
  rtn_export.maneuver_frame = ManeuverFrame::kRtn;
  const testing::OcmMessage inertial = testing::read_ocm(write_ocm(f.ephemeris));
  const testing::OcmMessage rtn = testing::read_ocm(write_ocm(rtn_export));
  ASSERT_EQ(rtn.blocks.size(), inertial.blocks.size());
  std::map<std::string, const KvnBlock*> trajectory_of;
  for (const KvnBlock& b : rtn.blocks) {
    if (b.name == "TRAJ") trajectory_of[entry(b, "TRAJ_ID").value] = &b;
  }
  double worst_text = 0.0;
  int man_blocks = 0;
  for (std::size_t b = 0; b < rtn.blocks.size(); ++b) {
    const KvnBlock& r = rtn.blocks[b];
    const KvnBlock& e = inertial.blocks[b];
    ASSERT_EQ(r.name, e.name);
    if (r.name != "MAN") {
      EXPECT_EQ(r.rows, e.rows) << r.name;
      EXPECT_EQ(keys_of(r), keys_of(e)) << r.name;
      continue;
    }
    ++man_blocks;
    EXPECT_EQ(keys_of(r), keys_of(e));
    EXPECT_EQ(entry(r, "MAN_REF_FRAME").value, "RTN");
    EXPECT_EQ(testing::maneuver_axes(r), testing::ManeuverAxes::kRtn);
    EXPECT_EQ(testing::maneuver_axes(e), testing::ManeuverAxes::kEme2000);
    EXPECT_EQ(entry(r, "MAN_COMPOSITION").value, entry(e, "MAN_COMPOSITION").value);
    EXPECT_EQ(entry(r, "MAN_UNITS").value, entry(e, "MAN_UNITS").value);
    const KvnBlock& trajectory = *trajectory_of.at(entry(r, "MAN_ID").value);
    ASSERT_EQ(r.rows.size(), trajectory.rows.size());
    ASSERT_EQ(r.rows.size(), e.rows.size());
    for (std::size_t k = 0; k < r.rows.size(); ++k) {
      const auto& row = r.rows[k];
      const auto& state = trajectory.rows[k];
      ASSERT_EQ(row[0], state[0]);  // the same instant
      ASSERT_EQ(row[0], e.rows[k][0]);
      EXPECT_EQ(row.back(), e.rows[k].back());  // DELTA_MASS
      const auto vector = [](const std::vector<std::string>& fields, std::size_t first) {
        return Vector3(to_number(fields[first]), to_number(fields[first + 1]),
                       to_number(fields[first + 2]));
      };
      const Vector3 back =
          testing::inertial_of_rtn(vector(row, 1), vector(state, 1), vector(state, 4));
      const Vector3 expected = vector(e.rows[k], 1);
      worst_text = std::max(worst_text, (back - expected).norm() / expected.norm());
    }
  }
  EXPECT_GT(man_blocks, 0);
  EXPECT_LT(worst_text, kRtnRoundTripRelative);
  std::printf(
      "RTN accelerations turned back to EME2000: worst %.3g relative over %d samples, "
      "%.3g through the OCM texts\n",
      worst, checked, worst_text);
}

TEST(CcsdsReader, ManeuverAxesAcceptEme2000AndRtnWithItsAliasesOnly) {
  const auto block_with = [](const std::string& frame) {
    KvnBlock b;
    b.name = "MAN";
    b.entries.push_back({"MAN_REF_FRAME", frame, std::nullopt, 1});
    return b;
  };
  EXPECT_EQ(testing::maneuver_axes(block_with("EME2000")), testing::ManeuverAxes::kEme2000);
  for (const char* rtn : {"RTN", "RSW", "RIC"}) {
    EXPECT_EQ(testing::maneuver_axes(block_with(rtn)), testing::ManeuverAxes::kRtn) << rtn;
  }
  // Other orbit-relative frames have other axes (TNW: x along the velocity); refused.
  for (const char* other : {"TNW", "ICRF", "rtn", "RSW_INERTIAL"}) {
    EXPECT_THROW(testing::maneuver_axes(block_with(other)), std::runtime_error) << other;
  }
  EXPECT_THROW(testing::maneuver_axes(KvnBlock{}), std::runtime_error);  // no MAN_REF_FRAME
}

TEST(GmatScript, EveryObjectIsCreatedBeforeUseAndEachBurnArcHasItsThrustSegment) {
  const auto& f = fixture();
  const GmatExport gmat = write_gmat_script(f.ephemeris, "transfer.thf");
  EXPECT_EQ(gmat.thrust_history_file_name, "transfer.thf");
  std::set<std::string> created{"Earth"};  // built-in celestial body
  bool mission = false;
  int begin_thrust = 0;
  int end_thrust = 0;
  bool thrust_on = false;
  double elapsed_s = 0.0;
  int thrust_arcs_propagated = 0;
  bool reported = false;
  std::istringstream in(gmat.script);
  std::string line;
  const auto name_before = [](const std::string& s, char stop) {
    return s.substr(0, s.find(stop));
  };
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '%') continue;
    std::istringstream words(line);
    std::string first;
    words >> first;
    if (first == "Create") {
      ASSERT_FALSE(mission) << "Create inside the mission sequence: " << line;
      std::string type;
      std::string name;
      words >> type >> name;
      if (!name.empty() && name.back() == ';') name.pop_back();
      created.insert(name);
    } else if (first == "BeginMissionSequence;") {
      mission = true;
    } else if (!mission) {
      // "Object.Field = value;": the object must exist, and so must objects named in {...}.
      const std::string object = name_before(first, '.');
      EXPECT_TRUE(created.count(object)) << "used before Create: " << line;
      const auto open = line.find('{');
      if (open != std::string::npos) {
        std::string list = line.substr(open + 1, line.find('}') - open - 1);
        for (const std::string& item : testing::split_list(list)) {
          EXPECT_TRUE(item.empty() || created.count(item)) << item << " in " << line;
        }
      }
    } else if (first == "BeginFileThrust") {
      EXPECT_FALSE(thrust_on);
      thrust_on = true;
      ++begin_thrust;
      std::string arg;
      words >> arg;
      EXPECT_TRUE(created.count(name_before(arg, '(')));
    } else if (first == "EndFileThrust") {
      EXPECT_TRUE(thrust_on);
      thrust_on = false;
      ++end_thrust;
    } else if (first == "Propagate") {
      std::string prop;
      words >> prop;
      EXPECT_TRUE(created.count(name_before(prop, '('))) << line;
      const auto eq = line.find("ElapsedSecs = ");
      ASSERT_NE(eq, std::string::npos);
      elapsed_s += std::stod(line.substr(eq + 14));
      if (thrust_on) ++thrust_arcs_propagated;
    } else if (first == "Report") {
      std::string file;
      words >> file;
      EXPECT_TRUE(created.count(file));
      EXPECT_NE(line.find("SMA"), std::string::npos);
      EXPECT_NE(line.find("ECC"), std::string::npos);
      EXPECT_NE(line.find("INC"), std::string::npos);
      reported = true;
    } else {
      ADD_FAILURE() << "unexpected mission command: " << line;
    }
  }
  EXPECT_TRUE(mission);
  EXPECT_TRUE(reported);
  EXPECT_EQ(begin_thrust, end_thrust);
  const auto arcs = arcs_with_duration(f.plan);
  const auto burns = std::count_if(arcs.begin(), arcs.end(),
                                   [](const Arc* a) { return a->kind != ArcKind::kCoast; });
  EXPECT_EQ(begin_thrust, burns);
  EXPECT_EQ(thrust_arcs_propagated, burns);
  EXPECT_NEAR(elapsed_s, f.plan.transfer_time_s, 1e-6);
  EXPECT_NE(gmat.script.find("ApsisSat.Epoch = '08 Jun 2017 00:00:00.000';"), std::string::npos);
  EXPECT_NE(gmat.script.find("FileName = 'transfer.thf'"), std::string::npos);

  // The thrust file: one BeginThrust/EndThrust per burn arc, each named in AddThrustSegment,
  // rows of 5 numbers with times rising; accelerations in m/s².
  std::istringstream thf(gmat.thrust_history);
  int segments = 0;
  bool inside = false;
  bool data = false;
  bool first_row = true;
  double previous = -1.0;
  while (std::getline(thf, line)) {
    if (line.rfind("BeginThrust{", 0) == 0) {
      EXPECT_FALSE(inside);
      inside = true;
      data = false;
      first_row = true;
      ++segments;
      const std::string name = line.substr(12, line.size() - 13);
      EXPECT_TRUE(created.count(name)) << name;
    } else if (line.rfind("EndThrust{", 0) == 0) {
      EXPECT_TRUE(inside && data);
      inside = false;
    } else if (line == "ModelAccelAndMassRate") {
      data = true;
    } else if (data) {
      std::istringstream row(line);
      std::vector<double> v;
      std::string field;
      while (row >> field) v.push_back(to_number(field));
      ASSERT_EQ(v.size(), 5u) << line;
      // Rising within a segment; a segment may start where the previous one ended (two burn
      // arcs back to back).
      if (first_row) {
        EXPECT_GE(v[0], previous);
      } else {
        EXPECT_GT(v[0], previous);
      }
      first_row = false;
      previous = v[0];
      const double acc_mps2 = std::sqrt(v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
      // m/s²: T/m0 (N/kg) at the start, (T/m0)/η_final at the end.
      EXPECT_GE(acc_mps2, f.request.thrust_to_mass_n_per_kg * (1.0 - 1e-12));
      EXPECT_LE(acc_mps2,
                f.request.thrust_to_mass_n_per_kg / f.plan.final_mass_ratio * (1.0 + 1e-12));
      EXPECT_GT(v[4], 0.0);
    } else {
      EXPECT_NE(line.find(" = "), std::string::npos) << line;
      if (line.rfind("Start_Epoch = ", 0) == 0) {
        EXPECT_EQ(line, "Start_Epoch = 08 Jun 2017 00:00:00.000");
      }
    }
  }
  EXPECT_EQ(segments, burns);
}

TEST(CsvExport, OneLinePerSampleWithUnitsInTheHeader) {
  const auto& f = fixture();
  const std::string csv = write_csv(f.ephemeris);
  std::istringstream in(csv);
  std::string header;
  std::getline(in, header);
  const auto columns = testing::split_list(header);
  for (const char* name : {"t_s", "epoch_UTC", "x_km", "vx_kmps", "acc_x_kmps2", "acc_r_kmps2",
                           "mass_ratio", "mass_kg"}) {
    EXPECT_NE(std::find(columns.begin(), columns.end(), name), columns.end()) << name;
  }
  std::size_t rows = 0;
  std::string line;
  while (std::getline(in, line)) {
    EXPECT_EQ(testing::split_list(line).size(), columns.size()) << line;
    ++rows;
  }
  std::size_t samples = 0;
  for (const auto& seg : f.ephemeris.segments) samples += seg.samples.size();
  EXPECT_EQ(rows, samples);
}

TEST(ExportFromPlan, RtnAccelerationIsTheInertialOneRotatedAndCoastsCarryNone) {
  const auto& f = fixture();
  for (const auto& seg : f.ephemeris.segments) {
    for (const auto& p : seg.samples) {
      if (!seg.thrusting) {
        EXPECT_EQ(p.thrust_accel_kmps2, Vector3::Zero());
        continue;
      }
      const RtnBasis b = rtn_basis({p.position_km, p.velocity_kmps});
      const Vector3 rtn = inertial_to_rtn(b, p.thrust_accel_kmps2);
      EXPECT_LT((inertial_to_rtn_matrix(b) * p.thrust_accel_kmps2 - rtn).norm(),
                1e-12 * p.thrust_accel_kmps2.norm());
      EXPECT_NEAR(p.thrust_accel_kmps2.norm(),
                  f.request.thrust_to_mass_n_per_kg / 1000.0 / p.mass_ratio, 1e-15);
    }
  }
}

// A request that gives the spacecraft in kilograms and newtons (thrust_to_mass_n_per_kg 0)
// exports the same accelerations as the same T/m0 given directly.
TEST(ExportFromPlan, ThrustInNewtonsExportsTheSameAccelerations) {
  const auto& f = fixture();
  TransferRequest in_newtons = f.request;
  in_newtons.thrust_to_mass_n_per_kg = 0.0;
  in_newtons.initial_mass_kg = kMassKg;
  in_newtons.thrust_n = f.request.thrust_to_mass_n_per_kg * kMassKg;
  ExportOptions options;
  options.initial_mass_kg = kMassKg;
  const auto exported = export_from_plan(in_newtons, f.plan, options);
  ASSERT_TRUE(exported.ok()) << exported.error().message;
  EXPECT_EQ(exported->thrust_to_mass_n_per_kg, f.request.thrust_to_mass_n_per_kg);
  ASSERT_EQ(exported->segments.size(), f.ephemeris.segments.size());
  for (std::size_t s = 0; s < exported->segments.size(); ++s) {
    const auto& got = exported->segments[s].samples;
    const auto& want = f.ephemeris.segments[s].samples;
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
      // The fixture's vectors are turned by its RAAN: the norms agree to rounding.
      EXPECT_DOUBLE_EQ(got[i].thrust_accel_kmps2.norm(), want[i].thrust_accel_kmps2.norm());
    }
  }
}

TEST(ExportFromPlan, RefusesAPlanWithoutHistoryOrABurnArcWithoutSamples) {
  const auto& f = fixture();
  TransferPlan bare = f.plan;
  bare.history.clear();
  const auto none = export_from_plan(f.request, bare, {});
  ASSERT_FALSE(none.ok());
  EXPECT_EQ(none.error().violations.at(0).field, "transfer.history_step_s");

  TransferPlan gap = f.plan;
  std::erase_if(gap.history, [](const HistorySample& s) { return s.arc_index == 0; });
  const auto missing = export_from_plan(f.request, gap, {});
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().violations.at(0).field, "transfer.history_step_s");
  EXPECT_NE(missing.error().message.find("burn arc 0"), std::string::npos);

  ExportOptions bad_mass;
  bad_mass.initial_mass_kg = -1.0;
  const auto mass = export_from_plan(f.request, f.plan, bad_mass);
  ASSERT_FALSE(mass.ok());
  EXPECT_EQ(mass.error().violations.at(0).field, "initial_mass_kg");
}

}  // namespace
}  // namespace apsis
