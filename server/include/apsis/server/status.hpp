#pragma once

// The one mapping from core's errors to gRPC statuses.

#include <grpcpp/support/status.h>

#include <vector>

#include "apsis/error.hpp"

namespace apsis::server {

// Why a computation was asked to stop; decides the status of a kCancelled error.
enum class StopCause {
  kNone,
  kClientCancelled,  // the client cancelled or went away -> CANCELLED
  kDeadline,         // the client's deadline passed -> DEADLINE_EXCEEDED
  kSiblingFailed,    // another level of the same sweep failed -> ABORTED
};

// core::Error -> grpc::Status:
//   kInvalidArgument -> INVALID_ARGUMENT with a google.rpc.BadRequest detail (one
//                       FieldViolation per core violation, field = dotted proto path);
//   kNotConverged    -> FAILED_PRECONDITION with a google.rpc.PreconditionFailure detail
//                       (type NOT_CONVERGED);
//   kBudgetExceeded  -> OUT_OF_RANGE (a revolution, arc or history budget ran out);
//   kCancelled       -> by `cause`: DEADLINE_EXCEEDED, CANCELLED, or ABORTED when a sibling
//                       level of a sweep failed.
grpc::Status to_grpc_status(const Error& error, StopCause cause = StopCause::kClientCancelled);

// INVALID_ARGUMENT with a BadRequest detail for service-level violations.
grpc::Status invalid_argument_status(std::vector<FieldViolation> violations);

}  // namespace apsis::server
