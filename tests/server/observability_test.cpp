// What every call gets from the call interceptor and run_logged: Prometheus metrics on their
// own HTTP port, an x-request-id in the response and the log line, INVALID_ARGUMENT for a
// request that is not a valid protobuf or has a field with the wrong wire type.

#include <arpa/inet.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/impl/codegen/client_unary_call.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <sstream>
#include <string>
#include <thread>

#include "apsis/client/channel.hpp"
#include "apsis/server/status.hpp"
#include "test_support.hpp"

namespace apsis::server {
namespace {

using testing::Clock;
using testing::HoldingPlanner;
using testing::fake_plan;

constexpr const char* kPlanMethod = "/apsis.v1.TransferPlannerService/PlanTransfer";

// GET http://127.0.0.1:port/metrics, body only.
std::string scrape(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  EXPECT_GE(fd, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  EXPECT_EQ(::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
  const std::string request = "GET /metrics HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
  EXPECT_EQ(::send(fd, request.data(), request.size(), 0), static_cast<ssize_t>(request.size()));
  std::string reply;
  char buffer[4096];
  for (ssize_t n; (n = ::recv(fd, buffer, sizeof buffer, 0)) > 0;) reply.append(buffer, n);
  ::close(fd);
  const auto body = reply.find("\r\n\r\n");
  EXPECT_NE(reply.find("200"), std::string::npos) << reply.substr(0, 200);
  return body == std::string::npos ? "" : reply.substr(body + 4);
}

// The value of the sample line of `name` whose labels include every one of `labels`
// ("grpc_code=\"OK\"", ...); nullopt when there is none.
std::optional<double> sample(const std::string& text, const std::string& name,
                             const std::vector<std::string>& labels = {}) {
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] == '#') continue;
    const auto end_of_name = line.find_first_of("{ ");
    if (line.substr(0, end_of_name) != name) continue;
    const bool all = std::all_of(labels.begin(), labels.end(), [&](const std::string& label) {
      return line.find(label) != std::string::npos;
    });
    if (all) return std::stod(line.substr(line.rfind(' ') + 1));
  }
  return std::nullopt;
}

struct MetricsServer {
  explicit MetricsServer(ServiceOptions options) {
    ServerConfig config;
    config.listen_address = "127.0.0.1:0";
    config.metrics_listen_address = "127.0.0.1:0";
    config.service = std::move(options);
    server = ApsisServer::start(std::move(config));
    channel = grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials());
    stub = v1::TransferPlannerService::NewStub(channel);
  }
  int metrics_port() const { return server->metrics_port().value(); }
  std::unique_ptr<ApsisServer> server;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::TransferPlannerService::Stub> stub;
};

ServiceOptions with_planner(Planner planner) {
  ServiceOptions options;
  options.planner = std::move(planner);
  return options;
}

// A plan that says it took 123 integrator steps and 4.5 revolutions.
Planner counted_planner() {
  return [](const TransferRequest& request, const CancelCheck&) {
    TransferPlan plan = fake_plan(request);
    plan.work = PlanningWork{123, 4.5};
    return Expected<TransferPlan>(plan);
  };
}

const std::vector<std::string> kPlanLabels = {"grpc_method=\"PlanTransfer\"",
                                              "grpc_service=\"apsis.v1.TransferPlannerService\"",
                                              "grpc_type=\"unary\""};

std::vector<std::string> with(std::vector<std::string> labels, const std::string& more) {
  labels.push_back(more);
  return labels;
}

TEST(Metrics, NoEndpointUnlessAsked) {
  testing::TestServer t(with_planner(counted_planner()));
  EXPECT_FALSE(t.server->metrics_port().has_value());
}

