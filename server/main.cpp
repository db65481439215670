// apsis-server: the Apsis transfer planner as a gRPC service. Flags only; see README.md.

#include <pthread.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "apsis/server/server.hpp"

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
  CLI11_PARSE(app, argc, argv);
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
                               .add("listen", config.listen_address)
                               .add("port", server->port())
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
