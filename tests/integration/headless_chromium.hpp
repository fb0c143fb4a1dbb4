#pragma once
// Debian's Chromium, headless, driven over the DevTools protocol on a pipe
// (--remote-debugging-pipe: the browser reads commands from its fd 3 and writes replies and
// events to its fd 4, each message one JSON object ended by a NUL byte). A test opens a page and
// evaluates expressions in it until what it waits for is there, so it waits for the page's own
// state rather than for a fixed time: `--dump-dom` dumps at the load event, before a page fed by
// an event stream has received anything.

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "../support/child_process.hpp"

namespace ctracc::test {

class HeadlessChromium {
 public:
  /// Starts the browser with a profile under `dir` (root needs --no-sandbox; nothing but
  /// loopback is touched: no first run, sync or component updates).
  explicit HeadlessChromium(const std::string& dir) {
    // The commands go over a socket pair rather than a pipe, so that send(MSG_NOSIGNAL) to a
    // browser that died is an error reply, not a SIGPIPE that kills the test (and nothing in
    // the test process has to ignore SIGPIPE for it). The browser reads its fd 3 with read(2),
    // which a stream socket serves as a pipe would.
    int to_browser[2], from_browser[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, to_browser) != 0 ||
        ::pipe2(from_browser, O_CLOEXEC) != 0)
      throw std::runtime_error("socketpair or pipe2 failed");
    ::shutdown(to_browser[0], SHUT_WR);  // the browser's end only reads
    ::shutdown(to_browser[1], SHUT_RD);
    // Above 10, so that neither end already is the 3 or 4 the child needs (a dup2 onto itself
    // would keep O_CLOEXEC and the browser would find the descriptor closed).
    command_fd_ = ::fcntl(to_browser[1], F_DUPFD_CLOEXEC, 10);
    const int browser_reads = ::fcntl(to_browser[0], F_DUPFD_CLOEXEC, 10);
    reply_fd_ = ::fcntl(from_browser[0], F_DUPFD_CLOEXEC, 10);
    const int browser_writes = ::fcntl(from_browser[1], F_DUPFD_CLOEXEC, 10);
    for (int fd : {to_browser[0], to_browser[1], from_browser[0], from_browser[1]}) ::close(fd);
    browser_.emplace(
        std::vector<std::string>{"/usr/bin/chromium", "--headless", "--no-sandbox", "--disable-gpu",
                                 "--no-first-run", "--disable-sync", "--disable-component-update",
                                 "--disable-extensions", "--user-data-dir=" + dir + "/chromium",
                                 "--remote-debugging-pipe", "about:blank"},
        dir + "/chromium_out.txt", dir + "/chromium_err.txt",
        std::vector<std::pair<int, int>>{{browser_reads, 3}, {browser_writes, 4}});
    ::close(browser_reads);
    ::close(browser_writes);
  }
  ~HeadlessChromium() {
    if (browser_ && browser_->running()) {
      send("Browser.close", nlohmann::json::object(), "");
      if (browser_->wait_exit(10) == -1) browser_->terminate(5);
    }
    ::close(command_fd_);
    ::close(reply_fd_);
  }
  HeadlessChromium(const HeadlessChromium&) = delete;
  HeadlessChromium& operator=(const HeadlessChromium&) = delete;

  /// Opens `url` in a new tab and attaches to it; the reply's error text on failure.
  std::optional<std::string> open(const std::string& url, double timeout_s) {
    const auto target = call("Target.createTarget", {{"url", url}}, "", timeout_s);
    if (!target.contains("result")) return target.dump();
    const auto attached =
        call("Target.attachToTarget",
             {{"targetId", target["result"]["targetId"]}, {"flatten", true}}, "", timeout_s);
    if (!attached.contains("result")) return attached.dump();
    session_ = attached["result"]["sessionId"].get<std::string>();
    return std::nullopt;
  }

  /// The value of a JavaScript expression in the open page (by value: strings, numbers,
  /// objects of those), or null when it threw or the browser did not answer in time.
  nlohmann::json evaluate(const std::string& expression, double timeout_s) {
    const auto reply =
        call("Runtime.evaluate", {{"expression", expression}, {"returnByValue", true}}, session_,
             timeout_s);
    if (!reply.contains("result") || reply["result"].contains("exceptionDetails")) return nullptr;
    return reply["result"]["result"].value("value", nlohmann::json());
  }

  std::string err() const { return browser_ ? browser_->err() : std::string(); }

 private:
  int send(const std::string& method, const nlohmann::json& params, const std::string& session) {
    nlohmann::json message = {{"id", ++last_id_}, {"method", method}, {"params", params}};
    if (!session.empty()) message["sessionId"] = session;
    const std::string bytes = message.dump() + '\0';
    for (std::size_t done = 0; done < bytes.size();) {
      const ssize_t n = ::send(command_fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n <= 0) return -1;
      done += static_cast<std::size_t>(n);
    }
    return last_id_;
  }

  // The reply to the command just sent (events and replies to others are skipped), or
  // {"error": ...} when the browser closed the pipe or `timeout_s` passed.
  nlohmann::json call(const std::string& method, const nlohmann::json& params,
                      const std::string& session, double timeout_s) {
    const int id = send(method, params, session);
    if (id < 0) return {{"error", "the browser's command pipe is closed"}};
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      for (std::size_t end; (end = received_.find('\0')) != std::string::npos;) {
        auto message = nlohmann::json::parse(received_.substr(0, end), nullptr, false);
        received_.erase(0, end + 1);
        if (message.is_object() && message.value("id", -1) == id) return message;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return {{"error", method + ": no reply in time"}};
      pollfd p{reply_fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char chunk[65536];
      const ssize_t n = ::read(reply_fd_, chunk, sizeof chunk);
      if (n <= 0) return {{"error", "the browser closed its reply pipe"}};
      received_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  int command_fd_ = -1, reply_fd_ = -1;
  int last_id_ = 0;
  std::string received_, session_;
  std::optional<ChildProcess> browser_;
};

}  // namespace ctracc::test
