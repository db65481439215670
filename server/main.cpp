// apsis-server: the Apsis transfer planner as a gRPC service. Flags only; see README.md.

#include <pthread.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "apsis/server/server.hpp"
#include "apsis/version.hpp"

namespace {

using apsis::server::LogFormat;
using apsis::server::LogLine;

// Writes the port to `path` atomically (a reader never sees a partial file).
void write_port_file(const std::string& path, int port) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::trunc);
    out << port << "\n";
    if (!out) throw std::runtime_error("cannot write " + temporary);
  }
  std::filesystem::rename(temporary, path);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"apsis-server: Spencer & Culp continuous-thrust transfer planner over gRPC"};
  apsis::server::ServerConfig config;
  std::string port_file;
  std::string log_level = "info";
  double shutdown_grace_s = 10.0;
  app.add_option("--listen", config.listen_address, "HOST:PORT to listen on (port 0 = any free)")
      ->capture_default_str();
  app.add_option("--port-file", port_file, "Write the bound port to FILE once serving");
  app.add_option("--metrics-listen", config.metrics_listen_address,
                 "HOST:PORT serving Prometheus metrics at /metrics (port 0 = any free; off when "
                 "not given)");
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|critical|off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}))
      ->capture_default_str();
  std::string log_format_name = "text";
  app.add_option("--log-format", log_format_name, "text|json (JSON: one object per line)")
      ->check(CLI::IsMember({"text", "json"}))
      ->capture_default_str();
  app.add_option("--max-concurrent", config.service.max_concurrent,
                 "Calls computing at once (a sweep counts once); more get RESOURCE_EXHAUSTED")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  app.add_option("--sweep-threads", config.service.sweep_threads,
                 "Worker threads per SweepThrustLevels call")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  app.add_option("--shutdown-grace-s", shutdown_grace_s,
                 "On SIGTERM/SIGINT, let calls in flight finish for this long")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  app.add_flag(
      "--no-reflection", [&config](std::int64_t) { config.reflection = false; },
      "Do not serve grpc.reflection.v1alpha (served by default)");
  app.add_option("--tls-cert", config.tls.cert_file, "PEM certificate chain: serve TLS");
  app.add_option("--tls-key", config.tls.key_file, "PEM private key of --tls-cert");
  app.add_option("--tls-client-ca", config.tls.client_ca_file,
                 "PEM CA bundle: require and verify client certificates (mutual TLS)");
  app.add_option("--auth-token-file", config.auth_token_file,
                 "File with a bearer token every call must send (authorization: Bearer <token>; "
                 "health checks exempt; needs TLS)");
  apsis::server::TransportOptions& transport = config.transport;
  app.add_option("--max-concurrent-streams", transport.max_concurrent_streams,
                 "HTTP/2 streams (calls) at once per connection")
      ->check(CLI::Range(1, 1 << 20))
      ->capture_default_str();
  app.add_option("--max-header-bytes", transport.max_metadata_bytes,
                 "Largest request header list (metadata), bytes")
      ->check(CLI::Range(1024, 1 << 24))
      ->capture_default_str();
  app.add_option("--max-threads", transport.max_threads,
                 "Threads serving calls, all connections together; calls past it get "
                 "RESOURCE_EXHAUSTED (0 = no cap)")
      ->check(CLI::Range(0, 1 << 16))
      ->capture_default_str();
  int keepalive_time_s = transport.keepalive_time_ms / 1000;
  int keepalive_timeout_s = transport.keepalive_timeout_ms / 1000;
  int idle_s = transport.max_connection_idle_ms / 1000;
  int age_s = transport.max_connection_age_ms / 1000;
  int age_grace_s = transport.max_connection_age_grace_ms / 1000;
  app.add_option("--keepalive-time-s", keepalive_time_s, "Ping a connection after this quiet time")
      ->check(CLI::Range(1, 86400))
      ->capture_default_str();
  app.add_option("--keepalive-timeout-s", keepalive_timeout_s,
                 "Close the connection when a ping is unanswered this long")
      ->check(CLI::Range(1, 3600))
      ->capture_default_str();
  app.add_option("--max-connection-idle-s", idle_s,
                 "Close a connection without calls after this long (0 = never)")
      ->check(CLI::Range(0, 86400 * 7))
      ->capture_default_str();
  app.add_option("--max-connection-age-s", age_s,
                 "Ask clients to reconnect (GOAWAY) after this long; spreads them over new "
                 "replicas (0 = never)")
      ->check(CLI::Range(0, 86400 * 7))
      ->capture_default_str();
  app.add_option("--max-connection-age-grace-s", age_grace_s,
                 "After that GOAWAY, calls in flight get this long")
      ->check(CLI::Range(0, 86400))
      ->capture_default_str();
  app.set_version_flag("--version",
                       std::string("apsis-server ") + apsis::kVersion + " (git " +
                           apsis::kGitRevision + ")");
  CLI11_PARSE(app, argc, argv);
  transport.keepalive_time_ms = keepalive_time_s * 1000;
  transport.keepalive_timeout_ms = keepalive_timeout_s * 1000;
  transport.max_connection_idle_ms = idle_s * 1000;
  transport.max_connection_age_ms = age_s * 1000;
  transport.max_connection_age_grace_ms = age_grace_s * 1000;
  const LogFormat log_format = log_format_name == "json" ? LogFormat::kJson : LogFormat::kText;

  // Block the shutdown signals in every thread (gRPC's included, so set before any start);
  // one thread takes them with sigwait. Shutdown never runs inside a signal handler.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  auto logger =
      apsis::server::make_logger("apsis-server", log_format, spdlog::level::from_str(log_level));
  config.service.logger = logger;
  config.service.log_format = log_format;
  config.service.served_by = apsis::server::default_served_by();

  std::unique_ptr<apsis::server::ApsisServer> server;
  try {
    server = apsis::server::ApsisServer::start(config);
    if (!port_file.empty()) write_port_file(port_file, server->port());
  } catch (const std::exception& e) {
    apsis::server::log_event(logger.get(), log_format, spdlog::level::critical,
                             LogLine("cannot start").add("error", e.what()));
    return 1;
  }
  apsis::server::log_event(logger.get(), log_format, spdlog::level::info,
                           LogLine("serving")
                               .add("version", apsis::kVersion)
                               .add("git_revision", apsis::kGitRevision)
                               .add("listen", config.listen_address)
                               .add("port", server->port())
                               .add("tls", config.tls.cert_file.empty()        ? "off"
                                           : config.tls.client_ca_file.empty() ? "on"
                                                                               : "mutual")
                               .add("auth_token", config.auth_token_file.empty() ? "off" : "on")
                               .add("reflection", config.reflection ? "on" : "off")
                               .add("metrics_port", server->metrics_port().value_or(0))
                               .add("served_by", config.service.served_by)
                               .add("max_concurrent", config.service.max_concurrent)
                               .add("sweep_threads", config.service.sweep_threads));

  const auto grace = std::chrono::milliseconds(static_cast<long long>(shutdown_grace_s * 1000.0));
  std::thread signal_thread([&] {
    int signal_number = 0;
    sigwait(&signals, &signal_number);
    apsis::server::log_event(logger.get(), log_format, spdlog::level::info,
                             LogLine("shutting down")
                                 .add("signal", signal_number == SIGINT ? "SIGINT" : "SIGTERM")
                                 .add("grace_s", shutdown_grace_s));
    server->shutdown(grace);
  });
  server->wait();
  signal_thread.join();
  apsis::server::log_event(logger.get(), log_format, spdlog::level::info, LogLine("stopped"));
  return 0;
}
