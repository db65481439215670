// Transport security of a real port-0 server: TLS, mutual TLS, the bearer token, reflection
// switched off, the listen-address rule, and the ErrorInfo/RetryInfo every error carries.
// Certificates come from tests/support/certificates.hpp (openssl CLI, temporary directory).

#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/support/error_details.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "apsis/server/server.hpp"
#include "apsis/server/status.hpp"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "certificates.hpp"
#include "test_support.hpp"

namespace apsis::server {
namespace {

namespace fs = std::filesystem;
using testing::paper_plan_request;
using testing::RecordingPlanner;

const apsis::testing::TestCertificates& certificates() {
  static const apsis::testing::TestCertificates certs("apsis-tls-", {{"token", "s3cret-token\n"}});
  return certs;
}

class Tls : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(certificates().ok()) << "openssl failed"; }

  std::unique_ptr<ApsisServer> start(bool mutual, bool token) {
    ServerConfig config;
    config.listen_address = "127.0.0.1:0";
    config.service.planner = planner_.planner();
    config.tls.cert_file = certificates().path("server.pem");
    config.tls.key_file = certificates().path("server.key");
    if (mutual) config.tls.client_ca_file = certificates().path("ca.pem");
    if (token) config.auth_token_file = certificates().path("token");
    return ApsisServer::start(std::move(config));
  }

  static std::shared_ptr<grpc::ChannelCredentials> tls(const std::string& client = "") {
    grpc::SslCredentialsOptions options;
    options.pem_root_certs = certificates().pem("ca.pem");
    if (!client.empty()) {
      options.pem_private_key = certificates().pem(client + ".key");
      options.pem_cert_chain = certificates().pem(client + ".pem");
    }
    return grpc::SslCredentials(options);
  }

  static grpc::Status plan(const ApsisServer& server,
                           const std::shared_ptr<grpc::ChannelCredentials>& creds,
                           const std::string& authorization = "") {
    auto stub = v1::TransferPlannerService::NewStub(grpc::CreateChannel(server.address(), creds));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + testing::kEventTimeout);
    if (!authorization.empty()) context.AddMetadata("authorization", authorization);
    v1::PlanTransferResponse response;
    return stub->PlanTransfer(&context, paper_plan_request(0.1), &response);
  }

  RecordingPlanner planner_;
};

TEST_F(Tls, HandshakeSucceedsAndPlaintextIsRefused) {
  auto server = start(/*mutual=*/false, /*token=*/false);
  EXPECT_TRUE(plan(*server, tls()).ok());
  const grpc::Status plaintext = plan(*server, grpc::InsecureChannelCredentials());
  EXPECT_EQ(plaintext.error_code(), grpc::StatusCode::UNAVAILABLE) << plaintext.error_message();
}

