#pragma once

// Child processes for the end-to-end tests: run a program to completion with its output
// captured, and an apsis-server on a free loopback port. Every wait is bounded.

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace apsis::client::testing {

struct ProcessResult {
  int exit_code = -1;      // the exit status, or 128 + signal when killed
  bool timed_out = false;  // killed because it outlived its time limit
  std::string out;         // everything written to stdout
  std::string err;         // everything written to stderr
};

struct RunOptions {
  std::vector<std::string> extra_env;  // "NAME=value", added to (or overriding) the environment
  std::vector<std::string> unset_env;  // names removed from the environment
  std::chrono::milliseconds time_limit{std::chrono::seconds(120)};
  bool stderr_is_terminal = false;  // stderr on a pseudo-terminal (isatty() is true)
};

// Runs argv[0] (a path) with argv, waits for it (at most time_limit, then SIGKILL).
ProcessResult run_process(const std::vector<std::string>& argv, const RunOptions& options = {});

// A fresh directory under the system temporary directory, removed by the destructor.
class TempDir {
 public:
  TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

struct ServerOptions {
  std::vector<std::string> extra_args;
  std::vector<std::string> extra_env;  // e.g. "POD_NAME=replica-a" (it becomes served_by)
  std::chrono::milliseconds start_limit{std::chrono::seconds(30)};
};

// `apsis-server --listen 127.0.0.1:0 --port-file F`; start() returns once F names the port.
class ServerProcess {
 public:
  // Throws std::runtime_error (with the server's log) if it exits or times out while starting.
  static std::unique_ptr<ServerProcess> start(const std::string& binary,
                                              const ServerOptions& options = {});
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;
  ~ServerProcess();  // stop()

  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string log() const;  // what the server wrote to stdout and stderr so far

  // SIGTERM, then wait up to `limit` (SIGKILL after it). Returns the exit code.
  int stop(std::chrono::milliseconds limit = std::chrono::seconds(20));

 private:
  ServerProcess() = default;

  TempDir dir_;
  pid_t pid_ = -1;
  int port_ = 0;
  std::optional<int> exit_code_;
};

// A loopback TCP port on which nothing listens (bound to port 0, then closed).
int unused_loopback_port();

}  // namespace apsis::client::testing
