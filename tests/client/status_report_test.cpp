// The one-line failure reports and exit codes of the `apsis` command.

#include "apsis/client/status_report.hpp"

#include <gtest/gtest.h>

#include "apsis/client/exit_code.hpp"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace apsis::client {
namespace {

grpc::Status bad_request(const std::vector<std::pair<std::string, std::string>>& violations) {
  google::rpc::BadRequest detail;
  for (const auto& [field, description] : violations) {
    auto* v = detail.add_field_violations();
    v->set_field(field);
    v->set_description(description);
  }
  google::rpc::Status status;
  status.set_code(static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  status.set_message("invalid request");
  status.add_details()->PackFrom(detail);
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "invalid request",
                      status.SerializeAsString());
}

TEST(StatusReportTest, InvalidArgumentNamesTheCodeAndEveryFieldViolation) {
  const auto status = bad_request({{"thrust_to_mass_n_per_kg", "must be positive"},
                                   {"initial_orbit.radius_km", "is below 6478 km"}});
  const std::string line = describe_failure(status, "127.0.0.1:50051");
  EXPECT_EQ(line.rfind("INVALID_ARGUMENT: invalid request", 0), 0u) << line;
  EXPECT_NE(line.find("thrust_to_mass_n_per_kg: must be positive"), std::string::npos) << line;
  EXPECT_NE(line.find("initial_orbit.radius_km: is below 6478 km"), std::string::npos) << line;
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_EQ(exit_code_for(status.error_code()), ExitCode::kInvalidArgument);
}

TEST(StatusReportTest, ViolationsTheMessageAlreadySpellsOutAreNotRepeated) {
  auto status = bad_request({{"thrust_to_mass_n_per_kg", "must be positive"},
                             {"history_step_s", "must not be negative"}});
  status = grpc::Status(status.error_code(),
                        "invalid request: thrust_to_mass_n_per_kg: must be positive",
                        status.error_details());
  EXPECT_EQ(describe_failure(status, "h:1"),
            "INVALID_ARGUMENT: invalid request: thrust_to_mass_n_per_kg: must be positive "
            "[field violation: history_step_s: must not be negative]");
}

TEST(StatusReportTest, FieldViolationsAreReadFromTheStatusDetails) {
  const auto violations = field_violations(bad_request({{"thrust_to_mass_n_per_kg[2]", "nan"}}));
  ASSERT_EQ(violations.size(), 1u);
  EXPECT_EQ(violations[0].field, "thrust_to_mass_n_per_kg[2]");
  EXPECT_EQ(violations[0].description, "nan");
}

TEST(StatusReportTest, UndecodableDetailsGiveNoViolationsAndStillAReport) {
  const grpc::Status status(grpc::StatusCode::INVALID_ARGUMENT, "bad", "\xff\xff not a proto");
  EXPECT_TRUE(field_violations(status).empty());
  EXPECT_EQ(describe_failure(status, "x:1"), "INVALID_ARGUMENT: bad");
}

TEST(StatusReportTest, UnreachableServerSaysWhichServerCannotBeReachedOnOneLine) {
  const grpc::Status status(grpc::StatusCode::UNAVAILABLE, "failed to connect\nall addresses");
  const std::string line = describe_failure(status, "127.0.0.1:1");
  EXPECT_EQ(line.rfind("UNAVAILABLE: cannot reach the Apsis server at 127.0.0.1:1", 0), 0u) << line;
  EXPECT_EQ(line.find('\n'), std::string::npos) << line;
  EXPECT_EQ(exit_code_for(status.error_code()), ExitCode::kUnavailable);
}

TEST(StatusReportTest, DeadlineExceededMentionsTheTimeout) {
  const std::string line =
      describe_failure(grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED, ""), "h:1");
  EXPECT_EQ(line.rfind("DEADLINE_EXCEEDED: ", 0), 0u);
  EXPECT_NE(line.find("--timeout"), std::string::npos) << line;
  EXPECT_EQ(exit_code_for(grpc::StatusCode::DEADLINE_EXCEEDED), ExitCode::kDeadlineExceeded);
}

TEST(StatusReportTest, EveryCodeHasItsCanonicalNameAndADocumentedExitCode) {
  EXPECT_EQ(status_code_name(grpc::StatusCode::OK), "OK");
  EXPECT_EQ(status_code_name(grpc::StatusCode::RESOURCE_EXHAUSTED), "RESOURCE_EXHAUSTED");
  EXPECT_EQ(status_code_name(grpc::StatusCode::UNAUTHENTICATED), "UNAUTHENTICATED");
  for (int code = 0; code <= 16; ++code) {
    const auto c = static_cast<grpc::StatusCode>(code);
    EXPECT_NE(status_code_name(c), "UNKNOWN_STATUS_CODE") << code;
    const int exit_code = to_int(exit_code_for(c));
    EXPECT_GE(exit_code, 0);
    EXPECT_LE(exit_code, 8);
    EXPECT_EQ(exit_code == 0, c == grpc::StatusCode::OK);
  }
  EXPECT_EQ(exit_code_for(grpc::StatusCode::FAILED_PRECONDITION), ExitCode::kPlannerFailed);
  EXPECT_EQ(exit_code_for(grpc::StatusCode::OUT_OF_RANGE), ExitCode::kPlannerFailed);
  EXPECT_EQ(exit_code_for(grpc::StatusCode::RESOURCE_EXHAUSTED), ExitCode::kResourceExhausted);
  EXPECT_EQ(exit_code_for(grpc::StatusCode::INTERNAL), ExitCode::kOther);
}

}  // namespace
}  // namespace apsis::client
