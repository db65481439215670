#include "apsis/server/fit.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "apsis/server/conversion.hpp"
#include "apsis/server/validation.hpp"

namespace apsis::server {
namespace {

// The public overloads of conversion.hpp, beside this file's own.
using server::to_proto;

constexpr const char* kTransferPrefix = "transfer.";
constexpr const char* kCoefficientsField = "coefficients";
constexpr const char* kMaxResidualField = "max_residual";
constexpr const char* kSmallestUplinkField = "find_smallest_uplink";

apsis::FitBasis to_core(v1::FitBasis basis) {
  switch (basis) {
    case v1::FIT_BASIS_POLYNOMIAL:
      return apsis::FitBasis::kChebyshev;
    case v1::FIT_BASIS_LINE:
      return apsis::FitBasis::kLine;
    default:
      return apsis::FitBasis::kFourier;
  }
}

v1::FitBasis to_proto(apsis::FitBasis basis) {
  switch (basis) {
    case apsis::FitBasis::kFourier:
      return v1::FIT_BASIS_FOURIER;
    case apsis::FitBasis::kChebyshev:
      return v1::FIT_BASIS_POLYNOMIAL;
    case apsis::FitBasis::kLine:
      return v1::FIT_BASIS_LINE;
  }
  return v1::FIT_BASIS_UNSPECIFIED;
}

v1::FitQuantity to_proto(apsis::FitQuantity quantity) {
  return quantity == apsis::FitQuantity::kEccentricity ? v1::FIT_QUANTITY_ECCENTRICITY
                                                       : v1::FIT_QUANTITY_INCLINATION_DEG;
}

bool selects(v1::FitPhase selected, v1::FitPhase phase) {
  return selected == v1::FIT_PHASE_ALL || selected == phase;
}

void to_proto(const ArcReplay& arc, v1::ArcReplay* out) {
  out->set_arc_index(arc.arc_index);
  out->set_kind(to_proto(arc.kind));
  out->set_phase(to_proto(arc.phase));
  out->set_fourier_driven(arc.fourier_driven);
  to_proto(summarize(arc.planned_end.elements), out->mutable_planned_end_orbit());
  to_proto(summarize(arc.replayed_end.elements), out->mutable_replayed_end_orbit());
  out->set_step_count(arc.steps);
  out->set_saturated_step_count(arc.saturated_steps);
  out->set_singular_step_count(arc.singular_steps);
  out->set_saturated_time_s(arc.saturated_time_s);
  out->set_singular_time_s(arc.singular_time_s);
}

void to_proto(const ReplayResult& replay, v1::ReplayDeviation* out) {
  out->set_final_semi_major_axis_error_km(replay.final_semi_major_axis_error_km);
  out->set_final_semi_major_axis_relative_error(replay.final_semi_major_axis_relative_error);
  out->set_final_eccentricity_error(replay.final_eccentricity_error);
  out->set_final_inclination_error_deg(replay.final_inclination_error_deg);
  out->set_delta_v_error_mps(replay.delta_v_error_mps);
  out->set_transfer_time_error_s(replay.transfer_time_error_s);
  out->set_planned_delta_v_mps(replay.planned_delta_v_mps);
  out->set_replayed_delta_v_mps(replay.replayed_delta_v_mps);
  to_proto(replay.planned_final, out->mutable_planned_final_orbit());
  to_proto(replay.replayed_final, out->mutable_replayed_final_orbit());
  out->set_step_count(replay.steps);
  out->set_saturated_step_count(replay.saturated_steps);
  out->set_singular_step_count(replay.singular_steps);
  for (const ArcReplay& arc : replay.arcs) to_proto(arc, out->add_arcs());
}

}  // namespace

double default_fit_history_step_s(const TransferRequest& request) {
  const double bound_s = kFitHistoryMarginFactor * min_transfer_time_s(request) /
                         static_cast<double>(kMaxHistorySamplesPerPlan);
  return std::max(kDefaultFitHistoryStepS, std::ceil(bound_s));
}

TransferRequest fit_transfer_request(const v1::FitControlHistoryRequest& request) {
  TransferRequest core = to_core(request.transfer());
  if (!core.history_step_s.has_value()) core.history_step_s = default_fit_history_step_s(core);
  return core;
}

TransferFitOptions fit_options(const v1::FitControlHistoryRequest& request) {
  TransferFitOptions options;
  options.clamp_coefficients_to_samples = request.clamp_coefficients_to_samples();
  if (request.size_case() == v1::FitControlHistoryRequest::kPaperCoefficients) {
    const TransferFitOptions paper = paper_fit_options();
    if (selects(request.phase(), v1::FIT_PHASE_FIRST_BURN)) options.first_burn = paper.first_burn;
    if (selects(request.phase(), v1::FIT_PHASE_PLANE_CHANGE)) {
      options.plane_change = paper.plane_change;
    }
    if (selects(request.phase(), v1::FIT_PHASE_RECIRCULARIZATION)) {
      options.recircularization = paper.recircularization;
    }
    return options;
  }
  FitOptions one;
  one.basis = to_core(request.basis());
  if (request.size_case() == v1::FitControlHistoryRequest::kCoefficients) {
    one.coefficients = request.coefficients();
  } else {
    one.max_residual = request.max_residual();
  }
  if (selects(request.phase(), v1::FIT_PHASE_FIRST_BURN)) options.first_burn = one;
  if (selects(request.phase(), v1::FIT_PHASE_PLANE_CHANGE)) options.plane_change = one;
  if (selects(request.phase(), v1::FIT_PHASE_RECIRCULARIZATION)) {
    options.recircularization = one;
  }
  return options;
}

Perturbation perturbation_of(const v1::FitControlHistoryRequest& request) {
  const v1::ReplayPerturbation& p = request.perturbation();
  Perturbation out;
  out.thrust_error_percent = p.thrust_error_percent();
  out.isp_error_percent = p.isp_error_percent();
  out.position_error_km = p.position_error_km();
  out.velocity_error_mps = p.velocity_error_mps();
  return out;
}

namespace {
// A landing's errors: TrackedReplay and UplinkArc share the field names.
template <typename Message>
void set_landing(const Landing& landing, Message* out) {
  out->set_final_semi_major_axis_error_km(landing.semi_major_axis_error_km);
  out->set_final_semi_major_axis_relative_error(landing.semi_major_axis_relative_error);
  out->set_final_eccentricity_error(landing.eccentricity_error);
  out->set_final_inclination_error_deg(landing.inclination_error_deg);
  out->set_delta_v_error_mps(landing.delta_v_error_mps);
  out->set_transfer_time_error_s(landing.transfer_time_error_s);
}
}  // namespace

void to_proto(const GuidedFlight& flight, const Landing& landing, v1::TrackedReplay* out) {
  set_landing(landing, out);
  to_proto(summarize(flight.final_elements), out->mutable_final_orbit());
  out->set_fitted_burns(flight.fitted_burns);
  out->set_unfitted_burns(flight.unfitted_burns);
  out->set_solved_evaluations(flight.solved_evaluations);
  out->set_saturated_evaluations(flight.saturated_evaluations);
  out->set_singular_evaluations(flight.singular_evaluations);
}

void to_proto(const std::vector<UplinkArc>& uplink, v1::FitControlHistoryResponse* out) {
  for (const UplinkArc& u : uplink) {
    v1::UplinkArc* arc = out->add_smallest_uplink();
    arc->set_arc_index(u.arc_index);
    arc->set_phase(to_proto(u.phase));
    arc->set_coefficients(u.coefficients);
    arc->set_samples(u.samples);
    arc->set_compression_ratio(u.compression_ratio);
    set_landing(u.landing, arc);
    arc->set_guided_flights(u.flights);
    // Core flies the count it found once more to check it lands; 0 is its "none did".
    arc->set_lands(u.coefficients > 0);
  }
}

std::vector<FieldViolation> validate_fit_request(const v1::FitControlHistoryRequest& request) {
  // `transfer` is checked by validate_plan below.
  std::vector<FieldViolation> violations = wire_type_violations(
      request, "", v1::FitControlHistoryRequest::descriptor()->FindFieldByName("transfer"));
  for (FieldViolation& v : validate_plan(request.transfer())) {
    violations.push_back({kTransferPrefix + v.field, std::move(v.description)});
  }
  for (FieldViolation& v : validate(perturbation_of(request), "perturbation.")) {
    violations.push_back(std::move(v));
  }
  if (!v1::FitPhase_IsValid(request.phase()) || request.phase() == v1::FIT_PHASE_UNSPECIFIED) {
    violations.push_back({"phase", "unknown or unset phase " + std::to_string(request.phase()) +
                                       " (first burn, plane change, recircularization or all)"});
  }
  const bool basis_known =
      v1::FitBasis_IsValid(request.basis()) && request.basis() != v1::FIT_BASIS_UNSPECIFIED;
  if (!basis_known) {
    violations.push_back({"basis", "unknown or unset basis " + std::to_string(request.basis()) +
                                       " (fourier, polynomial or line)"});
  }
  switch (request.size_case()) {
    case v1::FitControlHistoryRequest::kCoefficients: {
      const int count = request.coefficients();
      if (count < 1 || count > kMaxFitCoefficients) {
        violations.push_back({kCoefficientsField, std::to_string(count) + " is outside [1, " +
                                                      std::to_string(kMaxFitCoefficients) + "]"});
      } else if (basis_known && !is_valid_count(to_core(request.basis()), count)) {
        violations.push_back({kCoefficientsField,
                              std::to_string(count) +
                                  " is not a count of this basis (fourier: odd 1 + 2H; line: 2)"});
      }
      break;
    }
    case v1::FitControlHistoryRequest::kMaxResidual:
      if (!std::isfinite(request.max_residual()) || request.max_residual() <= 0.0) {
        violations.push_back({kMaxResidualField, "must be finite and > 0"});
      }
      break;
    case v1::FitControlHistoryRequest::kPaperCoefficients:
      if (!request.paper_coefficients()) {
        violations.push_back({"paper_coefficients", "false: set coefficients or max_residual"});
      } else if (basis_known && request.basis() != v1::FIT_BASIS_FOURIER) {
        violations.push_back({"paper_coefficients", "the paper's counts are Fourier counts"});
      }
      break;
    case v1::FitControlHistoryRequest::SIZE_NOT_SET:
      violations.push_back({kCoefficientsField, "set coefficients or max_residual"});
      break;
  }
  if (request.find_smallest_uplink()) {
    // The search shrinks each arc's count down to 1; a line has the one count 2.
    if (request.basis() == v1::FIT_BASIS_LINE) {
      violations.push_back({kSmallestUplinkField,
                            "the search shrinks the count: needs basis fourier or polynomial"});
    }
    // Its guided flights fly the paper's phases (guidance_set_from_fits); say so before planning.
    if (to_core(request.transfer().strategy()) != Strategy::kSpencerCulp) {
      violations.push_back({kSmallestUplinkField,
                            "the guided flights fly the paper's phases: needs strategy "
                            "spencer-culp (or unset)"});
    }
  }
  return violations;
}

Error map_fit_error(Error error) {
  for (FieldViolation& v : error.violations) {
    const auto dot = v.field.rfind('.');
    const std::string leaf = dot == std::string::npos ? v.field : v.field.substr(dot + 1);
    std::string mapped;
    if (leaf == kCoefficientsField || leaf == "max_coefficients") {
      mapped = kCoefficientsField;
    } else if (leaf == kMaxResidualField) {
      mapped = kMaxResidualField;
    } else if (leaf == "samples" || leaf == "history" || leaf == "times_s") {
      mapped = std::string(kTransferPrefix) + "history_step_s";
    }
    if (!mapped.empty() && mapped != v.field) {
      v.description = v.field + ": " + v.description;
      v.field = mapped;
    }
  }
  return error;
}

void to_proto(const std::vector<ArcFit>& fits, const TransferPlan& plan,
              const std::optional<ReplayResult>& replay, bool include_samples,
              v1::FitControlHistoryResponse* out) {
  for (const ArcFit& f : fits) {
    v1::ArcFit* arc = out->add_fits();
    arc->set_arc_index(f.arc_index);
    arc->set_kind(to_proto(f.kind));
    arc->set_phase(to_proto(f.phase));
    arc->set_quantity(to_proto(f.quantity));
    arc->set_basis(to_proto(f.fit.basis));
    arc->mutable_coefficients()->Add(f.fit.coefficients.data(),
                                     f.fit.coefficients.data() + f.fit.coefficients.size());
    arc->set_max_residual(f.fit.max_residual);
    arc->set_rms_residual(f.fit.rms_residual);
    arc->set_rank(f.fit.rank);
    arc->set_condition_number(f.fit.condition_number);
    arc->set_period_s(f.fit.period_s);
    arc->set_arc_start_time_s(f.fit.t0_s);
    arc->set_arc_end_time_s(f.fit.t1_s);
    arc->set_sample_count(f.fit.samples);
    arc->set_requested_coefficients(f.requested_coefficients);
    arc->set_trial_count(f.fit.trials);
    if (include_samples) {
      if (auto samples = arc_samples(plan, f.arc_index, f.quantity); samples.ok()) {
        for (Eigen::Index i = 0; i < samples->t_s.size(); ++i) {
          v1::FitSample* s = arc->add_samples();
          s->set_time_s(samples->t_s[i]);
          s->set_value(samples->values[i]);
          s->set_fit(f.fit.value(samples->t_s[i]));
        }
      }
    }
  }
  if (replay) to_proto(*replay, out->mutable_replay());
  out->set_transfer_time_s(plan.transfer_time_s);
}

}  // namespace apsis::server
