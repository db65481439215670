#include "apsis/server/server.hpp"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server_builder.h>

#include <mutex>
#include <stdexcept>

#include "grpc/health/v1/health.pb.h"

namespace apsis::server {
namespace {

void install_global_plugins() {
  static std::once_flag once;
  std::call_once(once, [] {
    grpc::EnableDefaultHealthCheckService(true);
    grpc::reflection::InitProtoReflectionServerBuilderPlugin();
    // gRPC's built-in health service does not register grpc.health.v1's descriptors; touching
    // our generated copy links it in, so reflection clients can describe the health service.
    (void)grpc::health::v1::HealthCheckRequest::descriptor();
  });
}

// The host part of HOST:PORT ("[::1]:0" -> "[::1]").
std::string host_of(const std::string& address) {
  const auto colon = address.rfind(':');
  return colon == std::string::npos ? address : address.substr(0, colon);
}

}  // namespace

std::unique_ptr<ApsisServer> ApsisServer::start(ServerConfig config) {
  install_global_plugins();
  std::unique_ptr<ApsisServer> self(new ApsisServer());
  self->config_ = std::move(config);
  self->service_ = std::make_unique<TransferPlannerServiceImpl>(self->config_.service);
  self->host_ = host_of(self->config_.listen_address);

  grpc::ServerBuilder builder;
  builder.AddListeningPort(self->config_.listen_address, grpc::InsecureServerCredentials(),
                           &self->port_);
  builder.RegisterService(self->service_.get());
  self->server_ = builder.BuildAndStart();
  if (self->server_ == nullptr || self->port_ == 0) {
    throw std::runtime_error("cannot listen on " + self->config_.listen_address);
  }
  if (auto* health = self->server_->GetHealthCheckService()) {
    health->SetServingStatus(true);
    health->SetServingStatus(v1::TransferPlannerService::service_full_name(), true);
  }
  return self;
}

ApsisServer::~ApsisServer() { shutdown(std::chrono::milliseconds(0)); }

std::string ApsisServer::address() const {
  const std::string host = (host_.empty() || host_ == "0.0.0.0") ? "127.0.0.1"
                           : host_ == "[::]"                     ? "[::1]"
                                                                 : host_;
  return host + ":" + std::to_string(port_);
}

void ApsisServer::shutdown(std::chrono::milliseconds grace) {
  std::lock_guard lock(shutdown_mutex_);
  if (shut_down_ || server_ == nullptr) return;
  shut_down_ = true;
  if (auto* health = server_->GetHealthCheckService()) health->SetServingStatus(false);
  server_->Shutdown(std::chrono::system_clock::now() + grace);
}

void ApsisServer::wait() {
  if (server_ != nullptr) server_->Wait();
}

}  // namespace apsis::server