TEST(Metrics, CallsAreCountedByMethodAndCodeWithLatencyAndPlannerWork) {
  MetricsServer t(with_planner(counted_planner()));
  for (int i = 0; i < 2; ++i) {
    grpc::ClientContext context;
    v1::PlanTransferResponse response;
    ASSERT_TRUE(t.stub->PlanTransfer(&context, testing::paper_plan_request(1.0), &response).ok());
  }
  grpc::ClientContext context;
  v1::PlanTransferResponse response;
  ASSERT_EQ(t.stub->PlanTransfer(&context, testing::paper_plan_request(-1.0), &response)
                .error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);

  const std::string text = scrape(t.metrics_port());
  EXPECT_EQ(sample(text, "grpc_server_started_total", kPlanLabels), 3.0) << text;
  EXPECT_EQ(sample(text, "grpc_server_handled_total", with(kPlanLabels, "grpc_code=\"OK\"")), 2.0);
  EXPECT_EQ(sample(text, "grpc_server_handled_total",
                   with(kPlanLabels, "grpc_code=\"InvalidArgument\"")),
            1.0);
  EXPECT_EQ(sample(text, "grpc_server_handling_seconds_count", kPlanLabels), 3.0);
  EXPECT_EQ(sample(text, "grpc_server_handling_seconds_bucket", with(kPlanLabels, "le=\"+Inf\"")),
            3.0);
  EXPECT_EQ(sample(text, "apsis_server_calls_in_flight", {"grpc_method=\"PlanTransfer\""}), 0.0);
  // The invalid request never reached the planner.
  EXPECT_EQ(sample(text, "apsis_planner_plans_total"), 2.0);
  EXPECT_EQ(sample(text, "apsis_planner_integrator_steps_total"), 246.0);
  EXPECT_EQ(sample(text, "apsis_planner_revolutions_total"), 9.0);
  EXPECT_EQ(sample(text, "apsis_computation_limit"), 4.0);
}

TEST(Metrics, RejectionsAndComputationsInFlightAreVisibleWhileTheyHappen) {
  HoldingPlanner planner;
  ServiceOptions options = with_planner(planner.planner());
  options.max_concurrent = 1;
  MetricsServer t(std::move(options));
  grpc::Status held_status;
  std::thread held([&] {
    grpc::ClientContext context;
    v1::PlanTransferResponse response;
    held_status = t.stub->PlanTransfer(&context, testing::paper_plan_request(1.0), &response);
  });
  ASSERT_TRUE(planner.wait_entered(1));
  grpc::ClientContext context;
  v1::PlanTransferResponse response;
  EXPECT_EQ(t.stub->PlanTransfer(&context, testing::paper_plan_request(2.0), &response)
                .error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);
  const std::string during = scrape(t.metrics_port());
  EXPECT_EQ(sample(during, "apsis_computations_in_flight"), 1.0) << during;
  EXPECT_EQ(sample(during, "apsis_server_calls_in_flight", {"grpc_method=\"PlanTransfer\""}), 1.0);
  EXPECT_EQ(sample(during, "apsis_server_rejected_total", {"grpc_method=\"PlanTransfer\""}), 1.0);
  planner.release();
  held.join();
  EXPECT_TRUE(held_status.ok()) << held_status.error_message();
  const std::string after = scrape(t.metrics_port());
  EXPECT_EQ(sample(after, "apsis_computations_in_flight"), 0.0);
  EXPECT_EQ(sample(after, "grpc_server_handled_total",
                   with(kPlanLabels, "grpc_code=\"ResourceExhausted\"")),
            1.0);
}

// The CLI's retry policy must still work against the real server: a busy answer carries no
// headers (Trailers-Only), or gRPC would commit the call and not retry it.
TEST(Metrics, ABusyAnswerIsRetriedByTheClientsPolicy) {
  HoldingPlanner planner([](const TransferRequest& r) { return r.thrust_to_mass_n_per_kg == 1.0; });
  ServiceOptions options = with_planner(planner.planner());
  options.max_concurrent = 1;
  MetricsServer t(std::move(options));
  std::thread held([&] {
    grpc::ClientContext context;
    v1::PlanTransferResponse response;
    EXPECT_TRUE(t.stub->PlanTransfer(&context, testing::paper_plan_request(1.0), &response).ok());
  });
  ASSERT_TRUE(planner.wait_entered(1));

  grpc::ChannelArguments args;
  args.SetServiceConfigJSON(client::service_config_json());
  args.SetInt(GRPC_ARG_SERVICE_CONFIG_DISABLE_RESOLUTION, 1);
  args.SetInt(GRPC_ARG_ENABLE_RETRIES, 1);
  auto retrying = v1::TransferPlannerService::NewStub(grpc::CreateCustomChannel(
      t.server->address(), grpc::InsecureChannelCredentials(), args));
  grpc::Status retried_status;
  std::thread retried([&] {
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + testing::kEventTimeout);
    v1::PlanTransferResponse response;
    retried_status = retrying->PlanTransfer(&context, testing::paper_plan_request(2.0), &response);
  });
  // Release the held call once the server has turned the second one away at least once.
  const auto give_up = Clock::now() + testing::kEventTimeout;
  while (t.server->busy_rejections() < 1.0 && Clock::now() < give_up) std::this_thread::yield();
  EXPECT_GE(t.server->busy_rejections(), 1.0);
  planner.release();
  held.join();
  retried.join();
  EXPECT_TRUE(retried_status.ok()) << retried_status.error_message();
}

