// HTTP/2 "rapid reset" (CVE-2023-44487) against a port-0 server in this process: a client opens
// streams and resets each at once, so it never has more than one open and the concurrent-stream
// limit does not stop it; Debian's gRPC 1.51 predates gRPC's own mitigation. Prints the
// resident-memory growth and whether the server answers right after.
//
//   apsis_rapid_reset_bench [STREAMS] [MAX_THREADS]     (defaults 20000, the server's default)
//
// Measured (2 shared cores, 20,000 streams, default 100 streams per connection): no thread cap
// (the default, --max-threads 0) +428 MiB (+867 MiB in another run on a busier machine), the call
// right after answered; --max-threads 512 +309 MiB, the call right after RESOURCE_EXHAUSTED
// ("Server Threadpool Exhausted") while the backlog drains. A bound that holds needs gRPC's own
// fix (1.57+) or a proxy in front that has it.
//
// The frames are written by hand (RFC 9113 framing, RFC 7541 HPACK with literal fields only), so
// no HTTP/2 library is needed.

#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <string>
#include <thread>

#include <cstdlib>
#include <memory>

#include "apsis/server/server.hpp"
#include "apsis/v1/transfer_planner.grpc.pb.h"

namespace {

double resident_mib() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  long pages = 0;
  long resident = 0;
  if (f == nullptr || std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
  if (f != nullptr) std::fclose(f);
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1 << 20);
}

std::string frame(std::uint8_t type, std::uint8_t flags, std::uint32_t stream,
                  const std::string& payload) {
  std::string out;
  const auto length = static_cast<std::uint32_t>(payload.size());
  out.push_back(static_cast<char>((length >> 16) & 0xFF));
  out.push_back(static_cast<char>((length >> 8) & 0xFF));
  out.push_back(static_cast<char>(length & 0xFF));
  out.push_back(static_cast<char>(type));
  out.push_back(static_cast<char>(flags));
  out.push_back(static_cast<char>((stream >> 24) & 0x7F));
  out.push_back(static_cast<char>((stream >> 16) & 0xFF));
  out.push_back(static_cast<char>((stream >> 8) & 0xFF));
  out.push_back(static_cast<char>(stream & 0xFF));
  return out + payload;
}

// An HPACK string literal, no Huffman coding (all ours are shorter than 127 bytes).
std::string literal(const std::string& text) {
  return std::string(1, static_cast<char>(text.size())) + text;
}

// The request headers of a PlanTransfer call.
std::string request_headers(const std::string& authority) {
  std::string block;
  block += '\x83';  // :method POST (static table 3)
  block += '\x86';  // :scheme http (static table 6)
  block += '\x04' + literal("/apsis.v1.TransferPlannerService/PlanTransfer");  // :path, not indexed
  block += '\x01' + literal(authority);                                       // :authority
  block += '\x00' + literal("content-type") + literal("application/grpc");
  block += '\x00' + literal("te") + literal("trailers");
  return block;
}

bool plan_once(apsis::v1::TransferPlannerService::Stub& stub, std::string* why) {
  grpc::ClientContext context;
  apsis::v1::PlanTransferRequest request;
  request.set_thrust_to_mass_n_per_kg(1000.0);
  apsis::v1::PlanTransferResponse response;
  const grpc::Status status = stub.PlanTransfer(&context, request, &response);
  *why = status.ok() ? "OK" : std::to_string(status.error_code()) + " " + status.error_message();
  return status.ok();
}

}  // namespace

int main(int argc, char** argv) {
  const int streams = argc > 1 ? std::atoi(argv[1]) : 20000;
  apsis::server::ServerConfig config;
  config.listen_address = "127.0.0.1:0";
  if (argc > 2) config.transport.max_threads = std::atoi(argv[2]);
  auto server = apsis::server::ApsisServer::start(config);
  auto stub = apsis::v1::TransferPlannerService::NewStub(
      grpc::CreateChannel(server->address(), grpc::InsecureChannelCredentials()));
  std::string why;
  // Warm up: the first call allocates the server's and client's lasting structures.
  if (!plan_once(*stub, &why)) {
    std::printf("warm-up call failed: %s\n", why.c_str());
    return 1;
  }
  const double before_mib = resident_mib();

  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(server->port()));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd < 0 || ::connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) {
    std::printf("cannot connect\n");
    return 1;
  }
  // Whatever the server sends (SETTINGS, RST_STREAM, GOAWAY) is read and dropped, so its writes
  // never block on us.
  std::atomic<long> received{0};
  std::thread reader([&] {
    char buffer[16384];
    for (ssize_t n; (n = ::recv(fd, buffer, sizeof buffer, 0)) > 0;) received += n;
  });

  const std::string headers = request_headers(server->address());
  const std::string rst_cancel = std::string("\x00\x00\x00\x08", 4);  // error code CANCEL
  std::string burst = "PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + frame(0x4, 0, 0, "");  // preface, SETTINGS
  bool sent_all = true;
  for (int i = 0; i < streams; ++i) {
    const auto stream = static_cast<std::uint32_t>(2 * i + 1);
    burst += frame(0x1, 0x4, stream, headers);  // HEADERS, END_HEADERS
    burst += frame(0x3, 0, stream, rst_cancel);  // RST_STREAM
    if (burst.size() > (1 << 16) || i + 1 == streams) {
      if (::send(fd, burst.data(), burst.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(burst.size())) {
        sent_all = false;  // the server closed the connection: also a defence
        break;
      }
      burst.clear();
    }
  }
  ::shutdown(fd, SHUT_WR);
  reader.join();
  ::close(fd);
  const bool answered = plan_once(*stub, &why);
  std::printf("rapid reset: %d streams %s, %ld bytes back; resident memory %+.1f MiB; "
              "max_threads %d; a call right after: %s\n",
              streams, sent_all ? "sent" : "cut short by the server", received.load(),
              resident_mib() - before_mib, config.transport.max_threads, why.c_str());
  (void)answered;
  server->shutdown(std::chrono::milliseconds(0));
  return 0;
}
