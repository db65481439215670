// End-to-end: the real `apsis-server` on a free loopback port and the real `apsis` binary
// (and the Python example) against it. Every child process has a time limit.

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <set>
#include <sstream>

#include "apsis/v1/transfer_planner.pb.h"
#include "process.hpp"
#include "text_lines.hpp"

namespace apsis::client::testing {
namespace {

namespace v1 = apsis::v1;

// Fast levels (well under a second of planning each) keep the suite short.
constexpr const char* kFastLevels = "100000,10000,1000";
// Exit codes documented in client/include/apsis/client/exit_code.hpp.
constexpr int kExitUsage = 2;
constexpr int kExitInvalidArgument = 3;
constexpr int kExitUnavailable = 4;
constexpr int kExitDeadlineExceeded = 5;

ServerOptions named_server(const std::string& pod_name) {
  ServerOptions options;
  options.extra_env = {"POD_NAME=" + pod_name};  // it becomes the responses' served_by
  return options;
}

RunOptions with_env(std::vector<std::string> env) {
  RunOptions options;
  options.extra_env = std::move(env);
  return options;
}

ProcessResult run_apsis(std::vector<std::string> args, const RunOptions& options = {}) {
  args.insert(args.begin(), APSIS_CLIENT_BINARY);
  RunOptions without_server_env = options;
  without_server_env.unset_env.push_back("APSIS_SERVER");
  return run_process(args, without_server_env);
}

std::string describe(const ProcessResult& r) {
  return "exit " + std::to_string(r.exit_code) + (r.timed_out ? " (timed out)" : "") +
         "\n--- stdout\n" + r.out + "\n--- stderr\n" + r.err;
}

class ClientAgainstServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = ServerProcess::start(APSIS_SERVER_BINARY, named_server("e2e-server"));
  }
  void TearDown() override {
    if (HasFailure()) std::cerr << "server log:\n" << server_->log();
  }

  ProcessResult apsis(std::vector<std::string> args) {
    args.insert(args.begin(), {"--server", server_->address()});
    return run_apsis(std::move(args));
  }

  std::unique_ptr<ServerProcess> server_;
};

