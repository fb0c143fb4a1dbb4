#pragma once
// ctraccd as a child process for integration tests: spawn, talk to its control socket, signal,
// wait for its exit status and output.

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "control_request.hpp"

namespace ctracc::test {

class DaemonProcess {
 public:
  /// Starts `ctraccd --config CONFIG --socket DIR/ctracc.sock --log DIR/log.csv --state-dir DIR
  /// [extra...]` with stdout/stderr to DIR/stdout.txt and DIR/stderr.txt.
  /// `state_dir` replaces DIR as the state directory when given.
  DaemonProcess(const std::string& config, const std::string& dir,
                std::vector<std::string> extra = {}, const std::string& state_dir = "")
      : dir_((std::filesystem::create_directories(dir), dir)),
        process_(arguments(config, dir, std::move(extra), state_dir.empty() ? dir : state_dir),
                 dir + "/stdout.txt", dir + "/stderr.txt") {}

  std::string socket_path() const { return dir_ + "/ctracc.sock"; }
  std::string log_path() const { return dir_ + "/log.csv"; }
  pid_t pid() const { return process_.pid(); }

  /// One request, one reply line; null if the socket is not there (yet).
  nlohmann::json request(const nlohmann::json& req) const {
    return control_request(socket_path(), req);
  }
  nlohmann::json command(const std::string& cmd) const { return request({{"cmd", cmd}}); }

  /// Polls status until `pred` holds or `timeout_s` passes; returns the last status.
  template <class Pred>
  nlohmann::json wait_for(Pred pred, double timeout_s) const {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    nlohmann::json status;
    do {
      status = command("status");
      if (!status.is_null() && pred(status)) return status;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    } while (std::chrono::steady_clock::now() < deadline);
    return status;
  }
  /// Waits until the loop has run (a tick counted: before that, the state is the start's
  /// "disabled" and every command is refused "the loop is not running") and is in `state`.
  bool wait_for_state(const std::string& state, double timeout_s) const {
    const auto in_state = [&](const nlohmann::json& j) {
      return j.value("state", "") == state && j.value("ticks", std::uint64_t{0}) > 0;
    };
    const auto s = wait_for(in_state, timeout_s);
    return !s.is_null() && in_state(s);
  }

  void signal(int sig) const { process_.signal(sig); }

  /// Waits for the exit; the exit status (128 + signal for a signal death), −1 on a timeout.
  int wait_exit(double timeout_s) { return process_.wait_exit(timeout_s); }

  std::string file(const std::string& name) const { return read_text(dir_ + "/" + name); }
  static std::string read_text(const std::string& path) { return ChildProcess::read_text(path); }

 private:
  static std::vector<std::string> arguments(const std::string& config, const std::string& dir,
                                            std::vector<std::string> extra,
                                            const std::string& state_dir) {
    std::vector<std::string> args = {CTRACC_BINARY_DIR "/src/app/ctraccd",
                                     "--config",
                                     config,
                                     "--socket",
                                     dir + "/ctracc.sock",
                                     "--log",
                                     dir + "/log.csv",
                                     "--state-dir",
                                     state_dir};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }

  std::string dir_;
  ChildProcess process_;
};

}  // namespace ctracc::test
