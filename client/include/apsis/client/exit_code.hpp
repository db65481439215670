#pragma once

// The `apsis` command's exit codes: one per kind of failure a script may want to react to.

#include <grpcpp/support/status.h>

namespace apsis::client {

enum class ExitCode : int {
  kOk = 0,
  kOther = 1,              // anything not listed below (INTERNAL, UNKNOWN, CANCELLED, ...)
  kUsage = 2,              // bad command line (unknown option, malformed number, bad --server)
  kInvalidArgument = 3,    // the server rejected an input (INVALID_ARGUMENT)
  kUnavailable = 4,        // the server cannot be reached or is shutting down (UNAVAILABLE)
  kDeadlineExceeded = 5,   // no answer within --timeout (DEADLINE_EXCEEDED)
  kNotServing = 6,         // `health`: the server answered but is not SERVING
  kResourceExhausted = 7,  // the server is at its limit of concurrent computations; retry later
  kPlannerFailed = 8,      // the planner could not finish (FAILED_PRECONDITION / OUT_OF_RANGE)
};

// The exit code for a call that ended with `code` (kOk for OK).
ExitCode exit_code_for(grpc::StatusCode code);

inline int to_int(ExitCode code) { return static_cast<int>(code); }

}  // namespace apsis::client
