// `apsis export`'s request building: the plan's inputs, the default history step, the epoch
// fields (also carried by a fanned-out sweep), the maneuver frame, and the names of formats and
// time systems.

#include <gtest/gtest.h>

#include "apsis/client/channel.hpp"
#include "apsis/client/request.hpp"

namespace apsis::client {
namespace {

namespace v1 = apsis::v1;

TEST(ExportRequest, CarriesThePlanInputsTheEpochAndADefaultStep) {
  ExportInputs in;
  in.thrust_to_mass_n_per_kg = 0.5;
  in.format = v1::EXPORT_FORMAT_OCM;
  in.object_name = "SAT";
  in.transfer.epoch = "2026-03-20T12:00:00";
  in.transfer.time_system = v1::TIME_SYSTEM_TT;
  in.transfer.initial_raan_deg = 45.0;
  in.transfer.strategy = v1::STRATEGY_MINIMUM_PROPELLANT;
  const v1::ExportTrajectoryRequest request = make_export_request(in);
  EXPECT_EQ(request.format(), v1::EXPORT_FORMAT_OCM);
  EXPECT_EQ(request.object_name(), "SAT");
  EXPECT_EQ(request.transfer().thrust_to_mass_n_per_kg(), 0.5);
  EXPECT_EQ(request.transfer().history_step_s(), kDefaultExportHistoryStepS);
  EXPECT_EQ(request.transfer().epoch(), "2026-03-20T12:00:00");
  EXPECT_EQ(request.transfer().time_system(), v1::TIME_SYSTEM_TT);
  EXPECT_EQ(request.transfer().initial_raan_deg(), 45.0);
  EXPECT_EQ(request.transfer().strategy(), v1::STRATEGY_MINIMUM_PROPELLANT);

  in.transfer.history_step_s = 5.0;
  EXPECT_EQ(make_export_request(in).transfer().history_step_s(), 5.0);
}

TEST(ExportRequest, CarriesTheManeuverFrameOnlyWhenGiven) {
  ExportInputs in;
  in.thrust_to_mass_n_per_kg = 1e-3;
  in.format = v1::EXPORT_FORMAT_OCM;
  // Not given: unset, the server's default (EME2000), so other formats stay valid.
  EXPECT_EQ(make_export_request(in).maneuver_frame(), v1::MANEUVER_FRAME_UNSPECIFIED);
  in.maneuver_frame = parse_maneuver_frame("rtn");
  EXPECT_EQ(make_export_request(in).maneuver_frame(), v1::MANEUVER_FRAME_RTN);
  in.maneuver_frame = parse_maneuver_frame("eme2000");
  EXPECT_EQ(make_export_request(in).maneuver_frame(), v1::MANEUVER_FRAME_EME2000);
  EXPECT_EQ(parse_maneuver_frame("RTN"), v1::MANEUVER_FRAME_RTN);
  EXPECT_THROW(parse_maneuver_frame("rsw"), UsageError);
  EXPECT_THROW(parse_maneuver_frame(""), UsageError);
}

TEST(ExportRequest, SweepLevelsKeepTheEpochFields) {
  TransferInputs in;
  in.epoch = "2026-03-20T12:00:00";
  in.time_system = v1::TIME_SYSTEM_TAI;
  in.initial_raan_deg = 10.0;
  const v1::PlanTransferRequest level =
      plan_request_for_level(make_sweep_request(in, {1.0, 10.0}), 10.0);
  EXPECT_EQ(level.epoch(), "2026-03-20T12:00:00");
  EXPECT_EQ(level.time_system(), v1::TIME_SYSTEM_TAI);
  EXPECT_EQ(level.initial_raan_deg(), 10.0);
}

TEST(ExportRequest, NamesOfFormatsAndTimeSystems) {
  EXPECT_EQ(parse_export_format("oem"), v1::EXPORT_FORMAT_OEM);
  EXPECT_EQ(parse_export_format("GMAT"), v1::EXPORT_FORMAT_GMAT);
  EXPECT_EQ(parse_export_format("csv"), v1::EXPORT_FORMAT_CSV);
  EXPECT_THROW(parse_export_format("xml"), UsageError);
  EXPECT_EQ(parse_time_system("utc"), v1::TIME_SYSTEM_UTC);
  EXPECT_EQ(parse_time_system("TT"), v1::TIME_SYSTEM_TT);
  EXPECT_THROW(parse_time_system("gps"), UsageError);
}

}  // namespace
}  // namespace apsis::client
