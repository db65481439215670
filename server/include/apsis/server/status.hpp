#pragma once

// The one mapping from core's errors to gRPC statuses.

#include <grpcpp/support/status.h>

#include <optional>
#include <string>
#include <vector>

#include "apsis/error.hpp"
#include "google/rpc/error_details.pb.h"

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
//                       (type NOT_CONVERGED, subject the service);
//   kInfeasible      -> FAILED_PRECONDITION, PreconditionFailure type INFEASIBLE, one
//                       violation per field the error names (subject = the field, e.g.
//                       max_transfer_time_s), the message core's;
//   kTargetMissed    -> FAILED_PRECONDITION, PreconditionFailure type TARGET_MISSED (subject
//                       the field when named, else the service), the message core's;
//   kBudgetExceeded  -> OUT_OF_RANGE (a revolution, arc or history budget ran out);
//   kCancelled       -> by `cause`: DEADLINE_EXCEEDED, CANCELLED, or ABORTED when a sibling
//                       level of a sweep failed.
grpc::Status to_grpc_status(const Error& error, StopCause cause = StopCause::kClientCancelled);

// What a FAILED_PRECONDITION status of to_grpc_status() carries: its message and detail.
struct PreconditionReport {
  std::string message;
  google::rpc::PreconditionFailure failure;
};
// For the errors to_grpc_status() reports as FAILED_PRECONDITION (kNotConverged, kInfeasible,
// kTargetMissed): that status's message and detail; nullopt for every other error.
std::optional<PreconditionReport> precondition_report(const Error& error);

// AIP-193: `status` (not OK) with a google.rpc.ErrorInfo detail appended when it has none:
// domain "apsis.v1", reason an UPPER_SNAKE code (the PreconditionFailure type when there is
// one: NOT_CONVERGED, INFEASIBLE, TARGET_MISSED; else by code: INVALID_REQUEST,
// BUDGET_EXCEEDED, DEADLINE_EXCEEDED, CANCELLED, SWEEP_LEVEL_FAILED, SERVER_BUSY,
// UNAUTHENTICATED, UNAVAILABLE, INTERNAL_ERROR, ...). RESOURCE_EXHAUSTED also gets a
// google.rpc.RetryInfo (retry_delay kBusyRetryDelay). Existing details are kept. Applied to
// every status the server sends (server.cpp), so each handler need not.
grpc::Status with_error_info(const grpc::Status& status);
// The ErrorInfo of a status (reason, domain); nullopt when it has none.
struct ErrorInfoDetail {
  std::string reason;
  std::string domain;
};
std::optional<ErrorInfoDetail> error_info(const grpc::Status& status);
inline constexpr int kBusyRetryDelayMs = 1000;

// INVALID_ARGUMENT with a BadRequest detail for service-level violations.
grpc::Status invalid_argument_status(std::vector<FieldViolation> violations);

}  // namespace apsis::server
