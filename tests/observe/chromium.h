// Debian's chromium, headless, driven over the DevTools protocol on a pipe
// (--remote-debugging-pipe: JSON messages separated by NUL bytes on fds 3 and 4), so no
// WebSocket client or npm package is needed. WebGL renders on SwiftShader
// (--enable-unsafe-swiftshader). One page attached with a flat session, and more on demand
// (NewPage: tabs of the same browser, each with its own flat session).
#pragma once

#include <fcntl.h>
#include <openssl/evp.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace footfall::testing {

inline constexpr const char* kChromium = "/usr/bin/chromium";

class Chromium {
 public:
  // Starts the browser on about:blank with a profile in `profile_dir`; its output goes to
  // profile_dir/chromium.log. ok() is false when it did not come up.
  explicit Chromium(const std::filesystem::path& profile_dir, int width = 1280, int height = 720) {
    int to_browser[2];
    int from_browser[2];
    if (pipe(to_browser) != 0 || pipe(from_browser) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      const std::string log = (profile_dir / "chromium.log").string();
      const int log_fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(log_fd, STDOUT_FILENO);
      dup2(log_fd, STDERR_FILENO);
      // fd 3: what the browser reads; fd 4: what it writes. Move the ends out of the way first.
      const int in = fcntl(to_browser[0], F_DUPFD, 10);
      const int out = fcntl(from_browser[1], F_DUPFD, 10);
      dup2(in, 3);
      dup2(out, 4);
      std::vector<std::string> args = {
          kChromium,
          "--headless",
          "--no-sandbox",
          "--enable-unsafe-swiftshader",
          "--use-angle=swiftshader",
          "--ignore-gpu-blocklist",
          "--remote-debugging-pipe",
          "--no-first-run",
          "--no-default-browser-check",
          "--disable-extensions",
          "--disable-background-networking",
          "--user-data-dir=" + (profile_dir / "profile").string(),
          "--window-size=" + std::to_string(width) + "," + std::to_string(height),
          "about:blank"};
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(kChromium, argv.data());
      _exit(127);
    }
    close(to_browser[0]);
    close(from_browser[1]);
    write_fd_ = to_browser[1];
    read_fd_ = from_browser[0];
    signal(SIGPIPE, SIG_IGN);
    // The page target, and a flat session on it.
    const nlohmann::json targets = Call("Target.getTargets", nlohmann::json::object());
    for (const auto& target : targets.value("targetInfos", nlohmann::json::array())) {
      if (target.value("type", "") == "page") {
        const nlohmann::json attached =
            Call("Target.attachToTarget", {{"targetId", target["targetId"]}, {"flatten", true}});
        session_ = attached.value("sessionId", "");
        break;
      }
    }
  }
  ~Chromium() {
    if (write_fd_ >= 0) close(write_fd_);
    if (read_fd_ >= 0) close(read_fd_);
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Chromium(const Chromium&) = delete;
  Chromium& operator=(const Chromium&) = delete;

  bool ok() const { return !session_.empty(); }

  // Sends a command (to the page's session unless `browser`) and waits up to `timeout` for its
  // result; an object with "error" when it failed or timed out.
  nlohmann::json Call(const std::string& method, const nlohmann::json& params, bool browser = true,
                      std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
    return CallIn(browser ? std::string() : session_, method, params, timeout);
  }

  // Sends a command to the page session `session` ("" for the browser itself).
  nlohmann::json CallIn(const std::string& session, const std::string& method,
                        const nlohmann::json& params,
                        std::chrono::milliseconds timeout = std::chrono::seconds(30)) {
    const int id = ++last_id_;
    nlohmann::json message = {{"id", id}, {"method", method}, {"params", params}};
    if (!session.empty()) message["sessionId"] = session;
    const std::string text = message.dump() + '\0';
    if (write(write_fd_, text.data(), text.size()) != static_cast<ssize_t>(text.size())) {
      return {{"error", "write failed"}};
    }
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      for (size_t end; (end = buffer_.find('\0')) != std::string::npos;) {
        const nlohmann::json reply = nlohmann::json::parse(buffer_.substr(0, end), nullptr, false);
        buffer_.erase(0, end + 1);
        if (reply.is_object() && reply.value("id", -1) == id) {
          if (reply.contains("error")) return {{"error", reply["error"].dump()}};
          return reply.value("result", nlohmann::json::object());
        }
      }
      pollfd p{read_fd_, POLLIN, 0};
      if (poll(&p, 1, 100) <= 0) continue;
      char chunk[65536];
      const ssize_t n = read(read_fd_, chunk, sizeof(chunk));
      if (n <= 0) return {{"error", "the browser closed the pipe"}};
      buffer_.append(chunk, static_cast<size_t>(n));
    }
    return {{"error", "timeout waiting for " + method}};
  }

  nlohmann::json Navigate(const std::string& url) {
    return Call("Page.navigate", {{"url", url}}, false);
  }

  // Evaluates `expression` in the page (promises awaited); its value as JSON, or null.
  nlohmann::json Evaluate(const std::string& expression) {
    return EvaluateIn({"", session_, ""}, expression);
  }

  // Another page (a tab of the same browser, the size of its window) opened on `url`, with a flat
  // session on it; empty ids when it failed.
  struct Page {
    std::string target_id;
    std::string session;
    std::string error;  // the browser's answer when it failed
  };
  Page NewPage(const std::string& url) {
    Page page;
    const nlohmann::json created = Call("Target.createTarget", {{"url", url}});
    page.target_id = created.value("targetId", "");
    if (page.target_id.empty()) {
      page.error = created.dump();
      return page;
    }
    const nlohmann::json attached =
        Call("Target.attachToTarget", {{"targetId", page.target_id}, {"flatten", true}});
    page.session = attached.value("sessionId", "");
    if (page.session.empty()) page.error = attached.dump();
    return page;
  }
  // Closes a page (its connections with it); true when the browser confirmed.
  bool ClosePage(const Page& page) {
    return Call("Target.closeTarget", {{"targetId", page.target_id}}).value("success", false);
  }
  // Evaluate in page `page`.
  nlohmann::json EvaluateIn(const Page& page, const std::string& expression) {
    const nlohmann::json result =
        CallIn(page.session, "Runtime.evaluate",
               {{"expression", expression}, {"returnByValue", true}, {"awaitPromise", true}});
    if (result.contains("error") || result.contains("exceptionDetails")) return nullptr;
    return result["result"].value("value", nlohmann::json());
  }

  // Writes a PNG of the page to `path`; its size in bytes (0 on failure).
  size_t Screenshot(const std::filesystem::path& path) {
    const nlohmann::json shot = Call("Page.captureScreenshot", {{"format", "png"}}, false);
    if (!shot.contains("data")) return 0;
    const std::string base64 = shot["data"].get<std::string>();
    std::string png(base64.size() / 4 * 3 + 3, '\0');
    const int n = EVP_DecodeBlock(reinterpret_cast<unsigned char*>(png.data()),
                                  reinterpret_cast<const unsigned char*>(base64.data()),
                                  static_cast<int>(base64.size()));
    if (n <= 0) return 0;
    size_t padding = 0;
    while (padding < 2 && base64.size() > padding && base64[base64.size() - 1 - padding] == '=') {
      ++padding;
    }
    png.resize(static_cast<size_t>(n) - padding);
    std::ofstream(path, std::ios::binary) << png;
    return png.size();
  }

 private:
  pid_t pid_ = -1;
  int write_fd_ = -1;
  int read_fd_ = -1;
  int last_id_ = 0;
  std::string buffer_;
  std::string session_;
};

}  // namespace footfall::testing
