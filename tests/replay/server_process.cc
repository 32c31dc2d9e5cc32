#include "tests/replay/server_process.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <thread>
#include <vector>

extern char** environ;

namespace footfall::replay {

core::StatusOr<std::unique_ptr<ServerProcess>> ServerProcess::Start(
    const std::filesystem::path& binary, std::chrono::milliseconds timeout,
    const std::vector<std::string>& extra_args, std::string_view then_marker) {
  if (!std::filesystem::exists(binary)) {
    return core::NotFound(
        fmt::format("server binary {} not found (build the footfall-server "
                    "target, or pass --server ADDR)",
                    binary.string()));
  }
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) return core::Internal(fmt::format("pipe: {}", std::strerror(errno)));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[1]);
  const std::string path = binary.string();
  std::vector<std::string> args = {path,        "--listen", "127.0.0.1:0", "--no-demo",
                                   "--threads", "2",        "--log-level", "warn"};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int spawned = posix_spawn(&pid, path.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(pipe_fds[1]);
  if (spawned != 0) {
    close(pipe_fds[0]);
    return core::Internal(fmt::format("spawn {}: {}", path, std::strerror(spawned)));
  }
  std::unique_ptr<ServerProcess> server(new ServerProcess());
  server->pid_ = pid;
  server->stdout_fd_ = pipe_fds[0];

  // Read until the "listening on ADDR" line.
  constexpr std::string_view kMarker = "listening on ";
  std::string text;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const size_t at = text.find(kMarker);
    if (at != std::string::npos) {
      const size_t end = text.find('\n', at);
      if (end != std::string::npos) {
        server->address_ = text.substr(at + kMarker.size(), end - at - kMarker.size());
        if (then_marker.empty()) break;
        const size_t then = text.find(then_marker);
        const size_t then_end = then == std::string::npos ? then : text.find('\n', then);
        if (then_end != std::string::npos) {
          server->marked_ =
              text.substr(then + then_marker.size(), then_end - then - then_marker.size());
          break;
        }
      }
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      return core::Internal(fmt::format("{} said nothing within {} ms", path, timeout.count()));
    }
    pollfd fd{server->stdout_fd_, POLLIN, 0};
    if (poll(&fd, 1, static_cast<int>(left.count())) <= 0) continue;
    char buffer[512];
    const ssize_t got = read(server->stdout_fd_, buffer, sizeof(buffer));
    if (got <= 0) {
      return core::Internal(fmt::format("{} exited before listening (output: {})", path, text));
    }
    text.append(buffer, static_cast<size_t>(got));
  }
  return server;
}

ServerProcess::~ServerProcess() {
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    int status = 0;
    for (int i = 0; i < 100; ++i) {  // up to 5 s for the graceful shutdown
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status, 0);
    }
  }
  if (stdout_fd_ >= 0) close(stdout_fd_);
}

std::filesystem::path DefaultServerBinary() {
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  if (!error) {
    const std::filesystem::path sibling = self.parent_path() / "footfall-server";
    if (std::filesystem::exists(sibling)) return sibling;
  }
  return std::filesystem::path(FOOTFALL_BIN_DIR) / "footfall-server";
}

}  // namespace footfall::replay
