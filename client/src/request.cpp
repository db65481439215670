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

// An elliptical start replaces the circular one: both radii, the inclination (the paper's when
// not given, as for a circular start) and the orientation.
template <typename Request>
bool fill_elliptical_start(const TransferInputs& in, Request* request) {
  if (!in.initial_perigee_radius_km && !in.initial_apogee_radius_km) return false;
  if (!in.initial_perigee_radius_km || !in.initial_apogee_radius_km) {
    throw UsageError("--initial-perigee-radius-km and --initial-apogee-radius-km go together");
  }
  if (in.initial_radius_km) {
    throw UsageError("--initial-radius-km is a circular start; an elliptical one takes "
                     "--initial-perigee-radius-km and --initial-apogee-radius-km instead");
  }
  apsis::v1::EllipticalOrbit* orbit = request->mutable_initial_elliptical_orbit();
  orbit->set_perigee_radius_km(*in.initial_perigee_radius_km);
  orbit->set_apogee_radius_km(*in.initial_apogee_radius_km);
  orbit->set_inclination_deg(in.initial_inclination_deg.value_or(kPaperInitialOrbit.inclination_deg));
  orbit->set_raan_deg(in.initial_raan_deg.value_or(0.0));
  orbit->set_argument_of_perigee_deg(in.initial_argument_of_perigee_deg.value_or(0.0));
  orbit->set_true_anomaly_deg(in.initial_true_anomaly_deg.value_or(0.0));
  return true;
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
  if (in.mass_kg) request->set_initial_mass_kg(*in.mass_kg);
  request->set_earth_shadow(in.earth_shadow);
  request->set_j2(in.j2);
  if (in.fidelity) request->set_fidelity(*in.fidelity);
  if (in.initial_argument_of_latitude_deg) {
    request->set_initial_argument_of_latitude_deg(*in.initial_argument_of_latitude_deg);
  }
  if (fill_elliptical_start(in, request)) {
    request->clear_initial_orbit();
    return;
  }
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

apsis::v1::Fidelity parse_fidelity(std::string_view name) {
  const std::string key = lower(name);
  if (key == "averaged") return apsis::v1::FIDELITY_AVERAGED;
  if (key == "osculating") return apsis::v1::FIDELITY_OSCULATING;
  throw UsageError("unknown fidelity '" + std::string(name) + "' (averaged or osculating)");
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

apsis::v1::ManeuverFrame parse_maneuver_frame(std::string_view name) {
  const std::string key = lower(name);
  if (key == "eme2000") return apsis::v1::MANEUVER_FRAME_EME2000;
  if (key == "rtn") return apsis::v1::MANEUVER_FRAME_RTN;
  throw UsageError("unknown maneuver frame '" + std::string(name) + "' (eme2000 or rtn)");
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
  request.set_maneuver_frame(inputs.maneuver_frame);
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
  if (inputs.thrust_n) {
    if (thrust_to_mass_n_per_kg != 0.0) throw UsageError("give --thrust-to-mass or --thrust-n with --mass-kg, not both");
    if (!inputs.mass_kg) throw UsageError("--thrust-n needs --mass-kg");
    request.set_thrust_n(*inputs.thrust_n);
  }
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
  if (sweep.has_initial_argument_of_latitude_deg()) {
    request.set_initial_argument_of_latitude_deg(sweep.initial_argument_of_latitude_deg());
  }
  if (sweep.has_initial_elliptical_orbit()) {
    *request.mutable_initial_elliptical_orbit() = sweep.initial_elliptical_orbit();
  }
  request.set_initial_mass_kg(sweep.initial_mass_kg());
  request.set_earth_shadow(sweep.earth_shadow());
  request.set_j2(sweep.j2());
  request.set_fidelity(sweep.fidelity());
  return request;
}

}  // namespace apsis::client
