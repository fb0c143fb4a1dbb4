#pragma once
// ctraccd: configuration, the loop thread, telemetry, reload and stop. Everything that allocates
// happens here, off the loop thread; the loop thread runs DaemonLoop::tick() at a fixed rate and
// talks to the rest only through the hand-over slot, the command mailbox and the snapshots.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ctracc/app/control_cycle.hpp"
#include "ctracc/app/control_handler.hpp"
#include "ctracc/app/daemon_loop.hpp"
#include "ctracc/app/event_log.hpp"
#include "ctracc/app/loop_snapshot.hpp"
#include "ctracc/app/state_dir_lock.hpp"
#include "ctracc/app/stream_channel.hpp"
#include "ctracc/config/config.hpp"
#include "ctracc/control/ctracc.hpp"
#include "ctracc/hal/joint_bus.hpp"
#include "ctracc/rt/loop_statistics.hpp"
#include "ctracc/rt/rt_thread.hpp"
#include "ctracc/safety/guard.hpp"
#include "ctracc/telemetry/log_writer.hpp"
#include "ctracc/traj/reference.hpp"

namespace ctracc::app {

struct DaemonOptions {
  std::string config_path;
  std::optional<double> duration_s;     ///< overrides run.daemon_duration_s
  std::optional<bool> enable_on_start;  ///< overrides run.enable_on_start
  std::optional<std::string> log_path;  ///< overrides telemetry.log_path
  std::optional<std::string> socket_path;
  std::optional<std::string> state_dir;
  /// Tests only, sim HAL only: the loop does not sleep; tick k's deadline is (k + 1) periods on
  /// a simulated clock that the plant's feedback stamps follow, so a test runs 10^6 ticks of the
  /// real loop in seconds.
  bool free_running_clock = false;
};

/// Loads the configuration with the command-line overrides applied (throws ConfigError).
config::Config load_daemon_config(const DaemonOptions& options);

class Daemon final : public ControlHandler {
 public:
  /// Builds everything from a validated configuration (Riccati included). Throws on a
  /// configuration that cannot run.
  Daemon(config::Config config, DaemonOptions options);
  ~Daemon() override;
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  /// Starts the drives and the loop thread (not rt). Throws hal::HalError and the like.
  void start();
  /// Stops (request_stop(), then request_stop_now() once stop_bound_s() has passed), joins the
  /// loop, stops the drives, flushes the log and saves Θ. Idempotent. Returns a one-paragraph
  /// summary.
  std::string stop();
  /// True while the loop thread runs (it ends by itself after run.daemon_duration_s).
  bool loop_running() const noexcept { return loop_running_.load(); }
  /// Asks the loop to ramp down (or to let the fault reaction run for at most stop_ramp_s) and
  /// exit. Async-signal-safe: an atomic or.
  void request_stop() noexcept;
  /// Asks the loop to exit at its next tick (zero torque, then the drives are stopped).
  void request_stop_now() noexcept;
  /// Loop time a stop may take before request_stop_now() is due: the ramp, then a fault that
  /// latched during it and its bounded reaction, plus a margin of 1 s.
  double stop_bound_s() const noexcept;

  /// Re-reads the configuration file. Every changed key is applied at the next tick
  /// (controller, safety) or at the next enable (trajectory), or the reload is refused with the
  /// key paths that need a restart; nothing is half-applied. Refused once a stop is requested.
  /// Whatever its path (SIGHUP, ctraccctl), the outcome is one "reload" event, the daemon's
  /// only log of it.
  nlohmann::json reload() noexcept;

  nlohmann::json handle(const nlohmann::json& request) noexcept override;
  /// A subscription's push: one "sample" line and the new events (src/app/daemon_subscription.cpp).
  std::string subscription_lines(SubscriptionCursor& cursor) noexcept override;

  /// For the watchdog and status: the loop's last published state.
  LoopView view() const { return snapshot_.read(); }
  std::uint64_t published_ticks() const noexcept { return snapshot_.tick(); }
  /// The loop is healthy: running and not faulted.
  bool healthy() const;

  const config::Config& config() const { return config_; }
  /// The setpoint stream's channel to the loop (null when streaming.enabled is false).
  StreamChannel* stream_channel() noexcept { return stream_.get(); }
  /// The limits a stream's setpoints are checked with, as configured now (a reload changes them).
  traj::ReferenceLimits stream_limits() const;
  /// The robot's joint names (any thread).
  std::vector<std::string> joint_names() const;
  nlohmann::json status_json() const;
  /// status_json() and, from the same snapshot, the loop's histograms as cumulative buckets and
  /// the faults latched since start by cause (docs/OPERATIONS.md, "metrics"; ctracc-scope's
  /// /metrics; src/app/daemon_metrics.cpp).
  nlohmann::json metrics_json() const;
  nlohmann::json dump_json() const;
  /// The reply to {"cmd": "subscribe", "interval_s": S, "events": B}.
  nlohmann::json subscribe_json(const nlohmann::json& request) const;
  /// {"ok": true, "events": [...], "lost": n}: the events after sequence `after`, at most `max`.
  nlohmann::json events_json(const nlohmann::json& request) const;

