// Memory of StreamTrajectory against the length of the history, through a real port-0 server
// in this process: for each history step, the samples streamed, the bytes on the wire, and the
// peak resident memory of this process (server and client) while the stream ran, reset before
// each stream (/proc/self/clear_refs 5 resets VmHWM), against what holding the history would
// cost (samples x sizeof(HistorySample), before any encoding).
//
//   apsis_stream_memory_bench [--steps-s S1,S2,...] [--chunk N]
//
// The transfer: an Ariane GTO (250 x 35786 km, 6 deg) to GEO at 1e-4 N/kg, minimum time
// (averaged, ~237 days). Not a timed test: the figures are bytes and sample counts (the time
// printed is for orientation only).

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "apsis/server/server.hpp"
#include "apsis/transfer.hpp"
#include "apsis/v1/transfer_planner.grpc.pb.h"

namespace {

// A field of /proc/self/status in KiB ("VmHWM", "VmRSS"); 0 when absent.
long status_kib(const std::string& field) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind(field + ":", 0) == 0) return std::atol(line.c_str() + field.size() + 1);
  }
  return 0;
}

// Resets VmHWM to the current RSS (Linux ≥ 4.0); false where the kernel refuses.
bool reset_peak_rss() {
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
  clear.flush();
  return static_cast<bool>(clear);
}

double mib(double kib) { return kib / 1024.0; }

std::vector<double> parse_list(const std::string& text) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::atof(item.c_str()));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> steps_s = {80.0, 40.0, 20.0, 10.0};
  int chunk = 1024;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--steps-s") {
      steps_s = parse_list(argv[i + 1]);
    } else if (flag == "--chunk") {
      chunk = std::atoi(argv[i + 1]);
    } else {
      std::fprintf(stderr, "unknown flag %s\n", argv[i]);
      return 2;
    }
  }
  apsis::server::ServerConfig config;
  config.listen_address = "127.0.0.1:0";
  auto server = apsis::server::ApsisServer::start(std::move(config));
  auto channel = grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials());
  auto stub = apsis::v1::TransferPlannerService::NewStub(channel);

  std::printf("%10s %10s %12s %14s %16s %16s %8s\n", "step_s", "samples", "wire_MB",
              "held_whole_MiB", "peak_rss_MiB", "peak_growth_MiB", "time_s");
  int failures = 0;
  for (const double step_s : steps_s) {
    apsis::v1::StreamTrajectoryRequest request;
    apsis::v1::PlanTransferRequest& transfer = *request.mutable_transfer();
    apsis::v1::EllipticalOrbit& gto = *transfer.mutable_initial_elliptical_orbit();
    gto.set_perigee_radius_km(6628.137);
    gto.set_apogee_radius_km(42164.137);
    gto.set_inclination_deg(6.0);
    gto.set_argument_of_perigee_deg(180.0);
    transfer.mutable_target_orbit()->set_radius_km(42164.0);
    transfer.set_strategy(apsis::v1::STRATEGY_MINIMUM_TIME);
    transfer.set_thrust_to_mass_n_per_kg(1e-4);
    transfer.set_specific_impulse_s(1500.0);
    transfer.set_final_eccentricity_tolerance(1e-3);
    transfer.set_history_step_s(step_s);
    request.set_max_samples_per_chunk(chunk);

    const long rss_before_kib = status_kib("VmRSS");
    const bool reset = reset_peak_rss();
    const auto start = std::chrono::steady_clock::now();
    grpc::ClientContext context;
    auto reader = stub->StreamTrajectory(&context, request);
    apsis::v1::StreamTrajectoryResponse response;
    long long samples = 0;
    double wire_bytes = 0.0;
    while (reader->Read(&response)) {
      samples += response.samples_size();
      wire_bytes += static_cast<double>(response.ByteSizeLong());
    }
    const grpc::Status status = reader->Finish();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const long peak_kib = reset ? status_kib("VmHWM") : 0;
    if (!status.ok()) {
      std::fprintf(stderr, "step %g s: %s\n", step_s, status.error_message().c_str());
      ++failures;
      continue;
    }
    const double held_whole_mib = static_cast<double>(samples) *
                                  static_cast<double>(sizeof(apsis::HistorySample)) / 1048576.0;
    std::printf("%10g %10lld %12.1f %14.1f %16.1f %16.1f %8.2f\n", step_s, samples,
                wire_bytes / 1e6, held_whole_mib, mib(static_cast<double>(peak_kib)),
                mib(static_cast<double>(peak_kib - rss_before_kib)), seconds);
  }
  server->shutdown(std::chrono::milliseconds(0));
  return failures == 0 ? 0 : 1;
}