TEST(Metrics, MethodsTheServerDoesNotServeShareOneLabel) {
  MetricsServer t(with_planner(counted_planner()));
  grpc::GenericStub generic(t.channel);
  for (const char* method : {"/apsis.v1.TransferPlannerService/Invented", "/no.such.Service/X"}) {
    grpc::ClientContext context;
    grpc::Slice empty("");
    grpc::ByteBuffer request(&empty, 1);
    grpc::ByteBuffer response;
    const grpc::Status status = grpc::internal::BlockingUnaryCall<grpc::ByteBuffer, grpc::ByteBuffer>(
        t.channel.get(), grpc::internal::RpcMethod(method, grpc::internal::RpcMethod::NORMAL_RPC),
        &context, request, &response);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::UNIMPLEMENTED);
  }
  const std::string text = scrape(t.metrics_port());
  EXPECT_EQ(text.find("Invented"), std::string::npos);
  EXPECT_EQ(text.find("no.such.Service"), std::string::npos);
}

// A raw unary call of PlanTransfer with `bytes` as the request.
grpc::Status raw_plan_call(grpc::Channel* channel, const std::string& bytes,
                           grpc::ClientContext* context) {
  grpc::Slice slice(bytes);
  grpc::ByteBuffer request(&slice, 1);
  grpc::ByteBuffer response;
  return grpc::internal::BlockingUnaryCall<grpc::ByteBuffer, grpc::ByteBuffer>(
      channel, grpc::internal::RpcMethod(kPlanMethod, grpc::internal::RpcMethod::NORMAL_RPC),
      context, request, &response);
}

TEST(MalformedRequests, ATruncatedMessageIsInvalidArgumentWithAMessage) {
  testing::RecordingPlanner planner;
  testing::TestServer t(with_planner(planner.planner()));
  // Field 1, length-delimited, length 0x7f... but only one byte follows; then a bare tag.
  for (const std::string& bytes : {std::string("\x0a\x7f\x01", 3), std::string("\xff\xff\xff", 3),
                                  std::string("\x0d\x00", 2)}) {
    grpc::ClientContext context;
    const grpc::Status status = raw_plan_call(t.channel.get(), bytes, &context);
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << status.error_message();
    EXPECT_NE(status.error_message().find("not a valid protobuf"), std::string::npos)
        << status.error_message();
    EXPECT_EQ(error_info(status).value_or(ErrorInfoDetail{}).reason, "INVALID_REQUEST");
  }
  EXPECT_TRUE(planner.requests().empty());
}

// The wire bytes of a varint.
std::string varint(std::uint64_t value) {
  std::string out;
  do {
    const auto low = static_cast<char>(value & 0x7F);
    value >>= 7;
    out.push_back(static_cast<char>(low | (value != 0 ? 0x80 : 0)));
  } while (value != 0);
  return out;
}

TEST(MalformedRequests, AFieldWithTheWrongWireTypeIsNamedNotIgnored) {
  testing::RecordingPlanner planner;
  testing::TestServer t(with_planner(planner.planner()));
  const int number = v1::PlanTransferRequest::descriptor()
                         ->FindFieldByName("thrust_to_mass_n_per_kg")
                         ->number();
  // A double field sent as a varint: the parser keeps it as an unknown field.
  const std::string bytes = varint(static_cast<std::uint64_t>(number) << 3) + varint(5);
  grpc::ClientContext context;
  const grpc::Status status = raw_plan_call(t.channel.get(), bytes, &context);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const std::vector<std::string> fields = testing::bad_request_fields(status);
  EXPECT_NE(std::find(fields.begin(), fields.end(), "thrust_to_mass_n_per_kg"), fields.end())
      << status.error_message();
  EXPECT_NE(status.error_message().find("wrong wire type"), std::string::npos);
  EXPECT_TRUE(planner.requests().empty());
}