TEST_F(Tls, MutualTlsAcceptsTheCaSignedClientAndRefusesOthers) {
  auto server = start(/*mutual=*/true, /*token=*/false);
  EXPECT_TRUE(plan(*server, tls("client")).ok());
  EXPECT_EQ(plan(*server, tls("wrong")).error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(plan(*server, tls()).error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(plan(*server, grpc::InsecureChannelCredentials()).error_code(),
            grpc::StatusCode::UNAVAILABLE);
}

TEST_F(Tls, BearerTokenMissingOrWrongIsUnauthenticatedHealthIsExempt) {
  auto server = start(/*mutual=*/false, /*token=*/true);
  EXPECT_EQ(plan(*server, tls()).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(plan(*server, tls(), "Bearer nope").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(plan(*server, tls(), "s3cret-token").error_code(), grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_TRUE(plan(*server, tls(), "Bearer s3cret-token").ok());

  auto health = grpc::health::v1::Health::NewStub(grpc::CreateChannel(server->address(), tls()));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + testing::kEventTimeout);
  grpc::health::v1::HealthCheckRequest request;
  grpc::health::v1::HealthCheckResponse response;
  EXPECT_TRUE(health->Check(&context, request, &response).ok());
}

TEST(ServerConfigRules, TokenWithoutTlsAndHostlessListenAreRefused) {
  ServerConfig token_plaintext;
  token_plaintext.listen_address = "127.0.0.1:0";
  token_plaintext.auth_token_file = "/nonexistent";
  EXPECT_THROW(ApsisServer::start(token_plaintext), std::runtime_error);
  ServerConfig hostless;
  hostless.listen_address = ":0";
  EXPECT_THROW(ApsisServer::start(hostless), std::runtime_error);
}

// Listening TCP sockets of this process (LISTEN entries of /proc/net/tcp{,6} whose inode is
// one of our descriptors).
int listening_sockets() {
  std::set<std::string> inodes;
  for (const auto& entry : fs::directory_iterator("/proc/self/fd")) {
    std::error_code error;
    const std::string target = fs::read_symlink(entry.path(), error).string();
    if (!error && target.rfind("socket:[", 0) == 0) {
      inodes.insert(target.substr(8, target.size() - 9));
    }
  }
  int count = 0;
  for (const char* table : {"/proc/net/tcp", "/proc/net/tcp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string slot, local, remote, state, queues, timer, retransmits, uid, timeout, inode;
      fields >> slot >> local >> remote >> state >> queues >> timer >> retransmits >> uid >>
          timeout >> inode;
      if (state == "0A" && inodes.count(inode) > 0) ++count;
    }
  }
  return count;
}

TEST(Listen, PortZeroOpensExactlyTheReportedPort) {
  const int before = listening_sockets();
  ServerConfig config;
  config.listen_address = "127.0.0.1:0";
  auto server = ApsisServer::start(std::move(config));
  EXPECT_GT(server->port(), 0);
  EXPECT_EQ(listening_sockets() - before, 1);
}

TEST(Reflection, NoReflectionLeavesTheServiceOut) {
  for (const bool on : {true, false}) {
    ServerConfig config;
    config.listen_address = "127.0.0.1:0";
    config.reflection = on;
    auto server = ApsisServer::start(std::move(config));
    grpc::GenericStub stub(
        grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials()));
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + testing::kEventTimeout);
    grpc::CompletionQueue cq;
    auto call = stub.PrepareCall(
        &context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
    void* tag = nullptr;
    bool ok = false;
    call->StartCall(reinterpret_cast<void*>(1));
    ASSERT_TRUE(cq.Next(&tag, &ok));
    call->WritesDone(reinterpret_cast<void*>(2));
    ASSERT_TRUE(cq.Next(&tag, &ok));
    grpc::Status status;
    call->Finish(&status, reinterpret_cast<void*>(3));
    ASSERT_TRUE(cq.Next(&tag, &ok));
    // With reflection, the empty stream ends OK; without, the method is unknown.
    EXPECT_EQ(status.error_code() == grpc::StatusCode::UNIMPLEMENTED, !on)
        << on << " " << status.error_code();
    cq.Shutdown();
    while (cq.Next(&tag, &ok)) {
    }
  }
}

google::rpc::Status details_of(const grpc::Status& status) {
  google::rpc::Status details;
  EXPECT_TRUE(details.ParseFromString(status.error_details()));
  return details;
}

TEST(ErrorInfo, EveryErrorCarriesErrorInfoAndBusyCarriesRetryInfo) {
  const grpc::Status busy =
      with_error_info(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, "busy"));
  const auto info = error_info(busy);
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->domain, "apsis.v1");
  EXPECT_EQ(info->reason, "SERVER_BUSY");
  EXPECT_EQ(busy.error_message(), "busy");
  bool has_retry = false;
  const google::rpc::Status busy_details = details_of(busy);
  for (const auto& any : busy_details.details()) {
    google::rpc::RetryInfo retry;
    if (any.UnpackTo(&retry)) {
      has_retry = true;
      EXPECT_EQ(retry.retry_delay().seconds() * 1000 + retry.retry_delay().nanos() / 1000000,
                kBusyRetryDelayMs);
    }
  }
  EXPECT_TRUE(has_retry);

  // A mapped core error keeps its detail and gets the specific reason; applying twice adds
  // nothing.
  const grpc::Status infeasible =
      with_error_info(with_error_info(to_grpc_status(Error{ErrorCode::kInfeasible, "no", {}})));
  EXPECT_EQ(details_of(infeasible).details_size(), 2);
  ASSERT_TRUE(error_info(infeasible).has_value());
  EXPECT_EQ(error_info(infeasible)->reason, "INFEASIBLE");
  EXPECT_FALSE(error_info(grpc::Status::OK).has_value());
}

TEST(ErrorInfo, TheServerAddsItToHandlerErrors) {
  ServerConfig config;
  config.listen_address = "127.0.0.1:0";
  auto server = ApsisServer::start(std::move(config));
  auto stub = v1::TransferPlannerService::NewStub(
      grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + testing::kEventTimeout);
  v1::PlanTransferRequest request = paper_plan_request(0.1);
  request.set_thrust_to_mass_n_per_kg(-1.0);
  v1::PlanTransferResponse response;
  const grpc::Status status = stub->PlanTransfer(&context, request, &response);
  ASSERT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const auto info = error_info(status);
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->reason, "INVALID_REQUEST");
  EXPECT_EQ(info->domain, "apsis.v1");
  EXPECT_FALSE(testing::bad_request_fields(status).empty());  // the BadRequest is still there
}

}  // namespace
}  // namespace apsis::server