TEST_F(ClientAgainstServerTest, PlanTablePrintsArcsDeltaVAndWhoServedIt) {
  const auto r = apsis({"plan", "--thrust-to-mass", "100"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("RAISE_APOGEE"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("RECIRCULARIZE"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("3 Impulse Approx."), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Served by         e2e-server"), std::string::npos) << r.out;
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST_F(ClientAgainstServerTest, PlanJsonIsProtobufJsonWithProtoFieldNames) {
  const auto r = apsis({"--format", "json", "plan", "--thrust-to-mass", "100"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  ASSERT_EQ(lines_of(r.out).size(), 1u) << r.out;
  EXPECT_NE(r.out.find("\"effective_delta_v\""), std::string::npos);
  v1::PlanTransferResponse plan;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(r.out, &plan).ok()) << r.out;
  EXPECT_GT(plan.arcs_size(), 0);
  EXPECT_GT(plan.effective_delta_v().total_mps(), plan.impulsive_delta_v().total_mps() * 0.9);
  EXPECT_EQ(plan.served_by(), "e2e-server");
}

TEST_F(ClientAgainstServerTest, PlanWithThePapersStrategyNamesItAndCarriesTheBounds) {
  const auto r = apsis({"--format", "json", "plan", "--thrust-to-mass", "1000", "--strategy",
                        "spencer-culp", "--max-transfer-time-s", "0"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  v1::PlanTransferResponse plan;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(r.out, &plan).ok()) << r.out;
  EXPECT_EQ(plan.strategy(), v1::STRATEGY_SPENCER_CULP);
  const auto& b = plan.bounds();
  EXPECT_GT(b.impulsive_optimum_mps(), 0.0);
  EXPECT_LT(b.impulsive_optimum_mps(), plan.effective_delta_v().total_mps());
  EXPECT_GT(b.low_thrust_limit_mps(), b.impulsive_optimum_mps());
  EXPECT_NEAR(b.gap_to_impulsive_optimum_percent(),
              (plan.effective_delta_v().total_mps() / b.impulsive_optimum_mps() - 1.0) * 100.0,
              1e-6);

  const auto table = apsis({"plan", "--thrust-to-mass", "1000"});
  ASSERT_EQ(table.exit_code, 0) << describe(table);
  for (const char* text : {"Strategy          spencer-culp", "Impulsive optimum",
                           "Low-thrust limit", "Edelbaum", "Gap to optimum"}) {
    EXPECT_NE(table.out.find(text), std::string::npos) << text << "\n" << table.out;
  }
}

TEST_F(ClientAgainstServerTest, NegativeTimeLimitIsRejectedNamingTheField) {
  const auto r = apsis({"plan", "--thrust-to-mass", "1", "--max-transfer-time-s", "-5"});
  EXPECT_EQ(r.exit_code, kExitInvalidArgument) << describe(r);
  EXPECT_NE(r.err.find("max_transfer_time_s"), std::string::npos) << r.err;
  const auto sweep = apsis({"sweep", "--thrust-levels", "1000", "--max-transfer-time-s", "-5"});
  EXPECT_EQ(sweep.exit_code, kExitInvalidArgument) << describe(sweep);
}

TEST_F(ClientAgainstServerTest, TradeWithTheRealPlannerPrintsPointsReferenceBoundsAndAPlot) {
  TempDir dir;
  const std::string svg = (dir.path() / "trade.svg").string();
  // One limit, twice the paper's 5.3 h at 1000 N/kg, keeps the real planner's work small.
  const auto r = apsis({"--timeout", "240", "trade", "--thrust-to-mass", "1000",
                        "--max-transfer-time-s", "40000", "--plot", svg});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("Paper's strategy  4571."), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("impulsive optimum"), std::string::npos) << r.out;
  const auto lines = lines_of(r.out);
  ASSERT_GE(lines.size(), 3u);
  EXPECT_EQ(lines[2].rfind("  0 ", 0), 0u) << r.out;  // the one point
  std::ifstream plot(svg);
  const std::string text((std::istreambuf_iterator<char>(plot)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.rfind("<?xml", 0), 0u);
  EXPECT_NE(text.find("class=\"reference-point\""), std::string::npos);
  EXPECT_NE(text.find("class=\"bound impulsive-optimum\""), std::string::npos);
}

TEST_F(ClientAgainstServerTest, FormatOptionAlsoWorksAfterTheSubcommand) {
  const auto r = apsis({"plan", "--thrust-to-mass", "100", "--format", "csv"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.out.rfind("index,kind,phase,", 0), 0u) << r.out;
}

TEST_F(ClientAgainstServerTest, PlanCsvHasOneRowPerArc) {
  const auto json = apsis({"--format", "json", "plan", "--thrust-to-mass", "1000"});
  ASSERT_EQ(json.exit_code, 0) << describe(json);
  v1::PlanTransferResponse plan;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json.out, &plan).ok());
  const auto r = apsis({"--format", "csv", "plan", "--thrust-to-mass", "1000"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(lines_of(r.out).size(), 1u + static_cast<std::size_t>(plan.arcs_size()));
}

TEST_F(ClientAgainstServerTest, PlanWithHistoryStepPrintsTheSampledHistoryAsCsv) {
  const auto r =
      apsis({"--format", "csv", "plan", "--thrust-to-mass", "100", "--history-step-s", "600"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const auto lines = lines_of(r.out);
  ASSERT_GT(lines.size(), 2u) << r.out;
  EXPECT_EQ(lines[0].rfind("time_s,arc_index,thrusting,", 0), 0u) << lines[0];
}

TEST_F(ClientAgainstServerTest, SweepTableLooksLikeTable1WithThePapersValuesBeside) {
  const auto r = apsis({"sweep", "--thrust-levels", kFastLevels, "--compare-paper"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const auto lines = lines_of(r.out);
  ASSERT_GE(lines.size(), 6u) << r.out;
  EXPECT_NE(lines[0].find("First burn (m/s)"), std::string::npos) << r.out;
  EXPECT_NE(lines[1].find("Paper"), std::string::npos) << r.out;
  EXPECT_EQ(lines[2].rfind("100000 ", 0), 0u) << r.out;
  EXPECT_NE(lines[2].find(" 2338 "), std::string::npos) << "paper's first burn at 1e5\n" << r.out;
  EXPECT_EQ(lines[3].rfind("10000 ", 0), 0u) << r.out;
  EXPECT_EQ(lines[4].rfind("1000 ", 0), 0u) << r.out;
  EXPECT_EQ(lines[5].rfind("3 Impulse Approx.", 0), 0u) << r.out;
  // Not a terminal: no progress line on stderr.
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST_F(ClientAgainstServerTest, SweepOnATerminalShowsProgressOnStderrAndKeepsStdoutClean) {
  RunOptions on_terminal;
  on_terminal.stderr_is_terminal = true;
  const auto r = run_apsis(
      {"--server", server_->address(), "--format", "json", "sweep", "--thrust-levels", kFastLevels},
      on_terminal);
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.err.find("sweep: 0/3 levels done"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sweep: 3/3 levels done"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.substr(r.err.size() - 4), "\r\033[K") << "the line is erased at the end";
  EXPECT_EQ(lines_of(r.out).size(), 3u) << r.out;
  EXPECT_EQ(r.out.find("sweep:"), std::string::npos) << r.out;
}

TEST_F(ClientAgainstServerTest, SweepJsonPrintsOneObjectPerLevelInRequestOrder) {
  const auto r = apsis({"--format", "json", "sweep", "--thrust-levels", kFastLevels});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 3u) << r.out;
  const std::vector<double> expected{1e5, 1e4, 1e3};
  for (std::size_t i = 0; i < lines.size(); ++i) {
    v1::SweepThrustLevelsResponse level;
    ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(lines[i], &level).ok()) << lines[i];
    EXPECT_EQ(level.level_index(), static_cast<int>(i));
    EXPECT_EQ(level.thrust_to_mass_n_per_kg(), expected[i]);
    EXPECT_GT(level.plan().effective_delta_v().total_mps(), 0.0);
  }
}

TEST_F(ClientAgainstServerTest, SweepCsvPrintsAHeaderAndARowPerLevel) {
  const auto r = apsis({"--format", "csv", "sweep", "--thrust-levels", kFastLevels});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), 4u) << r.out;
  EXPECT_EQ(lines[0].rfind("level_index,thrust_to_mass_n_per_kg,", 0), 0u);
  EXPECT_EQ(lines[1].rfind("0,100000,", 0), 0u) << lines[1];
}

TEST_F(ClientAgainstServerTest, HealthReportsServingAndExitsZero) {
  const auto r = apsis({"health"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(r.out, "SERVING\n");
}

TEST_F(ClientAgainstServerTest, HealthOfThePlannerServiceIsServing) {
  const auto r = apsis({"health", "--service", "apsis.v1.TransferPlannerService"});
  EXPECT_EQ(r.exit_code, 0) << describe(r);
}

TEST_F(ClientAgainstServerTest, HealthOfAnUnknownServiceFails) {
  const auto r = apsis({"health", "--service", "no.such.Service"});
  EXPECT_NE(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.err.find("NOT_FOUND"), std::string::npos) << r.err;
}

TEST_F(ClientAgainstServerTest, ServerComesFromApsisServerEnvironmentVariable) {
  const auto r = run_process({APSIS_CLIENT_BINARY, "health"},
                             with_env({"APSIS_SERVER=" + server_->address()}));
  EXPECT_EQ(r.exit_code, 0) << describe(r);
}

TEST_F(ClientAgainstServerTest, DnsTargetReachesTheServer) {
  const auto r = run_apsis({"--server", "dns:///127.0.0.1:" + std::to_string(server_->port()),
                            "plan", "--thrust-to-mass", "1000"});
  EXPECT_EQ(r.exit_code, 0) << describe(r);
}

TEST_F(ClientAgainstServerTest, TooShortTimeoutEndsWithDeadlineExceeded) {
  // 1 ms cannot cover a low-thrust plan (seconds of computation).
  const auto r = apsis({"--timeout", "0.001", "plan", "--thrust-to-mass", "0.01"});
  EXPECT_EQ(r.exit_code, kExitDeadlineExceeded) << describe(r);
  EXPECT_EQ(r.err.rfind("apsis: DEADLINE_EXCEEDED: ", 0), 0u) << r.err;
}

TEST_F(ClientAgainstServerTest, PythonExamplePlansSweepsAndReadsFieldViolations) {
  const auto r = run_process(
      {"/usr/bin/python3", APSIS_PYTHON_EXAMPLE, "--server", server_->address(), "--thrust-levels",
       kFastLevels},
      with_env({std::string("PYTHONPATH=") + APSIS_PYTHON_STUBS_DIR, "PYTHONDONTWRITEBYTECODE=1"}));
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("served by e2e-server"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("    100000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rejected: INVALID_ARGUMENT"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  thrust_to_mass_n_per_kg: "), std::string::npos) << r.out;
}

// Each kind of bad input: exit code 3 and a one-line message naming the offending field.
struct BadInput {
  const char* name;
  std::vector<std::string> args;
  const char* field;
};

// Names the case in ctest's listing instead of dumping its bytes.
void PrintTo(const BadInput& input, std::ostream* out) { *out << input.name; }

class BadInputTest : public ClientAgainstServerTest,
                     public ::testing::WithParamInterface<BadInput> {};

TEST_P(BadInputTest, IsRejectedWithInvalidArgumentNamingTheField) {
  const auto r = apsis(GetParam().args);
  EXPECT_EQ(r.exit_code, kExitInvalidArgument) << describe(r);
  EXPECT_EQ(r.err.rfind("apsis: INVALID_ARGUMENT: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(GetParam().field), std::string::npos) << r.err;
  EXPECT_EQ(lines_of(r.err).size(), 1u) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

std::string many_levels(int count) {
  std::string levels;
  for (int i = 0; i < count; ++i) levels += (i > 0 ? ",100" : "100");
  return levels;
}

INSTANTIATE_TEST_SUITE_P(
    EachRule, BadInputTest,
    ::testing::Values(
        BadInput{"NegativeThrust", {"plan", "--thrust-to-mass", "-1"}, "thrust_to_mass_n_per_kg"},
        BadInput{"ZeroThrust", {"plan", "--thrust-to-mass", "0"}, "thrust_to_mass_n_per_kg"},
        BadInput{"NanThrust", {"plan", "--thrust-to-mass", "nan"}, "thrust_to_mass_n_per_kg"},
        BadInput{
            "ThrustAboveRange", {"plan", "--thrust-to-mass", "1e9"}, "thrust_to_mass_n_per_kg"},
        BadInput{"InitialRadiusBelowFloor",
                 {"plan", "--thrust-to-mass", "1", "--initial-radius-km", "100"},
                 "initial_orbit.radius_km"},
        BadInput{"TargetNotAboveInitial",
                 {"plan", "--thrust-to-mass", "1", "--target-radius-km", "6900"},
                 "target_orbit.radius_km"},
        BadInput{"InfiniteTargetRadius",
                 {"plan", "--thrust-to-mass", "1", "--target-radius-km", "inf"},
                 "target_orbit.radius_km"},
        BadInput{"InclinationOutOfRange",
                 {"plan", "--thrust-to-mass", "1", "--initial-inclination-deg", "200"},
                 "initial_orbit.inclination_deg"},
        BadInput{"NegativeTargetInclination",
                 {"plan", "--thrust-to-mass", "1", "--target-inclination-deg", "-5"},
                 "target_orbit.inclination_deg"},
        BadInput{"NegativeIsp",
                 {"plan", "--thrust-to-mass", "1", "--isp", "-300"},
                 "specific_impulse_s"},
        BadInput{"FinalEccentricityOutOfRange",
                 {"plan", "--thrust-to-mass", "1", "--final-eccentricity", "0.9"},
                 "final_eccentricity_tolerance"},
        BadInput{"NegativeHistoryStep",
                 {"plan", "--thrust-to-mass", "1", "--history-step-s", "-10"},
                 "history_step_s"},
        BadInput{
            "BadSweepLevel", {"sweep", "--thrust-levels", "100,-2"}, "thrust_to_mass_n_per_kg[1]"},
        BadInput{"TooManySweepLevels",
                 {"sweep", "--thrust-levels", many_levels(65)},
                 "thrust_to_mass_n_per_kg"},
        BadInput{"BadSweepOrbit",
                 {"sweep", "--thrust-levels", "100", "--initial-radius-km", "-7000"},
                 "initial_orbit.radius_km"}),
    [](const ::testing::TestParamInfo<BadInput>& param_info) { return param_info.param.name; });

// Command lines the client itself refuses: exit code 2, nothing sent.
TEST(ClientUsageTest, MalformedCommandLinesExitWithUsageCode) {
  const std::vector<std::vector<std::string>> cases{
      {"plan"},                                      // --thrust-to-mass is required
      {"plan", "--thrust-to-mass", "fast"},          // not a number
      {"plan", "--thrust-to-mass", "1", "--bogus"},  // unknown option
      {"--format", "yaml", "plan", "--thrust-to-mass", "1"},
      {"--server", "127.0.0.1", "health"},            // no port
      {"--server", "127.0.0.1:1,[::1]:2", "health"},  // mixed address families
      {"--timeout", "-1", "health"},
      {"sweep", "--fan-out", "0"},
      {"plan", "--thrust-to-mass", "1", "--strategy", "fastest"},  // not a strategy
      {"sweep", "--strategy", "minimum_time"},                     // CLI spelling is dashed
      {"plan", "--thrust-to-mass", "1", "--max-transfer-time-s", "soon"},
      {"trade"},  // --thrust-to-mass is required
      {"export", "--format", "oem"},                      // no thrust at all
      {"export", "--format", "oem", "--mass-kg", "1000"},  // a mass is not a thrust
      {},         // no subcommand
  };
  for (const auto& args : cases) {
    const auto r = run_apsis(args);
    EXPECT_EQ(r.exit_code, kExitUsage) << describe(r);
    EXPECT_FALSE(r.err.empty());
  }
}

TEST(ClientUsageTest, HelpExitsZeroAndDocumentsExitCodes) {
  const auto r = run_apsis({"--help"});
  EXPECT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.out.find("Exit codes"), std::string::npos) << r.out;
}

TEST(UnreachableServerTest, EveryCommandSaysTheServerCannotBeReached) {
  const std::string address = "127.0.0.1:" + std::to_string(unused_loopback_port());
  for (const auto& command : std::vector<std::vector<std::string>>{
           {"plan", "--thrust-to-mass", "1"}, {"sweep"}, {"health"}}) {
    std::vector<std::string> args{"--server", address, "--timeout", "20"};
    args.insert(args.end(), command.begin(), command.end());
    const auto r = run_apsis(args);
    EXPECT_EQ(r.exit_code, kExitUnavailable) << describe(r);
    EXPECT_EQ(r.err.rfind("apsis: UNAVAILABLE: cannot reach the Apsis server at " + address, 0), 0u)
        << r.err;
    EXPECT_EQ(lines_of(r.err).size(), 1u) << r.err;
  }
}

// Scale-out on loopback: three servers behind one comma-separated --server list; one sweep
// through the round-robin channel; every server computed part of it.
TEST(ScaleOutTest, SweepThroughRoundRobinListIsSpreadOverEveryServer) {
  const std::vector<std::string> names{"replica-a", "replica-b", "replica-c"};
  std::vector<std::unique_ptr<ServerProcess>> servers;
  std::string list;
  for (const auto& name : names) {
    servers.push_back(ServerProcess::start(APSIS_SERVER_BINARY, named_server(name)));
    list += (list.empty() ? "" : ",") + servers.back()->address();
  }
  // Round-robin places each call on the next connected server. Servers connect within a few
  // milliseconds of each other, and 48 levels of a few milliseconds each keep the sweep going
  // for well over that, so every server must get part of it.
  constexpr int kLevelCount = 48;
  std::string levels;
  for (int i = 0; i < kLevelCount; ++i) levels += (i > 0 ? "," : "") + std::to_string(100 + i);
  const auto r = run_apsis({"--server", list, "--timeout", "300", "--format", "json", "sweep",
                            "--thrust-levels", levels});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const auto lines = lines_of(r.out);
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(kLevelCount)) << r.out;
  std::set<std::string> served_by;
  std::set<int> indices;
  for (const auto& line : lines) {
    v1::SweepThrustLevelsResponse level;
    ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(line, &level).ok()) << line;
    served_by.insert(level.plan().served_by());
    indices.insert(level.level_index());
  }
  EXPECT_EQ(served_by, std::set<std::string>(names.begin(), names.end())) << r.out;
  EXPECT_EQ(indices.size(), static_cast<std::size_t>(kLevelCount)) << "every level exactly once";
  for (auto& server : servers) EXPECT_EQ(server->stop(), 0) << server->log();
}

TEST(ScaleOutTest, SpreadSweepSkipsAListedServerThatIsDown) {
  std::vector<std::unique_ptr<ServerProcess>> servers;
  std::string list = "127.0.0.1:" + std::to_string(unused_loopback_port());
  for (const char* name : {"replica-a", "replica-b"}) {
    servers.push_back(ServerProcess::start(APSIS_SERVER_BINARY, named_server(name)));
    list += "," + servers.back()->address();
  }
  const auto r = run_apsis({"--server", list, "--timeout", "300", "--format", "csv", "sweep",
                            "--thrust-levels", "1000,100,10,1"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  EXPECT_EQ(lines_of(r.out).size(), 5u) << r.out;
}

TEST(UnreachableServerTest, SpreadSweepOverUnreachableServersSaysSo) {
  const std::string list = "127.0.0.1:" + std::to_string(unused_loopback_port()) +
                           ",127.0.0.1:" + std::to_string(unused_loopback_port());
  const auto r = run_apsis({"--server", list, "--timeout", "20", "sweep"});
  EXPECT_EQ(r.exit_code, kExitUnavailable) << describe(r);
  EXPECT_EQ(r.err.rfind("apsis: UNAVAILABLE: cannot reach the Apsis server at " + list, 0), 0u)
      << r.err;
}

TEST(ScaleOutTest, TableOfASpreadSweepIsInLevelOrderAndNamesEveryServer) {
  std::vector<std::unique_ptr<ServerProcess>> servers;
  std::string list;
  for (const char* name : {"replica-a", "replica-b"}) {
    servers.push_back(ServerProcess::start(APSIS_SERVER_BINARY, named_server(name)));
    list += (list.empty() ? "" : ",") + servers.back()->address();
  }
  // Levels arrive in completion order over two servers; the table is in request order.
  constexpr int kLevelCount = 32;
  std::string levels;
  for (int i = 0; i < kLevelCount; ++i) levels += (i > 0 ? "," : "") + std::to_string(200 - i);
  const auto r =
      run_apsis({"--server", list, "--timeout", "300", "sweep", "--thrust-levels", levels});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const auto rows = lines_of(r.out);
  ASSERT_GE(rows.size(), static_cast<std::size_t>(kLevelCount + 3)) << r.out;
  for (int i = 0; i < kLevelCount; ++i) {
    EXPECT_EQ(rows[2 + i].rfind(std::to_string(200 - i) + " ", 0), 0u) << r.out;
  }
  EXPECT_EQ(rows[2 + kLevelCount].rfind("3 Impulse Approx.", 0), 0u) << r.out;
  EXPECT_NE(r.out.find("replica-a ("), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("replica-b ("), std::string::npos) << r.out;
}

}  // namespace
}  // namespace apsis::client::testing
