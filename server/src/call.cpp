#include "call.hpp"

#include <absl/status/status.h>

#include <random>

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

bool usable_request_id(std::string_view id) {
  if (id.empty() || id.size() > kMaxRequestIdLength) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           c == '.' || c == '_' || c == ':' || c == '-';
  });
}

std::string new_request_id() {
  thread_local std::mt19937_64 generator{std::random_device{}()};
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id(32, '0');
  for (std::size_t half = 0; half < 2; ++half) {
    std::uint64_t bits = generator();
    for (std::size_t i = 0; i < 16; ++i, bits >>= 4) id[half * 16 + i] = kHex[bits & 0xF];
  }
  return id;
}

std::optional<std::string> client_request_id(
    const std::multimap<grpc::string_ref, grpc::string_ref>& metadata) {
  const auto header = metadata.find(kRequestIdHeader);
  if (header == metadata.end()) return std::nullopt;
  const std::string_view id(header->second.data(), header->second.size());
  if (!usable_request_id(id)) return std::nullopt;
  return std::string(id);
}

}  // namespace apsis::server::call
