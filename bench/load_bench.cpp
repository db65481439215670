// Capacity of one server under concurrent clients: a real port-0 server in this process (the
// real planner, default --max-concurrent 4), and 1, 8, 64 or 256 clients, each on its own
// connection with the CLI's retry policy (RESOURCE_EXHAUSTED and UNAVAILABLE retried with
// backoff, apsis::client::service_config_json()), each making PlanTransfer calls back to back
// at 1 N/kg (the paper's orbits, about 1 ms of planning).
//
//   apsis_load_bench [--benchmark_filter=...]
//
// Counters per client count: calls_per_s (answered OK per second of wall time), p50_ms and
// p99_ms (latency of a call, retries included), failed (calls whose last attempt still failed),
// busy_attempts (attempts the server answered RESOURCE_EXHAUSTED, from its metrics).

#include <benchmark/benchmark.h>
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include "apsis/client/channel.hpp"
#include "apsis/server/server.hpp"
#include "apsis/v1/transfer_planner.grpc.pb.h"

namespace {

using Clock = std::chrono::steady_clock;

// Calls in all per run, shared out over the clients (at least kMinCallsPerClient each).
constexpr int kCallsPerRun = 1024;
constexpr int kMinCallsPerClient = 4;
constexpr auto kCallDeadline = std::chrono::seconds(60);

// A channel of its own (own subchannel pool: its own TCP connection, as a separate client
// process would have) with the CLI's service config and retries.
std::shared_ptr<grpc::Channel> client_channel(const std::string& address) {
  grpc::ChannelArguments args;
  args.SetServiceConfigJSON(apsis::client::service_config_json());
  args.SetInt(GRPC_ARG_SERVICE_CONFIG_DISABLE_RESOLUTION, 1);
  args.SetInt(GRPC_ARG_ENABLE_RETRIES, 1);
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args);
}

double percentile_ms(std::vector<double> latencies_ms, double fraction) {
  if (latencies_ms.empty()) return 0.0;
  std::sort(latencies_ms.begin(), latencies_ms.end());
  const auto index = static_cast<std::size_t>(fraction * static_cast<double>(latencies_ms.size() - 1));
  return latencies_ms[index];
}

void BM_ConcurrentClients(benchmark::State& state) {
  const int clients = static_cast<int>(state.range(0));
  const int calls_per_client = std::max(kMinCallsPerClient, kCallsPerRun / clients);
  apsis::server::ServerConfig config;
  config.listen_address = "127.0.0.1:0";
  config.metrics_listen_address = "";
  auto server = apsis::server::ApsisServer::start(config);
  std::vector<std::unique_ptr<apsis::v1::TransferPlannerService::Stub>> stubs;
  for (int c = 0; c < clients; ++c) {
    stubs.push_back(apsis::v1::TransferPlannerService::NewStub(client_channel(server->address())));
  }
  apsis::v1::PlanTransferRequest request;
  request.set_thrust_to_mass_n_per_kg(1.0);

  for (auto _ : state) {
    const double busy_before = server->busy_rejections();
    std::vector<std::vector<double>> latencies(static_cast<std::size_t>(clients));
    std::atomic<int> ok{0};
    std::atomic<int> failed{0};
    const auto start = Clock::now();
    std::vector<std::thread> threads;
    for (int c = 0; c < clients; ++c) {
      threads.emplace_back([&, c] {
        for (int i = 0; i < calls_per_client; ++i) {
          grpc::ClientContext context;
          context.set_deadline(std::chrono::system_clock::now() + kCallDeadline);
          apsis::v1::PlanTransferResponse response;
          const auto t0 = Clock::now();
          const grpc::Status status = stubs[static_cast<std::size_t>(c)]->PlanTransfer(
              &context, request, &response);
          latencies[static_cast<std::size_t>(c)].push_back(
              std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
          (status.ok() ? ok : failed).fetch_add(1);
        }
      });
    }
    for (std::thread& t : threads) t.join();
    const double wall_s = std::chrono::duration<double>(Clock::now() - start).count();
    std::vector<double> all;
    for (const auto& l : latencies) all.insert(all.end(), l.begin(), l.end());
    state.SetIterationTime(wall_s);
    state.counters["calls_per_s"] = ok.load() / wall_s;
    state.counters["p50_ms"] = percentile_ms(all, 0.50);
    state.counters["p99_ms"] = percentile_ms(all, 0.99);
    state.counters["failed"] = failed.load();
    state.counters["busy_attempts"] = server->busy_rejections() - busy_before;
    state.counters["calls"] = static_cast<double>(all.size());
  }
  server->shutdown(std::chrono::milliseconds(0));
}

BENCHMARK(BM_ConcurrentClients)
    ->Arg(1)
    ->Arg(8)
    ->Arg(64)
    ->Arg(256)
    ->Iterations(1)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
