// make_channel(): the retry policy (UNAVAILABLE and RESOURCE_EXHAUSTED retried, nothing else),
// TLS, mutual TLS and the bearer token against a real port-0 apsis server, and the usage errors
// of inconsistent security flags. Certificates are generated with the openssl CLI.

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "apsis/client/channel.hpp"
#include "apsis/server/server.hpp"
#include "apsis/v1/transfer_planner.grpc.pb.h"

namespace apsis::client {
namespace {

namespace fs = std::filesystem;
constexpr std::chrono::seconds kEventTimeout{30};

// Answers PlanTransfer with `failures` times `code`, then OK.
class FlakyService final : public v1::TransferPlannerService::Service {
 public:
  FlakyService(grpc::StatusCode code, int failures) : code_(code), failures_(failures) {}
  grpc::Status PlanTransfer(grpc::ServerContext*, const v1::PlanTransferRequest*,
                            v1::PlanTransferResponse*) override {
    return calls_.fetch_add(1) < failures_ ? grpc::Status(code_, "flaky") : grpc::Status::OK;
  }
  int calls() const { return calls_.load(); }

 private:
  const grpc::StatusCode code_;
  const int failures_;
  std::atomic<int> calls_{0};
};

struct FlakyServer {
  FlakyServer(grpc::StatusCode code, int failures) : service(code, failures) {
    grpc::ServerBuilder builder;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(&service);
    server = builder.BuildAndStart();
  }
  grpc::Status plan() {
    auto stub = v1::TransferPlannerService::NewStub(
        make_channel(parse_server("127.0.0.1:" + std::to_string(port))));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + kEventTimeout);
    v1::PlanTransferResponse response;
    return stub->PlanTransfer(&context, v1::PlanTransferRequest(), &response);
  }
  FlakyService service;
  int port = 0;
  std::unique_ptr<grpc::Server> server;
};

TEST(ChannelRetry, ResourceExhaustedAndUnavailableAreRetried) {
  for (const auto code : {grpc::StatusCode::RESOURCE_EXHAUSTED, grpc::StatusCode::UNAVAILABLE}) {
    FlakyServer server(code, 2);
    EXPECT_TRUE(server.plan().ok());
    EXPECT_EQ(server.service.calls(), 3);
  }
}

TEST(ChannelRetry, AttemptsAreBoundedAndOtherCodesAreNotRetried) {
  FlakyServer busy(grpc::StatusCode::RESOURCE_EXHAUSTED, 1000);
  EXPECT_EQ(busy.plan().error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(busy.service.calls(), kMaxAttempts);

  FlakyServer invalid(grpc::StatusCode::INVALID_ARGUMENT, 1000);
  EXPECT_EQ(invalid.plan().error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(invalid.service.calls(), 1);
}

class Certificates {
 public:
  Certificates() {
    dir_ = fs::temp_directory_path() / ("apsis-client-tls-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    const std::string key = "-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes";
    const std::string script =
        "cd '" + dir_.string() + "' && " + "openssl req -x509 " + key +
        " -keyout ca.key -out ca.pem -days 2 -subj /CN=apsis-ca && " + "openssl req " + key +
        " -keyout server.key -out server.csr -subj /CN=localhost && " +
        "printf 'subjectAltName=IP:127.0.0.1,DNS:localhost\\n' > server.ext && " +
        "openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 2 "
        "-extfile server.ext -out server.pem && " +
        "openssl req " + key + " -keyout client.key -out client.csr -subj /CN=client && " +
        "openssl x509 -req -in client.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 2 "
        "-out client.pem && printf 'the-token\\n' > token && printf 'other\\n' > wrong-token";
    ok_ = std::system(
              ("(" + script + ") > '" + (dir_ / "openssl.log").string() + "' 2>&1").c_str()) == 0;
  }
  ~Certificates() {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  bool ok() const { return ok_; }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

 private:
  fs::path dir_;
  bool ok_ = false;
};

grpc::Status health_and_plan(const std::string& address, const ChannelSecurity& security) {
  auto stub = v1::TransferPlannerService::NewStub(make_channel(parse_server(address), security));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + kEventTimeout);
  v1::PlanTransferRequest request;
  request.set_thrust_to_mass_n_per_kg(0.1);
  v1::PlanTransferResponse response;
  return stub->PlanTransfer(&context, request, &response);
}

TEST(ChannelTls, MutualTlsWithTokenThroughMakeChannel) {
  const Certificates certs;
  ASSERT_TRUE(certs.ok());
  server::ServerConfig config;
  config.listen_address = "127.0.0.1:0";
  config.service.planner = [](const TransferRequest&,
                              const CancelCheck&) -> Expected<TransferPlan> {
    return TransferPlan{};
  };
  config.tls = {certs.path("server.pem"), certs.path("server.key"), certs.path("ca.pem")};
  config.auth_token_file = certs.path("token");
  auto server = server::ApsisServer::start(std::move(config));

  ChannelSecurity good{certs.path("ca.pem"), certs.path("client.pem"), certs.path("client.key"),
                       certs.path("token")};
  const grpc::Status ok = health_and_plan(server->address(), good);
  EXPECT_NE(ok.error_code(), grpc::StatusCode::UNAUTHENTICATED) << ok.error_message();
  EXPECT_NE(ok.error_code(), grpc::StatusCode::UNAVAILABLE) << ok.error_message();

  ChannelSecurity wrong_token = good;
  wrong_token.token_file = certs.path("wrong-token");
  EXPECT_EQ(health_and_plan(server->address(), wrong_token).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  ChannelSecurity no_token = good;
  no_token.token_file.clear();
  EXPECT_EQ(health_and_plan(server->address(), no_token).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  ChannelSecurity no_client_cert = good;
  no_client_cert.cert_file.clear();
  no_client_cert.key_file.clear();
  EXPECT_EQ(health_and_plan(server->address(), no_client_cert).error_code(),
            grpc::StatusCode::UNAVAILABLE);
}

TEST(ChannelTls, InconsistentFlagsAreUsageErrors) {
  const auto target = parse_server("127.0.0.1:1");
  EXPECT_THROW(make_channel(target, ChannelSecurity{"", "", "", "/some/token"}), UsageError);
  EXPECT_THROW(make_channel(target, ChannelSecurity{"", "/c.pem", "", ""}), UsageError);
  EXPECT_THROW(make_channel(target, ChannelSecurity{"/nonexistent/ca.pem", "", "", ""}),
               UsageError);
}

}  // namespace
}  // namespace apsis::client
