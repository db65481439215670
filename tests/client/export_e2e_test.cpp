// End-to-end `apsis export` and `--version`: the real apsis-server on a free loopback port and
// the real `apsis` binary at 1 N/kg (plans in milliseconds).

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "process.hpp"

namespace apsis::client::testing {
namespace {

// Exit codes (client/include/apsis/client/exit_code.hpp).
constexpr int kExitUsage = 2;
constexpr int kExitInvalidArgument = 3;

std::string describe(const ProcessResult& r) {
  return "exit " + std::to_string(r.exit_code) + (r.timed_out ? " (timed out)" : "") +
         "\n--- stdout\n" + r.out + "\n--- stderr\n" + r.err;
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// One server for the suite: every test only reads from it.
class ExportAgainstServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { server_ = ServerProcess::start(APSIS_SERVER_BINARY); }
  static void TearDownTestSuite() { server_.reset(); }
  void TearDown() override {
    if (HasFailure()) std::cerr << "server log:\n" << server_->log();
  }
  static ProcessResult apsis(std::vector<std::string> args) {
    args.insert(args.begin(), {APSIS_CLIENT_BINARY, "--server", server_->address()});
    RunOptions without_server_env;
    without_server_env.unset_env.push_back("APSIS_SERVER");
    return run_process(args, without_server_env);
  }
  static std::unique_ptr<ServerProcess> server_;
};
std::unique_ptr<ServerProcess> ExportAgainstServerTest::server_;

TEST_F(ExportAgainstServerTest, OemGoesToStandardOutputAtTheEpochAndRaan) {
  const auto r =
      apsis({"export", "--format", "oem", "--thrust-to-mass", "1", "--epoch", "2026-03-20T12:00:00",
             "--time-system", "tai", "--initial-raan-deg", "30", "--object-name", "CLI SAT"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.out.rfind("CCSDS_OEM_VERS = 3.0\n", 0), 0u) << r.out.substr(0, 200);
  EXPECT_NE(r.out.find("OBJECT_NAME = CLI SAT\n"), std::string::npos);
  EXPECT_NE(r.out.find("TIME_SYSTEM = TAI\n"), std::string::npos);
  EXPECT_NE(r.out.find("START_TIME = 2026-03-20T12:00:00.000000\n"), std::string::npos);
}

TEST_F(ExportAgainstServerTest, OcmAndCsvGoToTheOutputFile) {
  const TempDir dir;
  const auto ocm = dir.path() / "transfer.ocm";
  auto r = apsis({"export", "--format", "ocm", "--thrust-to-mass", "1", "--history-step-s", "120",
                  "--output", ocm.string()});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_TRUE(r.out.empty()) << r.out.substr(0, 200);
  const std::string text = read_file(ocm);
  EXPECT_EQ(text.rfind("CCSDS_OCM_VERS", 0), 0u);
  EXPECT_NE(text.find("ACC_X"), std::string::npos);
  EXPECT_NE(text.find("MAN_REF_FRAME = EME2000\n"), std::string::npos);

  r = apsis({"export", "--format", "ocm", "--thrust-to-mass", "1", "--history-step-s", "120",
             "--maneuver-frame", "rtn", "--output", ocm.string()});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const std::string rtn = read_file(ocm);
  EXPECT_NE(rtn.find("MAN_REF_FRAME = RTN\n"), std::string::npos);
  EXPECT_EQ(rtn.find("MAN_REF_FRAME = EME2000"), std::string::npos);

  const auto csv = dir.path() / "transfer.csv";
  r = apsis({"export", "--format", "csv", "--thrust-to-mass", "1", "--output", csv.string()});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_GT(read_file(csv).size(), 1000u);
}

// The spacecraft in kilograms and newtons, starting a quarter revolution past the node: the
// OEM is the same transfer (1 N/kg), begun by a coast.
TEST_F(ExportAgainstServerTest, ThrustInNewtonsAndAStartOnTheOrbitAreExported) {
  const auto r = apsis({"export", "--format", "oem", "--mass-kg", "1500", "--thrust-n", "1500",
                        "--initial-argument-of-latitude-deg", "90"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.out.rfind("CCSDS_OEM_VERS = 3.0\n", 0), 0u) << r.out.substr(0, 200);
  EXPECT_NE(r.out.find("arc 0: coast"), std::string::npos) << r.out.substr(0, 2000);
}

TEST_F(ExportAgainstServerTest, GmatWritesTheScriptAndItsThrustHistoryBesideIt) {
  const TempDir dir;
  const auto script = dir.path() / "leo_geo.script";
  const auto r =
      apsis({"export", "--format", "gmat", "--thrust-to-mass", "1", "--output", script.string()});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const std::string text = read_file(script);
  EXPECT_NE(text.find("Create Spacecraft"), std::string::npos);
  EXPECT_NE(text.find("'leo_geo.thf'"), std::string::npos);
  EXPECT_FALSE(read_file(dir.path() / "leo_geo.thf").empty());
}

TEST_F(ExportAgainstServerTest, BadInputIsReportedWithItsField) {
  auto r = apsis({"export", "--format", "gmat", "--thrust-to-mass", "1"});
  EXPECT_EQ(r.exit_code, kExitUsage) << describe(r);
  EXPECT_NE(r.err.find("--output"), std::string::npos) << r.err;

  r = apsis({"export", "--format", "xml", "--thrust-to-mass", "1"});
  EXPECT_EQ(r.exit_code, kExitUsage) << describe(r);

  r = apsis(
      {"export", "--format", "oem", "--thrust-to-mass", "1", "--epoch", "2026-02-30T00:00:00"});
  EXPECT_EQ(r.exit_code, kExitInvalidArgument) << describe(r);
  EXPECT_NE(r.err.find("transfer.epoch"), std::string::npos) << r.err;

  r = apsis({"export", "--format", "ocm", "--thrust-to-mass", "1", "--maneuver-frame", "tnw"});
  EXPECT_EQ(r.exit_code, kExitUsage) << describe(r);

  // Only the OCM has maneuver blocks: the server refuses the frame for another format.
  r = apsis({"export", "--format", "oem", "--thrust-to-mass", "1", "--maneuver-frame", "rtn"});
  EXPECT_EQ(r.exit_code, kExitInvalidArgument) << describe(r);
  EXPECT_NE(r.err.find("maneuver_frame"), std::string::npos) << r.err;
}

TEST(Version, BothProgramsPrintTheVersionAndRevision) {
  for (const char* binary : {APSIS_CLIENT_BINARY, APSIS_SERVER_BINARY}) {
    const ProcessResult r = run_process({binary, "--version"});
    EXPECT_EQ(r.exit_code, 0) << describe(r);
    EXPECT_NE(r.out.find(APSIS_EXPECTED_VERSION), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("(git "), std::string::npos) << r.out;
  }
}

}  // namespace
}  // namespace apsis::client::testing
