#pragma once

// The transfer inputs of `apsis plan` / `apsis sweep`, as given on the command line, and the
// apsis.v1 requests built from them.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "apsis/v1/transfer_planner.pb.h"

namespace apsis::client {

// Every field is optional: what the user leaves out is left to the server's defaults.
struct TransferInputs {
  std::optional<double> initial_radius_km;
  std::optional<double> initial_inclination_deg;
  std::optional<double> target_radius_km;
  std::optional<double> target_inclination_deg;
  std::optional<double> specific_impulse_s;
  std::optional<double> final_eccentricity_tolerance;
  std::optional<double> history_step_s;
  std::optional<apsis::v1::FirstBurnPlacement> first_burn_placement;
  std::optional<apsis::v1::Strategy> strategy;
  std::optional<double> max_transfer_time_s;
  // Where and when the transfer is placed (exports and streamed states): ISO 8601 epoch, its
  // time scale and the initial RAAN.
  std::optional<std::string> epoch;
  std::optional<apsis::v1::TimeSystem> time_system;
  std::optional<double> initial_raan_deg;
  // Where on the circular initial orbit the transfer starts (from the ascending node).
  std::optional<double> initial_argument_of_latitude_deg;
  // An elliptical start (--initial-perigee-radius-km with --initial-apogee-radius-km): its
  // inclination is --initial-inclination-deg and its node --initial-raan-deg.
  std::optional<double> initial_perigee_radius_km;
  std::optional<double> initial_apogee_radius_km;
  std::optional<double> initial_argument_of_perigee_deg;
  std::optional<double> initial_true_anomaly_deg;
  // The spacecraft in kilograms and newtons, and the force model.
  std::optional<double> mass_kg;
  std::optional<double> thrust_n;
  bool earth_shadow = false;
  bool j2 = false;
  std::optional<apsis::v1::Fidelity> fidelity;
};

// "averaged", "osculating" (the --fidelity values); throws UsageError otherwise.
apsis::v1::Fidelity parse_fidelity(std::string_view name);

// "utc", "tai", "tt" (the --time-system values, upper case accepted too); throws UsageError
// otherwise.
apsis::v1::TimeSystem parse_time_system(std::string_view name);

// "oem", "ocm", "gmat", "csv" (the export --format values); throws UsageError otherwise.
apsis::v1::ExportFormat parse_export_format(std::string_view name);

// "eme2000", "rtn" (the export --maneuver-frame values, upper case accepted too); throws
// UsageError otherwise.
apsis::v1::ManeuverFrame parse_maneuver_frame(std::string_view name);

// The inputs of `apsis export`.
struct ExportInputs {
  TransferInputs transfer;
  double thrust_to_mass_n_per_kg = 0.0;
  apsis::v1::ExportFormat format = apsis::v1::EXPORT_FORMAT_UNSPECIFIED;
  std::string object_name;               // empty: the server's default
  std::string object_id;                 // empty: the server's default
  std::string thrust_history_file_name;  // GMAT; empty: the server's default
  // OCM; UNSPECIFIED (the flag not given): the server's default, EME2000. The server refuses a
  // frame set for another format.
  apsis::v1::ManeuverFrame maneuver_frame = apsis::v1::MANEUVER_FRAME_UNSPECIFIED;
};
// The history step `apsis export` asks for when --history-step-s is not given.
inline constexpr double kDefaultExportHistoryStepS = 60.0;
apsis::v1::ExportTrajectoryRequest make_export_request(const ExportInputs& inputs);

// "spencer-culp", "minimum-time", "minimum-propellant" (the --strategy values); throws
// UsageError otherwise.
apsis::v1::Strategy parse_strategy(std::string_view name);
// The --strategy value of a strategy; UNSPECIFIED is the paper's, "spencer-culp".
std::string strategy_name(apsis::v1::Strategy strategy);

// An orbit with only one of its two values given gets the paper's value for the other.
apsis::v1::PlanTransferRequest make_plan_request(const TransferInputs& inputs,
                                                 double thrust_to_mass_n_per_kg);

// Empty `thrust_levels_n_per_kg` asks for the paper's eight levels.
apsis::v1::SweepThrustLevelsRequest make_sweep_request(
    const TransferInputs& inputs, const std::vector<double>& thrust_levels_n_per_kg);

// The thrust levels a sweep request stands for (the paper's eight when it lists none).
std::vector<double> sweep_levels(const apsis::v1::SweepThrustLevelsRequest& sweep);

// The TradePropellantAgainstTime request: the orbits, Isp and tolerance of `inputs` (its
// history, placement, strategy and single time limit do not apply); empty
// `max_transfer_time_s` asks for the server's default limits.
apsis::v1::TradePropellantAgainstTimeRequest make_trade_request(
    const TransferInputs& inputs, double thrust_to_mass_n_per_kg,
    const std::vector<double>& max_transfer_time_s);

// The PlanTransfer request for one level of a sweep (used to fan a sweep out over many calls).
apsis::v1::PlanTransferRequest plan_request_for_level(
    const apsis::v1::SweepThrustLevelsRequest& sweep, double thrust_to_mass_n_per_kg);

}  // namespace apsis::client
