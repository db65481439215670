#pragma once

// Turns a failed gRPC call into the one-line message the `apsis` command prints.

#include <grpcpp/support/status.h>

#include <string>
#include <string_view>
#include <vector>

namespace apsis::client {

// The canonical name of a status code, e.g. "INVALID_ARGUMENT".
std::string_view status_code_name(grpc::StatusCode code);

struct FieldViolation {
  std::string field;
  std::string description;
};

// The google.rpc.BadRequest field violations carried in the status details
// (grpc-status-details-bin trailer); empty when there are none or they cannot be parsed.
std::vector<FieldViolation> field_violations(const grpc::Status& status);

struct PreconditionViolation {
  std::string type;     // e.g. "INFEASIBLE", "TARGET_MISSED", "NOT_CONVERGED"
  std::string subject;  // the request field at fault, or the service
  std::string description;
};

// The google.rpc.PreconditionFailure violations carried in the status details; empty when
// there are none or they cannot be parsed.
std::vector<PreconditionViolation> precondition_violations(const grpc::Status& status);

// One line (no newline at the end): "<CODE>: <what happened>[: field: description; ...]",
// then "[INFEASIBLE on max_transfer_time_s]" for a precondition failure naming a field.
// `server` is the address the user asked for, used to say which server could not be reached.
std::string describe_failure(const grpc::Status& status, std::string_view server);

}  // namespace apsis::client
