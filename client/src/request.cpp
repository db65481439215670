#include "apsis/client/request.hpp"

#include "apsis/client/channel.hpp"
#include "apsis/client/paper.hpp"

namespace apsis::client {
namespace {

void set_orbit(const std::optional<double>& radius_km, const std::optional<double>& inclination_deg,
               const PaperOrbit& paper, apsis::v1::CircularOrbit* orbit) {
  orbit->set_radius_km(radius_km.value_or(paper.radius_km));
  orbit->set_inclination_deg(inclination_deg.value_or(paper.inclination_deg));
}

// The fields every request message shares.
template <typename Request>
void fill_transfer(const TransferInputs& in, Request* request) {
  if (in.initial_radius_km || in.initial_inclination_deg) {
    set_orbit(in.initial_radius_km, in.initial_inclination_deg, kPaperInitialOrbit,
              request->mutable_initial_orbit());
  }
  if (in.target_radius_km || in.target_inclination_deg) {
    set_orbit(in.target_radius_km, in.target_inclination_deg, kPaperTargetOrbit,
              request->mutable_target_orbit());
  }
  if (in.specific_impulse_s) request->set_specific_impulse_s(*in.specific_impulse_s);
  if (in.final_eccentricity_tolerance) {
    request->set_final_eccentricity_tolerance(*in.final_eccentricity_tolerance);
  }
}

// The fields PlanTransferRequest and SweepThrustLevelsRequest share.
template <typename Request>
void fill_common(const TransferInputs& in, Request* request) {
  fill_transfer(in, request);
  if (in.strategy) request->set_strategy(*in.strategy);
  if (in.max_transfer_time_s) request->set_max_transfer_time_s(*in.max_transfer_time_s);
  if (in.history_step_s) request->set_history_step_s(*in.history_step_s);
  if (in.first_burn_placement) request->set_first_burn_placement(*in.first_burn_placement);
  if (in.epoch) request->set_epoch(*in.epoch);
  if (in.time_system) request->set_time_system(*in.time_system);
  if (in.initial_raan_deg) request->set_initial_raan_deg(*in.initial_raan_deg);
}

// Lower-case a command-line value (the enum names are matched case-insensitively).
std::string lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

struct StrategyName {
  apsis::v1::Strategy strategy;
  const char* name;
};
constexpr StrategyName kStrategyNames[] = {
    {apsis::v1::STRATEGY_SPENCER_CULP, "spencer-culp"},
    {apsis::v1::STRATEGY_MINIMUM_TIME, "minimum-time"},
    {apsis::v1::STRATEGY_MINIMUM_PROPELLANT, "minimum-propellant"},
};

}  // namespace

apsis::v1::Strategy parse_strategy(std::string_view name) {
  for (const auto& entry : kStrategyNames) {
    if (name == entry.name) return entry.strategy;
  }
  throw UsageError("unknown strategy '" + std::string(name) +
                   "' (spencer-culp, minimum-time or minimum-propellant)");
}

apsis::v1::TimeSystem parse_time_system(std::string_view name) {
  const std::string key = lower(name);
  if (key == "utc") return apsis::v1::TIME_SYSTEM_UTC;
  if (key == "tai") return apsis::v1::TIME_SYSTEM_TAI;
  if (key == "tt") return apsis::v1::TIME_SYSTEM_TT;
  throw UsageError("unknown time system '" + std::string(name) + "' (utc, tai or tt)");
}

apsis::v1::ExportFormat parse_export_format(std::string_view name) {
  const std::string key = lower(name);
  if (key == "oem") return apsis::v1::EXPORT_FORMAT_OEM;
  if (key == "ocm") return apsis::v1::EXPORT_FORMAT_OCM;
  if (key == "gmat") return apsis::v1::EXPORT_FORMAT_GMAT;
  if (key == "csv") return apsis::v1::EXPORT_FORMAT_CSV;
  throw UsageError("unknown export format '" + std::string(name) + "' (oem, ocm, gmat or csv)");
}

apsis::v1::ExportTrajectoryRequest make_export_request(const ExportInputs& inputs) {
  apsis::v1::ExportTrajectoryRequest request;
  TransferInputs transfer = inputs.transfer;
  if (!transfer.history_step_s) transfer.history_step_s = kDefaultExportHistoryStepS;
  *request.mutable_transfer() = make_plan_request(transfer, inputs.thrust_to_mass_n_per_kg);
  request.set_format(inputs.format);
  request.set_object_name(inputs.object_name);
  request.set_object_id(inputs.object_id);
  request.set_thrust_history_file_name(inputs.thrust_history_file_name);
  return request;
}

std::string strategy_name(apsis::v1::Strategy strategy) {
  if (strategy == apsis::v1::STRATEGY_UNSPECIFIED) strategy = apsis::v1::STRATEGY_SPENCER_CULP;
  for (const auto& entry : kStrategyNames) {
    if (strategy == entry.strategy) return entry.name;
  }
  return "strategy-" + std::to_string(static_cast<int>(strategy));
}

apsis::v1::TradePropellantAgainstTimeRequest make_trade_request(
    const TransferInputs& inputs, double thrust_to_mass_n_per_kg,
    const std::vector<double>& max_transfer_time_s) {
  apsis::v1::TradePropellantAgainstTimeRequest request;
  fill_transfer(inputs, &request);
  request.set_thrust_to_mass_n_per_kg(thrust_to_mass_n_per_kg);
  for (const double limit_s : max_transfer_time_s) request.add_max_transfer_time_s(limit_s);
  return request;
}

apsis::v1::PlanTransferRequest make_plan_request(const TransferInputs& inputs,
                                                 double thrust_to_mass_n_per_kg) {
  apsis::v1::PlanTransferRequest request;
  fill_common(inputs, &request);
  request.set_thrust_to_mass_n_per_kg(thrust_to_mass_n_per_kg);
  return request;
}

apsis::v1::SweepThrustLevelsRequest make_sweep_request(
    const TransferInputs& inputs, const std::vector<double>& thrust_levels_n_per_kg) {
  apsis::v1::SweepThrustLevelsRequest request;
  fill_common(inputs, &request);
  for (double level : thrust_levels_n_per_kg) request.add_thrust_to_mass_n_per_kg(level);
  return request;
}

std::vector<double> sweep_levels(const apsis::v1::SweepThrustLevelsRequest& sweep) {
  std::vector<double> levels(sweep.thrust_to_mass_n_per_kg().begin(),
                             sweep.thrust_to_mass_n_per_kg().end());
  if (levels.empty()) {
    for (const auto& row : kPaperTable1) levels.push_back(row.thrust_to_mass_n_per_kg);
  }
  return levels;
}

apsis::v1::PlanTransferRequest plan_request_for_level(
    const apsis::v1::SweepThrustLevelsRequest& sweep, double thrust_to_mass_n_per_kg) {
  apsis::v1::PlanTransferRequest request;
  if (sweep.has_initial_orbit()) *request.mutable_initial_orbit() = sweep.initial_orbit();
  if (sweep.has_target_orbit()) *request.mutable_target_orbit() = sweep.target_orbit();
  request.set_thrust_to_mass_n_per_kg(thrust_to_mass_n_per_kg);
  request.set_specific_impulse_s(sweep.specific_impulse_s());
  request.set_final_eccentricity_tolerance(sweep.final_eccentricity_tolerance());
  request.set_history_step_s(sweep.history_step_s());
  request.set_first_burn_placement(sweep.first_burn_placement());
  request.set_strategy(sweep.strategy());
  request.set_max_transfer_time_s(sweep.max_transfer_time_s());
  request.set_epoch(sweep.epoch());
  request.set_time_system(sweep.time_system());
  request.set_initial_raan_deg(sweep.initial_raan_deg());
  return request;
}

}  // namespace apsis::client
