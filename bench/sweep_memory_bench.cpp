// Memory of a sweep whose client reads slowly, through a real port-0 server in this process:
// peak RSS and the most finished levels the server held, with the flow-control bound
// (--max-held-levels, default the service's) and without it (--max-held-levels 64).
//
//   apsis_sweep_memory_bench [--max-held-levels N] [--levels L] [--thrust-to-mass T]
//                            [--history-step-s S] [--read-interval-ms M]
//
// The client reads one level, then waits M ms before the next. Not a timed test: the figures
// are bytes (RSS of this process: server and client) and level counts.
//
// Measured (2 shared cores; 64 levels at 0.1 N/kg, history every 4 s: 4.0 MB per level
// message; --read-interval-ms 300):
//   --max-held-levels 4 (the default): at most 4 finished levels held, RSS +126 MiB
//   --max-held-levels 64 (no bound):     50 finished levels held,       RSS +317 MiB
// The bounded figure does not grow with the number of levels; the unbounded one does.

#include <grpcpp/grpcpp.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "apsis/server/server.hpp"
#include "apsis/v1/transfer_planner.grpc.pb.h"

namespace {

long peak_rss_kib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

long current_rss_kib() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return 0;
  long pages = 0;
  long resident = 0;
  if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
  std::fclose(f);
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

double mib(long kib) { return static_cast<double>(kib) / 1024.0; }

}  // namespace

int main(int argc, char** argv) {
  int max_held = apsis::server::kDefaultSweepMaxHeldLevels;
  int levels = 64;
  double thrust_to_mass = 0.1;
  double history_step_s = 20.0;
  int read_interval_ms = 100;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    const char* value = argv[i + 1];
    if (flag == "--max-held-levels") max_held = std::atoi(value);
    else if (flag == "--levels") levels = std::atoi(value);
    else if (flag == "--thrust-to-mass") thrust_to_mass = std::atof(value);
    else if (flag == "--history-step-s") history_step_s = std::atof(value);
    else if (flag == "--read-interval-ms") read_interval_ms = std::atoi(value);
    else {
      std::fprintf(stderr, "unknown flag %s\n", argv[i]);
      return 2;
    }
  }
  apsis::server::ServerConfig config;
  config.listen_address = "127.0.0.1:0";
  config.service.sweep_threads = 2;
  config.service.sweep_max_held_levels = max_held;
  auto work = config.service.work;
  auto server = apsis::server::ApsisServer::start(std::move(config));
  auto channel = grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials());
  auto stub = apsis::v1::TransferPlannerService::NewStub(channel);

  apsis::v1::SweepThrustLevelsRequest request;
  for (int i = 0; i < levels; ++i) request.add_thrust_to_mass_n_per_kg(thrust_to_mass);
  request.set_history_step_s(history_step_s);
  const long rss_before = current_rss_kib();
  grpc::ClientContext context;
  auto reader = stub->SweepThrustLevels(&context, request);
  apsis::v1::SweepThrustLevelsResponse response;
  int received = 0;
  std::size_t level_bytes = 0;
  long max_rss_during = rss_before;
  while (reader->Read(&response)) {
    ++received;
    level_bytes = response.ByteSizeLong();
    max_rss_during = std::max(max_rss_during, current_rss_kib());
    std::this_thread::sleep_for(std::chrono::milliseconds(read_interval_ms));
  }
  const grpc::Status status = reader->Finish();
  const auto sweep = work->sweep();
  std::printf(
      "max_held_levels=%d levels=%d T/m0=%g N/kg history_step_s=%g read_interval_ms=%d\n"
      "status=%d received=%d level_message_bytes=%zu (%.1f MB)\n"
      "server max finished levels held=%d\n"
      "rss before sweep=%.1f MiB, max rss during sweep=%.1f MiB (+%.1f MiB), peak rss=%.1f MiB\n",
      max_held, levels, thrust_to_mass, history_step_s, read_interval_ms,
      static_cast<int>(status.error_code()), received, level_bytes,
      static_cast<double>(level_bytes) / 1e6, sweep.max_levels_held, mib(rss_before),
      mib(max_rss_during), mib(max_rss_during - rss_before), mib(peak_rss_kib()));
  server->shutdown(std::chrono::milliseconds(0));
  return status.ok() ? 0 : 1;
}
