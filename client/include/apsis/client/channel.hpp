#pragma once

// From the user's --server value to a gRPC channel with round-robin load balancing.
//
// Accepted forms:
//   host:port                      one server (gRPC's DNS resolver; every address it returns is
//   used) dns:///host:port               gRPC's DNS resolver, e.g. a Kubernetes headless Service
//   a:port,b:port,...              a fixed list; names are resolved here, once, and the addresses
//                                  passed as gRPC's ipv4:/ipv6: target (IPv6 as [addr]:port)
//   ipv4:..., ipv6:..., unix:...   any other gRPC target, passed through unchanged

#include <grpcpp/channel.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

namespace apsis::client {

// A --server value that cannot be understood.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ChannelTarget {
  std::string grpc_target;  // what the channel is created with
  int address_count = 1;    // backends known up front (a list's length; 1 when not known)
};

// Throws UsageError for a malformed list (missing port, unresolvable name, IPv4 mixed with IPv6).
ChannelTarget parse_server(std::string_view server);

// Number of addresses a dns:///host:port target resolves to now (1 when it cannot be resolved);
// for other targets the address_count of parse_server.
int count_backends(const ChannelTarget& target);

// How the channel authenticates. Any TLS file turns TLS on (no ca_file: the system roots);
// cert_file and key_file (both or neither) present a client certificate (mutual TLS);
// token_file sends `authorization: Bearer <its content, trimmed>` on every call and needs TLS.
struct ChannelSecurity {
  std::string ca_file;
  std::string cert_file;
  std::string key_file;
  std::string token_file;
  bool tls() const { return !ca_file.empty() || !cert_file.empty() || !key_file.empty(); }
};

// The retry policy of every TransferPlannerService method (gRPC service config): UNAVAILABLE
// and RESOURCE_EXHAUSTED are retried up to kMaxAttempts attempts in all, with exponential
// backoff from 0.25 s to 5 s (jittered), within the call's deadline.
inline constexpr int kMaxAttempts = 5;
// The service config make_channel() installs (round_robin + that retry policy).
std::string service_config_json();

// A channel over `target` whose load-balancing policy is round_robin (service config in the
// channel arguments; DNS TXT service configs are ignored), with the retry policy above, and
// without a receive-size limit. Throws UsageError for unreadable or inconsistent files.
std::shared_ptr<grpc::Channel> make_channel(const ChannelTarget& target,
                                            const ChannelSecurity& security = {});

}  // namespace apsis::client
