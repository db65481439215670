#include "apsis/client/channel.hpp"

#include <arpa/inet.h>
#include <grpc/grpc.h>
#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/support/channel_arguments.h>
#include <netdb.h>
#include <sys/socket.h>

#include <algorithm>
#include <charconv>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

namespace apsis::client {
namespace {

std::string read_file(const std::string& path, const char* flag) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in || text.str().empty()) {
    throw UsageError(std::string("cannot read ") + flag + " file '" + path + "'");
  }
  return text.str();
}

std::string trimmed(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  const auto last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

std::shared_ptr<grpc::ChannelCredentials> credentials(const ChannelSecurity& security) {
  if (!security.tls()) {
    if (!security.token_file.empty()) {
      throw UsageError("--auth-token-file needs TLS (--tls-ca, or --tls-cert and --tls-key)");
    }
    return grpc::InsecureChannelCredentials();
  }
  if (security.cert_file.empty() != security.key_file.empty()) {
    throw UsageError("--tls-cert and --tls-key go together");
  }
  grpc::SslCredentialsOptions options;
  if (!security.ca_file.empty()) options.pem_root_certs = read_file(security.ca_file, "--tls-ca");
  if (!security.cert_file.empty()) {
    options.pem_cert_chain = read_file(security.cert_file, "--tls-cert");
    options.pem_private_key = read_file(security.key_file, "--tls-key");
  }
  auto creds = grpc::SslCredentials(options);
  if (security.token_file.empty()) return creds;
  const std::string token = trimmed(read_file(security.token_file, "--auth-token-file"));
  if (token.empty()) throw UsageError("empty token in '" + security.token_file + "'");
  return grpc::CompositeChannelCredentials(creds, grpc::AccessTokenCredentials(token));
}

struct HostPort {
  std::string host;
  std::string port;
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

bool valid_port(std::string_view port) {
  int value = 0;
  const auto* end = port.data() + port.size();
  const auto [ptr, ec] = std::from_chars(port.data(), end, value);
  return ec == std::errc{} && ptr == end && value >= 1 && value <= 65535;
}

// "host:port" or "[v6]:port".
HostPort split_host_port(std::string_view entry) {
  HostPort out;
  std::size_t colon = std::string_view::npos;
  if (!entry.empty() && entry.front() == '[') {
    const auto close = entry.find(']');
    if (close == std::string_view::npos || close + 1 >= entry.size() || entry[close + 1] != ':') {
      throw UsageError("bad server address '" + std::string(entry) + "': expected [IPv6]:PORT");
    }
    out.host = std::string(entry.substr(1, close - 1));
    colon = close + 1;
  } else {
    colon = entry.rfind(':');
    if (colon == std::string_view::npos || colon == 0) {
      throw UsageError("bad server address '" + std::string(entry) + "': expected HOST:PORT");
    }
    out.host = std::string(entry.substr(0, colon));
    if (out.host.find(':') != std::string::npos) {
      throw UsageError("bad server address '" + std::string(entry) +
                       "': write IPv6 addresses as [ADDR]:PORT");
    }
  }
  out.port = std::string(entry.substr(colon + 1));
  if (!valid_port(out.port)) {
    throw UsageError("bad server address '" + std::string(entry) + "': port must be 1 to 65535");
  }
  return out;
}

enum class Family { kIpv4, kIpv6 };
struct Address {
  Family family;
  std::string text;  // numeric, without brackets
};

std::vector<Address> resolve(const std::string& host) {
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return {{Family::kIpv4, host}};
  in6_addr v6{};
  if (inet_pton(AF_INET6, host.c_str(), &v6) == 1) return {{Family::kIpv6, host}};

  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* result = nullptr;
  if (getaddrinfo(host.c_str(), nullptr, &hints, &result) != 0 || result == nullptr) return {};
  std::vector<Address> v4s;
  std::vector<Address> v6s;
  for (const addrinfo* ai = result; ai != nullptr; ai = ai->ai_next) {
    char text[INET6_ADDRSTRLEN] = {};
    if (ai->ai_family == AF_INET) {
      const auto* sa = reinterpret_cast<const sockaddr_in*>(ai->ai_addr);
      inet_ntop(AF_INET, &sa->sin_addr, text, sizeof text);
      v4s.push_back({Family::kIpv4, text});
    } else if (ai->ai_family == AF_INET6) {
      const auto* sa = reinterpret_cast<const sockaddr_in6*>(ai->ai_addr);
      inet_ntop(AF_INET6, &sa->sin6_addr, text, sizeof text);
      v6s.push_back({Family::kIpv6, text});
    }
  }
  freeaddrinfo(result);
  // One family per channel target (ipv4: or ipv6:); prefer IPv4 when a name has both.
  return v4s.empty() ? v6s : v4s;
}

ChannelTarget parse_list(std::string_view list) {
  std::vector<std::string> v4;
  std::vector<std::string> v6;
  std::set<std::string> seen;
  std::size_t start = 0;
  while (start <= list.size()) {
    const auto comma = list.find(',', start);
    const auto end = comma == std::string_view::npos ? list.size() : comma;
    const auto entry = trim(list.substr(start, end - start));
    start = end + 1;
    if (entry.empty()) {
      if (comma == std::string_view::npos) break;
      continue;
    }
    const HostPort hp = split_host_port(entry);
    const auto addresses = resolve(hp.host);
    if (addresses.empty()) {
      throw UsageError("cannot resolve server host '" + hp.host + "'");
    }
    for (const auto& a : addresses) {
      if (a.family == Family::kIpv4) {
        const std::string item = a.text + ":" + hp.port;
        if (seen.insert(item).second) v4.push_back(item);
      } else {
        const std::string item = "[" + a.text + "]:" + hp.port;
        if (seen.insert(item).second) v6.push_back(item);
      }
    }
    if (comma == std::string_view::npos) break;
  }
  if (v4.empty() && v6.empty()) throw UsageError("empty server list");
  if (!v4.empty() && !v6.empty()) {
    throw UsageError("a server list must be all IPv4 or all IPv6 addresses");
  }
  const auto& items = v4.empty() ? v6 : v4;
  std::string target = v4.empty() ? "ipv6:" : "ipv4:";
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) target += ",";
    target += items[i];
  }
  return ChannelTarget{target, static_cast<int>(items.size())};
}

