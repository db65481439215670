#include "apsis/server/status.hpp"

#include <grpcpp/support/error_details.h>

#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace apsis::server {
namespace {

constexpr const char* kErrorSubject = "apsis.v1.TransferPlannerService";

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

}  // namespace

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
  }
  return grpc::Status(grpc::StatusCode::INTERNAL, "unknown planner error: " + error.message);
}

}  // namespace apsis::server
