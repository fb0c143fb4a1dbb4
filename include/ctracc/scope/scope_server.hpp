#pragma once
// ctracc-scope (docs/SCOPE.md): a read-only web view of a running ctraccd. One thread asks the
// daemon's control socket for `metrics` every poll interval and keeps the last reply and a
// window of samples; the HTTP server (cpp-httplib) serves from those:
//   GET /          the page: live plots (Chart.js, served from this machine) and a state banner
//   GET /chart.js  Chart.js from Debian's libjs-chart.js
//   GET /events    Server-Sent Events: one `sample` event per poll
//   GET /metrics   the Prometheus text exposition
// Nothing it serves changes the daemon: it sends only `metrics`, a request that commands nothing.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "ctracc/scope/prometheus_text.hpp"

namespace httplib {
class Server;
}

namespace ctracc::scope {

/// Chart.js as Debian's libjs-chart.js installs it (the UMD build: a global `Chart`).
inline constexpr const char* kDefaultChartJs = "/usr/share/javascript/chart.js/chart.min.js";

struct ScopeOptions {
  std::string socket_path;         ///< ctraccd's control socket
  std::string host = "127.0.0.1";  ///< where to listen: loopback unless told otherwise
  int port = 9880;                 ///< 0: any free port (port() tells which)
  double poll_interval_s = 0.1;    ///< how often the daemon is asked, s (0.01 ... 10)
  double window_s = 10.0;          ///< the tracking-error RMS window, s (0.1 ... 3600)
  double request_timeout_s = 2.0;  ///< one request to the daemon, s
  std::string chartjs_path = kDefaultChartJs;
  std::size_t max_event_clients = 8;  ///< /events streams at once; more get 503
};

class ScopeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The state the poller keeps (any thread, under its mutex).
struct ScopeSample {
  std::uint64_t sequence = 0;  ///< 1, 2, ... per answered poll; 0: none yet
  std::uint64_t polls = 0;     ///< polls made, answered or not
  nlohmann::json metrics;      ///< the last reply (null when the last poll failed)
  std::string error;           ///< why the last poll failed (empty: it did not)
};

class ScopeServer {
 public:
  using Options = ScopeOptions;
  /// Checks the options and binds the listening socket (so port() is known at once); throws
  /// ScopeError naming the option or the address that failed. The daemon need not be running.
  explicit ScopeServer(Options options);
  ~ScopeServer();  ///< stop()
  ScopeServer(const ScopeServer&) = delete;
  ScopeServer& operator=(const ScopeServer&) = delete;

  int port() const noexcept { return port_; }
  /// Serves until stop(): polls the daemon on its own thread, answers HTTP on httplib's pool.
  void run();
  /// Any thread (a signal's waiter): ends run() and every open event stream.
  void stop();

  /// The Prometheus text of now (also for tests without HTTP).
  std::string metrics_text() const;
  /// What GET /events sends for `sample`: {"sequence", "state", "fault", "joints", "q", "qd",
  /// "tau", "dq", "loop_time_s", "wake_p99_ns", "overruns", "wake_histogram"} or {"error"}.
  static nlohmann::json event_json(const ScopeSample& sample);

 private:
  void poll_loop();
  void take(nlohmann::json reply);
  void setup_routes();

  Options options_;
  std::unique_ptr<httplib::Server> http_;
  int port_ = 0;
  std::string chartjs_;  ///< the file's bytes, read at start

  mutable std::mutex mutex_;
  std::condition_variable changed_;
  ScopeSample sample_;
  std::uint64_t poll_failures_ = 0;
  struct ErrorSample {
    double time_s;
    std::vector<double> squared;  ///< (q_d - q)² per joint
  };
  std::deque<ErrorSample> window_;
  std::size_t event_clients_ = 0;
  bool stopping_ = false;
  std::thread poller_;
};

}  // namespace ctracc::scope