bool has_scheme(std::string_view server) {
  for (std::string_view scheme : {"dns:", "ipv4:", "ipv6:", "unix:", "unix-abstract:", "xds:"}) {
    if (server.substr(0, scheme.size()) == scheme) return true;
  }
  return false;
}

int count_list(std::string_view list) {
  return static_cast<int>(std::count(list.begin(), list.end(), ',')) + 1;
}

}  // namespace

ChannelTarget parse_server(std::string_view server) {
  server = trim(server);
  if (server.empty()) throw UsageError("empty --server");
  if (server.substr(0, 5) == "ipv4:" || server.substr(0, 5) == "ipv6:") {
    return ChannelTarget{std::string(server), count_list(server)};
  }
  if (has_scheme(server)) return ChannelTarget{std::string(server), 1};
  if (server.find(',') != std::string_view::npos) return parse_list(server);
  split_host_port(server);  // validate
  return ChannelTarget{std::string(server), 1};
}

int count_backends(const ChannelTarget& target) {
  std::string_view t = target.grpc_target;
  if (t.substr(0, 4) != "dns:") return target.address_count;
  t.remove_prefix(4);
  // dns:[//authority/]host:port
  if (t.substr(0, 2) == "//") {
    const auto slash = t.find('/', 2);
    if (slash == std::string_view::npos) return 1;
    t.remove_prefix(slash + 1);
  }
  try {
    const HostPort hp = split_host_port(t);
    return std::max<int>(1, static_cast<int>(resolve(hp.host).size()));
  } catch (const UsageError&) {
    return 1;
  }
}

std::string service_config_json() {
  std::string config = R"({"loadBalancingConfig":[{"round_robin":{}}],)";
  config.append(R"("methodConfig":[{"name":[{"service":"apsis.v1.TransferPlannerService"}],)")
      .append(R"("retryPolicy":{"maxAttempts":)")
      .append(std::to_string(kMaxAttempts))
      .append(R"(,"initialBackoff":"0.25s","maxBackoff":"5s","backoffMultiplier":2,)")
      .append(R"("retryableStatusCodes":["UNAVAILABLE","RESOURCE_EXHAUSTED"]}}]})");
  return config;
}

std::shared_ptr<grpc::Channel> make_channel(const ChannelTarget& target,
                                            const ChannelSecurity& security) {
  grpc::ChannelArguments args;
  args.SetServiceConfigJSON(service_config_json());
  args.SetInt(GRPC_ARG_SERVICE_CONFIG_DISABLE_RESOLUTION, 1);
  args.SetInt(GRPC_ARG_ENABLE_RETRIES, 1);
  args.SetMaxReceiveMessageSize(-1);
  return grpc::CreateCustomChannel(target.grpc_target, credentials(security), args);
}

}  // namespace apsis::client
