#include "apsis/server/server.hpp"

#include <grpc/grpc.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/impl/server_builder_option.h>
#include <grpcpp/resource_quota.h>
#include <grpcpp/security/auth_metadata_processor.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/server_builder.h>
#include <grpcpp/support/server_interceptor.h>

#include <algorithm>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <google/protobuf/descriptor.h>

#include "apsis/server/status.hpp"
#include "call.hpp"
#include "grpc/health/v1/health.pb.h"

namespace apsis::server {
namespace {

// After a drain, how long the connections are kept open (within the grace) before shutdown
// returns and the process may exit. A call that finished in the drain has handed its last
// frames to the transport, not had them read by its client, and closing the connection with
// the client's own frames unread resets it: measured in deploy/container-test.sh's drain, a
// sweep whose OK status was sent 4 ms before the server exited reached its client as UNAVAILABLE
// ("Broken pipe") after 2 of its 64 rows; with this linger the same step received all 64 (the
// server stopped 502 ms after the sweep's OK). Not reproduced on demand: the race is rare.
constexpr std::chrono::milliseconds kDrainLinger{500};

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

// Reflection on or off per server. Linking grpc++_reflection registers its plugin for every
// builder (a static initializer); this option removes it, or adds it when it is missing.
class ReflectionOption final : public grpc::ServerBuilderOption {
 public:
  explicit ReflectionOption(bool on) : on_(on) {}
  void UpdateArguments(grpc::ChannelArguments* /*args*/) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    auto plugin = std::make_unique<grpc::reflection::ProtoServerReflectionPlugin>();
    const std::string name = plugin->name();
    std::erase_if(*plugins, [&](const auto& p) { return p != nullptr && p->name() == name; });
    if (on_) plugins->push_back(std::move(plugin));
  }

 private:
  const bool on_;
};

std::string read_file(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in || text.str().empty()) {
    throw std::runtime_error(std::string("cannot read ") + what + " " + path);
  }
  return text.str();
}

std::string trimmed(std::string text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  const auto last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

// Constant-time comparison (no early exit on the first differing byte).
bool same_secret(std::string_view a, std::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
  }
  return diff == 0;
}

// `authorization: Bearer <token>` on every call. grpc.health.v1.Health is exempt: probes
// (kubelet, load balancers) carry no secret, and the answer reveals nothing but liveness.
class BearerTokenProcessor final : public grpc::AuthMetadataProcessor {
 public:
  explicit BearerTokenProcessor(std::string token) : expected_("Bearer " + std::move(token)) {}
  bool IsBlocking() const override { return false; }
  grpc::Status Process(const InputMetadata& metadata, grpc::AuthContext* /*context*/,
                       OutputMetadata* consumed, OutputMetadata* /*response*/) override {
    if (const auto path = metadata.find(":path"); path != metadata.end()) {
      const std::string_view method(path->second.data(), path->second.size());
      if (method.rfind("/grpc.health.v1.Health/", 0) == 0) return grpc::Status::OK;
    }
    const auto header = metadata.find("authorization");
    if (header == metadata.end()) {
      return grpc::Status(grpc::StatusCode::UNAUTHENTICATED,
                          "missing 'authorization: Bearer <token>' metadata");
    }
    if (!same_secret(std::string_view(header->second.data(), header->second.size()), expected_)) {
      return grpc::Status(grpc::StatusCode::UNAUTHENTICATED, "wrong bearer token");
    }
    consumed->insert({std::string(header->first.data(), header->first.size()),
                      std::string(header->second.data(), header->second.size())});
    return grpc::Status::OK;
  }

 private:
  const std::string expected_;
};

