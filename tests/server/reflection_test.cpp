// Server reflection (grpc.reflection.v1alpha, what buf curl, grpcurl and Postman use) lists the
// planner and health services and can describe both. Speaks the protocol with dynamic
// messages built from the descriptors gRPC's reflection library registers.

#include <gmock/gmock.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/dynamic_message.h>
#include <grpcpp/impl/codegen/sync_stream.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "test_support.hpp"

namespace apsis::server::testing {
namespace {

namespace pb = google::protobuf;

constexpr const char* kReflectionMethod =
    "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo";

class ReflectionClient {
 public:
  explicit ReflectionClient(const std::shared_ptr<grpc::Channel>& channel)
      : request_type_(find("grpc.reflection.v1alpha.ServerReflectionRequest")),
        response_type_(find("grpc.reflection.v1alpha.ServerReflectionResponse")),
        stream_(
            grpc::internal::ClientReaderWriterFactory<grpc::ByteBuffer, grpc::ByteBuffer>::Create(
                channel.get(),
                grpc::internal::RpcMethod(kReflectionMethod,
                                          grpc::internal::RpcMethod::BIDI_STREAMING),
                &context_)) {}

  ~ReflectionClient() {
    stream_->WritesDone();
    (void)stream_->Finish();
  }

  // Sends a request with `field` (a string field of the oneof) set to `value`.
  std::unique_ptr<pb::Message> ask(const std::string& field, const std::string& value) {
    std::unique_ptr<pb::Message> request(factory_.GetPrototype(request_type_)->New());
    request->GetReflection()->SetString(request.get(), request_type_->FindFieldByName(field),
                                        value);
    const std::string bytes = request->SerializeAsString();
    grpc::Slice slice(bytes);
    grpc::ByteBuffer buffer(&slice, 1);
    EXPECT_TRUE(stream_->Write(buffer));
    grpc::ByteBuffer reply;
    EXPECT_TRUE(stream_->Read(&reply));
    std::vector<grpc::Slice> slices;
    EXPECT_TRUE(reply.Dump(&slices).ok());
    std::string reply_bytes;
    for (const grpc::Slice& s : slices)
      reply_bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
    std::unique_ptr<pb::Message> response(factory_.GetPrototype(response_type_)->New());
    EXPECT_TRUE(response->ParseFromString(reply_bytes));
    return response;
  }

 private:
  static const pb::Descriptor* find(const std::string& name) {
    const pb::Descriptor* d = pb::DescriptorPool::generated_pool()->FindMessageTypeByName(name);
    EXPECT_NE(d, nullptr) << name;
    return d;
  }
  pb::DynamicMessageFactory factory_;
  const pb::Descriptor* request_type_;
  const pb::Descriptor* response_type_;
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<grpc::ByteBuffer, grpc::ByteBuffer>> stream_;
};

// Messages reached through reflection by field name.
const pb::Message& sub(const pb::Message& m, const std::string& field) {
  return m.GetReflection()->GetMessage(m, m.GetDescriptor()->FindFieldByName(field));
}

ServiceOptions options() {
  ServiceOptions o;
  o.planner = [](const TransferRequest& r, const CancelCheck&) -> Expected<TransferPlan> {
    return fake_plan(r);
  };
  return o;
}

TEST(Reflection, ListsThePlannerAndHealthServices) {
  TestServer t(options());
  ReflectionClient client(t.channel);
  const auto response = client.ask("list_services", "");
  const pb::Message& list = sub(*response, "list_services_response");
  const auto* service_field = list.GetDescriptor()->FindFieldByName("service");
  std::vector<std::string> names;
  for (int i = 0; i < list.GetReflection()->FieldSize(list, service_field); ++i) {
    const pb::Message& s = list.GetReflection()->GetRepeatedMessage(list, service_field, i);
    names.push_back(s.GetReflection()->GetString(s, s.GetDescriptor()->FindFieldByName("name")));
  }
  EXPECT_NE(std::find(names.begin(), names.end(), "apsis.v1.TransferPlannerService"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "grpc.health.v1.Health"), names.end());
}

// The files reflection returns for `symbol` (gRPC 1.51 repeats earlier answers of the same
// stream in later ones, so this is a list to search, not one file).
std::vector<std::string> files_for_symbol(ReflectionClient& client, const std::string& symbol) {
  const auto response = client.ask("file_containing_symbol", symbol);
  const pb::Message& files = sub(*response, "file_descriptor_response");
  const auto* field = files.GetDescriptor()->FindFieldByName("file_descriptor_proto");
  std::vector<std::string> names;
  for (int i = 0; i < files.GetReflection()->FieldSize(files, field); ++i) {
    pb::FileDescriptorProto file;
    EXPECT_TRUE(file.ParseFromString(files.GetReflection()->GetRepeatedString(files, field, i)));
    names.push_back(file.name());
  }
  return names;
}

TEST(Reflection, DescribesThePlannerAndHealthServices) {
  TestServer t(options());
  ReflectionClient client(t.channel);
  EXPECT_THAT(files_for_symbol(client, "apsis.v1.TransferPlannerService"),
              ::testing::Contains("apsis/v1/transfer_planner.proto"));
  EXPECT_THAT(files_for_symbol(client, "grpc.health.v1.Health"),
              ::testing::Contains("grpc/health/v1/health.proto"));
  EXPECT_THAT(files_for_symbol(client, "google.rpc.BadRequest"),
              ::testing::Contains("google/rpc/error_details.proto"));
}

}  // namespace
}  // namespace apsis::server::testing
