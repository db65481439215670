#include "apsis/server/validation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

#include "apsis/constants.hpp"
#include "apsis/server/conversion.hpp"

namespace apsis::server {

// validate_plan() with a history of at most `max_history_samples`.
std::vector<FieldViolation> plan_violations(const v1::PlanTransferRequest& request,
                                            std::int64_t max_history_samples);

namespace {

constexpr const char* kThrustField = "thrust_to_mass_n_per_kg";
constexpr const char* kHistoryStepField = "history_step_s";
constexpr const char* kStrategyField = "strategy";
constexpr const char* kTimeLimitField = "max_transfer_time_s";
constexpr const char* kTransferPrefix = "transfer.";
constexpr double kMaxRaanDeg = 360.0;
constexpr std::size_t kMaxObjectNameLength = 80;
constexpr std::size_t kMaxFileNameLength = 255;
constexpr double kMetersPerKm = 1000.0;

std::string format_number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

template <typename Message>
void check_placement(const Message& message, std::vector<FieldViolation>* out) {
  if (!v1::FirstBurnPlacement_IsValid(message.first_burn_placement())) {
    out->push_back({"first_burn_placement",
                    "unknown value " + std::to_string(message.first_burn_placement())});
  }
}

template <typename Message>
void check_strategy(const Message& message, std::vector<FieldViolation>* out) {
  if (!v1::Strategy_IsValid(message.strategy())) {
    out->push_back({kStrategyField, "unknown value " + std::to_string(message.strategy())});
  }
}

bool names(const std::vector<FieldViolation>& violations, const std::string& field);

// Epoch, time system and initial RAAN (PlanTransfer and sweep requests; the argument of
// latitude is a planning input, checked by core's validate()).
template <typename Message>
void check_placement_inputs(const Message& message, std::vector<FieldViolation>* out) {
  if (Expected<PlanPlacement> placement = to_core_placement(message); !placement) {
    for (const FieldViolation& v : placement.error().violations) out->push_back(v);
  }
  if (!std::isfinite(message.initial_raan_deg()) ||
      std::abs(message.initial_raan_deg()) > kMaxRaanDeg) {
    out->push_back({"initial_raan_deg", "must be finite and within [-360, 360] degrees, not " +
                                            format_number(message.initial_raan_deg())});
  }
}

// The two forms of the start orbit, and the fidelity (PlanTransfer and sweep requests).
template <typename Message>
void check_electric_inputs(const Message& message, std::vector<FieldViolation>* out) {
  if (message.has_initial_orbit() && message.has_initial_elliptical_orbit()) {
    out->push_back({"initial_elliptical_orbit", "give initial_orbit or initial_elliptical_orbit, not both"});
  }
  if (message.has_initial_elliptical_orbit() && message.initial_raan_deg() != 0.0) {
    out->push_back({"initial_raan_deg",
                    "with initial_elliptical_orbit the node is initial_elliptical_orbit.raan_deg; leave "
                    "initial_raan_deg at 0"});
  }
  if (!v1::Fidelity_IsValid(message.fidelity())) {
    out->push_back({"fidelity", "unknown value " + std::to_string(message.fidelity())});
  }
}

// One violation per field: the first found (an unparsable epoch with earth_shadow is also an
// absent epoch to core; the request is told once).
void keep_first_per_field(std::vector<FieldViolation>& violations) {
  std::vector<FieldViolation> kept;
  for (FieldViolation& v : violations) {
    if (!names(kept, v.field)) kept.push_back(std::move(v));
  }
  violations = std::move(kept);
}

// A KVN value or file name: printable ASCII (no line breaks, which would end the KVN line)
// within `max_length`, and none of `forbidden`.
void check_text(const std::string& text, const std::string& field, std::size_t max_length,
                std::string_view forbidden, std::vector<FieldViolation>* out) {
  if (text.size() > max_length) {
    out->push_back({field, std::to_string(text.size()) + " characters; at most " +
                               std::to_string(max_length)});
    return;
  }
  for (const char c : text) {
    if (c < 0x20 || c > 0x7e || forbidden.find(c) != std::string_view::npos) {
      out->push_back(
          {field, "printable ASCII only" +
                      (forbidden.empty() ? std::string() : ", without " + std::string(forbidden))});
      return;
    }
  }
}

// A nested PlanTransferRequest whose history is required (stream and export), at most
// `max_history_samples` of it.
std::vector<FieldViolation> transfer_with_history_violations(
    const v1::PlanTransferRequest& transfer, std::int64_t max_history_samples) {
  std::vector<FieldViolation> violations;
  for (FieldViolation& v : plan_violations(transfer, max_history_samples)) {
    violations.push_back({kTransferPrefix + v.field, std::move(v.description)});
  }
  if (transfer.history_step_s() == 0.0 &&
      !names(violations, std::string(kTransferPrefix) + kHistoryStepField)) {
    violations.push_back({std::string(kTransferPrefix) + kHistoryStepField,
                          "required: the trajectory is sampled at this step (seconds, > 0)"});
  }
  return violations;
}

bool names(const std::vector<FieldViolation>& violations, const std::string& field) {
  return std::any_of(violations.begin(), violations.end(),
                     [&](const FieldViolation& v) { return v.field == field; });
}

// A time limit: 0 (no limit) or a positive finite number of seconds. Core may check it too;
// the field is then named once.
void check_time_limit(double limit_s, const std::string& field, std::vector<FieldViolation>* out) {
  if (names(*out, field)) return;
  if (!std::isfinite(limit_s) || limit_s < 0.0) {
    out->push_back({field, "must be 0 (no limit) or a positive finite number of seconds, not " +
                               format_number(limit_s)});
  }
}

// Samples a history at `step_s` would hold for a transfer of at least `time_s`.
double min_history_samples(double time_s, double step_s) { return std::floor(time_s / step_s) + 1; }

std::string too_many_samples(double samples, double step_s, std::int64_t max_samples) {
  return "a step of " + format_number(step_s) + " s gives at least " + format_number(samples) +
         " samples; at most " + std::to_string(max_samples) + " are allowed";
}

const char* wire_type_name(google::protobuf::UnknownField::Type type) {
  switch (type) {
    case google::protobuf::UnknownField::TYPE_VARINT:
      return "varint";
    case google::protobuf::UnknownField::TYPE_FIXED32:
      return "32-bit";
    case google::protobuf::UnknownField::TYPE_FIXED64:
      return "64-bit";
    case google::protobuf::UnknownField::TYPE_LENGTH_DELIMITED:
      return "length-delimited";
    case google::protobuf::UnknownField::TYPE_GROUP:
      return "group";
  }
  return "unknown";
}

void add_wire_type_violations(const google::protobuf::Message& message, const std::string& prefix,
                              const google::protobuf::FieldDescriptor* skip,
                              std::vector<FieldViolation>* out) {
  const google::protobuf::Descriptor* descriptor = message.GetDescriptor();
  const google::protobuf::Reflection* reflection = message.GetReflection();
  const google::protobuf::UnknownFieldSet& unknown = reflection->GetUnknownFields(message);
  for (int i = 0; i < unknown.field_count(); ++i) {
    const google::protobuf::UnknownField& field = unknown.field(i);
    const google::protobuf::FieldDescriptor* declared = descriptor->FindFieldByNumber(field.number());
    if (declared == nullptr || names(*out, prefix + declared->name())) continue;
    out->push_back({prefix + declared->name(),
                    std::string("sent with the wrong wire type (") + wire_type_name(field.type()) +
                        ") for a field of type " + declared->type_name() + "; not read"});
  }
  for (int f = 0; f < descriptor->field_count(); ++f) {
    const google::protobuf::FieldDescriptor* field = descriptor->field(f);
    if (field == skip || field->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_MESSAGE) {
      continue;
    }
    if (field->is_repeated()) {
      for (int j = 0; j < reflection->FieldSize(message, field); ++j) {
        add_wire_type_violations(reflection->GetRepeatedMessage(message, field, j),
                                 prefix + field->name() + "[" + std::to_string(j) + "].",
                                 nullptr, out);
      }
    } else if (reflection->HasField(message, field)) {
      add_wire_type_violations(reflection->GetMessage(message, field),
                               prefix + field->name() + ".", nullptr, out);
    }
  }
}

}  // namespace

std::vector<FieldViolation> wire_type_violations(const google::protobuf::Message& message,
                                                 const std::string& prefix,
                                                 const google::protobuf::FieldDescriptor* skip) {
  std::vector<FieldViolation> violations;
  add_wire_type_violations(message, prefix, skip, &violations);
  return violations;
}

double min_transfer_time_s(const TransferRequest& request) {
  // From an elliptical start, the circle through its apogee: a low estimate of the cost (it is
  // only used to reject a history step that must give too many samples).
  const double r1_km = request.initial_elliptical_orbit ? request.initial_elliptical_orbit->apogee_radius_km
                                                        : request.initial_orbit.radius_km;
  const double r2_km = request.target_orbit.radius_km;
  const double v1_kmps = std::sqrt(kMuEarthKm3PerS2 / r1_km);
  const double v2_kmps = std::sqrt(kMuEarthKm3PerS2 / r2_km);
  const double hohmann_kmps = v1_kmps * (std::sqrt(2.0 * r2_km / (r1_km + r2_km)) - 1.0) +
                              v2_kmps * (1.0 - std::sqrt(2.0 * r1_km / (r1_km + r2_km)));
  const double biparabolic_kmps = (std::sqrt(2.0) - 1.0) * (v1_kmps + v2_kmps);
  const double min_delta_v_mps = std::max(0.0, std::min(hohmann_kmps, biparabolic_kmps) * kMetersPerKm);
  const double exhaust_speed_mps = request.specific_impulse_s * kStandardGravityMps2;
  return exhaust_speed_mps / initial_thrust_to_mass_n_per_kg(request) *
         -std::expm1(-min_delta_v_mps / exhaust_speed_mps);
}

std::vector<FieldViolation> plan_violations(const v1::PlanTransferRequest& request,
                                            std::int64_t max_history_samples) {
  std::vector<FieldViolation> violations = wire_type_violations(request);
  check_placement(request, &violations);
  check_strategy(request, &violations);
  const TransferRequest core = to_core(request);
  for (FieldViolation& v : validate(core)) violations.push_back(std::move(v));
  check_time_limit(request.max_transfer_time_s(), kTimeLimitField, &violations);
  check_placement_inputs(request, &violations);
  check_electric_inputs(request, &violations);
  keep_first_per_field(violations);
  if (violations.empty() && core.history_step_s.has_value()) {
    const double samples = min_history_samples(min_transfer_time_s(core), *core.history_step_s);
    if (samples > static_cast<double>(max_history_samples)) {
      violations.push_back({kHistoryStepField, too_many_samples(samples, *core.history_step_s,
                                                                max_history_samples)});
    }
  }
  return violations;
}

std::vector<FieldViolation> validate_plan(const v1::PlanTransferRequest& request) {
  return plan_violations(request, kMaxHistorySamplesPerPlan);
}

std::vector<FieldViolation> validate_plan_transfer(const v1::PlanTransferRequest& request) {
  std::vector<FieldViolation> violations = validate_plan(request);
  const TransferRequest core = to_core(request);
  if (violations.empty() && core.history_step_s.has_value()) {
    const double samples = min_history_samples(min_transfer_time_s(core), *core.history_step_s);
    if (samples > static_cast<double>(kMaxInlineHistorySamples)) {
      violations.push_back(
          {kHistoryStepField,
           "a step of " + format_number(*core.history_step_s) + " s gives at least " +
               format_number(samples) + " samples; a PlanTransfer response carries at most " +
               std::to_string(kMaxInlineHistorySamples) +
               " inline (to stay under gRPC's 4 MB message limit): use StreamTrajectory for "
               "longer histories, or a larger step"});
    }
  }
  return violations;
}

FieldViolation inline_history_too_large(std::size_t samples, std::size_t bytes) {
  return {kHistoryStepField,
          "the plan's history of " + std::to_string(samples) + " samples makes a response of " +
              std::to_string(bytes) + " bytes; a PlanTransfer response may be at most " +
              std::to_string(kMaxInlineResponseBytes) +
              " (gRPC's 4 MB message limit): use StreamTrajectory for this history, or a "
              "larger step"};
}

std::vector<FieldViolation> validate_stream(const v1::StreamTrajectoryRequest& request) {
  std::vector<FieldViolation> violations = wire_type_violations(
      request, "", v1::StreamTrajectoryRequest::descriptor()->FindFieldByName("transfer"));
  for (FieldViolation& v :
       transfer_with_history_violations(request.transfer(), kMaxStreamedHistorySamplesPerCall)) {
    violations.push_back(std::move(v));
  }
  const int per_chunk = request.max_samples_per_chunk();
  if (per_chunk < 0 || per_chunk > kMaxSamplesPerChunk) {
    violations.push_back(
        {"max_samples_per_chunk", std::to_string(per_chunk) + " is outside [0 (the default, " +
                                      std::to_string(kDefaultSamplesPerChunk) + "), " +
                                      std::to_string(kMaxSamplesPerChunk) + "]"});
  }
  return violations;
}

std::vector<FieldViolation> validate_export(const v1::ExportTrajectoryRequest& request) {
  std::vector<FieldViolation> violations = wire_type_violations(
      request, "", v1::ExportTrajectoryRequest::descriptor()->FindFieldByName("transfer"));
  for (FieldViolation& v :
       transfer_with_history_violations(request.transfer(), kMaxHistorySamplesPerPlan)) {
    violations.push_back(std::move(v));
  }
  if (!v1::ExportFormat_IsValid(request.format()) ||
      request.format() == v1::EXPORT_FORMAT_UNSPECIFIED) {
    violations.push_back({"format", "unknown or unset format " + std::to_string(request.format()) +
                                        " (oem, ocm, gmat or csv)"});
  }
  if (!v1::ManeuverFrame_IsValid(request.maneuver_frame())) {
    violations.push_back({"maneuver_frame", "unknown maneuver frame " +
                                                std::to_string(request.maneuver_frame()) +
                                                " (eme2000 or rtn)"});
  } else if (request.maneuver_frame() != v1::MANEUVER_FRAME_UNSPECIFIED &&
             v1::ExportFormat_IsValid(request.format()) &&
             request.format() != v1::EXPORT_FORMAT_UNSPECIFIED &&
             request.format() != v1::EXPORT_FORMAT_OCM) {
    // Refused rather than ignored: a caller asking for RTN accelerations from a format that
    // carries inertial ones (GMAT, CSV) or none (OEM) would otherwise get what it did not ask.
    const std::string format = v1::ExportFormat_Name(request.format());
    violations.push_back(
        {"maneuver_frame", "only the OCM has maneuver blocks; leave it unset for " + format});
  }
  check_text(request.object_name(), "object_name", kMaxObjectNameLength, "", &violations);
  check_text(request.object_id(), "object_id", kMaxObjectNameLength, "", &violations);
  check_text(request.thrust_history_file_name(), "thrust_history_file_name", kMaxFileNameLength,
             "/\\\"'", &violations);
  return violations;
}

std::vector<FieldViolation> validate_sweep(const v1::SweepThrustLevelsRequest& request) {
  std::vector<FieldViolation> violations = wire_type_violations(request);
  check_placement(request, &violations);
  check_strategy(request, &violations);
  TransferRequest base = to_core_base(request);
  for (FieldViolation& v : validate(base)) {
    if (v.field != kThrustField) violations.push_back(std::move(v));
  }
  check_time_limit(request.max_transfer_time_s(), kTimeLimitField, &violations);
  check_placement_inputs(request, &violations);
  check_electric_inputs(request, &violations);
  keep_first_per_field(violations);
  if (request.thrust_n() != 0.0) {
    violations.push_back({"thrust_n", "a sweep's levels are thrust_to_mass_n_per_kg; leave thrust_n at 0"});
  }
  const int level_count = request.thrust_to_mass_n_per_kg_size();
  if (level_count > kMaxThrustLevelsPerSweep) {
    violations.push_back({kThrustField, std::to_string(level_count) + " levels; at most " +
                                            std::to_string(kMaxThrustLevelsPerSweep) +
                                            " per sweep"});
    return violations;
  }
  const std::vector<double> levels = thrust_levels(request);
  std::vector<FieldViolation> level_violations;
  for (std::size_t i = 0; i < levels.size(); ++i) {
    TransferRequest level = base;
    level.thrust_to_mass_n_per_kg = levels[i];
    for (FieldViolation& v : validate(level)) {
      if (v.field == kThrustField) {
        level_violations.push_back(
            {std::string(kThrustField) + "[" + std::to_string(i) + "]", std::move(v.description)});
      }
    }
  }
  for (FieldViolation& v : level_violations) violations.push_back(std::move(v));
  if (violations.empty() && base.history_step_s.has_value()) {
    // The lowest thrust level has the longest transfer and so the most samples.
    base.thrust_to_mass_n_per_kg = *std::min_element(levels.begin(), levels.end());
    const double samples = min_history_samples(min_transfer_time_s(base), *base.history_step_s);
    if (samples > static_cast<double>(kMaxHistorySamplesPerPlan)) {
      violations.push_back(
          {kHistoryStepField, too_many_samples(samples, *base.history_step_s,
                                               kMaxHistorySamplesPerPlan) + " (at level " +
                                  format_number(base.thrust_to_mass_n_per_kg) + " N/kg)"});
    }
  }
  return violations;
}

std::vector<FieldViolation> validate_trade(const v1::TradePropellantAgainstTimeRequest& request) {
  std::vector<FieldViolation> violations = wire_type_violations(request);
  for (FieldViolation& v : validate(to_core_base(request))) violations.push_back(std::move(v));
  const int limit_count = request.max_transfer_time_s_size();
  if (limit_count > kMaxTradePoints) {
    violations.push_back({kTimeLimitField, std::to_string(limit_count) + " limits; at most " +
                                               std::to_string(kMaxTradePoints) + " per trade"});
    return violations;
  }
  for (int i = 0; i < limit_count; ++i) {
    const double limit_s = request.max_transfer_time_s(i);
    if (!std::isfinite(limit_s) || limit_s <= 0.0) {
      violations.push_back(
          {std::string(kTimeLimitField) + "[" + std::to_string(i) + "]",
           "must be a positive finite number of seconds, not " + format_number(limit_s)});
    }
  }
  return violations;
}

}  // namespace apsis::server
