#include "apsis/client/status_report.hpp"

#include <grpcpp/support/error_details.h>

#include <algorithm>

#include "apsis/client/exit_code.hpp"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace apsis::client {
namespace {

// Messages may span lines (e.g. gRPC's connection errors); the report is one line.
std::string one_line(std::string text) {
  std::replace_if(
      text.begin(), text.end(), [](char c) { return c == '\n' || c == '\r'; }, ' ');
  return text;
}

}  // namespace

ExitCode exit_code_for(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return ExitCode::kOk;
    case grpc::StatusCode::INVALID_ARGUMENT:
      return ExitCode::kInvalidArgument;
    case grpc::StatusCode::UNAVAILABLE:
      return ExitCode::kUnavailable;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return ExitCode::kDeadlineExceeded;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return ExitCode::kResourceExhausted;
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::OUT_OF_RANGE:
      return ExitCode::kPlannerFailed;
    default:
      return ExitCode::kOther;
  }
}

std::string_view status_code_name(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    default:
      return "UNKNOWN_STATUS_CODE";
  }
}

std::vector<FieldViolation> field_violations(const grpc::Status& status) {
  std::vector<FieldViolation> out;
  if (status.error_details().empty()) return out;
  google::rpc::Status details;
  if (!grpc::ExtractErrorDetails(status, &details).ok()) return out;
  for (const auto& any : details.details()) {
    google::rpc::BadRequest bad_request;
    if (!any.Is<google::rpc::BadRequest>() || !any.UnpackTo(&bad_request)) continue;
    for (const auto& v : bad_request.field_violations()) {
      out.push_back(FieldViolation{v.field(), v.description()});
    }
  }
  return out;
}

std::vector<PreconditionViolation> precondition_violations(const grpc::Status& status) {
  std::vector<PreconditionViolation> out;
  if (status.error_details().empty()) return out;
  google::rpc::Status details;
  if (!grpc::ExtractErrorDetails(status, &details).ok()) return out;
  for (const auto& any : details.details()) {
    google::rpc::PreconditionFailure failure;
    if (!any.Is<google::rpc::PreconditionFailure>() || !any.UnpackTo(&failure)) continue;
    for (const auto& v : failure.violations()) {
      out.push_back(PreconditionViolation{v.type(), v.subject(), v.description()});
    }
  }
  return out;
}

std::string describe_failure(const grpc::Status& status, std::string_view server) {
  std::string line{status_code_name(status.error_code())};
  line += ": ";
  const std::string message = one_line(status.error_message());
  switch (status.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
      line += "cannot reach the Apsis server at ";
      line += server;
      line += " (is it running?)";
      if (!message.empty()) line += ": " + message;
      return line;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      line += "no answer from ";
      line += server;
      line += " within the deadline (--timeout)";
      if (!message.empty()) line += ": " + message;
      return line;
    default:
      break;
  }
  line += message.empty() ? std::string{"the call failed"} : message;
  // Each violation once: those the server's message already spells out are not repeated.
  std::vector<std::string> missing;
  for (const auto& v : field_violations(status)) {
    std::string text = v.field + ": " + one_line(v.description);
    if (message.find(text) == std::string::npos) missing.push_back(std::move(text));
  }
  if (!missing.empty()) {
    line += missing.size() == 1 ? " [field violation: " : " [field violations: ";
    for (std::size_t i = 0; i < missing.size(); ++i) {
      if (i > 0) line += "; ";
      line += missing[i];
    }
    line += "]";
  }
  // Which precondition failed and on which field (the service itself is not a field).
  std::vector<std::string> preconditions;
  for (const auto& v : precondition_violations(status)) {
    if (v.subject.empty() || v.subject == "apsis.v1.TransferPlannerService") continue;
    preconditions.push_back(v.type + " on " + v.subject);
  }
  if (!preconditions.empty()) {
    line += " [";
    for (std::size_t i = 0; i < preconditions.size(); ++i) {
      line += (i > 0 ? "; " : "") + preconditions[i];
    }
    line += "]";
  }
  return line;
}

}  // namespace apsis::client
