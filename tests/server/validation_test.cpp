// Every validation rule, through a real gRPC call: INVALID_ARGUMENT, a google.rpc.BadRequest
// naming the field by its dotted path, and no computation started.

#include "apsis/server/validation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "apsis/constants.hpp"
#include "apsis/server/fit.hpp"
#include "test_support.hpp"

namespace apsis::server::testing {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct PlanCase {
  std::string name;
  std::function<void(v1::PlanTransferRequest&)> mutate;
  std::string field;
};

std::ostream& operator<<(std::ostream& os, const PlanCase& c) { return os << c.name; }

class PlanValidation : public ::testing::TestWithParam<PlanCase> {};

TEST_P(PlanValidation, RejectsWithBadRequestNamingTheFieldAndComputesNothing) {
  RecordingPlanner planner;
  ServiceOptions options;
  options.planner = planner.planner();
  TestServer t(std::move(options));

  v1::PlanTransferRequest request = paper_plan_request(1.0);
  GetParam().mutate(request);
  grpc::ClientContext context;
  v1::PlanTransferResponse response;
  const grpc::Status status = t.stub->PlanTransfer(&context, request, &response);

  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
  EXPECT_EQ(bad_request_fields(status), std::vector<std::string>{GetParam().field});
  EXPECT_NE(status.error_message().find(GetParam().field), std::string::npos);
  EXPECT_TRUE(planner.requests().empty());
}

void set_initial(v1::PlanTransferRequest& r, double radius_km, double inclination_deg) {
  r.mutable_initial_orbit()->set_radius_km(radius_km);
  r.mutable_initial_orbit()->set_inclination_deg(inclination_deg);
}
void set_target(v1::PlanTransferRequest& r, double radius_km, double inclination_deg) {
  r.mutable_target_orbit()->set_radius_km(radius_km);
  r.mutable_target_orbit()->set_inclination_deg(inclination_deg);
}
// An Ariane GTO (250 x 35786 km altitude, 6 deg) to GEO at 1e-4 N/kg, minimum time: valid.
void set_gto(v1::PlanTransferRequest& r) {
  v1::EllipticalOrbit* o = r.mutable_initial_elliptical_orbit();
  o->set_perigee_radius_km(6628.137);
  o->set_apogee_radius_km(42164.137);
  o->set_inclination_deg(6.0);
  o->set_argument_of_perigee_deg(180.0);
  set_target(r, 42164.0, 0.0);
  r.set_strategy(v1::STRATEGY_MINIMUM_TIME);
  r.set_thrust_to_mass_n_per_kg(1e-4);
}

TEST(PlanValidation, AGtoStartIsValid) {
  v1::PlanTransferRequest request;
  request.set_thrust_to_mass_n_per_kg(1.0);
  set_gto(request);
  EXPECT_TRUE(validate_plan(request).empty());
  request.set_earth_shadow(true);
  request.set_j2(true);
  request.set_epoch("2017-06-08T00:00:00Z");
  request.set_thrust_to_mass_n_per_kg(0.0);
  request.set_thrust_n(0.33);
  request.set_initial_mass_kg(2000.0);
  EXPECT_TRUE(validate_plan(request).empty());
}

INSTANTIATE_TEST_SUITE_P(
    EveryRule, PlanValidation,
    ::testing::Values(
        PlanCase{"ThrustAbsentIsZero", [](auto& r) { r.clear_thrust_to_mass_n_per_kg(); },
                 "thrust_to_mass_n_per_kg"},
        PlanCase{"ThrustNegative", [](auto& r) { r.set_thrust_to_mass_n_per_kg(-1.0); },
                 "thrust_to_mass_n_per_kg"},
        PlanCase{"ThrustNaN", [](auto& r) { r.set_thrust_to_mass_n_per_kg(kNaN); },
                 "thrust_to_mass_n_per_kg"},
        PlanCase{"ThrustInfinite", [](auto& r) { r.set_thrust_to_mass_n_per_kg(kInfinity); },
                 "thrust_to_mass_n_per_kg"},
        PlanCase{"ThrustBelowRange",
                 [](auto& r) { r.set_thrust_to_mass_n_per_kg(kMinThrustToMassNPerKg / 2); },
                 "thrust_to_mass_n_per_kg"},
        PlanCase{"ThrustAboveRange",
                 [](auto& r) { r.set_thrust_to_mass_n_per_kg(kMaxThrustToMassNPerKg * 2); },
                 "thrust_to_mass_n_per_kg"},
        PlanCase{"InitialRadiusBelowFloor", [](auto& r) { set_initial(r, 6400.0, 28.5); },
                 "initial_orbit.radius_km"},
        PlanCase{"InitialRadiusPresentButZero", [](auto& r) { set_initial(r, 0.0, 28.5); },
                 "initial_orbit.radius_km"},
        PlanCase{"InitialRadiusNaN", [](auto& r) { set_initial(r, kNaN, 28.5); },
                 "initial_orbit.radius_km"},
        PlanCase{"TargetRadiusAboveMaximum", [](auto& r) { set_target(r, 2e6, 0.0); },
                 "target_orbit.radius_km"},
        PlanCase{"TargetNotAboveInitial", [](auto& r) { set_target(r, 7000.0, 0.0); },
                 "target_orbit.radius_km"},
        PlanCase{"TargetBelowInitial",
                 [](auto& r) {
                   set_initial(r, 42241.0, 0.0);
                   set_target(r, 7000.0, 0.0);
                 },
                 "target_orbit.radius_km"},
        PlanCase{"InitialInclinationNegative", [](auto& r) { set_initial(r, 7000.0, -1.0); },
                 "initial_orbit.inclination_deg"},
        PlanCase{"InitialInclination180", [](auto& r) { set_initial(r, 7000.0, 180.0); },
                 "initial_orbit.inclination_deg"},
        PlanCase{"TargetInclinationInfinite", [](auto& r) { set_target(r, 42241.0, kInfinity); },
                 "target_orbit.inclination_deg"},
        PlanCase{"SpecificImpulseNegative", [](auto& r) { r.set_specific_impulse_s(-300.0); },
                 "specific_impulse_s"},
        PlanCase{"SpecificImpulseAboveRange",
                 [](auto& r) { r.set_specific_impulse_s(kMaxSpecificImpulseS * 2); },
                 "specific_impulse_s"},
        PlanCase{"EccentricityToleranceAboveRange",
                 [](auto& r) { r.set_final_eccentricity_tolerance(0.9); },
                 "final_eccentricity_tolerance"},
        PlanCase{"EccentricityToleranceNaN",
                 [](auto& r) { r.set_final_eccentricity_tolerance(kNaN); },
                 "final_eccentricity_tolerance"},
        PlanCase{"HistoryStepNegative", [](auto& r) { r.set_history_step_s(-1.0); },
                 "history_step_s"},
        PlanCase{"HistoryStepNaN", [](auto& r) { r.set_history_step_s(kNaN); }, "history_step_s"},
        PlanCase{"HistoryStepGivingTooManySamples",
                 // At 0.01 N/kg the burn alone lasts days: a 1 s step is far over the limit.
                 [](auto& r) {
                   r.set_thrust_to_mass_n_per_kg(0.01);
                   r.set_history_step_s(1.0);
                 },
                 "history_step_s"},
        PlanCase{"StrategyUnknown", [](auto& r) { r.set_strategy(static_cast<v1::Strategy>(17)); },
                 "strategy"},
        PlanCase{"MaxTransferTimeNegative", [](auto& r) { r.set_max_transfer_time_s(-1.0); },
                 "max_transfer_time_s"},
        PlanCase{"MaxTransferTimeNaN", [](auto& r) { r.set_max_transfer_time_s(kNaN); },
                 "max_transfer_time_s"},
        PlanCase{"MaxTransferTimeInfinite", [](auto& r) { r.set_max_transfer_time_s(kInfinity); },
                 "max_transfer_time_s"},
        // Electric orbit raising (the bad-input list).
        PlanCase{"EllipticalApogeeBelowPerigee",
                 [](auto& r) {
                   set_gto(r);
                   r.mutable_initial_elliptical_orbit()->set_apogee_radius_km(6500.0);
                 },
                 "initial_elliptical_orbit.apogee_radius_km"},
        PlanCase{"EllipticalPerigeeInsideTheAtmosphereFloor",
                 [](auto& r) {
                   set_gto(r);
                   r.mutable_initial_elliptical_orbit()->set_perigee_radius_km(6400.0);
                 },
                 "initial_elliptical_orbit.perigee_radius_km"},
        PlanCase{"EpochUnparsable",
                 [](auto& r) {
                   set_gto(r);
                   r.set_earth_shadow(true);
                   r.set_epoch("2017-06-08 noon");
                 },
                 "epoch"},
        PlanCase{"ShadowWithoutEpoch",
                 [](auto& r) {
                   set_gto(r);
                   r.set_earth_shadow(true);
                 },
                 "epoch"},
        PlanCase{"ThrustInNewtonsWithoutMass",
                 [](auto& r) {
                   set_gto(r);
                   r.set_thrust_to_mass_n_per_kg(0.0);
                   r.set_thrust_n(0.33);
                 },
                 "thrust_n"},
        PlanCase{"BothFormsOfTheThrust",
                 [](auto& r) {
                   set_gto(r);
                   r.set_initial_mass_kg(2000.0);
                   r.set_thrust_n(0.33);
                 },
                 "thrust_n"},
        PlanCase{"BothFormsOfTheStartOrbit",
                 [](auto& r) {
                   set_gto(r);
                   set_initial(r, 7000.0, 28.5);
                 },
                 "initial_elliptical_orbit"},
        PlanCase{"EllipticalStartForThePapersStrategy",
                 [](auto& r) {
                   set_gto(r);
                   r.set_thrust_to_mass_n_per_kg(0.5);
                   r.set_strategy(v1::STRATEGY_SPENCER_CULP);
                 },
                 "initial_elliptical_orbit"},
        PlanCase{"FidelityUnknown", [](auto& r) { r.set_fidelity(static_cast<v1::Fidelity>(9)); },
                 "fidelity"},
        PlanCase{"ElectricThrustForThePapersStrategyOsculating",
                 [](auto& r) {
                   r.set_thrust_to_mass_n_per_kg(5e-5);
                   r.set_fidelity(v1::FIDELITY_OSCULATING);
                 },
                 "thrust_to_mass_n_per_kg"},
        PlanCase{"ShadowForThePapersStrategyOsculating",
                 [](auto& r) {
                   r.set_thrust_to_mass_n_per_kg(5e-4);
                   r.set_fidelity(v1::FIDELITY_OSCULATING);
                   r.set_earth_shadow(true);
                   r.set_epoch("2017-06-08T00:00:00Z");
                 },
                 "earth_shadow"},
        PlanCase{
            "FirstBurnPlacementUnknown",
            [](auto& r) { r.set_first_burn_placement(static_cast<v1::FirstBurnPlacement>(9)); },
            "first_burn_placement"}),
    [](const auto& param_info) { return param_info.param.name; });

TEST(PlanValidationReport, ListsEveryViolationOfOneRequest) {
  v1::PlanTransferRequest request;
  request.set_thrust_to_mass_n_per_kg(kNaN);
  request.mutable_initial_orbit()->set_radius_km(100.0);
  request.set_specific_impulse_s(-1.0);
  std::vector<std::string> fields;
  for (const FieldViolation& v : validate_plan(request)) fields.push_back(v.field);
  EXPECT_EQ(fields, (std::vector<std::string>{"initial_orbit.radius_km", "thrust_to_mass_n_per_kg",
                                              "specific_impulse_s"}));
}

TEST(MinTransferTime, IsBelowTheBurnTimeOfTheImpulsiveDeltaVForThePaperTransfer) {
  TransferRequest request;
  request.thrust_to_mass_n_per_kg = 0.01;
  const double exhaust_speed_mps = request.specific_impulse_s * kStandardGravityMps2;
  // Table 1's impulsive total, 4568 m/s, includes the plane change the bound leaves out.
  const double impulsive_burn_time_s = exhaust_speed_mps / request.thrust_to_mass_n_per_kg *
                                       -std::expm1(-4568.0 / exhaust_speed_mps);
  const double bound_s = min_transfer_time_s(request);
  EXPECT_GT(bound_s, 0.0);
  EXPECT_LT(bound_s, impulsive_burn_time_s);
  // ... but not uselessly so: the coplanar Hohmann cost is 3.9 km/s of the 4.57.
  EXPECT_GT(bound_s, 0.75 * impulsive_burn_time_s);
}

class SweepValidation : public ::testing::Test {
 protected:
  grpc::Status sweep(const v1::SweepThrustLevelsRequest& request) {
    ServiceOptions options;
    options.planner = planner_.planner();
    TestServer t(std::move(options));
    grpc::ClientContext context;
    auto reader = t.stub->SweepThrustLevels(&context, request);
    v1::SweepThrustLevelsResponse response;
    while (reader->Read(&response)) ++responses_;
    return reader->Finish();
  }
  RecordingPlanner planner_;
  int responses_ = 0;
};

TEST_F(SweepValidation, BadLevelIsNamedWithItsIndex) {
  v1::SweepThrustLevelsRequest request;
  for (const double level : {1.0, 10.0, 100.0, -5.0, 0.1, kNaN}) {
    request.add_thrust_to_mass_n_per_kg(level);
  }
  const grpc::Status status = sweep(request);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(bad_request_fields(status),
            (std::vector<std::string>{"thrust_to_mass_n_per_kg[3]", "thrust_to_mass_n_per_kg[5]"}));
  EXPECT_EQ(responses_, 0);
  EXPECT_TRUE(planner_.requests().empty());
}

TEST_F(SweepValidation, MoreLevelsThanTheLimitAreRejected) {
  v1::SweepThrustLevelsRequest request;
  for (int i = 0; i <= kMaxThrustLevelsPerSweep; ++i) request.add_thrust_to_mass_n_per_kg(1.0);
  const grpc::Status status = sweep(request);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(bad_request_fields(status), std::vector<std::string>{"thrust_to_mass_n_per_kg"});
  EXPECT_TRUE(planner_.requests().empty());
}

TEST_F(SweepValidation, SharedInputsUseTheirPlainFieldNames) {
  v1::SweepThrustLevelsRequest request;
  request.mutable_target_orbit()->set_radius_km(5000.0);
  request.set_specific_impulse_s(kNaN);
  const grpc::Status status = sweep(request);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(bad_request_fields(status),
            (std::vector<std::string>{"target_orbit.radius_km", "specific_impulse_s"}));
}

TEST_F(SweepValidation, StrategyAndTimeLimitUseTheirPlainFieldNames) {
  v1::SweepThrustLevelsRequest request;
  request.set_strategy(static_cast<v1::Strategy>(42));
  request.set_max_transfer_time_s(-kInfinity);
  const grpc::Status status = sweep(request);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(bad_request_fields(status),
            (std::vector<std::string>{"strategy", "max_transfer_time_s"}));
  EXPECT_TRUE(planner_.requests().empty());
}

TEST(PlanValidationReport, ZeroTimeLimitMeansNoLimitAndIsValid) {
  v1::PlanTransferRequest request = paper_plan_request(1.0);
  request.set_max_transfer_time_s(0.0);
  request.set_strategy(v1::STRATEGY_MINIMUM_PROPELLANT);
  EXPECT_TRUE(validate_plan(request).empty());
}

TEST_F(SweepValidation, HistoryStepIsCheckedAgainstTheSlowestLevel) {
  v1::SweepThrustLevelsRequest request;  // the paper's levels, down to 0.01 N/kg
  request.set_history_step_s(1.0);
  const grpc::Status status = sweep(request);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(bad_request_fields(status), std::vector<std::string>{"history_step_s"});
}

TEST(ExportValidation, ManeuverFrameIsAnOcmOptionAndMustBeKnown) {
  v1::ExportTrajectoryRequest request;
  *request.mutable_transfer() = paper_plan_request(1.0);
  request.mutable_transfer()->set_history_step_s(60.0);
  request.set_format(v1::EXPORT_FORMAT_OCM);
  for (const v1::ManeuverFrame frame :
       {v1::MANEUVER_FRAME_UNSPECIFIED, v1::MANEUVER_FRAME_EME2000, v1::MANEUVER_FRAME_RTN}) {
    request.set_maneuver_frame(frame);
    EXPECT_TRUE(validate_export(request).empty()) << v1::ManeuverFrame_Name(frame);
  }
  const auto fields = [](const std::vector<FieldViolation>& violations) {
    std::vector<std::string> out;
    for (const FieldViolation& v : violations) out.push_back(v.field);
    return out;
  };
  request.set_maneuver_frame(static_cast<v1::ManeuverFrame>(7));
  EXPECT_EQ(fields(validate_export(request)), std::vector<std::string>{"maneuver_frame"});
  // Only the OCM has maneuver blocks: a frame asked of another format is refused, not ignored.
  for (const v1::ExportFormat format :
       {v1::EXPORT_FORMAT_OEM, v1::EXPORT_FORMAT_GMAT, v1::EXPORT_FORMAT_CSV}) {
    request.set_format(format);
    request.set_maneuver_frame(v1::MANEUVER_FRAME_RTN);
    EXPECT_EQ(fields(validate_export(request)), std::vector<std::string>{"maneuver_frame"})
        << v1::ExportFormat_Name(format);
    request.set_maneuver_frame(v1::MANEUVER_FRAME_UNSPECIFIED);
    EXPECT_TRUE(validate_export(request).empty()) << v1::ExportFormat_Name(format);
  }
}

TEST(FitValidation, SmallestUplinkNeedsACountThatShrinksAndThePapersPhases) {
  v1::FitControlHistoryRequest request;
  *request.mutable_transfer() = paper_plan_request(1.0);
  request.set_phase(v1::FIT_PHASE_ALL);
  request.set_basis(v1::FIT_BASIS_FOURIER);
  request.set_coefficients(81);
  request.set_find_smallest_uplink(true);
  const auto fields = [](const std::vector<FieldViolation>& violations) {
    std::vector<std::string> out;
    for (const FieldViolation& v : violations) out.push_back(v.field);
    return out;
  };
  EXPECT_TRUE(validate_fit_request(request).empty());
  request.set_basis(v1::FIT_BASIS_POLYNOMIAL);
  EXPECT_TRUE(validate_fit_request(request).empty());
  // A line has the one count 2: there is nothing to shrink.
  request.set_basis(v1::FIT_BASIS_LINE);
  request.set_coefficients(2);
  EXPECT_EQ(fields(validate_fit_request(request)),
            std::vector<std::string>{"find_smallest_uplink"});
  request.set_find_smallest_uplink(false);
  EXPECT_TRUE(validate_fit_request(request).empty());
  // The guided flights fly the paper's phases: another strategy is refused before planning.
  request.set_find_smallest_uplink(true);
  request.set_basis(v1::FIT_BASIS_FOURIER);
  request.set_coefficients(81);
  for (const v1::Strategy strategy : {v1::STRATEGY_MINIMUM_TIME, v1::STRATEGY_MINIMUM_PROPELLANT}) {
    request.mutable_transfer()->set_strategy(strategy);
    EXPECT_EQ(fields(validate_fit_request(request)),
              std::vector<std::string>{"find_smallest_uplink"})
        << v1::Strategy_Name(strategy);
  }
  request.mutable_transfer()->set_strategy(v1::STRATEGY_SPENCER_CULP);
  EXPECT_TRUE(validate_fit_request(request).empty());

  // Through the service: INVALID_ARGUMENT naming the field, and nothing planned.
  RecordingPlanner planner;
  ServiceOptions options;
  options.planner = planner.planner();
  TestServer t(std::move(options));
  request.set_basis(v1::FIT_BASIS_LINE);
  request.set_coefficients(2);
  grpc::ClientContext context;
  v1::FitControlHistoryResponse response;
  const grpc::Status status = t.stub->FitControlHistory(&context, request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
  EXPECT_EQ(bad_request_fields(status), std::vector<std::string>{"find_smallest_uplink"});
  EXPECT_TRUE(planner.requests().empty());
}

}  // namespace
}  // namespace apsis::server::testing
