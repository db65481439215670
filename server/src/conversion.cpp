#include "apsis/server/conversion.hpp"

#include <iterator>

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

// PlanTransferRequest and SweepThrustLevelsRequest also share the history, placement, strategy
// and time limit.
template <typename Message>
TransferRequest common_inputs(const Message& message) {
  TransferRequest request = transfer_inputs(message);
  if (message.history_step_s() != 0.0) request.history_step_s = message.history_step_s();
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

void to_proto(const HistorySample& sample, v1::HistorySample* out) {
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

void to_proto(const TransferPlan& plan, const std::string& served_by,
              v1::PlanTransferResponse* out) {
  out->mutable_arcs()->Reserve(static_cast<int>(plan.arcs.size()));
  for (const Arc& arc : plan.arcs) to_proto(arc, out->add_arcs());
  to_proto(plan.effective_delta_v, out->mutable_effective_delta_v());
  to_proto(plan.impulsive_delta_v, out->mutable_impulsive_delta_v());
  out->set_transfer_time_s(plan.transfer_time_s);
  to_proto(plan.final_orbit, out->mutable_final_orbit());
  to_proto(plan.final_elements, out->mutable_final_elements());
  out->set_final_mass_ratio(plan.final_mass_ratio);
  to_proto(plan.plane_change, out->mutable_plane_change());
  out->set_strategy(to_proto(plan.strategy));
  to_proto(plan.bounds, out->mutable_bounds());
  out->mutable_history()->Reserve(static_cast<int>(plan.history.size()));
  for (const HistorySample& sample : plan.history) to_proto(sample, out->add_history());
  out->set_served_by(served_by);
}

}  // namespace apsis::server