// What every call, of every service (the planner's, health, reflection), gets on its way in and
// out, in one place:
//  - an x-request-id: the client's usable one, or a generated one put into the call's received
//    metadata, so the handler's log line carries it; returned in the trailing metadata of every
//    call, and in the initial metadata of calls that send a response message. (Not in the
//    initial metadata of an error without messages: gRPC answers those "Trailers-Only", and a
//    client may retry only such an answer; headers would commit the call and end the retries
//    of RESOURCE_EXHAUSTED.)
//  - a request that is not a valid protobuf of its method's type (malformed, truncated) is
//    INVALID_ARGUMENT saying so, not gRPC's INTERNAL with an empty message (the handler never
//    ran; gRPC hands the interceptor a null message);
//  - every error a google.rpc.ErrorInfo (and RetryInfo when busy);
//  - the call counted in the Prometheus call families.
class CallInterceptor final : public grpc::experimental::Interceptor {
 public:
  CallInterceptor(grpc::experimental::ServerRpcInfo* info, CallMetrics* metrics,
                  const ServiceOptions* log)
      : info_(info),
        labels_(known_method_labels(info)),
        metrics_(metrics),
        log_(log),
        start_(std::chrono::steady_clock::now()) {
    if (metrics_ != nullptr) metrics_->started(labels_);
  }
  ~CallInterceptor() override {
    // A call that ended without a status from the server (the client cancelled first).
    if (!handled_) count(grpc::StatusCode::CANCELLED);
  }
  CallInterceptor(const CallInterceptor&) = delete;
  CallInterceptor& operator=(const CallInterceptor&) = delete;

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    using Hook = grpc::experimental::InterceptionHookPoints;
    if (methods->QueryInterceptionHookPoint(Hook::POST_RECV_INITIAL_METADATA)) {
      if (auto* metadata = methods->GetRecvInitialMetadata()) adopt_request_id(metadata);
    }
    if (methods->QueryInterceptionHookPoint(Hook::POST_RECV_MESSAGE) &&
        methods->GetRecvMessage() == nullptr) {
      malformed_request_ = true;
    }
    if (methods->QueryInterceptionHookPoint(Hook::PRE_SEND_INITIAL_METADATA) &&
        methods->QueryInterceptionHookPoint(Hook::PRE_SEND_MESSAGE)) {
      methods->GetSendInitialMetadata()->emplace(call::kRequestIdHeader, request_id());
    }
    if (methods->QueryInterceptionHookPoint(Hook::PRE_SEND_STATUS)) {
      grpc::Status status = methods->GetSendStatus();
      if (malformed_request_ && status.error_code() == grpc::StatusCode::INTERNAL) {
        status = malformed_request_status();
        log_malformed(status);
      }
      if (!status.ok()) status = with_error_info(status);
      methods->ModifySendStatus(status);
      methods->GetSendTrailingMetadata()->emplace(call::kRequestIdHeader, request_id());
      count(status.error_code());
    }
    methods->Proceed();
  }

 private:
  // Labels only for methods the server serves: a client cannot mint label values.
  static CallLabels known_method_labels(grpc::experimental::ServerRpcInfo* info) {
    CallLabels labels = call_labels(info->method(), info->type());
    const auto* service =
        google::protobuf::DescriptorPool::generated_pool()->FindServiceByName(labels.service);
    if (service == nullptr || service->FindMethodByName(labels.method) == nullptr) {
      labels.service = "unknown";
      labels.method = "unknown";
    }
    return labels;
  }

  // Keeps the client's usable x-request-id, or replaces it (or its absence) with a generated one
  // the handler then finds in ServerContext::client_metadata(). The map refers to the strings it
  // holds; request_id_ lives as long as the call.
  void adopt_request_id(std::multimap<grpc::string_ref, grpc::string_ref>* metadata) {
    if (auto id = call::client_request_id(*metadata)) {
      request_id_ = std::move(*id);
      return;
    }
    metadata->erase(call::kRequestIdHeader);
    request_id_ = call::new_request_id();
    metadata->emplace(call::kRequestIdHeader, request_id_);
  }
  const std::string& request_id() {
    if (request_id_.empty()) request_id_ = call::new_request_id();
    return request_id_;
  }

  grpc::Status malformed_request_status() const {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        "request: the message is not a valid protobuf encoding of " +
                            labels_.service + "/" + labels_.method +
                            "'s request (malformed or truncated)");
  }

  void log_malformed(const grpc::Status& status) const {
    if (log_ == nullptr) return;
    LogLine line("request");
    line.add("method", labels_.method)
        .add("request_id", request_id_)
        .add("peer", info_->server_context() != nullptr ? info_->server_context()->peer() : "")
        .add("duration_ms", std::chrono::duration<double, std::milli>(
                                std::chrono::steady_clock::now() - start_)
                                .count())
        .add("status", call::status_code_name(status.error_code()))
        .add("status_message", status.error_message());
    log_event(log_->logger.get(), log_->log_format, spdlog::level::warn, line);
  }

  void count(grpc::StatusCode code) {
    if (handled_) return;
    handled_ = true;
    if (metrics_ == nullptr) return;
    metrics_->handled(labels_, code,
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_)
                          .count());
  }

  grpc::experimental::ServerRpcInfo* const info_;
  const CallLabels labels_;
  CallMetrics* const metrics_;
  const ServiceOptions* const log_;
  const std::chrono::steady_clock::time_point start_;
  std::string request_id_;
  bool malformed_request_ = false;
  bool handled_ = false;
};

class CallInterceptorFactory final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  CallInterceptorFactory(CallMetrics* metrics, const ServiceOptions* log)
      : metrics_(metrics), log_(log) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override {
    return new CallInterceptor(info, metrics_, log_);
  }

 private:
  CallMetrics* const metrics_;
  const ServiceOptions* const log_;
};

