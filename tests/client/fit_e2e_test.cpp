// End-to-end `apsis fit`: the real apsis-server on a free loopback port and the real `apsis`
// binary; the SVG it writes is parsed by python3's xml.etree.

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "apsis/v1/transfer_planner.pb.h"
#include "process.hpp"

namespace apsis::client::testing {
namespace {

namespace v1 = apsis::v1;

// Exit code of an INVALID_ARGUMENT (client/include/apsis/client/exit_code.hpp).
constexpr int kExitInvalidArgument = 3;
// The paper's plane-change count: the plane change is the shortest phase to fit and replay.
constexpr const char* kPlaneChangeCount = "81";

std::string describe(const ProcessResult& r) {
  return "exit " + std::to_string(r.exit_code) + (r.timed_out ? " (timed out)" : "") +
         "\n--- stdout\n" + r.out + "\n--- stderr\n" + r.err;
}

class FitAgainstServerTest : public ::testing::Test {
 protected:
  void SetUp() override { server_ = ServerProcess::start(APSIS_SERVER_BINARY); }
  void TearDown() override {
    if (HasFailure()) std::cerr << "server log:\n" << server_->log();
  }
  ProcessResult apsis(std::vector<std::string> args) {
    args.insert(args.begin(), {APSIS_CLIENT_BINARY, "--server", server_->address()});
    RunOptions options;
    options.unset_env.push_back("APSIS_SERVER");
    return run_process(args, options);
  }
  std::unique_ptr<ServerProcess> server_;
};

v1::FitControlHistoryResponse parse_json(const std::string& json) {
  v1::FitControlHistoryResponse response;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &response);
  EXPECT_TRUE(status.ok()) << status.ToString() << "\n" << json;
  return response;
}

TEST_F(FitAgainstServerTest, JsonHasFitsWithTheIssuesFieldNames) {
  const auto r = apsis({"fit", "--thrust-to-mass", "1", "--phase", "plane-change", "--basis",
                        "fourier", "--coefficients", kPlaneChangeCount, "--format", "json"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  for (const char* name : {"\"fits\"", "\"phase\"", "\"coefficients\"", "\"max_residual\"",
                           "\"rms_residual\"", "\"condition_number\""}) {
    EXPECT_NE(r.out.find(name), std::string::npos) << name << " in " << r.out;
  }
  const v1::FitControlHistoryResponse response = parse_json(r.out);
  ASSERT_GE(response.fits_size(), 1);
  for (const v1::ArcFit& f : response.fits()) {
    EXPECT_EQ(f.phase(), v1::PHASE_PLANE_CHANGE);
    EXPECT_EQ(f.coefficients_size(), 81);
  }
  EXPECT_FALSE(response.has_replay());
}

TEST_F(FitAgainstServerTest, ReplayJsonHasTheDeviations) {
  const auto r =
      apsis({"fit", "--thrust-to-mass", "1", "--phase", "plane-change", "--basis", "fourier",
             "--coefficients", kPlaneChangeCount, "--replay", "--format", "json"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  for (const char* name :
       {"\"replay\"", "\"final_semi_major_axis_error_km\"", "\"final_eccentricity_error\"",
        "\"final_inclination_error_deg\"", "\"delta_v_error_mps\""}) {
    EXPECT_NE(r.out.find(name), std::string::npos) << name << " in " << r.out;
  }
  EXPECT_TRUE(parse_json(r.out).has_replay());
}

TEST_F(FitAgainstServerTest, PlotIsXmlWithOnePanelPairPerArc) {
  TempDir dir;
  const std::string svg = (dir.path() / "fit.svg").string();
  const auto r =
      apsis({"fit", "--thrust-to-mass", "1", "--phase", "plane-change", "--basis", "fourier",
             "--coefficients", kPlaneChangeCount, "--plot", svg, "--format", "json"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const v1::FitControlHistoryResponse response = parse_json(r.out);
  ASSERT_GE(response.fits_size(), 1);
  for (const v1::ArcFit& f : response.fits()) {
    EXPECT_EQ(f.samples_size(), 0) << "the samples are for the plot only";
  }
  const std::string script =
      "import sys, xml.etree.ElementTree as ET\n"
      "root = ET.parse(sys.argv[1]).getroot()\n"
      "ns = '{http://www.w3.org/2000/svg}'\n"
      "assert root.tag == ns + 'svg', root.tag\n"
      "pairs = [g for g in root.iter(ns + 'g') if g.get('class') == 'panel-pair']\n"
      "for p in pairs:\n"
      "    kinds = [g.get('class') for g in p.findall(ns + 'g')]\n"
      "    assert kinds == ['panel history', 'panel residual'], kinds\n"
      "print(len(pairs))\n";
  const auto parsed = run_process({APSIS_PYTHON3, "-c", script, svg});
  ASSERT_EQ(parsed.exit_code, 0) << describe(parsed);
  EXPECT_EQ(std::stoi(parsed.out), response.fits_size());
}

TEST_F(FitAgainstServerTest, PerturbedReplayHasBothLandingsAndExportsTheGuidanceSet) {
  const std::string path = ::testing::TempDir() + "/apsis_fit_guidance.json";
  const auto r = apsis({"fit",
                        "--thrust-to-mass",
                        "1",
                        "--phase",
                        "all",
                        "--basis",
                        "fourier",
                        "--max-residual",
                        "1e-4",
                        "--replay",
                        "--thrust-error-percent",
                        "-2",
                        "--isp-error-percent",
                        "2",
                        "--position-error-km",
                        "1",
                        "--velocity-error-mps",
                        "1",
                        "--export",
                        path,
                        "--format",
                        "json"});
  ASSERT_EQ(r.exit_code, 0) << describe(r);
  const v1::FitControlHistoryResponse response = parse_json(r.out);
  EXPECT_TRUE(response.has_replay());
  ASSERT_TRUE(response.has_tracked_replay());
  EXPECT_LT(std::abs(response.tracked_replay().final_inclination_error_deg()), 0.01);
  EXPECT_TRUE(response.guidance_set_json().empty());  // written to the file, not printed
  const char* script =
      "import json, sys\n"
      "d = json.load(open(sys.argv[1]))\n"
      "assert d['format'] == 'apsis-guidance-set', d['format']\n"
      "for a in d['arcs']:\n"
      "    assert a['basis'] == 'fourier' and a['period_s'] > 0 and a['t1_s'] > a['t0_s']\n"
      "    law = {'first-burn': 'eccentricity-yaw', 'plane-change': 'inclination-pitch',\n"
      "           'recircularization': 'eccentricity-yaw-holding-apogee',\n"
      "           'trim': 'eccentricity-yaw-holding-apogee'}[a['phase']]\n"
      "    assert a['law'] == law, (a['phase'], a['law'])\n"
      "print(len(d['arcs']))\n";
  const auto parsed = run_process({APSIS_PYTHON3, "-c", script, path});
  ASSERT_EQ(parsed.exit_code, 0) << describe(parsed);
  EXPECT_EQ(std::stoi(parsed.out), response.fits_size());
}

TEST_F(FitAgainstServerTest, SmallestUplinkIsInTheJsonAndTheTable) {
  const std::vector<std::string> args = {"fit",          "--thrust-to-mass", "1",
                                         "--phase",      "plane-change",     "--basis",
                                         "fourier",      "--coefficients",   kPlaneChangeCount,
                                         "--smallest-uplink"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> all = args;
    all.insert(all.end(), extra.begin(), extra.end());
    return all;
  };
  const auto json = apsis(with({"--format", "json"}));
  ASSERT_EQ(json.exit_code, 0) << describe(json);
  for (const char* name : {"\"smallest_uplink\"", "\"compression_ratio\"", "\"guided_flights\"",
                           "\"lands\""}) {
    EXPECT_NE(json.out.find(name), std::string::npos) << name << " in " << json.out;
  }
  const v1::FitControlHistoryResponse response = parse_json(json.out);
  ASSERT_EQ(response.smallest_uplink_size(), response.fits_size());
  for (const v1::UplinkArc& u : response.smallest_uplink()) {
    EXPECT_EQ(u.phase(), v1::PHASE_PLANE_CHANGE);
    EXPECT_TRUE(u.lands());
    EXPECT_LE(u.coefficients(), 81);
  }
  const auto table = apsis(with({}));
  ASSERT_EQ(table.exit_code, 0) << describe(table);
  EXPECT_NE(table.out.find("smallest uplink"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("plane change"), std::string::npos) << table.out;
}

TEST_F(FitAgainstServerTest, SmallestUplinkOfALineNamesTheField) {
  const auto r = apsis({"fit", "--thrust-to-mass", "1", "--phase", "plane-change", "--basis",
                        "line", "--coefficients", "2", "--smallest-uplink"});
  EXPECT_EQ(r.exit_code, kExitInvalidArgument) << describe(r);
  EXPECT_NE(r.err.find("find_smallest_uplink"), std::string::npos) << r.err;
}

TEST_F(FitAgainstServerTest, PerturbationOutOfRangeOrWithoutReplayNamesTheFlag) {
  auto r = apsis({"fit", "--thrust-to-mass", "1", "--phase", "all", "--basis", "fourier",
                  "--coefficients", "81", "--replay", "--velocity-error-mps", "150"});
  EXPECT_NE(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.err.find("--velocity-error-mps"), std::string::npos) << r.err;
  r = apsis({"fit", "--thrust-to-mass", "1", "--phase", "all", "--basis", "fourier",
             "--coefficients", "81", "--thrust-error-percent", "-2"});
  EXPECT_NE(r.exit_code, 0) << describe(r);
  EXPECT_NE(r.err.find("--thrust-error-percent"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--replay"), std::string::npos) << r.err;
}

TEST_F(FitAgainstServerTest, BadCountIsRejectedNamingTheField) {
  const auto r = apsis({"fit", "--thrust-to-mass", "1", "--phase", "all", "--basis", "fourier",
                        "--coefficients", "80"});
  EXPECT_EQ(r.exit_code, kExitInvalidArgument) << describe(r);
  EXPECT_NE(r.err.find("coefficients"), std::string::npos) << r.err;
}

TEST_F(FitAgainstServerTest, BadToleranceIsRejectedNamingTheField) {
  const auto r = apsis({"fit", "--thrust-to-mass", "1", "--phase", "all", "--basis", "line",
                        "--max-residual", "-1"});
  EXPECT_EQ(r.exit_code, kExitInvalidArgument) << describe(r);
  EXPECT_NE(r.err.find("max_residual"), std::string::npos) << r.err;
}

TEST_F(FitAgainstServerTest, BadTransferInputIsNamedWithItsDottedPath) {
  const auto r = apsis({"fit", "--thrust-to-mass", "1", "--phase", "all", "--basis", "fourier",
                        "--coefficients", "81", "--initial-radius-km", "10"});
  EXPECT_EQ(r.exit_code, kExitInvalidArgument) << describe(r);
  EXPECT_NE(r.err.find("transfer.initial_orbit.radius_km"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace apsis::client::testing
