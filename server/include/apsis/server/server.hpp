#pragma once

// A running apsis server: the planner service, the standard health service
// (grpc.health.v1.Health) and server reflection, on one listening address.

#include <grpcpp/server.h>

#include <chrono>
#include <memory>
#include <mutex>
#include <string>

#include "apsis/server/service.hpp"

namespace apsis::server {

struct ServerConfig {
  // HOST:PORT; port 0 picks a free port (see ApsisServer::port()).
  std::string listen_address = "127.0.0.1:50051";
  ServiceOptions service;
};

class ApsisServer {
 public:
  // Builds and starts the server. Throws std::runtime_error when it cannot listen.
  static std::unique_ptr<ApsisServer> start(ServerConfig config);
  ~ApsisServer();
  ApsisServer(const ApsisServer&) = delete;
  ApsisServer& operator=(const ApsisServer&) = delete;

  // The bound port.
  int port() const { return port_; }
  // "127.0.0.1:<port>" style address a client on this machine can dial.
  std::string address() const;
  TransferPlannerServiceImpl& service() { return *service_; }

  // Health NOT_SERVING, refuse new calls, let calls in flight finish for up to `grace`, then
  // cancel what is left. Thread-safe, idempotent; returns when the server has stopped.
  void shutdown(std::chrono::milliseconds grace);
  // Blocks until the server has shut down.
  void wait();

 private:
  ApsisServer() = default;
  ServerConfig config_;
  std::unique_ptr<TransferPlannerServiceImpl> service_;
  std::unique_ptr<grpc::Server> server_;
  std::string host_;
  int port_ = 0;
  std::mutex shutdown_mutex_;
  bool shut_down_ = false;
};

}  // namespace apsis::server
