#pragma once
// A program as a child process for the end-to-end tests: spawned with its stdout and stderr in
// files, signalled, waited for with a timeout, and killed when the test leaves (so a failing
// test never leaves a daemon or a plantd behind).

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

extern char** environ;

namespace ctracc::test {

class ChildProcess {
 public:
  /// Starts argv[0] with `args`; stdout to `out_file`, stderr to `err_file`; each pair of
  /// `pass_fds` is (the parent's descriptor, the number the child sees it as).
  ChildProcess(std::vector<std::string> args, std::string out_file, std::string err_file,
               const std::vector<std::pair<int, int>>& pass_fds = {})
      : out_(std::move(out_file)), err_(std::move(err_file)) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, out_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    for (const auto& [parent_fd, child_fd] : pass_fds)
      posix_spawn_file_actions_adddup2(&actions, parent_fd, child_fd);
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~ChildProcess() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  bool running() {
    if (pid_ <= 0 || exited_) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      exited_ = true;
      status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return false;
    }
    return true;
  }
  void signal(int sig) const {
    if (pid_ > 0 && !exited_) ::kill(pid_, sig);
  }
  /// The exit status (128 + signal for a signal death), or -1 after `timeout_s`.
  int wait_exit(double timeout_s) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (running()) {
      if (std::chrono::steady_clock::now() > deadline) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return status_;
  }
  /// SIGTERM, then SIGKILL after `grace_s`; returns the exit status.
  int terminate(double grace_s) {
    signal(SIGTERM);
    const int s = wait_exit(grace_s);
    if (s != -1) return s;
    signal(SIGKILL);
    return wait_exit(5.0);
  }
  std::string out() const { return read_text(out_); }
  std::string err() const { return read_text(err_); }
  /// Waits until stderr contains `text`; false after `timeout_s` or when the process ended.
  /// Waits until `text` appears in stderr at or after byte `from` (what came before, e.g. the
  /// same line for an earlier event, does not count).
  bool wait_for_err(const std::string& text, double timeout_s, std::size_t from = 0) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < deadline) {
      if (err().find(text, from) != std::string::npos) return true;
      if (!running()) return err().find(text, from) != std::string::npos;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

  static std::string read_text(const std::string& path) {
    std::ifstream f(path);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  }

 private:
  std::string out_, err_;
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = -1;
};

}  // namespace ctracc::test
