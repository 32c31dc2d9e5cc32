// A real footfall-server (build/bin/footfall-server) as a child process on a real port, for the
// client and end-to-end tests: started on 127.0.0.1:0 (or a given address), its address read
// from the "listening on ADDR" line, killable with any signal and restartable on the same port.
// Its stdout and stderr go to a temporary file (never a pipe that could fill up and block it).
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/test_data.h"

namespace footfall::testing {

// A fresh temporary folder, removed with the object.
class ScratchDir {
 public:
  ScratchDir() {
    std::random_device random;
    path_ = std::filesystem::temp_directory_path() /
            ("footfall-client-test-" + std::to_string(random()) + std::to_string(random()));
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path Write(const std::string& name, const std::string& contents) const {
    const std::filesystem::path file = path_ / name;
    std::filesystem::create_directories(file.parent_path());
    std::ofstream(file, std::ios::binary) << contents;
    return file;
  }

 private:
  std::filesystem::path path_;
};

// A child process whose output goes to a file. Killed (SIGKILL) with the object if still alive.
class ChildProcess {
 public:
  ChildProcess(const std::filesystem::path& binary, std::vector<std::string> args,
               const std::filesystem::path& log_file)
      : log_file_(log_file) {
    pid_ = fork();
    if (pid_ == 0) {
      FILE* log = std::fopen(log_file.c_str(), "w");
      if (log) {
        dup2(fileno(log), STDOUT_FILENO);
        dup2(fileno(log), STDERR_FILENO);
      }
      const std::string path = binary.string();
      std::vector<char*> argv{const_cast<char*>(path.c_str())};
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(path.c_str(), argv.data());
      _exit(127);
    }
  }
  ~ChildProcess() { Kill(); }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool running() const { return pid_ > 0 && !exited_; }
  pid_t pid() const { return pid_; }
  void Signal(int sig) {
    if (running()) kill(pid_, sig);
  }
  // SIGKILL and reap: gone for good when this returns.
  void Kill() {
    if (!running()) return;
    kill(pid_, SIGKILL);
    Wait();
  }
  // Waits for the process to end; exit code, or -signal.
  int Wait() {
    if (exit_code_) return *exit_code_;
    int status = 0;
    waitpid(pid_, &status, 0);
    exited_ = true;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
    return *exit_code_;
  }
  // Waits at most `timeout` for the process to end on its own; false if it is still running.
  bool WaitFor(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      const pid_t done = waitpid(pid_, &status, WNOHANG);
      if (done == pid_) {
        exited_ = true;
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }
  std::string Output() const {
    std::ifstream in(log_file_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

 private:
  std::filesystem::path log_file_;
  pid_t pid_ = -1;
  bool exited_ = false;
  std::optional<int> exit_code_;
};

// footfall-server with the embedded demo level (plus `extra_args`), an asset root of its own.
class ServerProcess {
 public:
  explicit ServerProcess(std::vector<std::string> extra_args = {}) : extra_args_(extra_args) {
    Start("127.0.0.1:0");
  }

  // "127.0.0.1:PORT", once Start has seen the listening line ("" if the server did not start).
  const std::string& address() const { return address_; }
  const std::filesystem::path& assets() const { return scratch_.path(); }
  const ScratchDir& scratch() const { return scratch_; }
  std::string log() const { return process_ ? process_->Output() : std::string(); }
  pid_t pid() const { return process_ ? process_->pid() : -1; }

  // Sends `sig` to the server (SIGTERM: the orderly shutdown).
  void Signal(int sig) {
    if (process_) process_->Signal(sig);
  }
  // Waits at most `timeout` for the server to exit: its exit code (or -signal), or nullopt when
  // it is still running.
  std::optional<int> WaitForExit(std::chrono::milliseconds timeout) {
    if (!process_ || !process_->WaitFor(timeout)) return std::nullopt;
    return process_->Wait();
  }
  // Ends the server at once, as a crash would (no goodbye to its clients).
  void Kill() {
    if (process_) process_->Kill();
  }
  // Starts it again on the same address (the port it had), waiting until it listens.
  bool Restart() {
    Kill();
    const std::string address = address_;
    // The port was just released; retry briefly if the kernel has not let go of it yet.
    for (int attempt = 0; attempt < 50; ++attempt) {
      if (Start(address)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }

 private:
  bool Start(const std::string& listen) {
    std::vector<std::string> args{"--listen",  listen, "--asset-root", scratch_.path().string(),
                                  "--threads", "2"};
    args.insert(args.end(), extra_args_.begin(), extra_args_.end());
    const std::filesystem::path log =
        scratch_.path() / ("server-" + std::to_string(++starts_) + ".log");
    process_ = std::make_unique<ChildProcess>(BinDir() / "footfall-server", args, log);
    const std::string marker = "listening on ";
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < deadline) {
      const std::string out = process_->Output();
      if (const size_t at = out.find(marker); at != std::string::npos) {
        const size_t end = out.find('\n', at);
        if (end != std::string::npos) {
          address_ = out.substr(at + marker.size(), end - at - marker.size());
          return true;
        }
      }
      if (process_->WaitFor(std::chrono::milliseconds(5))) return false;  // exited early
    }
    return false;
  }

  std::vector<std::string> extra_args_;
  ScratchDir scratch_;
  std::unique_ptr<ChildProcess> process_;
  std::string address_;
  int starts_ = 0;
};

// Resident memory of a process (pid 0: this one), bytes; 0 when it cannot be read.
inline uint64_t ResidentBytes(pid_t pid = 0) {
  const std::string path =
      pid == 0 ? std::string("/proc/self/statm") : "/proc/" + std::to_string(pid) + "/statm";
  std::ifstream in(path);
  uint64_t size_pages = 0, resident_pages = 0;
  if (!(in >> size_pages >> resident_pages)) return 0;
  return resident_pages * static_cast<uint64_t>(sysconf(_SC_PAGESIZE));
}

}  // namespace footfall::testing