TEST(MalformedRequests, AnUnknownFieldNumberIsAcceptedForForwardCompatibility) {
  testing::RecordingPlanner planner;
  testing::TestServer t(with_planner(planner.planner()));
  std::string bytes;
  testing::paper_plan_request(1.0).SerializeToString(&bytes);
  bytes += varint(std::uint64_t{1999} << 3) + varint(7);
  grpc::ClientContext context;
  const grpc::Status status = raw_plan_call(t.channel.get(), bytes, &context);
  EXPECT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(planner.requests().size(), 1u);
}

// A counted planner whose service logs its per-call lines into `log`.
ServiceOptions logging_to(std::ostringstream& log) {
  ServiceOptions options = with_planner(counted_planner());
  options.logger = std::make_shared<spdlog::logger>(
      "request-id-test", std::make_shared<spdlog::sinks::ostream_sink_mt>(log));
  return options;
}

std::string header_value(const std::multimap<grpc::string_ref, grpc::string_ref>& metadata) {
  const auto header = metadata.find("x-request-id");
  return header == metadata.end() ? "" : std::string(header->second.data(), header->second.size());
}

// The x-request-id the server returned: in the trailing metadata always, in the initial
// metadata too when it sent a response message (the same id).
std::string returned_request_id(const grpc::ClientContext& context, bool with_message = true) {
  const std::string trailing = header_value(context.GetServerTrailingMetadata());
  const std::string initial = header_value(context.GetServerInitialMetadata());
  EXPECT_EQ(initial, with_message ? trailing : "");
  return trailing;
}

bool is_generated_id(const std::string& id) {
  return id.size() == 32 && std::all_of(id.begin(), id.end(), [](char c) {
           return std::isdigit(static_cast<unsigned char>(c)) || (c >= 'a' && c <= 'f');
         });
}

TEST(RequestId, TheClientsIdIsReturnedAndLogged) {
  std::ostringstream log;
  testing::TestServer t(logging_to(log));
  grpc::ClientContext context;
  context.AddMetadata("x-request-id", "mission-planner:42");
  v1::PlanTransferResponse response;
  ASSERT_TRUE(t.stub->PlanTransfer(&context, testing::paper_plan_request(1.0), &response).ok());
  EXPECT_EQ(returned_request_id(context), "mission-planner:42");
  EXPECT_NE(log.str().find("request_id=mission-planner:42"), std::string::npos) << log.str();
}

TEST(RequestId, OneIsGeneratedWhenTheClientSendsNoneOrAnUnusableOne) {
  std::ostringstream log;
  testing::TestServer t(logging_to(log));
  std::vector<std::string> ids;
  for (const char* sent : {"", "has space", "x"}) {
    grpc::ClientContext context;
    if (*sent != '\0') context.AddMetadata("x-request-id", sent);
    v1::PlanTransferResponse response;
    const grpc::Status status =
        t.stub->PlanTransfer(&context, testing::paper_plan_request(1.0), &response);
    ASSERT_TRUE(status.ok());
    ids.push_back(returned_request_id(context));
  }
  EXPECT_TRUE(is_generated_id(ids[0])) << ids[0];
  EXPECT_TRUE(is_generated_id(ids[1])) << ids[1];
  EXPECT_NE(ids[0], ids[1]);
  EXPECT_EQ(ids[2], "x");
  EXPECT_NE(log.str().find("request_id=" + ids[0]), std::string::npos);
}

TEST(RequestId, ErrorsAndMalformedRequestsCarryOneToo) {
  std::ostringstream log;
  testing::TestServer t(logging_to(log));
  grpc::ClientContext invalid;
  v1::PlanTransferResponse response;
  EXPECT_FALSE(t.stub->PlanTransfer(&invalid, testing::paper_plan_request(-1.0), &response).ok());
  EXPECT_TRUE(is_generated_id(returned_request_id(invalid, false)));
  grpc::ClientContext malformed;
  malformed.AddMetadata("x-request-id", "broken-bytes-1");
  EXPECT_EQ(raw_plan_call(t.channel.get(), std::string("\xff\xff\xff", 3), &malformed).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(returned_request_id(malformed, false), "broken-bytes-1");
  EXPECT_NE(log.str().find("request_id=broken-bytes-1"), std::string::npos) << log.str();
}

}  // namespace
}  // namespace apsis::server
