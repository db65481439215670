#include "call.hpp"

#include <absl/status/status.h>

namespace apsis::server::call {

StopCause poll_context(grpc::ServerContext* context) {
  if (std::chrono::system_clock::now() >= context->deadline()) return StopCause::kDeadline;
  if (context->IsCancelled()) return StopCause::kClientCancelled;
  return StopCause::kNone;
}

std::optional<Clock::time_point> steady_deadline(const grpc::ServerContext* context) {
  const auto deadline = context->deadline();
  if (deadline == std::chrono::system_clock::time_point::max()) return std::nullopt;
  const auto left = deadline - std::chrono::system_clock::now();
  // Far-future deadlines (years) are none: no overflow of the steady clock.
  if (left > std::chrono::hours(24 * 365)) return std::nullopt;
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(left);
}

grpc::Status failure_status(const std::string& internal_error, const Error* error, StopCause cause,
                            const std::string& what) {
  const std::string prefix = what.empty() ? "" : what + ": ";
  if (!internal_error.empty() || error == nullptr) {
    return grpc::Status(grpc::StatusCode::INTERNAL,
                        prefix + (internal_error.empty() ? "no result" : internal_error));
  }
  Error prefixed = *error;
  prefixed.message = prefix + prefixed.message;
  return to_grpc_status(prefixed, cause);
}

grpc::Status busy_status(int limit) {
  return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                      "server busy: " + std::to_string(limit) +
                          " computations already in flight (--max-concurrent); retry later");
}

// gRPC's codes are Abseil's status codes, value for value.
std::string status_code_name(grpc::StatusCode code) {
  return absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
}

}  // namespace apsis::server::call