std::shared_ptr<grpc::ServerCredentials> credentials(const ServerConfig& config) {
  const TlsOptions& tls = config.tls;
  const bool tls_on = !tls.cert_file.empty() || !tls.key_file.empty();
  if (!tls_on) {
    if (!tls.client_ca_file.empty()) {
      throw std::runtime_error("--tls-client-ca needs --tls-cert and --tls-key");
    }
    if (!config.auth_token_file.empty()) {
      throw std::runtime_error("--auth-token-file needs TLS (--tls-cert and --tls-key)");
    }
    return grpc::InsecureServerCredentials();
  }
  if (tls.cert_file.empty() || tls.key_file.empty()) {
    throw std::runtime_error("TLS needs both --tls-cert and --tls-key");
  }
  grpc::SslServerCredentialsOptions options(
      tls.client_ca_file.empty() ? GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE
                                 : GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  options.pem_key_cert_pairs.push_back(
      {read_file(tls.key_file, "TLS key"), read_file(tls.cert_file, "TLS certificate")});
  if (!tls.client_ca_file.empty()) {
    options.pem_root_certs = read_file(tls.client_ca_file, "TLS client CA");
  }
  auto creds = grpc::SslServerCredentials(options);
  if (!config.auth_token_file.empty()) {
    const std::string token = trimmed(read_file(config.auth_token_file, "token file"));
    if (token.empty()) throw std::runtime_error("empty token in " + config.auth_token_file);
    creds->SetAuthMetadataProcessor(std::make_shared<BearerTokenProcessor>(token));
  }
  return creds;
}

void apply_transport(const TransportOptions& t, grpc::ServerBuilder& builder) {
  const auto set = [&builder](const char* name, int value) {
    if (value > 0) builder.AddChannelArgument(name, value);
  };
  // gRPC 1.51 clones each listener per poller with SO_REUSEPORT; for port 0 the clone binds a
  // second, different (unreported) port. One socket, on the port asked for, and no other
  // process can share it.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  set(GRPC_ARG_MAX_CONCURRENT_STREAMS, t.max_concurrent_streams);
  set(GRPC_ARG_MAX_METADATA_SIZE, t.max_metadata_bytes);
  set(GRPC_ARG_KEEPALIVE_TIME_MS, t.keepalive_time_ms);
  set(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, t.keepalive_timeout_ms);
  set(GRPC_ARG_MAX_CONNECTION_IDLE_MS, t.max_connection_idle_ms);
  set(GRPC_ARG_MAX_CONNECTION_AGE_MS, t.max_connection_age_ms);
  set(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS, t.max_connection_age_grace_ms);
  if (t.max_threads > 0) {
    grpc::ResourceQuota quota("apsis-server");
    quota.SetMaxThreads(t.max_threads);
    builder.SetResourceQuota(quota);
  }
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
  self->call_metrics_ = std::make_unique<CallMetrics>();
  const TransferPlannerServiceImpl* service = self->service_.get();
  self->service_metrics_ = std::make_shared<ServiceCollectable>(
      [service] {
        return ServiceSnapshot{service->computations_in_flight(), service->computation_limit()};
      },
      service->work());
  if (!self->config_.metrics_listen_address.empty()) {
    self->metrics_endpoint_ = std::make_unique<MetricsEndpoint>(
        self->config_.metrics_listen_address,
        std::vector<std::weak_ptr<prometheus::Collectable>>{self->call_metrics_->registry(),
                                                            self->service_metrics_});
  }
  self->host_ = host_of(self->config_.listen_address);
  // gRPC reads an empty host as "every interface, IPv4 and IPv6"; bind only what was asked.
  if (self->host_.empty()) {
    throw std::runtime_error("listen address '" + self->config_.listen_address +
                             "' has no host: write 127.0.0.1:PORT, 0.0.0.0:PORT or [::]:PORT");
  }

  grpc::ServerBuilder builder;
  builder.AddListeningPort(self->config_.listen_address, credentials(self->config_), &self->port_);
  apply_transport(self->config_.transport, builder);
  builder.SetOption(std::make_unique<ReflectionOption>(self->config_.reflection));
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> interceptors;
  interceptors.push_back(
      std::make_unique<CallInterceptorFactory>(self->call_metrics_.get(), &self->config_.service));
  builder.experimental().SetInterceptorCreators(std::move(interceptors));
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
  const auto deadline = std::chrono::system_clock::now() + grace;
  server_->Shutdown(deadline);
  std::this_thread::sleep_until(std::min(deadline, std::chrono::system_clock::now() + kDrainLinger));
}

void ApsisServer::wait() {
  if (server_ != nullptr) server_->Wait();
}

}  // namespace apsis::server
