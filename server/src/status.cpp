#include "apsis/server/status.hpp"

#include <google/protobuf/unknown_field_set.h>
#include <grpcpp/support/error_details.h>

#include <cstdint>
#include <string_view>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace apsis::server {
namespace {

constexpr const char* kErrorSubject = "apsis.v1.TransferPlannerService";
constexpr const char* kErrorDomain = "apsis.v1";

grpc::Status with_details(grpc::StatusCode code, const std::string& message,
                          const google::protobuf::Message& detail) {
  google::rpc::Status status;
  status.set_code(code);
  status.set_message(message);
  status.add_details()->PackFrom(detail);
  grpc::Status out;
  // SetErrorDetails only fails for a null target.
  (void)grpc::SetErrorDetails(status, &out);
  return out;
}

// One PreconditionFailure violation per field the error names, or one about the service.
PreconditionReport precondition(const Error& error, std::string message, const char* type) {
  PreconditionReport report;
  report.message = std::move(message);
  if (error.violations.empty()) {
    auto* violation = report.failure.add_violations();
    violation->set_type(type);
    violation->set_subject(kErrorSubject);
    violation->set_description(report.message);
  }
  for (const FieldViolation& v : error.violations) {
    auto* violation = report.failure.add_violations();
    violation->set_type(type);
    violation->set_subject(v.field);
    violation->set_description(v.description.empty() ? report.message : v.description);
  }
  return report;
}

constexpr const char* kErrorInfoType = "type.googleapis.com/google.rpc.ErrorInfo";

// google.rpc.ErrorInfo on the wire (Debian's common-protos jar predates the message, so it is
// encoded here): 1 reason, 2 domain, both strings.
void put_varint(std::string& out, std::uint64_t value) {
  while (value >= 0x80) {
    out.push_back(static_cast<char>((value & 0x7f) | 0x80));
    value >>= 7;
  }
  out.push_back(static_cast<char>(value));
}
void put_string(std::string& out, int field, std::string_view text) {
  put_varint(out, (static_cast<std::uint64_t>(field) << 3) | 2);
  put_varint(out, text.size());
  out.append(text);
}

const char* reason_for(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_REQUEST";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "BUDGET_EXCEEDED";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::ABORTED:
      return "SWEEP_LEVEL_FAILED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "SERVER_BUSY";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL_ERROR";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    default:
      return "UNKNOWN_ERROR";
  }
}

}  // namespace

grpc::Status with_error_info(const grpc::Status& status) {
  if (status.ok()) return status;
  google::rpc::Status details;
  if (!status.error_details().empty() && !details.ParseFromString(status.error_details())) {
    details.Clear();
  }
  details.set_code(status.error_code());
  details.set_message(status.error_message());
  std::string reason = reason_for(status.error_code());
  for (const google::protobuf::Any& any : details.details()) {
    if (any.type_url() == kErrorInfoType) return status;  // already finished
    google::rpc::PreconditionFailure failure;
    if (any.UnpackTo(&failure) && failure.violations_size() > 0) {
      reason = failure.violations(0).type();
    }
  }
  google::protobuf::Any* info = details.add_details();
  info->set_type_url(kErrorInfoType);
  std::string value;
  put_string(value, 1, reason);
  put_string(value, 2, kErrorDomain);
  info->set_value(std::move(value));
  if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
    google::rpc::RetryInfo retry;
    retry.mutable_retry_delay()->set_seconds(kBusyRetryDelayMs / 1000);
    retry.mutable_retry_delay()->set_nanos((kBusyRetryDelayMs % 1000) * 1'000'000);
    details.add_details()->PackFrom(retry);
  }
  grpc::Status out;
  (void)grpc::SetErrorDetails(details, &out);
  return out;
}

std::optional<ErrorInfoDetail> error_info(const grpc::Status& status) {
  google::rpc::Status details;
  if (status.error_details().empty() || !details.ParseFromString(status.error_details())) {
    return std::nullopt;
  }
  for (const google::protobuf::Any& any : details.details()) {
    if (any.type_url() != kErrorInfoType) continue;
    google::protobuf::UnknownFieldSet fields;
    if (!fields.ParseFromString(any.value())) return std::nullopt;
    ErrorInfoDetail out;
    for (int i = 0; i < fields.field_count(); ++i) {
      const auto& field = fields.field(i);
      if (field.type() != google::protobuf::UnknownField::TYPE_LENGTH_DELIMITED) continue;
      if (field.number() == 1) out.reason = field.length_delimited();
      if (field.number() == 2) out.domain = field.length_delimited();
    }
    return out;
  }
  return std::nullopt;
}

std::optional<PreconditionReport> precondition_report(const Error& error) {
  switch (error.code) {
    case ErrorCode::kNotConverged:
      return precondition(error, "planner did not converge: " + error.message, "NOT_CONVERGED");
    case ErrorCode::kInfeasible:
      return precondition(error, error.message, "INFEASIBLE");
    case ErrorCode::kTargetMissed:
      return precondition(error, error.message, "TARGET_MISSED");
    case ErrorCode::kInvalidArgument:
    case ErrorCode::kBudgetExceeded:
    case ErrorCode::kCancelled:
    case ErrorCode::kInternal:
      break;
  }
  return std::nullopt;
}

grpc::Status invalid_argument_status(std::vector<FieldViolation> violations) {
  google::rpc::BadRequest bad_request;
  std::string message = "invalid request:";
  for (const FieldViolation& v : violations) {
    auto* out = bad_request.add_field_violations();
    out->set_field(v.field);
    out->set_description(v.description);
    message += " " + v.field + ": " + v.description + ";";
  }
  message.pop_back();
  return with_details(grpc::StatusCode::INVALID_ARGUMENT, message, bad_request);
}

grpc::Status to_grpc_status(const Error& error, StopCause cause) {
  switch (error.code) {
    case ErrorCode::kInvalidArgument:
      if (error.violations.empty()) {
        return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, error.message);
      }
      return invalid_argument_status(error.violations);
    case ErrorCode::kNotConverged:
    case ErrorCode::kInfeasible:
    case ErrorCode::kTargetMissed: {
      const PreconditionReport report = *precondition_report(error);
      return with_details(grpc::StatusCode::FAILED_PRECONDITION, report.message, report.failure);
    }
    case ErrorCode::kBudgetExceeded:
      return grpc::Status(grpc::StatusCode::OUT_OF_RANGE,
                          "planner budget exceeded: " + error.message);
    case ErrorCode::kCancelled:
      switch (cause) {
        case StopCause::kDeadline:
          return grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED,
                              "deadline exceeded; computation stopped");
        case StopCause::kSiblingFailed:
          return grpc::Status(grpc::StatusCode::ABORTED,
                              "stopped because another level of the sweep failed");
        case StopCause::kNone:
        case StopCause::kClientCancelled:
          break;
      }
      return grpc::Status(grpc::StatusCode::CANCELLED, "cancelled; computation stopped");
    case ErrorCode::kInternal:
      return grpc::Status(grpc::StatusCode::INTERNAL, "planner defect: " + error.message);
  }
  return grpc::Status(grpc::StatusCode::INTERNAL, "unknown planner error: " + error.message);
}

}  // namespace apsis::server
