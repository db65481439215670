// --server values: which gRPC target each becomes and how many backends it names.

#include "apsis/client/channel.hpp"

#include <gtest/gtest.h>

namespace apsis::client {
namespace {

TEST(ChannelTargetTest, SingleHostPortIsPassedToGrpcUnchanged) {
  const auto target = parse_server("apsis.example:50051");
  EXPECT_EQ(target.grpc_target, "apsis.example:50051");
  EXPECT_EQ(target.address_count, 1);
}

TEST(ChannelTargetTest, DnsAndOtherSchemesArePassedThrough) {
  EXPECT_EQ(parse_server("dns:///apsis-headless.default.svc:50051").grpc_target,
            "dns:///apsis-headless.default.svc:50051");
  EXPECT_EQ(parse_server("unix:/run/apsis.sock").grpc_target, "unix:/run/apsis.sock");
}

TEST(ChannelTargetTest, ExplicitIpv4TargetCountsItsAddresses) {
  const auto target = parse_server("ipv4:127.0.0.1:1,127.0.0.1:2,127.0.0.1:3");
  EXPECT_EQ(target.grpc_target, "ipv4:127.0.0.1:1,127.0.0.1:2,127.0.0.1:3");
  EXPECT_EQ(target.address_count, 3);
}

TEST(ChannelTargetTest, CommaSeparatedIpv4ListBecomesAnIpv4Target) {
  const auto target = parse_server("127.0.0.1:5001, 127.0.0.2:5002,127.0.0.3:5003");
  EXPECT_EQ(target.grpc_target, "ipv4:127.0.0.1:5001,127.0.0.2:5002,127.0.0.3:5003");
  EXPECT_EQ(target.address_count, 3);
}

TEST(ChannelTargetTest, CommaSeparatedIpv6ListBecomesAnIpv6Target) {
  const auto target = parse_server("[::1]:5001,[::1]:5002");
  EXPECT_EQ(target.grpc_target, "ipv6:[::1]:5001,[::1]:5002");
  EXPECT_EQ(target.address_count, 2);
}

TEST(ChannelTargetTest, NamesInAListAreResolvedAndDuplicatesDropped) {
  const auto target = parse_server("localhost:5001,127.0.0.1:5001,localhost:5002");
  // localhost has an IPv4 address on every machine this runs on; IPv4 is preferred.
  EXPECT_EQ(target.grpc_target, "ipv4:127.0.0.1:5001,127.0.0.1:5002");
  EXPECT_EQ(target.address_count, 2);
}

TEST(ChannelTargetTest, MalformedServerValuesAreUsageErrors) {
  EXPECT_THROW(parse_server(""), UsageError);
  EXPECT_THROW(parse_server("127.0.0.1"), UsageError);                // no port
  EXPECT_THROW(parse_server("127.0.0.1:0"), UsageError);              // port 0
  EXPECT_THROW(parse_server("127.0.0.1:70000"), UsageError);          // port too large
  EXPECT_THROW(parse_server("127.0.0.1:1,127.0.0.1:x"), UsageError);  // bad port in a list
  EXPECT_THROW(parse_server("127.0.0.1:1,[::1]:2"), UsageError);      // mixed families
  EXPECT_THROW(parse_server("::1:5001,::1:5002"), UsageError);        // IPv6 without brackets
  EXPECT_THROW(parse_server("no-such-host.invalid:1,127.0.0.1:2"), UsageError);
}

TEST(ChannelTargetTest, DnsTargetCountsTheAddressesTheNameResolvesTo) {
  EXPECT_EQ(count_backends(parse_server("dns:///127.0.0.1:5001")), 1);
  EXPECT_EQ(count_backends(parse_server("dns:///no-such-host.invalid:5001")), 1);
  EXPECT_EQ(count_backends(parse_server("127.0.0.1:5001,127.0.0.2:5001")), 2);
}

}  // namespace
}  // namespace apsis::client
