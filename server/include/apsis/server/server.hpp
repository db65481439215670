#pragma once

// A running apsis server: the planner service, the standard health service
// (grpc.health.v1.Health) and server reflection, on one listening address.

#include <grpcpp/server.h>

#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "apsis/server/metrics.hpp"
#include "apsis/server/service.hpp"

namespace apsis::server {

// HTTP/2 connection limits (gRPC channel arguments). A value <= 0 leaves gRPC's default.
struct TransportOptions {
  int max_concurrent_streams = 100;            // GRPC_ARG_MAX_CONCURRENT_STREAMS, per connection
  int max_metadata_bytes = 16 * 1024;          // GRPC_ARG_MAX_METADATA_SIZE (header list size)
  int keepalive_time_ms = 60 * 1000;           // server pings an idle-on-the-wire connection
  int keepalive_timeout_ms = 20 * 1000;        // ...and closes it when the ping is not answered
  int max_connection_idle_ms = 5 * 60 * 1000;  // close a connection without calls after this
  int max_connection_age_ms = 30 * 60 * 1000;  // GOAWAY after this (re-balances clients)
  int max_connection_age_grace_ms = 2 * 60 * 1000;  // calls in flight then get this long
  // Threads the synchronous server may use for calls, all connections together (gRPC resource
  // quota); 0 = gRPC's default (no cap). Calls past it get RESOURCE_EXHAUSTED at once. Against
  // an HTTP/2 rapid-reset burst (streams opened and reset at once, so the stream limit does not
  // apply) a cap of 512 took the growth from +428 to +309 MiB for 20,000 streams, but calls
  // right after the burst were refused while the backlog drained (bench/rapid_reset_bench.cpp):
  // a trade, so it is off by default. No setting of gRPC 1.51 bounds the burst; gRPC 1.57+ or a
  // proxy in front with the CVE-2023-44487 fix does.
  int max_threads = 0;
};

// TLS: cert and key (PEM files) turn TLS on; client_ca_file additionally requires and verifies
// a client certificate signed by that CA (mutual TLS).
struct TlsOptions {
  std::string cert_file;
  std::string key_file;
  std::string client_ca_file;
};

struct ServerConfig {
  // HOST:PORT with an explicit host; port 0 picks a free port (see ApsisServer::port()).
  std::string listen_address = "127.0.0.1:50051";
  ServiceOptions service;
  TransportOptions transport;
  TlsOptions tls;
  // A file holding a bearer token (surrounding whitespace ignored); when set, every call but
  // grpc.health.v1.Health must carry `authorization: Bearer <token>` or gets UNAUTHENTICATED.
  // Requires TLS.
  std::string auth_token_file;
  bool reflection = true;  // grpc.reflection.v1alpha
  // HOST:PORT serving Prometheus metrics over HTTP at /metrics (metrics.hpp); empty = none.
  std::string metrics_listen_address;
};

class ApsisServer {
 public:
  // Builds and starts the server. Throws std::runtime_error when it cannot listen, when the
  // listen address has no host (":0"), or when a TLS or token file cannot be read.
  static std::unique_ptr<ApsisServer> start(ServerConfig config);
  ~ApsisServer();
  ApsisServer(const ApsisServer&) = delete;
  ApsisServer& operator=(const ApsisServer&) = delete;

  // The bound port.
  int port() const { return port_; }
  // The bound metrics port; none without ServerConfig::metrics_listen_address.
  std::optional<int> metrics_port() const {
    return metrics_endpoint_ ? std::optional<int>(metrics_endpoint_->port()) : std::nullopt;
  }
  // "127.0.0.1:<port>" style address a client on this machine can dial.
  std::string address() const;
  TransferPlannerServiceImpl& service() { return *service_; }
  // Calls answered RESOURCE_EXHAUSTED so far, every method (apsis_server_rejected_total).
  double busy_rejections() const { return call_metrics_->rejected_total(); }

  // Health NOT_SERVING, refuse new calls, let calls in flight finish for up to `grace`, then
  // cancel what is left. Thread-safe, idempotent; returns when the server has stopped and, where
  // the calls finished within the grace, up to half a second later (still within it): the
  // connections stay open while clients read their calls' last frames (server.cpp).
  void shutdown(std::chrono::milliseconds grace);
  // Blocks until the server has shut down.
  void wait();

 private:
  ApsisServer() = default;
  ServerConfig config_;
  std::unique_ptr<TransferPlannerServiceImpl> service_;
  std::unique_ptr<CallMetrics> call_metrics_;
  std::shared_ptr<ServiceCollectable> service_metrics_;  // shared: the exposer holds a weak_ptr
  std::unique_ptr<MetricsEndpoint> metrics_endpoint_;
  std::unique_ptr<grpc::Server> server_;
  std::string host_;
  int port_ = 0;
  std::mutex shutdown_mutex_;
  bool shut_down_ = false;
};

}  // namespace apsis::server
