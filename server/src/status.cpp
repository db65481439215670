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

grpc::Status precondition_failure(const std::string& message, const char* type) {
  google::rpc::PreconditionFailure failure;
  auto* violation = failure.add_violations();
  violation->set_type(type);
  violation->set_subject(kErrorSubject);
  violation->set_description(message);
  return with_details(grpc::StatusCode::FAILED_PRECONDITION, message, failure);
}

}  // namespace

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
      return precondition_failure("planner did not converge: " + error.message, "NOT_CONVERGED");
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
