// A footfall-server child process for the replay when no --server is given: started on
// 127.0.0.1 with port 0 (it prints the port it picked), stopped with SIGTERM (the server's
// graceful shutdown) when this object goes away. A real server binary, so frames go through the
// same process boundary and wire as an engine's.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "server/core/status.h"

namespace footfall::replay {

class ServerProcess {
 public:
  // Starts `binary` (with `extra_args` after the replay's own) and waits (at most `timeout`) for
  // its "listening on ADDR" line and, when `then_marker` is given, a line holding it as well (its
  // rest in marked()). NOT_FOUND when the binary does not exist; INTERNAL when it exits or says
  // nothing in time.
  static core::StatusOr<std::unique_ptr<ServerProcess>> Start(
      const std::filesystem::path& binary,
      std::chrono::milliseconds timeout = std::chrono::milliseconds(20000),
      const std::vector<std::string>& extra_args = {}, std::string_view then_marker = {});
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  const std::string& address() const { return address_; }
  // The rest of the then_marker line ("" without one).
  const std::string& marked() const { return marked_; }

 private:
  ServerProcess() = default;
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::string address_;
  std::string marked_;
};

// footfall-server next to this executable, else in FOOTFALL_BIN_DIR (a compile definition).
std::filesystem::path DefaultServerBinary();

}  // namespace footfall::replay
