#include "ctracc/app/daemon.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <time.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <thread>

#include "ctracc/app/json_eigen.hpp"
#include "ctracc/app/reference_factory.hpp"
#include "ctracc/app/simulated_robot.hpp"
#include "ctracc/app/theta_store.hpp"
#include "ctracc/config/config_error.hpp"
#include "ctracc/model/urdf_loader.hpp"
#include "ctracc/rt/monotonic_clock.hpp"
#include "ctracc/rt/periodic_timer.hpp"
#include "ctracc/sim/simulated_joint_bus.hpp"
#include "ctracc/traj/approach_then_track.hpp"
#include "ctracc/traj/hold_reference.hpp"

namespace ctracc::app {

// Telemetry records of the tick go into the log writer's lock-free ring.
class Daemon::LogSink final : public RecordSink {
 public:
  explicit LogSink(telemetry::LogWriter* writer) : writer_(writer) {}
  bool push(std::span<const double> record) noexcept override {
    return writer_ == nullptr || writer_->push_record(record);
  }

 private:
  telemetry::LogWriter* writer_;
};

namespace {

std::unique_ptr<hal::JointBus> make_bus(const config::Config& c) {
  if (c.hal.type == config::HalType::kSocketCan) {
    // The drives of hal.socketcan (validated by the config module, bus load included); the
    // sockets open in start().
    hal::SocketCanBusOptions o = c.hal.socketcan;
    const std::vector<std::string> names = c.nominal.joint_names();
    if (o.joints.size() != names.size())
      throw config::ConfigError(c.file, "hal.socketcan.joints", "one drive per robot joint");
    for (std::size_t k = 0; k < names.size(); ++k) o.joints[k].name = names[k];
    o.loop_rate_hz = c.loop.rate_hz;
    for (const hal::BusLoadCheck& load : c.hal.socketcan_bus_load)
      spdlog::info("bus load: {}", load.message);
    try {
      return std::make_unique<hal::SocketCanBus>(std::move(o));
    } catch (const hal::HalError& e) {
      throw config::ConfigError(c.file, "hal.socketcan", e.what());
    }
  }
  const auto n = static_cast<Eigen::Index>(c.dof());
  const Eigen::VectorXd q0 = simulated_start_position(c);
  sim::Plant plant(load_simulated_robot(c), c.hal.sim.plant);
  plant.reset(q0, Eigen::VectorXd::Zero(n));
  sim::SimulatedJointBusOptions options;
  options.period_s = 1.0 / c.loop.rate_hz;
  options.time_source = sim::TimeSource::kMonotonic;
  options.feedback_stops_after_s = c.hal.sim.feedback_stops_after_s;
  return std::make_unique<sim::SimulatedJointBus>(std::move(plant), options);
}

nlohmann::json fault_json(const safety::FaultRecord& f) {
  if (f.cause == safety::FaultCause::kNone) return nullptr;
  return {{"cause", safety::to_string(f.cause)},
          {"joint", f.joint >= 0 ? nlohmann::json(f.joint + 1) : nlohmann::json()},
          {"value", f.value},
          {"limit", f.limit},
          {"code", f.code},
          {"tick", f.tick},
          {"time_s", f.time_s}};
}

nlohmann::json latency_json(const rt::LatencySnapshot& s) {
  return {{"p50", s.p50_ns}, {"p99", s.p99_ns},   {"p999", s.p999_ns},
          {"max", s.max_ns}, {"mean", s.mean_ns}, {"count", s.count}};
}

nlohmann::json error_reply(const std::string& message) {
  return {{"ok", false}, {"error", message}};
}

}  // namespace

config::Config load_daemon_config(const DaemonOptions& options) {
  config::Config c = config::load_config_file(options.config_path);
  if (options.duration_s) c.run.daemon_duration_s = *options.duration_s;
  if (options.enable_on_start) c.run.enable_on_start = *options.enable_on_start;
  if (options.log_path) c.telemetry.log_path = *options.log_path;
  if (options.socket_path) c.control_socket.path = *options.socket_path;
  if (options.state_dir) c.state_dir = *options.state_dir;
  return c;
}

Daemon::Daemon(config::Config config, DaemonOptions options)
    : config_(std::move(config)),
      options_(std::move(options)),
      snapshot_(config_.dof()),
      period_s_(1.0 / config_.loop.rate_hz),
      daemon_duration_s_(config_.run.daemon_duration_s) {
  try {
    controller_ = std::make_unique<control::Ctracc>(config_.nominal, config_.controller);
  } catch (const std::exception& e) {
    throw config::ConfigError(config_.file, "controller", e.what());
  }
  // Θ of the last run, when the controller's rule bases are the same (fingerprint).
  if (controller_->rule_base_count() > 0) {
    try {
      const ThetaStore store({config_.state_dir});
      const ThetaLoadResult restored = store.restore(*controller_);
      theta_note_ = restored ? fmt::format("Θ restored from {}", store.path())
                             : fmt::format("Θ starts at theta_initial: {}", restored.reason);
    } catch (const std::exception& e) {
      theta_note_ = fmt::format("Θ starts at theta_initial: {}", e.what());
    }
    spdlog::info("{}", theta_note_);
  }
  guard_ = std::make_unique<safety::Guard>(config_.dof(), config_.safety.guard);
  bus_ = make_bus(config_);
  if (!config_.telemetry.log_path.empty()) {
    telemetry::LogWriterOptions o;
    o.path = config_.telemetry.log_path;
    o.decimation = config_.telemetry.decimation;
    o.ring_capacity_records = config_.telemetry.ring_capacity_records;
    o.fsync_on_stop = config_.telemetry.fsync_on_stop;
    log_ = std::make_unique<telemetry::LogWriter>(o, config_.dof());
  }
  sink_ = std::make_unique<LogSink>(log_.get());
}

Daemon::~Daemon() {
  stop();
}

void Daemon::start() {
  if (started_.exchange(true)) return;
  bus_->start();
  // Where the robot is, before anything moves.
  hal::JointState state(config_.dof());
  const hal::BusStatus status = bus_->read(state);
  if (status != hal::BusStatus::kOk) {
    throw hal::HalError(
        fmt::format("no feedback from the drives at start ({})", hal::to_string(status)));
  }
  traj::HoldReferenceOptions hold;
  hold.position = state.q;
  reference_ = std::make_unique<traj::HoldReference>(hold);
  cycle_ = std::make_unique<ControlCycle>(*bus_, *reference_, *controller_, *guard_, sink_.get());
  if (config_.run.enable_on_start) {
    auto motion = std::make_unique<traj::ApproachThenTrack>(
        make_trajectory(config_.trajectory, config_.dof(), state.q), state.q,
        config_.trajectory.approach);
    pending_reference_.store(motion.get());
    reference_ = std::move(motion);  // the hold reference is replaced before the loop runs
    cycle_->set_reference(*reference_);
  }
  if (log_) log_->start();

  rt::RtThreadOptions t;
  t.name = "ctracc-loop";
  t.stack_size_bytes = config_.loop.stack_size_bytes;
  t.fifo_priority = config_.loop.fifo_priority;
  t.cpus = config_.loop.cpus;
  t.prefault_stack_bytes = std::min<std::size_t>(config_.loop.stack_size_bytes / 2, 256 * 1024);
  loop_running_.store(true);
  start_time_ns_ = rt::monotonic_now_ns();
  thread_.start(t, [this] { loop_body(); });
  for (const rt::SetupResult& r : thread_.setup_results()) {
    if (!r.ok) spdlog::warn("loop thread: {} (running on without it)", r.message);
  }
}

void Daemon::loop_body() noexcept {
  rt::PeriodicTimerOptions timer_options;
  timer_options.rate_hz = config_.loop.rate_hz;
  rt::PeriodicTimer timer(timer_options);
  timer.start();
  // The feedback read at start-up may be older than the staleness limit by the time the loop
  // runs (drive start-up, thread creation): ages count from the loop's first deadline.
  cycle_->guard().set_staleness_origin(timer.first_deadline_ns());

  DaemonState state = DaemonState::kDisabled;
  const traj::ApproachThenTrack* motion = nullptr;
  double motion_start_s = 0.0;
  double ramp_start_s = 0.0;
  bool exit_after_ramp = false;
  bool exit_now = false;
  const double ramp_s = config_.loop.stop_ramp_s;

  for (std::uint64_t tick = 0; !exit_now; ++tick) {
    const rt::TickTiming timing = timer.wait();
    const double loop_t =
        static_cast<double>(timing.deadline_ns - timer.first_deadline_ns()) * 1e-9;

    // Hand-overs prepared off the loop: swapped at this tick boundary.
    if (control::Ctracc* c = pending_controller_.exchange(nullptr)) {
      if (adopt_theta_on_swap_.load()) c->adopt_adaptation(cycle_->controller());  // Θ carries over
      cycle_->set_controller(*c);
      handovers_done_.fetch_add(1);
    }
    if (safety::Guard* g = pending_guard_.exchange(nullptr)) {
      g->set_staleness_origin(timing.wake_ns);
      cycle_->set_guard(*g);
      handovers_done_.fetch_add(1);
    }
    if (traj::Reference* r = pending_reference_.exchange(nullptr)) {
      motion = static_cast<const traj::ApproachThenTrack*>(r);
      cycle_->set_reference(*r);
      motion_start_s = loop_t;
      state = DaemonState::kApproach;
      handovers_done_.fetch_add(1);
    }
    const std::uint32_t commands = commands_.exchange(0);
    if (commands & kEstop) cycle_->guard().emergency_stop(tick, loop_t);
    if ((commands & kReset) && state == DaemonState::kFaulted) {
      // Drives that fault by themselves (CiA 402) are brought back too; the guard latches
      // again if one does not come back.
      bus_->request_fault_reset();
      cycle_->guard().reset();
      cycle_->guard().set_staleness_origin(timing.wake_ns);
      state = DaemonState::kDisabled;
    }
    const bool moving = state == DaemonState::kApproach || state == DaemonState::kTracking;
    if ((commands & kDisable) && moving) {
      state = DaemonState::kStopping;
      ramp_start_s = loop_t;
      exit_after_ramp = false;
    }
    if (commands & kStop) {
      if (moving || state == DaemonState::kStopping) {
        if (state != DaemonState::kStopping) ramp_start_s = loop_t;
        state = DaemonState::kStopping;
        exit_after_ramp = true;
      } else {
        exit_now = true;  // disabled or faulted: nothing to ramp
      }
    }

    double scale = 0.0;
    if (state == DaemonState::kApproach || state == DaemonState::kTracking) scale = 1.0;
    if (state == DaemonState::kStopping) {
      scale = ramp_s > 0.0 ? std::max(0.0, 1.0 - (loop_t - ramp_start_s) / ramp_s) : 0.0;
    }

    CycleCommand command;
    command.reference_time_s = loop_t - motion_start_s;
    command.log_time_s = loop_t;
    command.dt_s = period_s_ * static_cast<double>(1 + timing.missed_periods);
    command.now_ns = timing.wake_ns;
    command.tick = tick;
    command.overrun = timing.missed_periods > 0;
    command.torque_scale = scale;
    const CycleResult result = cycle_->run(command);

    if (!result.guard_ok) state = DaemonState::kFaulted;
    if (state == DaemonState::kApproach && motion != nullptr &&
        motion->tracking(command.reference_time_s)) {
      state = DaemonState::kTracking;
    }
    if (state == DaemonState::kTracking && daemon_duration_s_ > 0.0 && motion != nullptr &&
        motion->tracking_time_s(command.reference_time_s) >= daemon_duration_s_) {
      state = DaemonState::kStopping;
      ramp_start_s = loop_t;
      exit_after_ramp = true;
    }
    if (state == DaemonState::kStopping && scale <= 0.0 && loop_t > ramp_start_s) {
      if (exit_after_ramp) {
        exit_now = true;
      } else {
        state = DaemonState::kDisabled;
      }
    }
    if (state == DaemonState::kFaulted && (commands & kStop)) exit_now = true;

    const std::int64_t done_ns = rt::monotonic_now_ns();
    stats_.record_tick(timing.wake_latency_ns, done_ns - timing.wake_ns, timing.missed_periods,
                       timing.overrun_streak);
    const control::Ctracc& c = cycle_->controller();
    snapshot_.publish(exit_now ? DaemonState::kStopped : state, tick, loop_t, cycle_->state().q,
                      cycle_->state().dq, cycle_->qd(), cycle_->tau_applied(), c.rho(),
                      cycle_->guard().faulted() ? cycle_->guard().fault() : safety::FaultRecord{});
  }
  loop_running_.store(false);
}

void Daemon::request_stop() noexcept {
  commands_.fetch_or(kStop);
}

std::string Daemon::stop() {
  if (!started_.load() || stopped_.exchange(true)) return summary_;
  if (!thread_.joinable() && !loop_running_.load()) {
    // start() failed before the loop ran: only what it had started needs stopping.
    bus_->stop();
    if (log_) log_->stop();
    summary_ = "ctraccd stopped before its loop ran";
    return summary_;
  }
  request_stop();
  thread_.join();
  bus_->stop();
  std::string theta_line = "no adaptive parameters";
  const control::Ctracc& controller = cycle_->controller();
  if (controller.rule_base_count() > 0) {
    try {
      const ThetaStore store({config_.state_dir});
      store.save(controller);
      theta_line = fmt::format("Θ saved to {}", store.path());
    } catch (const std::exception& e) {
      theta_line = fmt::format("Θ not saved: {}", e.what());
      spdlog::warn("{}", theta_line);
    }
  }
  std::string log_line = "no telemetry log";
  if (log_) {
    const telemetry::LogSummary s = log_->stop();
    log_line =
        fmt::format("telemetry log {}: {} rows written, {} dropped{}", config_.telemetry.log_path,
                    s.counters.written, s.counters.dropped, s.ok ? "" : " (" + s.error + ")");
  }
  const rt::LoopStatisticsSnapshot st = stats_.snapshot();
  const LoopView v = snapshot_.read();
  summary_ = fmt::format(
      "ctraccd stopped after {} ticks ({:.3f} s of loop time) at {:g} Hz\n"
      "  wake latency: p50 {:.1f} us, p99 {:.1f} us, p99.9 {:.1f} us, max {:.1f} us\n"
      "  compute time: p50 {:.1f} us, p99 {:.1f} us, p99.9 {:.1f} us, max {:.1f} us\n"
      "  overrun ticks {}, missed periods {}\n"
      "  fault: {}\n"
      "  {}\n"
      "  {}",
      st.ticks, v.loop_time_s, config_.loop.rate_hz,
      static_cast<double>(st.wake_latency.p50_ns) / 1e3,
      static_cast<double>(st.wake_latency.p99_ns) / 1e3,
      static_cast<double>(st.wake_latency.p999_ns) / 1e3,
      static_cast<double>(st.wake_latency.max_ns) / 1e3,
      static_cast<double>(st.compute_time.p50_ns) / 1e3,
      static_cast<double>(st.compute_time.p99_ns) / 1e3,
      static_cast<double>(st.compute_time.p999_ns) / 1e3,
      static_cast<double>(st.compute_time.max_ns) / 1e3, st.overrun_ticks, st.missed_periods,
      v.fault.cause == safety::FaultCause::kNone
          ? std::string("none")
          : fmt::format("{} (joint {}, value {:.6g}, limit {:.6g}, t = {:.3f} s)",
                        safety::to_string(v.fault.cause), v.fault.joint + 1, v.fault.value,
                        v.fault.limit, v.fault.time_s),
      log_line, theta_line);
  return summary_;
}

template <class T>
bool Daemon::hand_over(std::atomic<T*>& slot, T* pointer) {
  slot.store(pointer);
  // The loop takes it at its next tick; give it a generous 50 periods.
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(50 * period_s_ + 0.05);
  while (slot.load() != nullptr) {
    if (!loop_running_.load() || std::chrono::steady_clock::now() > deadline) {
      return slot.exchange(nullptr) == nullptr;  // taken at the last moment, or not at all
    }
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return true;
}

nlohmann::json Daemon::enable() {
  const LoopView v = snapshot_.read();
  if (!loop_running_.load()) return error_reply("the loop is not running");
  if (v.state != DaemonState::kDisabled) {
    return error_reply(fmt::format("cannot enable while {}{}", to_string(v.state),
                                   v.state == DaemonState::kFaulted ? " (reset first)" : ""));
  }
  std::unique_ptr<traj::ApproachThenTrack> motion;
  try {
    motion = std::make_unique<traj::ApproachThenTrack>(
        make_trajectory(config_.trajectory, config_.dof(), v.q), v.q, config_.trajectory.approach);
  } catch (const std::exception& e) {
    return error_reply(std::string("cannot plan the approach: ") + e.what());
  }
  const double approach_s = motion->approach_duration_s();
  if (!hand_over<traj::Reference>(pending_reference_, motion.get()))
    return error_reply("the loop did not take the new reference");
  reference_ = std::move(motion);  // the previous one is no longer sampled
  return {{"ok", true}, {"state", "approach"}, {"approach_s", approach_s}};
}

nlohmann::json Daemon::command(Command c, const char* name) {
  if (!loop_running_.load()) return error_reply("the loop is not running");
  commands_.fetch_or(c);
  // Wait until the loop has consumed it, so that the reply shows its effect.
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(50 * period_s_ + 0.05);
  while ((commands_.load() & c) != 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  const std::uint64_t seen = snapshot_.tick();
  while (snapshot_.tick() == seen && loop_running_.load() &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return {{"ok", true}, {"command", name}, {"state", to_string(snapshot_.read().state)}};
}

nlohmann::json Daemon::reload() noexcept {
  std::lock_guard<std::mutex> lock(control_mutex_);
  try {
    config::Config next = load_daemon_config(options_);
    // What a running loop cannot change: the robot, the bus, the loop itself.
    if (next.robot.urdf != config_.robot.urdf ||
        next.nominal.joint_names() != config_.nominal.joint_names()) {
      return error_reply(next.file + ": robot: changed; a new robot needs a restart");
    }
    if (next.loop.rate_hz != config_.loop.rate_hz)
      return error_reply(next.file + ": loop.rate_hz: changed; needs a restart");
    if (next.hal.source_text != config_.hal.source_text) {
      return error_reply(next.file + ": hal: changed; needs a restart");
    }
    std::unique_ptr<control::Ctracc> controller;
    try {
      controller =
          std::make_unique<control::Ctracc>(next.nominal, next.controller);  // Riccati (12) here
    } catch (const std::exception& e) {
      spdlog::warn("reload rejected, the running configuration stays: {}: controller: {}",
                   next.file, e.what());
      return error_reply(fmt::format("{}: controller: {}", next.file, e.what()));
    }
    auto guard = std::make_unique<safety::Guard>(next.dof(), next.safety.guard);
    const LoopView v = snapshot_.read();
    if (v.state == DaemonState::kFaulted)
      return error_reply("reload refused while faulted: reset first");
    // The same rule bases (same fingerprint): the learned Θ is kept, taken over at the swap.
    const bool keep_theta =
        controller->rule_base_count() > 0 &&
        controller_fingerprint(*controller) == controller_fingerprint(*controller_);
    adopt_theta_on_swap_.store(keep_theta);
    if (!hand_over(pending_controller_, controller.get()))
      return error_reply("the loop did not take the new controller");
    controller_ = std::move(controller);
    if (!hand_over(pending_guard_, guard.get()))
      return error_reply("the loop did not take the new safety limits");
    guard_ = std::move(guard);
    const std::string file = next.file;
    config_.controller = next.controller;
    config_.safety = next.safety;
    config_.trajectory = next.trajectory;  // used from the next enable on
    spdlog::info("reloaded {}: new controller and safety limits in use", file);
    return {{"ok", true},
            {"command", "reload"},
            {"config", file},
            {"theta", keep_theta ? "kept" : "reset"}};
  } catch (const std::exception& e) {
    spdlog::warn("reload rejected, the running configuration stays: {}", e.what());
    return error_reply(e.what());
  }
}

bool Daemon::healthy() const {
  const LoopView v = snapshot_.read();
  return loop_running_.load() && v.state != DaemonState::kFaulted;
}

nlohmann::json Daemon::status_json() const {
  const LoopView v = snapshot_.read();
  const rt::LoopStatisticsSnapshot st = stats_.snapshot();
  const hal::BusCounters bc = bus_->counters();
  nlohmann::json log = nullptr;
  if (log_) {
    const auto lc = log_->counters();
    log = {{"path", config_.telemetry.log_path}, {"rows", lc.written}, {"dropped", lc.dropped}};
  }
  return {
      {"ok", true},
      {"state", to_string(v.state)},
      {"config", config_.file},
      {"uptime_s", static_cast<double>(rt::monotonic_now_ns() - start_time_ns_) * 1e-9},
      {"ticks", st.ticks},
      {"loop_time_s", v.loop_time_s},
      {"rate_hz", config_.loop.rate_hz},
      {"fault", fault_json(v.fault)},
      {"latency",
       {{"wake_ns", latency_json(st.wake_latency)}, {"compute_ns", latency_json(st.compute_time)}}},
      {"overruns", st.overrun_ticks},
      {"missed_periods", st.missed_periods},
      {"joints", config_.nominal.joint_names()},
      {"q", json_vector(v.q)},
      {"qd", json_vector(v.qd)},
      {"tau", json_vector(v.tau)},
      {"rho", json_vector(v.rho)},
      {"log", log},
      {"bus",
       {{"frames_sent", bc.frames_sent},
        {"frames_received", bc.frames_received},
        {"malformed", bc.malformed_frames},
        {"errors", bc.bus_errors + bc.send_errors}}}};
}

nlohmann::json Daemon::dump_json() const {
  // Only a latched fault's snapshot is stable: no new fault can freeze until a reset, and reset
  // goes through control_mutex_, which the caller holds.
  const LoopView v = snapshot_.read();
  if (v.state != DaemonState::kFaulted && !stopped_.load()) {
    return error_reply(fmt::format("no latched fault to dump (state {})", to_string(v.state)));
  }
  const safety::Guard& g = cycle_->guard();
  if (g.postmortem_size() == 0) return error_reply("no post-mortem record");
  nlohmann::json columns = {"t"};
  for (std::size_t j = 1; j <= config_.dof(); ++j) {
    for (const char* q : {"q", "dq", "qd", "tau_req", "tau"})
      columns.push_back(fmt::format("{}{}", q, j));
  }
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t i = 0; i < g.postmortem_size(); ++i) {
    const auto r = g.postmortem_record(i);
    rows.push_back(std::vector<double>(r.begin(), r.end()));
  }
  return {{"ok", true},
          {"fault", fault_json(g.postmortem_fault())},
          {"columns", columns},
          {"rows", rows}};
}

nlohmann::json Daemon::handle(const nlohmann::json& request) noexcept {
  try {
    if (!request.is_object() || !request.contains("cmd") || !request["cmd"].is_string()) {
      return error_reply("a request is a JSON object with a string \"cmd\"");
    }
    const std::string cmd = request["cmd"].get<std::string>();
    if (cmd == "reload") return reload();
    std::lock_guard<std::mutex> lock(control_mutex_);
    if (cmd == "status" || cmd == "stats") return status_json();
    if (cmd == "enable") return enable();
    if (cmd == "disable") return command(kDisable, "disable");
    if (cmd == "estop") return command(kEstop, "estop");
    if (cmd == "reset") {
      nlohmann::json reply = command(kReset, "reset");
      return reply;
    }
    if (cmd == "dump") return dump_json();
    return error_reply(fmt::format(
        "unknown command '{}' (status, stats, enable, disable, estop, reset, reload, dump)", cmd));
  } catch (const std::exception& e) {
    return error_reply(e.what());
  }
}

}  // namespace ctracc::app
