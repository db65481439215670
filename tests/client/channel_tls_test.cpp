// make_channel(): the retry policy (UNAVAILABLE and RESOURCE_EXHAUSTED retried, nothing else),
// TLS, mutual TLS and the bearer token against a real port-0 apsis server, and the usage errors
// of inconsistent security flags. Certificates come from tests/support/certificates.hpp.

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "certificates.hpp"
#include "apsis/client/channel.hpp"
#include "apsis/server/server.hpp"
#include "apsis/v1/transfer_planner.grpc.pb.h"

namespace apsis::client {
namespace {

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
  const apsis::testing::TestCertificates certs(
      "apsis-client-tls-", {{"token", "the-token\n"}, {"wrong-token", "other\n"}});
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
