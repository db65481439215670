#include "apsis/server/conversion.hpp"

#include <cmath>
#include <cstdio>
#include <iterator>

#include "apsis/averaged_dynamics.hpp"
#include "apsis/averaged_spencer_culp.hpp"
#include "apsis/constants.hpp"
#include "apsis/dynamics.hpp"
#include "apsis/frames.hpp"
#include "apsis/version.hpp"

namespace apsis::server {
namespace {

// The public overloads of conversion.hpp, beside this file's own.
using server::to_core;
using server::to_proto;

FirstBurnPlacement to_core(v1::FirstBurnPlacement placement) {
  // Unknown values are rejected by validation before conversion matters.
  return placement == v1::FIRST_BURN_PLACEMENT_END_AT_NODE_CROSSING
             ? FirstBurnPlacement::kEndAtNodeCrossing
             : FirstBurnPlacement::kApsidesOnNodes;
}

// Every request message carries the orbits, the specific impulse and the eccentricity
// tolerance under the same names.
template <typename Message>
TransferRequest transfer_inputs(const Message& message) {
  TransferRequest request;
  if (message.has_initial_orbit()) {
    request.initial_orbit = {message.initial_orbit().radius_km(),
                             message.initial_orbit().inclination_deg()};
  }
  if (message.has_target_orbit()) {
    request.target_orbit = {message.target_orbit().radius_km(),
                            message.target_orbit().inclination_deg()};
  }
  if (message.specific_impulse_s() != 0.0)
    request.specific_impulse_s = message.specific_impulse_s();
  if (message.final_eccentricity_tolerance() != 0.0) {
    request.final_eccentricity_tolerance = message.final_eccentricity_tolerance();
  }
  return request;
}

Fidelity to_core(v1::Fidelity fidelity) {
  // Unknown values are rejected by validation before conversion matters.
  switch (fidelity) {
    case v1::FIDELITY_AVERAGED:
      return Fidelity::kAveraged;
    case v1::FIDELITY_OSCULATING:
      return Fidelity::kOsculating;
    default:
      return Fidelity::kAutomatic;
  }
}

TimeSystem to_core(v1::TimeSystem system);

// The start orbit, the spacecraft's mass and the force model (electric orbit raising).
template <typename Message>
void electric_inputs(const Message& message, TransferRequest& request) {
  if (message.has_initial_elliptical_orbit()) {
    const v1::EllipticalOrbit& o = message.initial_elliptical_orbit();
    request.initial_elliptical_orbit =
        EllipticalStartOrbit{o.perigee_radius_km(), o.apogee_radius_km(), o.inclination_deg(),
                             o.raan_deg(), o.argument_of_perigee_deg(), o.true_anomaly_deg()};
  }
  if (message.initial_mass_kg() != 0.0) request.initial_mass_kg = message.initial_mass_kg();
  request.earth_shadow = message.earth_shadow();
  request.j2 = message.j2();
  request.fidelity = to_core(message.fidelity());
  if (!message.epoch().empty()) {
    // An unparsable epoch or unknown time system is reported by the placement's validation.
    const TimeSystem system =
        v1::TimeSystem_IsValid(message.time_system()) ? to_core(message.time_system()) : TimeSystem::kUtc;
    if (Expected<Epoch> epoch = parse_iso8601(message.epoch(), system, "epoch")) {
      request.epoch_days_since_j2000_tt = days_since_j2000_tt(*epoch);
    }
  }
}

// PlanTransferRequest and SweepThrustLevelsRequest also share the history, placement, strategy,
// time limit, start orbit, spacecraft and force model.
template <typename Message>
TransferRequest common_inputs(const Message& message) {
  TransferRequest request = transfer_inputs(message);
  electric_inputs(message, request);
  if (message.history_step_s() != 0.0) request.history_step_s = message.history_step_s();
  if (message.has_initial_argument_of_latitude_deg()) {
    request.initial_argument_of_latitude_deg = message.initial_argument_of_latitude_deg();
  }
  request.options.first_burn_placement = to_core(message.first_burn_placement());
  request.strategy = to_core(message.strategy());
  // 0 = no limit; anything else (negative and non-finite included) is passed on for validation.
  if (message.max_transfer_time_s() != 0.0) {
    request.max_transfer_time_s = message.max_transfer_time_s();
  }
  return request;
}

void to_proto(const Equinoctial& el, v1::EquinoctialElements* out) {
  out->set_semi_major_axis_km(el.a_km);
  out->set_h(el.h);
  out->set_k(el.k);
  out->set_p(el.p);
  out->set_q(el.q);
  out->set_mean_longitude_rad(el.lambda_rad);
}

void to_proto(const PhaseDeltaV& dv, v1::PhaseDeltaV* out) {
  out->set_first_burn_mps(dv.first_burn_mps);
  out->set_plane_change_mps(dv.plane_change_mps);
  out->set_recircularization_mps(dv.recircularization_mps);
  out->set_spiral_mps(dv.spiral_mps);
  out->set_total_mps(dv.total_mps);
}

void to_proto(const Arc& arc, v1::Arc* out) {
  out->set_kind(to_proto(arc.kind));
  out->set_phase(to_proto(arc.phase));
  out->set_start_time_s(arc.start_time_s);
  out->set_duration_s(arc.duration_s);
  out->set_delta_v_mps(arc.delta_v_mps);
  out->set_start_mass_ratio(arc.start.mass_ratio);
  out->set_end_mass_ratio(arc.end.mass_ratio);
  to_proto(arc.start.elements, out->mutable_start_elements());
  to_proto(arc.end.elements, out->mutable_end_elements());
  to_proto(summarize(arc.end.elements), out->mutable_end_orbit());
}

void to_proto(const Vector3& v, v1::Vector3* out);

// `with_direction`: the sample's yaw and pitch are a thrust direction (not in an averaged plan,
// whose steering turns within each revolution).
void to_proto(const HistorySample& sample, bool with_direction, v1::HistorySample* out) {
  out->set_time_s(sample.t_s);
  to_proto(sample.elements, out->mutable_elements());
  out->set_eccentricity(sample.eccentricity);
  out->set_inclination_deg(sample.inclination_deg);
  out->set_radius_km(sample.radius_km);
  out->set_apogee_radius_km(sample.apogee_radius_km);
  out->set_perigee_radius_km(sample.perigee_radius_km);
  out->set_mass_ratio(sample.mass_ratio);
  out->set_thrusting(sample.thrusting);
  out->set_yaw_rad(sample.yaw_rad);
  out->set_pitch_rad(sample.pitch_rad);
  out->set_arc_index(sample.arc_index);
  if (with_direction && sample.thrusting) {
    const double cos_pitch = std::cos(sample.pitch_rad);
    const Vector3 u_fgw(std::cos(sample.yaw_rad) * cos_pitch, std::sin(sample.yaw_rad) * cos_pitch,
                        std::sin(sample.pitch_rad));
    const LocalFrame frame = local_frame_fgw(
        true_longitude_rad(sample.elements, eccentric_longitude_rad(sample.elements)));
    to_proto(Vector3(u_fgw.dot(frame.radial), u_fgw.dot(frame.transverse), u_fgw.dot(frame.normal)),
             out->mutable_thrust_direction_rtn());
  }
}

void to_proto(const Vector3& v, v1::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

// N/kg = m/s^2; exports and samples are in km.
constexpr double kKmPerM = 1e-3;

TimeSystem to_core(v1::TimeSystem system) {
  switch (system) {
    case v1::TIME_SYSTEM_TAI:
      return TimeSystem::kTai;
    case v1::TIME_SYSTEM_TT:
      return TimeSystem::kTt;
    default:
      return TimeSystem::kUtc;
  }
}

// PlanTransferRequest and SweepThrustLevelsRequest name the placement the same way.
template <typename Message>
Expected<PlanPlacement> placement_inputs(const Message& message) {
  if (!v1::TimeSystem_IsValid(message.time_system())) {
    return invalid_argument(
        "time_system",
        "unknown value " + std::to_string(message.time_system()) + " (UTC, TAI or TT)");
  }
  PlanPlacement placement;
  placement.time_system = to_core(message.time_system());
  placement.initial_raan_deg = message.initial_raan_deg();
  placement.epoch = default_plan_epoch();
  if (!message.epoch().empty()) {
    Expected<Epoch> epoch = parse_iso8601(message.epoch(), placement.time_system, "epoch");
    if (!epoch) return epoch.error();
    placement.epoch = *epoch;
  }
  return placement;
}

void to_proto(const PlaneChangeSolution& solution, v1::PlaneChangeSolution* out) {
  out->set_window_count(solution.windows);
  out->set_half_window_deg(solution.half_window_deg);
  out->set_centre_offset_deg(solution.centre_offset_deg);
  out->set_speed_threshold_mps(solution.speed_threshold_mps);
  out->set_iteration_count(solution.iterations);
}

}  // namespace

Strategy to_core(v1::Strategy strategy) {
  // Unknown values are rejected by validation before conversion matters.
  switch (strategy) {
    case v1::STRATEGY_MINIMUM_TIME:
      return Strategy::kMinimumTime;
    case v1::STRATEGY_MINIMUM_PROPELLANT:
      return Strategy::kMinimumPropellant;
    default:
      return Strategy::kSpencerCulp;
  }
}

v1::Strategy to_proto(Strategy strategy) {
  switch (strategy) {
    case Strategy::kSpencerCulp:
      return v1::STRATEGY_SPENCER_CULP;
    case Strategy::kMinimumTime:
      return v1::STRATEGY_MINIMUM_TIME;
    case Strategy::kMinimumPropellant:
      return v1::STRATEGY_MINIMUM_PROPELLANT;
  }
  return v1::STRATEGY_UNSPECIFIED;
}

v1::ArcKind to_proto(ArcKind kind) {
  switch (kind) {
    case ArcKind::kRaiseApogee:
      return v1::ARC_KIND_RAISE_APOGEE;
    case ArcKind::kCoast:
      return v1::ARC_KIND_COAST;
    case ArcKind::kPlaneChange:
      return v1::ARC_KIND_PLANE_CHANGE;
    case ArcKind::kRecircularize:
      return v1::ARC_KIND_RECIRCULARIZE;
    case ArcKind::kSpiral:
      return v1::ARC_KIND_SPIRAL;
    case ArcKind::kCombined:
      return v1::ARC_KIND_COMBINED;
    case ArcKind::kEclipse:
      return v1::ARC_KIND_ECLIPSE;
  }
  return v1::ARC_KIND_UNSPECIFIED;
}

v1::Phase to_proto(Phase phase) {
  switch (phase) {
    case Phase::kFirstBurn:
      return v1::PHASE_FIRST_BURN;
    case Phase::kPlaneChange:
      return v1::PHASE_PLANE_CHANGE;
    case Phase::kRecircularization:
      return v1::PHASE_RECIRCULARIZATION;
    case Phase::kTrim:
      return v1::PHASE_TRIM;
    case Phase::kSpiral:
      return v1::PHASE_SPIRAL;
  }
  return v1::PHASE_UNSPECIFIED;
}

void to_proto(const OrbitSummary& orbit, v1::OrbitSummary* out) {
  out->set_semi_major_axis_km(orbit.semi_major_axis_km);
  out->set_eccentricity(orbit.eccentricity);
  out->set_inclination_deg(orbit.inclination_deg);
  out->set_apogee_radius_km(orbit.apogee_radius_km);
  out->set_perigee_radius_km(orbit.perigee_radius_km);
}

TransferRequest to_core(const v1::PlanTransferRequest& request) {
  TransferRequest core = common_inputs(request);
  core.thrust_to_mass_n_per_kg = request.thrust_to_mass_n_per_kg();
  if (request.thrust_n() != 0.0) core.thrust_n = request.thrust_n();
  return core;
}

TransferRequest to_core_base(const v1::SweepThrustLevelsRequest& request) {
  return common_inputs(request);
}

TransferRequest to_core_base(const v1::TradePropellantAgainstTimeRequest& request) {
  TransferRequest core = transfer_inputs(request);
  core.thrust_to_mass_n_per_kg = request.thrust_to_mass_n_per_kg();
  return core;
}

void to_proto(const TransferBounds& bounds, v1::TransferBounds* out) {
  out->set_impulsive_optimum_mps(bounds.impulsive_optimum_mps);
  out->set_low_thrust_limit_mps(bounds.low_thrust_limit_mps);
  out->set_edelbaum_mps(bounds.edelbaum_mps);
  out->set_gap_to_impulsive_optimum_percent(bounds.gap_to_impulsive_optimum_percent);
}

std::vector<double> thrust_levels(const v1::SweepThrustLevelsRequest& request) {
  if (request.thrust_to_mass_n_per_kg().empty()) {
    return {std::begin(kPaperThrustLevelsNPerKg), std::end(kPaperThrustLevelsNPerKg)};
  }
  return {request.thrust_to_mass_n_per_kg().begin(), request.thrust_to_mass_n_per_kg().end()};
}

void to_proto(const TransferPlan& plan, const std::string& served_by, v1::PlanTransferResponse* out,
              bool with_history) {
  out->mutable_arcs()->Reserve(static_cast<int>(plan.arcs.size()));
  for (const Arc& arc : plan.arcs) to_proto(arc, out->add_arcs());
  to_proto(plan.effective_delta_v, out->mutable_effective_delta_v());
  if (plan.impulsive_delta_v) to_proto(*plan.impulsive_delta_v, out->mutable_impulsive_delta_v());
  out->set_transfer_time_s(plan.transfer_time_s);
  to_proto(plan.final_orbit, out->mutable_final_orbit());
  to_proto(plan.final_elements, out->mutable_final_elements());
  out->set_final_mass_ratio(plan.final_mass_ratio);
  to_proto(plan.plane_change, out->mutable_plane_change());
  out->set_strategy(to_proto(plan.strategy));
  if (plan.bounds) to_proto(*plan.bounds, out->mutable_bounds());
  out->set_initial_argument_of_latitude_deg(initial_argument_of_latitude_deg(plan));
  out->set_fidelity(plan.fidelity == Fidelity::kAveraged ? v1::FIDELITY_AVERAGED : v1::FIDELITY_OSCULATING);
  out->set_eclipse_time_s(plan.eclipse_time_s);
  if (plan.propellant_mass_kg) out->set_propellant_mass_kg(*plan.propellant_mass_kg);
  if (plan.final_mass_kg) out->set_final_mass_kg(*plan.final_mass_kg);
  out->set_final_raan_deg(plan.final_raan_deg);
  for (std::string& line : reproducibility_stamp(plan)) out->add_reproducibility_stamp(std::move(line));
  if (with_history) {
    out->mutable_history()->Reserve(static_cast<int>(plan.history.size()));
    const bool with_direction = plan.fidelity != Fidelity::kAveraged;
    for (const HistorySample& sample : plan.history) to_proto(sample, with_direction, out->add_history());
  }
  out->set_served_by(served_by);
}

double initial_argument_of_latitude_deg(const TransferPlan& plan) {
  if (plan.arcs.empty()) return 0.0;
  const CartesianState start = to_cartesian(plan.arcs.front().start.elements);
  const Vector3 normal = start.r_km.cross(start.v_kmps);
  Vector3 node = Vector3::UnitZ().cross(normal);
  // An equatorial orbit has no node: measure from +x, as the planner's frame puts it there.
  if (node.norm() <= 1e-12 * normal.norm()) node = Vector3::UnitX();
  node.normalize();
  const double along_km = node.dot(start.r_km);
  const double across_km = normal.normalized().cross(node).dot(start.r_km);
  const double deg = std::atan2(across_km, along_km) * kDegPerRad;
  return deg < 0.0 ? deg + 360.0 : deg;
}

Epoch default_plan_epoch() { return j2000_epoch(); }

Expected<PlanPlacement> to_core_placement(const v1::PlanTransferRequest& request) {
  return placement_inputs(request);
}

Expected<PlanPlacement> to_core_placement(const v1::SweepThrustLevelsRequest& request) {
  return placement_inputs(request);
}

std::vector<std::string> reproducibility_stamp(const TransferPlan& plan) {
  std::vector<std::string> lines{std::string("Apsis ") + kVersion + " (git " + kGitRevision +
                                 "), strategy " + to_string(plan.strategy) + ", fidelity " +
                                 to_string(plan.fidelity)};
  char model[200];
  std::snprintf(model, sizeof model, "model: mu %.10g km**3/s**2%s%s", kMuEarthKm3PerS2,
                plan.provenance.j2 ? ", J2 1.08262668e-3 with R 6378.137 km (secular)" : ", two-body",
                plan.provenance.earth_shadow
                    ? ", cylindrical Earth shadow, Sun from the Almanac's low-precision formula"
                    : "");
  lines.emplace_back(model);
  char integrator[200];
  if (plan.fidelity == Fidelity::kAveraged && plan.strategy == Strategy::kSpencerCulp) {
    std::snprintf(integrator, sizeof integrator,
                  "integrator: Gauss equations averaged by %d-node Gauss-Legendre quadrature, "
                  "Dormand-Prince 5(4) at tol %.3g, plane-change window by TOMS 748",
                  kDefaultQuadratureNodes, kAveragedSpencerCulpTolerance);
  } else if (plan.fidelity == Fidelity::kAveraged) {
    std::snprintf(integrator, sizeof integrator,
                  "integrator: Gauss equations averaged by %d-node Gauss-Legendre quadrature, "
                  "Dormand-Prince 5(4) at tol 1e-9, shooting residual 1e-8",
                  kDefaultQuadratureNodes);
  } else {
    std::snprintf(integrator, sizeof integrator,
                  "integrator: Dormand-Prince 5(4) on equinoctial elements, abs tol %.3g, rel tol %.3g",
                  plan.provenance.integrator_abs_tol, plan.provenance.integrator_rel_tol);
  }
  lines.emplace_back(integrator);
  return lines;
}

std::vector<std::string> reproducibility_stamp(const TransferRequest& core, const TransferPlan& plan) {
  std::vector<std::string> lines = reproducibility_stamp(plan);
  char inputs[256];
  std::snprintf(inputs, sizeof inputs,
                "inputs: initial %.6g km / %.6g deg, target %.6g km / %.6g deg, T/m0 %.6g N/kg, "
                "Isp %.6g s, final e %.6g",
                core.initial_orbit.radius_km, core.initial_orbit.inclination_deg,
                core.target_orbit.radius_km, core.target_orbit.inclination_deg,
                initial_thrust_to_mass_n_per_kg(core), core.specific_impulse_s,
                core.final_eccentricity_tolerance);
  lines.emplace_back(inputs);
  return lines;
}

ExportOptions to_core_export_options(const v1::ExportTrajectoryRequest& request,
                                     const TransferRequest& core, const TransferPlan& plan,
                                     const PlanPlacement& placement, const Epoch& creation_date) {
  ExportOptions options;
  options.comments = reproducibility_stamp(core, plan);
  options.epoch = placement.epoch;
  options.time_system = placement.time_system;
  options.initial_raan_deg = placement.initial_raan_deg;
  if (!request.object_name().empty()) options.object_name = request.object_name();
  if (!request.object_id().empty()) options.object_id = request.object_id();
  options.creation_date = creation_date;
  // UNSPECIFIED is EME2000 (validate_export refuses unknown values).
  options.maneuver_frame = request.maneuver_frame() == v1::MANEUVER_FRAME_RTN
                               ? ManeuverFrame::kRtn
                               : ManeuverFrame::kEme2000;
  return options;
}

std::string thrust_history_file_name(const v1::ExportTrajectoryRequest& request) {
  return request.thrust_history_file_name().empty() ? "apsis_transfer.thf"
                                                    : request.thrust_history_file_name();
}

TrajectorySampler::TrajectorySampler(const TransferRequest& request, const TransferPlan& plan,
                                     const PlanPlacement& placement, bool include_epochs)
    : plan_(plan),
      placement_(placement),
      raan_rad_(placement.initial_raan_deg * kRadPerDeg),
      thrust_to_mass_kmps2_(initial_thrust_to_mass_n_per_kg(request) * kKmPerM),
      initial_mass_kg_(request.initial_mass_kg),
      include_epochs_(include_epochs) {}

void TrajectorySampler::sample(const HistorySample& sample, v1::TrajectorySample* out) const {
  const CartesianState planner_frame = to_cartesian(sample.elements);
  const CartesianState state = rotated_about_z(planner_frame, raan_rad_);
  out->set_time_s(sample.t_s);
  if (include_epochs_) {
    out->set_epoch(format_iso8601(add_seconds(placement_.epoch, sample.t_s), placement_.time_system,
                                  kExportEpochDigits));
  }
  to_proto(state.r_km, out->mutable_position_km());
  to_proto(state.v_kmps, out->mutable_velocity_kmps());
  out->set_thrusting(sample.thrusting);
  if (sample.thrusting) {
    const Vector3 direction =
        thrust_direction_inertial(sample.elements, sample.yaw_rad, sample.pitch_rad);
    to_proto(rotation_about_z(raan_rad_) * direction, out->mutable_thrust_direction_inertial());
    // RTN is the same in either frame (a rotation about z turns r, v and u together).
    to_proto(inertial_to_rtn(rtn_basis(planner_frame), direction),
             out->mutable_thrust_direction_rtn());
    out->set_thrust_acceleration_kmps2(thrust_to_mass_kmps2_ / sample.mass_ratio);
  }  // coasting: the directions stay unset, which reads as zero
  out->set_mass_ratio(sample.mass_ratio);
  if (initial_mass_kg_) out->set_mass_kg(*initial_mass_kg_ * sample.mass_ratio);
  out->set_arc_index(sample.arc_index);
  if (sample.arc_index >= 0 && static_cast<std::size_t>(sample.arc_index) < plan_.arcs.size()) {
    out->set_arc_kind(to_proto(plan_.arcs[static_cast<std::size_t>(sample.arc_index)].kind));
  }
  out->set_yaw_rad(sample.yaw_rad);
  out->set_pitch_rad(sample.pitch_rad);
}

}  // namespace apsis::server