 private:
  void loop_body() noexcept;
  nlohmann::json enable();
  nlohmann::json hold();
  nlohmann::json teach();
  /// One SDO transfer to a CiA 402 drive (src/app/daemon_sdo.cpp).
  nlohmann::json sdo(const nlohmann::json& request);
  /// Records an operator command and its outcome as an event (with the peer's uid and pid).
  void record_command(const nlohmann::json& request, const nlohmann::json& reply) noexcept;
  nlohmann::json dispatch(const nlohmann::json& request) noexcept;
  nlohmann::json track();
  nlohmann::json play(const nlohmann::json& request);
  // The refusal of a trajectory command outside holding (null when holding).
  nlohmann::json status_reply(const LoopView& v, const rt::LoopStatisticsSnapshot& st) const;
  nlohmann::json refuse_unless_holding(const LoopView& v, const char* name) const;
  // Checks `trajectory` against the reference limits, plans its approach from the held
  // position and hands both to the loop (track, play).
  nlohmann::json start_trajectory(std::unique_ptr<traj::Reference> trajectory, const LoopView& v,
                                  const char* name);
  nlohmann::json move(const nlohmann::json& request);
  /// Hands `request` to the loop and says what became of it.
  nlohmann::json start_motion(MotionRequest& request, const char* name);
  nlohmann::json command(LoopCommand c, const char* name);
  /// Offers `changes` to the loop and waits until it has applied them (true) or withdraws them.
  bool hand_over(LoopChanges& changes);
  /// Returns once the loop has published another tick than the one published at the call: so a
  /// change the loop applied before the call is in the snapshot (or at `deadline`, or when the
  /// loop stops).
  void await_published_tick(std::chrono::steady_clock::time_point deadline) const;
  /// How long a request waits for the loop: 50 periods and 50 ms from now.
  std::chrono::steady_clock::time_point reply_deadline() const;
  /// Waits until the loop has ended, at most `timeout_s` of wall time.
  bool wait_for_loop_end(double timeout_s) const;

  class LogSink;

  config::Config config_;
  DaemonOptions options_;
  mutable std::mutex control_mutex_;  // serialises control requests (never taken by the loop)
  // One daemon per state directory, for the daemon's whole life (released last).
  std::unique_ptr<StateDirLock> state_lock_;

  std::unique_ptr<hal::JointBus> bus_;
  // What the loop uses; replaced only after the loop has acknowledged the replacement.
  std::unique_ptr<control::Ctracc> controller_;
  std::unique_ptr<safety::GuardLimits> limits_;   // null: the guard's own (the start's) limits
  std::unique_ptr<traj::Reference> placeholder_;  // the cycle's first reference
  std::unique_ptr<traj::ApproachThenTrack> trajectory_;  // the last trajectory started
  // Safety state: one guard for the daemon's life (a reload swaps only its limits).
  std::unique_ptr<safety::Guard> guard_;
  std::unique_ptr<telemetry::LogWriter> log_;
  std::unique_ptr<LogSink> sink_;
  std::unique_ptr<ControlCycle> cycle_;
  rt::LoopStatistics stats_;
  LoopSnapshot snapshot_;
  std::unique_ptr<StreamChannel> stream_;  // before the loop, which holds a reference
  std::unique_ptr<EventLog> events_;       // before the loop, which holds its ring
  std::unique_ptr<DaemonLoop> loop_;
  rt::RtThread thread_;

  std::atomic<bool> loop_running_{false};
  std::atomic<bool> started_{false};
  std::atomic<bool> stopped_{false};
  /// request_stop() or request_stop_now() was called: a reload is refused from then on, before
  /// the loop has published that it is stopping.
  std::atomic<bool> stop_requested_{false};
  double period_s_;
  /// Set by start(); atomic because the control socket's thread may already ask for status.
  std::atomic<std::int64_t> start_time_ns_{0};
  /// The bus's description after its start (status "bus.drives"); guarded, same reason.
  mutable std::mutex bus_description_mutex_;
  std::vector<std::string> bus_description_;
  std::uint64_t reloads_applied_ = 0;
  std::uint64_t reloads_refused_ = 0;
  std::string summary_;
  std::string theta_note_;
};

}  // namespace ctracc::app
