#include "process.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace apsis::client::testing {
namespace {

using Clock = std::chrono::steady_clock;

// How often a starting server's port file is looked for (bounded by start_limit overall).
constexpr std::chrono::milliseconds kPortFilePollInterval{10};
// How often a child that should be exiting is checked (bounded by the caller's limit).
constexpr std::chrono::milliseconds kExitPollInterval{10};

int decode_wait_status(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

std::vector<std::string> make_environment(const std::vector<std::string>& extra,
                                          const std::vector<std::string>& unset) {
  const auto name_of = [](const std::string& entry) { return entry.substr(0, entry.find('=')); };
  std::vector<std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry = *e;
    const std::string name = name_of(entry);
    bool drop = false;
    for (const auto& u : unset) drop = drop || u == name;
    for (const auto& x : extra) drop = drop || name_of(x) == name;
    if (!drop) env.push_back(entry);
  }
  env.insert(env.end(), extra.begin(), extra.end());
  return env;
}

std::vector<char*> c_strings(std::vector<std::string>& strings) {
  std::vector<char*> out;
  for (auto& s : strings) out.push_back(s.data());
  out.push_back(nullptr);
  return out;
}

// posix_spawn with stdin from /dev/null, stdout/stderr to the given fds, signals unblocked.
pid_t spawn(std::vector<std::string> argv, std::vector<std::string> env, int out_fd, int err_fd) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out_fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, err_fd, STDERR_FILENO);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attributes, &none);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGTERM);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGPIPE);
  posix_spawnattr_setsigdefault(&attributes, &defaults);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  auto c_argv = c_strings(argv);
  auto c_env = c_strings(env);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, c_argv[0], &actions, &attributes, c_argv.data(), c_env.data());
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  if (rc != 0) {
    throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
  }
  return pid;
}

// Waits for `pid` until `deadline`; nullopt if it is still running then.
std::optional<int> wait_until(pid_t pid, Clock::time_point deadline) {
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return decode_wait_status(status);
    if (r < 0 && errno != EINTR) return -1;
    if (Clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(kExitPollInterval);
  }
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

ProcessResult run_process(const std::vector<std::string>& argv, const RunOptions& options) {
  std::array<int, 2> out_pipe{};
  std::array<int, 2> err_pipe{};  // [0] read side (a pty master when stderr_is_terminal)
  if (pipe2(out_pipe.data(), O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  if (options.stderr_is_terminal) {
    if (openpty(&err_pipe[0], &err_pipe[1], nullptr, nullptr, nullptr) != 0) {
      throw std::runtime_error("openpty failed");
    }
    fcntl(err_pipe[0], F_SETFD, FD_CLOEXEC);
    fcntl(err_pipe[1], F_SETFD, FD_CLOEXEC);
  } else if (pipe2(err_pipe.data(), O_CLOEXEC) != 0) {
    throw std::runtime_error("pipe failed");
  }
  const pid_t pid =
      spawn(argv, make_environment(options.extra_env, options.unset_env), out_pipe[1], err_pipe[1]);
  close(out_pipe[1]);
  close(err_pipe[1]);

  ProcessResult result;
  const auto deadline = Clock::now() + options.time_limit;
  std::array<pollfd, 2> fds{{{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}}};
  std::array<std::string*, 2> sinks{&result.out, &result.err};
  int open_fds = 2;
  while (open_fds > 0) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) {
      result.timed_out = true;
      kill(pid, SIGKILL);
      break;
    }
    const int ready = poll(fds.data(), fds.size(), static_cast<int>(left.count()));
    if (ready < 0 && errno == EINTR) continue;
    for (std::size_t i = 0; i < fds.size(); ++i) {
      if (fds[i].fd < 0 || (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
      std::array<char, 4096> buffer{};
      const ssize_t n = read(fds[i].fd, buffer.data(), buffer.size());
      if (n > 0) {
        sinks[i]->append(buffer.data(), static_cast<std::size_t>(n));
      } else if (n == 0 || errno != EINTR) {  // EOF, or EIO from a pty whose child is gone
        close(fds[i].fd);
        fds[i].fd = -1;
        --open_fds;
      }
    }
  }
  for (auto& fd : fds) {
    if (fd.fd >= 0) close(fd.fd);
  }
  // Both pipes closed (or the child was killed): it is exiting; reap it, bounded as well.
  auto code = wait_until(pid, Clock::now() + std::chrono::seconds(10));
  if (!code) {
    kill(pid, SIGKILL);
    result.timed_out = true;
    code = wait_until(pid, Clock::now() + std::chrono::seconds(10));
  }
  result.exit_code = code.value_or(-1);
  return result;
}

TempDir::TempDir() {
  std::random_device random;
  for (int attempt = 0; attempt < 100; ++attempt) {
    auto candidate =
        std::filesystem::temp_directory_path() /
        ("apsis-client-test-" + std::to_string(getpid()) + "-" + std::to_string(random()));
    if (std::filesystem::create_directory(candidate)) {
      path_ = std::move(candidate);
      return;
    }
  }
  throw std::runtime_error("cannot create a temporary directory");
}

TempDir::~TempDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

std::unique_ptr<ServerProcess> ServerProcess::start(const std::string& binary,
                                                    const ServerOptions& options) {
  std::unique_ptr<ServerProcess> server(new ServerProcess());
  const auto port_file = server->dir_.path() / "port";
  const auto log_file = server->dir_.path() / "server.log";
  std::vector<std::string> argv{binary, "--listen", "127.0.0.1:0", "--port-file",
                                port_file.string()};
  argv.insert(argv.end(), options.extra_args.begin(), options.extra_args.end());
  const int log_fd = open(log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
  if (log_fd < 0) throw std::runtime_error("cannot create " + log_file.string());
  server->pid_ = spawn(argv, make_environment(options.extra_env, {}), log_fd, log_fd);
  close(log_fd);

  const auto deadline = Clock::now() + options.start_limit;
  for (;;) {
    // The server writes the file atomically (rename), so whatever is there is complete.
    if (std::filesystem::exists(port_file)) {
      const int port = std::atoi(read_file(port_file).c_str());
      if (port > 0) {
        server->port_ = port;
        return server;
      }
    }
    int status = 0;
    if (waitpid(server->pid_, &status, WNOHANG) == server->pid_) {
      server->exit_code_ = decode_wait_status(status);
      throw std::runtime_error("apsis-server exited with " + std::to_string(*server->exit_code_) +
                               " while starting:\n" + server->log());
    }
    if (Clock::now() >= deadline) {
      throw std::runtime_error("apsis-server wrote no port file in time:\n" + server->log());
    }
    std::this_thread::sleep_for(kPortFilePollInterval);
  }
}

ServerProcess::~ServerProcess() { stop(); }

std::string ServerProcess::log() const { return read_file(dir_.path() / "server.log"); }

int ServerProcess::stop(std::chrono::milliseconds limit) {
  if (exit_code_) return *exit_code_;
  if (pid_ <= 0) return -1;
  kill(pid_, SIGTERM);
  auto code = wait_until(pid_, Clock::now() + limit);
  if (!code) {
    kill(pid_, SIGKILL);
    code = wait_until(pid_, Clock::now() + std::chrono::seconds(10));
  }
  exit_code_ = code.value_or(-1);
  return *exit_code_;
}

int unused_loopback_port() {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error("socket failed");
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof address;
  if (bind(fd, reinterpret_cast<sockaddr*>(&address), length) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
    close(fd);
    throw std::runtime_error("cannot bind a loopback port");
  }
  close(fd);
  return ntohs(address.sin_port);
}

}  // namespace apsis::client::testing
