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
#include "ctracc/app/reload_plan.hpp"
#include "ctracc/app/simulated_robot.hpp"
#include "ctracc/app/theta_store.hpp"
#include "ctracc/app/vector_parsing.hpp"
#include "ctracc/config/config_error.hpp"
#include "ctracc/config/reference_limit_check.hpp"
#include "ctracc/control/controller_fingerprint.hpp"
#include "ctracc/hal/drive_fault.hpp"
#include "ctracc/hal/protocol/emcy_text.hpp"
#include "ctracc/hal/socketcan_bus.hpp"
#include "ctracc/model/urdf_loader.hpp"
#include "ctracc/rt/monotonic_clock.hpp"
#include "ctracc/rt/periodic_timer.hpp"
#include "ctracc/sim/simulated_joint_bus.hpp"
#include "ctracc/telemetry/tick_record_layout.hpp"
#include "ctracc/traj/approach_then_track.hpp"
#include "ctracc/traj/csv_reference.hpp"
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

std::unique_ptr<hal::JointBus> make_bus(const config::Config& c, bool free_running_clock) {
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
  // A free-running loop's clock is simulated: the feedback stamps follow the plant's time.
  options.time_source =
      free_running_clock ? sim::TimeSource::kPlantTime : sim::TimeSource::kMonotonic;
  options.feedback_stops_after_s = c.hal.sim.feedback_stops_after_s;
  options.brake = c.hal.sim.brake;
  return std::make_unique<sim::SimulatedJointBus>(std::move(plant), options);
}

nlohmann::json fault_json(const safety::FaultRecord& f) {
  if (f.cause == safety::FaultCause::kNone) return nullptr;
  nlohmann::json j = {{"cause", safety::to_string(f.cause)},
                      {"joint", f.joint >= 0 ? nlohmann::json(f.joint + 1) : nlohmann::json()},
                      {"value", f.value},
                      {"limit", f.limit},
                      {"code", f.code},
                      {"tick", f.tick},
                      {"time_s", f.time_s}};
  // What the drive's code means (an EMCY code in words), beside the number.
  if (f.cause == safety::FaultCause::kDriveFault)
    j["code_text"] = hal::describe_drive_fault(f.code);
  return j;
}

nlohmann::json latency_json(const rt::LatencySnapshot& s) {
  return {{"p50", s.p50_ns}, {"p99", s.p99_ns},   {"p999", s.p999_ns},
          {"max", s.max_ns}, {"mean", s.mean_ns}, {"count", s.count}};
}

nlohmann::json error_reply(const std::string& message) {
  return {{"ok", false}, {"error", message}};
}

// The reply to a request whose handling threw: error_reply(what) or, when even that cannot be
// built (std::bad_alloc), a null reply, which allocates nothing and which the control socket
// answers as an internal error. The control handlers are noexcept because an exception escaping
// one would end ctraccd (std::terminate) with the arm under control; so their catch handlers
// must not throw either.
nlohmann::json failure_reply(const char* what) noexcept {
  try {
    return error_reply(what);
  } catch (...) {
    return nullptr;
  }
}

nlohmann::json vector_json(const Eigen::VectorXd& v) {
  // Infinite limits ("none") are null in JSON, which has no infinity.
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i)
    out.push_back(std::isfinite(v[i]) ? nlohmann::json(v[i]) : nlohmann::json());
  return out;
}

// The limits every stop is planned with: the reference limits of `motion`.
traj::RestQuinticLimits stop_limits(const config::Config& c) {
  traj::RestQuinticLimits l;
  l.max_velocity_rad_s = c.motion.max_velocity_rad_s;
  l.max_acceleration_rad_s2 = c.motion.max_acceleration_rad_s2;
  l.min_duration_s = 0.05;
  l.max_duration_s = c.motion.stop_max_s;
  return l;
}

nlohmann::json limits_json(const safety::GuardOptions& g) {
  return {{"effort_limit_Nm", vector_json(g.effort_limit_Nm)},
          {"position_lower_rad", vector_json(g.position_lower_rad)},
          {"position_upper_rad", vector_json(g.position_upper_rad)},
          {"velocity_limit_rad_s", vector_json(g.velocity_limit_rad_s)},
          {"tracking_error_limit_rad", vector_json(g.tracking_error_limit_rad)},
          {"stale_feedback_ticks", g.stale_feedback_ticks},
          {"reaction", safety::to_string(g.reaction)}};
}

}  // namespace

config::Config load_daemon_config(const DaemonOptions& options) {
  config::Config c = config::load_config_file(options.config_path);
  // An override is the key's effective value: a reload compares it, not the file's.
  if (options.duration_s) {
    c.run.daemon_duration_s = *options.duration_s;
    c.values["run.daemon_duration_s"] = fmt::format("{:.17g}", *options.duration_s);
  }
  if (options.enable_on_start) {
    c.run.enable_on_start = *options.enable_on_start;
    c.values["run.enable_on_start"] = *options.enable_on_start ? "true" : "false";
  }
  if (options.log_path) c.values["telemetry.log_path"] = c.telemetry.log_path = *options.log_path;
  if (options.socket_path) {
    // The same check as the file's key, so that --check-config refuses what start would.
    if (const std::string problem = config::control_socket_path_problem(*options.socket_path);
        !problem.empty())
      throw config::ConfigError("--socket", "", problem);
    c.values["control_socket.path"] = c.control_socket.path = *options.socket_path;
  }
  if (options.state_dir) c.values["state_dir"] = c.state_dir = *options.state_dir;
  return c;
}

Daemon::Daemon(config::Config config, DaemonOptions options)
    : config_(std::move(config)),
      options_(std::move(options)),
      snapshot_(config_.dof()),
      period_s_(1.0 / config_.loop.rate_hz) {
  if (options_.free_running_clock && config_.hal.type != config::HalType::kSim)
    throw config::ConfigError(config_.file, "hal.type", "a free-running clock needs the sim HAL");
  // Before Θ is read: a second daemon on this state directory stops here (StateDirLockError,
  // naming the holder's PID), before it touches the drives or the files of the first.
  state_lock_ = std::make_unique<StateDirLock>(config_.state_dir);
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
      // On success the reason is the whole line, with the values capped to theta_max if any.
      theta_note_ = restored ? restored.reason
                             : fmt::format("Θ starts at theta_initial: {}", restored.reason);
    } catch (const std::exception& e) {
      theta_note_ = fmt::format("Θ starts at theta_initial: {}", e.what());
    }
    spdlog::info("{}", theta_note_);
  }
  try {
    guard_ = std::make_unique<safety::Guard>(config_.dof(), config_.safety.guard);
  } catch (const safety::SafetyOptionsError& e) {
    throw config::ConfigError(config_.file, "safety", e.what());
  }
  bus_ = make_bus(config_, options_.free_running_clock);
  if (!config_.telemetry.log_path.empty()) {
    telemetry::LogWriterOptions o;
    o.path = config_.telemetry.log_path;
    o.decimation = config_.telemetry.decimation;
    o.ring_capacity_records = config_.telemetry.ring_capacity_records;
    o.fsync_on_stop = config_.telemetry.fsync_on_stop;
    o.keep_previous = config_.telemetry.keep_logs;
    log_ = std::make_unique<telemetry::LogWriter>(o, config_.dof());
  }
  sink_ = std::make_unique<LogSink>(log_.get());
  // The setpoint stream's queue exists before start(): the stream server is made before the
  // loop starts (its socket file, like the control socket's, before other threads run).
  if (config_.streaming.enabled)
    stream_ = std::make_unique<StreamChannel>(config_.dof(), config_.streaming.queue_records);
  // The event log exists before the control socket does: a command that arrives while start()
  // runs is refused ("the loop is not running") and recorded like any other.
  EventLogOptions event_options;
  event_options.history = config_.telemetry.event_history;
  event_options.emcy_history = config_.telemetry.emcy_history;
  event_options.ring_records = config_.telemetry.event_ring_records;
  event_options.interfaces = bus_->interface_names();
  events_ = std::make_unique<EventLog>(event_options, config_.nominal.joint_names());
}

Daemon::~Daemon() {
  stop();
}

void Daemon::start() {
  if (started_.exchange(true)) return;
  bus_->start();
  {
    std::vector<std::string> lines = bus_->describe();
    for (const std::string& line : lines) spdlog::info("bus: {}", line);
    const std::lock_guard<std::mutex> lock(bus_description_mutex_);
    bus_description_ = std::move(lines);
  }
  // Where the robot is, before anything moves.
  traj::HoldReferenceOptions hold;
  hold.position = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(config_.dof()));
  placeholder_ = std::make_unique<traj::HoldReference>(hold);  // the loop plans its own
  cycle_ = std::make_unique<ControlCycle>(*bus_, *placeholder_, *controller_, *guard_, sink_.get());
  const hal::BusStatus status = cycle_->read_feedback();
  if (status != hal::BusStatus::kOk) {
    throw hal::HalError(
        fmt::format("no feedback from the drives at start ({})", hal::to_string(status)));
  }
  DaemonLoopOptions loop_options;
  loop_options.period_s = period_s_;
  loop_options.machine.disable_action = config_.safety.disable_action;
  loop_options.machine.stop_ramp_s = config_.loop.stop_ramp_s;
  loop_options.machine.brake_delay_s = config_.safety.brake_delay_s;
  loop_options.daemon_duration_s = config_.run.daemon_duration_s;
  loop_options.stop_limits = stop_limits(config_);
  loop_options.stream.start_tolerance_rad = config_.streaming.start_tolerance_rad;
  loop_options.stream.timeout_intervals = config_.streaming.timeout_intervals;
  loop_options.stream.first_timeout_s = config_.streaming.max_interval_s;
  loop_options.stream.delay_s = config_.streaming.delay_s;
  loop_options.teach = config_.teach.torque;
  loop_options.machine.teach_blend_s = config_.teach.blend_s;
  loop_ = std::make_unique<DaemonLoop>(*cycle_, *bus_, stats_, snapshot_, loop_options);
  if (stream_) loop_->attach_stream(*stream_);
  loop_->attach_events(events_->ring());
  if (config_.run.enable_on_start) {
    // Enable, then the configured trajectory through its approach, before the first tick.
    const Eigen::VectorXd q = cycle_->state().q;
    std::unique_ptr<traj::Reference> trajectory =
        make_trajectory(config_.trajectory, config_.dof(), q);
    if (const std::string problem = config::reference_limit_problem(config_, *trajectory);
        !problem.empty()) {
      throw hal::HalError("run.enable_on_start: the configured trajectory breaks a limit: " +
                          problem);
    }
    auto motion = std::make_unique<traj::ApproachThenTrack>(std::move(trajectory), q,
                                                            config_.trajectory.approach);
    MotionRequest request;
    request.kind = MotionRequest::Kind::kTrack;
    request.trajectory = motion.get();
    request.expected_start = q;
    LoopChanges changes;
    changes.motion = &request;
    loop_->apply_before_start(kCommandEnable, changes);  // the loop thread does not run yet
    if (changes.motion_refusal != MotionRefusal::kNone) {
      throw hal::HalError(fmt::format("run.enable_on_start: the trajectory did not start ({})",
                                      to_string(changes.motion_refusal)));
    }
    trajectory_ = std::move(motion);
  }
  if (log_) log_->start();
  events_->start();

  rt::RtThreadOptions t;
  t.name = "ctracc-loop";
  t.stack_size_bytes = config_.loop.stack_size_bytes;
  t.fifo_priority = config_.loop.fifo_priority;
  t.cpus = config_.loop.cpus;
  t.prefault_stack_bytes =
      std::min<std::size_t>(config_.loop.stack_size_bytes / 2, std::size_t{256} * 1024);
  start_time_ns_.store(rt::monotonic_now_ns());
  loop_running_.store(true);
  thread_.start(t, [this] { loop_body(); });
  for (const rt::SetupResult& r : thread_.setup_results()) {
    if (!r.ok) spdlog::warn("loop thread: {} (running on without it)", r.message);
  }
}

void Daemon::loop_body() noexcept {
  rt::PeriodicTimerOptions timer_options;
  timer_options.rate_hz = config_.loop.rate_hz;
  rt::PeriodicTimer timer(timer_options);
  if (options_.free_running_clock) {
    // Deadlines (k + 1) P on a simulated clock, never slept to.
    const std::int64_t period_ns = timer.period_ns();
    loop_->begin(period_ns);
    rt::TickTiming timing;
    do {
      timing.deadline_ns = static_cast<std::int64_t>(timing.index + 1) * period_ns;
      timing.wake_ns = timing.deadline_ns;
      ++timing.index;
    } while (loop_->tick(timing));
  } else {
    timer.start();
    loop_->begin(timer.first_deadline_ns());
    while (loop_->tick(timer.wait())) {
    }
  }
  loop_running_.store(false);
}

void Daemon::request_stop() noexcept {
  stop_requested_.store(true);
  if (loop_) loop_->post(kCommandStop);
}

void Daemon::request_stop_now() noexcept {
  stop_requested_.store(true);
  if (loop_) loop_->post(kCommandStopNow);
}

double Daemon::stop_bound_s() const noexcept {
  // The deceleration to rest, leaving power, and a fault during either with its reaction.
  return config_.motion.stop_max_s + config_.safety.brake_delay_s + 2.0 * config_.loop.stop_ramp_s +
         1.0;
}

bool Daemon::wait_for_loop_end(double timeout_s) const {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (loop_running_.load()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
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
  // The loop ends within stop_bound_s() of loop time: the ramp, or the fault reaction's bound.
  // Past it (wall time: the loop may have been starved), the loop is told to end now.
  if (!wait_for_loop_end(stop_bound_s())) {
    spdlog::warn("ctraccd: the stop took longer than {:.1f} s: ending the loop now",
                 stop_bound_s());
    request_stop_now();
  }
  thread_.join();
  events_->stop();  // the loop's last events (the stop's states) are logged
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
        fmt::format("telemetry log {}: {} rows written, {} lost ({} dropped, {} not written){}",
                    config_.telemetry.log_path, s.counters.written, s.counters.lost,
                    s.counters.dropped, s.counters.write_failed, s.ok ? "" : " (" + s.error + ")");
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
      safety::describe(guard_->faulted() ? guard_->fault() : v.fault), log_line, theta_line);
  return summary_;
}

bool Daemon::hand_over(LoopChanges& changes) {
  const auto timeout = reply_deadline() - std::chrono::steady_clock::now();
  return loop_->hand_over().offer_and_wait(&changes, timeout, [this] {
    return loop_running_.load();
  }) == rt::HandOverResult::kApplied;
}

nlohmann::json Daemon::enable() {
  const LoopView v = snapshot_.read();
  if (!loop_running_.load()) return error_reply("the loop is not running");
  if (v.state != DaemonState::kDisabled) {
    return error_reply(fmt::format("cannot enable while {}{}", to_string(v.state),
                                   v.state == DaemonState::kFaulted ? " (reset first)" : ""));
  }
  return command(kCommandEnable, "enable");
}

nlohmann::json Daemon::hold() {
  const LoopView v = snapshot_.read();
  if (!loop_running_.load()) return error_reply("the loop is not running");
  if (v.state == DaemonState::kDisabled || v.state == DaemonState::kFaulted || v.exit_pending) {
    return error_reply(fmt::format("cannot hold while {}", to_string(v.state)));
  }
  return command(kCommandHold, "hold");
}

nlohmann::json Daemon::teach() {
  const LoopView v = snapshot_.read();
  if (v.state == DaemonState::kTeach) return error_reply("already in teach");
  nlohmann::json refused = refuse_unless_holding(v, "teach");
  if (!refused.is_null()) return refused;
  nlohmann::json reply = command(kCommandTeach, "teach");
  // The state may have changed between the check and the tick (a fault, a stream).
  const LoopView after = snapshot_.read();
  if (after.state != DaemonState::kTeach)
    return error_reply(fmt::format("cannot teach while {}", to_string(after.state)));
  return reply;
}

nlohmann::json Daemon::start_motion(MotionRequest& request, const char* name) {
  LoopChanges changes;
  changes.motion = &request;
  if (!hand_over(changes)) return error_reply("the loop did not take the motion in time");
  if (changes.motion_refusal == MotionRefusal::kState) {
    return error_reply(fmt::format("cannot {} while {}{}", name, to_string(changes.state_after),
                                   changes.state_after == DaemonState::kDisabled ? " (enable first)"
                                   : changes.state_after == DaemonState::kFaulted ? " (reset first)"
                                   : changes.state_after == DaemonState::kMoving ||
                                           changes.state_after == DaemonState::kTracking ||
                                           changes.state_after == DaemonState::kStreaming ||
                                           changes.state_after == DaemonState::kTeach
                                       ? " (hold first)"
                                       : ""));
  }
  if (changes.motion_refusal == MotionRefusal::kLimits) {
    // No duration asked: no quintic from the arm's velocity and acceleration now (a running
    // move's) keeps within the limits at any duration; `hold` first brings it to rest.
    if (!(request.duration_s > 0.0)) {
      return error_reply(
          "no move from where the arm is, at its velocity and acceleration now, keeps within "
          "motion.max_velocity_rad_s and motion.max_acceleration_rad_s2 (hold first, or ask "
          "for higher limits)");
    }
    return error_reply(fmt::format(
        "a move of {:g} s from where the arm is would exceed motion.max_velocity_rad_s or "
        "motion.max_acceleration_rad_s2 (give a longer --duration, or none)",
        request.duration_s));
  }
  if (changes.motion_refusal != MotionRefusal::kNone)
    return error_reply(std::string(name) + ": " + to_string(changes.motion_refusal));
  // As for commands: a status after this reply shows the motion (not the state before it).
  await_published_tick(reply_deadline());
  return {{"ok", true},
          {"command", name},
          {"state", to_string(changes.state_after)},
          {"duration_s", changes.motion_duration_s}};
}

nlohmann::json Daemon::refuse_unless_holding(const LoopView& v, const char* name) const {
  if (!loop_running_.load()) return error_reply("the loop is not running");
  if (v.state == DaemonState::kHolding) return nullptr;
  return error_reply(
      fmt::format("cannot {} while {}{}", name, to_string(v.state),
                  v.state == DaemonState::kDisabled  ? " (enable first)"
                  : v.state == DaemonState::kFaulted ? " (reset first)"
                  : v.state == DaemonState::kMoving || v.state == DaemonState::kTracking ||
                          v.state == DaemonState::kStreaming || v.state == DaemonState::kTeach ||
                          v.state == DaemonState::kStopping
                      ? " (hold first)"
                      : ""));
}

nlohmann::json Daemon::start_trajectory(std::unique_ptr<traj::Reference> trajectory,
                                        const LoopView& v, const char* name) {
  // Every reference is checked before the loop may follow it; the guard's limits stay the
  // second line of defence in the tick.
  const std::string problem = config::reference_limit_problem(config_, *trajectory);
  if (!problem.empty())
    return error_reply(fmt::format("{}: the trajectory breaks a limit: {}", name, problem));
  // The approach starts where the arm is held: the published reference position.
  std::unique_ptr<traj::ApproachThenTrack> motion;
  try {
    motion = std::make_unique<traj::ApproachThenTrack>(std::move(trajectory), v.qd,
                                                       config_.trajectory.approach);
  } catch (const std::exception& e) {
    return error_reply(fmt::format("{}: cannot plan the approach: {}", name, e.what()));
  }
  MotionRequest request;
  request.kind = MotionRequest::Kind::kTrack;
  request.trajectory = motion.get();
  request.expected_start = v.qd;
  nlohmann::json reply = start_motion(request, name);
  if (reply.value("ok", false)) {
    trajectory_ = std::move(motion);  // the previous one is no longer sampled
    reply["approach_s"] = reply["duration_s"];
    reply["trajectory_s"] = std::isfinite(trajectory_->trajectory().duration_s())
                                ? nlohmann::json(trajectory_->trajectory().duration_s())
                                : nlohmann::json();  // runs until hold, disable or a stop
    reply.erase("duration_s");
  }
  return reply;
}

nlohmann::json Daemon::track() {
  const LoopView v = snapshot_.read();
  if (nlohmann::json refusal = refuse_unless_holding(v, "track"); !refusal.is_null())
    return refusal;
  std::unique_ptr<traj::Reference> trajectory;
  try {
    trajectory = make_trajectory(config_.trajectory, config_.dof(), v.qd);
  } catch (const std::exception& e) {
    return error_reply(std::string("track: ") + e.what());
  }
  return start_trajectory(std::move(trajectory), v, "track");
}

nlohmann::json Daemon::play(const nlohmann::json& request) {
  const LoopView v = snapshot_.read();
  if (!request.contains("file") || !request["file"].is_string())
    return error_reply("play: \"file\" (the path of a CSV file of t,q1,...,qn) is required");
  const std::string file = request["file"].get<std::string>();
  // The daemon's working directory is not the client's: ctraccctl sends an absolute path.
  if (file.empty() || file.front() != '/')
    return error_reply(fmt::format("play: '{}': the path must be absolute", file));
  if (request.contains("loop") && !request["loop"].is_boolean())
    return error_reply("play: \"loop\" must be true or false");
  const bool loop = request.value("loop", false);
  if (nlohmann::json refusal = refuse_unless_holding(v, "play"); !refusal.is_null()) return refusal;
  std::unique_ptr<traj::Reference> trajectory;
  try {
    traj::CsvReferenceOptions o;
    o.path = file;
    o.expected_dof = config_.dof();
    o.loop = loop;  // a periodic spline: the first row's state follows the last row's
    // At rest at the first and the last row: the approach ends at rest there, and the hold
    // that follows the last row starts without a velocity step.
    o.end_condition = traj::SplineEnd::kClampedAtRest;
    trajectory = std::make_unique<traj::CsvReference>(o);
  } catch (const std::exception& e) {
    return error_reply(std::string("play: ") + e.what());
  }
  nlohmann::json reply = start_trajectory(std::move(trajectory), v, "play");
  if (reply.value("ok", false)) {
    reply["file"] = file;
    reply["loop"] = loop;
  }
  return reply;
}

nlohmann::json Daemon::move(const nlohmann::json& request) {
  const std::size_t n = config_.dof();
  const auto index = static_cast<Eigen::Index>(n);
  if (!loop_running_.load()) return error_reply("the loop is not running");
  const auto numbers = [&](const char* key, bool required,
                           const Eigen::VectorXd& fallback) -> Eigen::VectorXd {
    if (!request.contains(key)) {
      if (required) throw UsageError(fmt::format("move: \"{}\" is required", key));
      return fallback;
    }
    const nlohmann::json& j = request[key];
    Eigen::VectorXd out(index);
    if (j.is_number()) {
      out.setConstant(j.get<double>());
    } else if (j.is_array() && j.size() == n) {
      for (std::size_t k = 0; k < n; ++k) {
        if (!j[k].is_number()) throw UsageError(fmt::format("move: \"{}\" has a non-number", key));
        out[static_cast<Eigen::Index>(k)] = j[k].get<double>();
      }
    } else {
      throw UsageError(fmt::format("move: \"{}\" must be a number or {} numbers", key, n));
    }
    for (Eigen::Index i = 0; i < index; ++i) {
      if (!std::isfinite(out[i]))
        throw UsageError(fmt::format("move: \"{}\" of joint {} is not finite", key, i + 1));
    }
    return out;
  };
  MotionRequest m;
  m.kind = MotionRequest::Kind::kMove;
  try {
    if (request.contains("to") && !request["to"].is_array())
      throw UsageError(fmt::format("move: \"to\" must be a list of {} positions", n));
    m.target = numbers("to", true, {});
    const config::MotionConfig& limits = config_.motion;
    m.limits = stop_limits(config_);
    m.limits.max_velocity_rad_s = numbers("max_velocity_rad_s", false, limits.max_velocity_rad_s);
    m.limits.max_acceleration_rad_s2 =
        numbers("max_acceleration_rad_s2", false, limits.max_acceleration_rad_s2);
    m.limits.max_duration_s = 600.0;
    const safety::GuardOptions& g = config_.safety.guard;
    for (Eigen::Index i = 0; i < index; ++i) {
      if (!(m.limits.max_velocity_rad_s[i] > 0.0) ||
          m.limits.max_velocity_rad_s[i] > limits.max_velocity_rad_s[i]) {
        throw UsageError(fmt::format(
            "move: max_velocity_rad_s of joint {} must be in (0, {:g}] (motion.max_velocity_rad_s)",
            i + 1, limits.max_velocity_rad_s[i]));
      }
      if (!(m.limits.max_acceleration_rad_s2[i] > 0.0) ||
          m.limits.max_acceleration_rad_s2[i] > limits.max_acceleration_rad_s2[i]) {
        throw UsageError(
            fmt::format("move: max_acceleration_rad_s2 of joint {} must be in (0, "
                        "{:g}] (motion.max_acceleration_rad_s2)",
                        i + 1, limits.max_acceleration_rad_s2[i]));
      }
      if (m.target[i] < g.position_lower_rad[i] || m.target[i] > g.position_upper_rad[i]) {
        throw UsageError(fmt::format(
            "move: joint {} target {:g} rad is outside the position limits [{:g}, {:g}]", i + 1,
            m.target[i], g.position_lower_rad[i], g.position_upper_rad[i]));
      }
    }
    if (request.contains("duration_s")) {
      if (!request["duration_s"].is_number())
        throw UsageError("move: \"duration_s\" must be a number");
      m.duration_s = request["duration_s"].get<double>();
      if (!(m.duration_s > 0.0) || !(m.duration_s <= 600.0))
        throw UsageError("move: \"duration_s\" must be in (0, 600] s");
    }
  } catch (const UsageError& e) {
    return error_reply(e.what());
  }
  return start_motion(m, "move");
}

nlohmann::json Daemon::command(LoopCommand c, const char* name) {
  if (!loop_running_.load()) return error_reply("the loop is not running");
  loop_->post(c);
  // Wait until the loop has consumed it and published a tick after it, so that the reply shows
  // its effect.
  const auto deadline = reply_deadline();
  while ((loop_->pending_commands() & c) != 0 && loop_running_.load() &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  await_published_tick(deadline);
  return {{"ok", true}, {"command", name}, {"state", to_string(snapshot_.read().state)}};
}

std::chrono::steady_clock::time_point Daemon::reply_deadline() const {
  // The loop takes a change at its next tick; give it a generous 50 periods (and 50 ms).
  return std::chrono::steady_clock::now() +
         std::chrono::duration_cast<std::chrono::steady_clock::duration>(
             std::chrono::duration<double>(50 * period_s_ + 0.05));
}

void Daemon::await_published_tick(std::chrono::steady_clock::time_point deadline) const {
  // The loop publishes its snapshot at the end of the tick that applied a change; a tick
  // published after this call has begun includes it, so a status read after the reply sees it.
  const std::uint64_t seen = snapshot_.tick();
  while (snapshot_.tick() == seen && loop_running_.load() &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
}

nlohmann::json Daemon::reload() noexcept {
  std::lock_guard<std::mutex> lock(control_mutex_);
  try {
    const auto refuse = [this](const std::string& message) {
      ++reloads_refused_;
      events_->record("reload", 4, "reload refused, the running configuration stays: " + message,
                      {{"OK", "false"}, {"ERROR", message}});
      return error_reply(message);
    };
    if (!loop_running_.load()) return refuse("the loop is not running");
    if (stop_requested_.load() || snapshot_.read().exit_pending)
      return refuse("the daemon is stopping");
    config::Config next;
    try {
      next = load_daemon_config(options_);
    } catch (const std::exception& e) {
      return refuse(e.what());
    }
    const ReloadPlan plan = plan_reload(config_.values, next.values);
    if (!plan.refused.empty()) {
      nlohmann::json reply = refuse(plan.refusal(next.file));
      reply["refused"] = plan.refused;
      return reply;
    }
    // Everything is built before anything is handed over: a refusal here changes nothing.
    std::unique_ptr<control::Ctracc> controller;
    if (plan.controller_changed) {
      try {
        controller = std::make_unique<control::Ctracc>(next.nominal, next.controller);
      } catch (const std::exception& e) {
        return refuse(fmt::format("{}: controller: {}", next.file, e.what()));
      }
    }
    std::unique_ptr<safety::GuardLimits> limits;
    if (plan.limits_changed) {
      try {
        limits = std::make_unique<safety::GuardLimits>(next.dof(), next.safety.guard);
      } catch (const std::exception& e) {
        return refuse(fmt::format("{}: safety: {}", next.file, e.what()));
      }
    }
    std::unique_ptr<traj::RestQuinticLimits> motion;
    if (plan.motion_changed) motion = std::make_unique<traj::RestQuinticLimits>(stop_limits(next));
    // The same rule bases (same fingerprint): the learned Θ is kept, copied over at the swap.
    const bool keep_theta =
        controller && controller->rule_base_count() > 0 &&
        controller_fingerprint(*controller) == controller_fingerprint(*controller_);
    const bool teach = plan.teach_changed;
    if (controller || limits || motion || teach) {
      LoopChanges changes;
      changes.teach = teach ? &next.teach.torque : nullptr;  // copied by the loop
      changes.teach_blend_s = next.teach.blend_s;
      changes.controller = controller.get();
      changes.adopt_theta = keep_theta;
      changes.limits = limits.get();
      changes.stop_limits = motion.get();  // copied by the loop
      if (!hand_over(changes)) return refuse("the loop did not take the new configuration in time");
      // Acknowledged: the loop no longer uses what these replace, which is released here.
      if (controller) controller_ = std::move(controller);
      if (limits) limits_ = std::move(limits);
    }
    config_.controller = next.controller;
    config_.safety = next.safety;
    config_.motion = next.motion;
    config_.teach = next.teach;
    config_.trajectory = next.trajectory;
    config_.values = next.values;
    ++reloads_applied_;
    const char* theta = !plan.controller_changed ? "unchanged" : keep_theta ? "kept" : "reset";
    if (plan.changed()) {
      std::string keys;
      for (const auto& k : plan.applied) keys += (keys.empty() ? "" : ", ") + k;
      for (const auto& k : plan.next_enable) keys += (keys.empty() ? "" : ", ") + k;
      events_->record("reload", 5, fmt::format("reloaded {}: {} (Θ {})", next.file, keys, theta),
                      {{"OK", "true"}, {"APPLIED", keys}, {"THETA", theta}});
    } else {
      events_->record("reload", 5, fmt::format("reloaded {}: nothing changed", next.file),
                      {{"OK", "true"}, {"APPLIED", ""}});
    }
    return {{"ok", true},
            {"command", "reload"},
            {"config", next.file},
            {"applied", plan.applied},
            {"next_enable", plan.next_enable},
            {"theta", theta}};
  } catch (const std::exception& e) {
    ++reloads_refused_;
    try {
      events_->record("reload", 4,
                      std::string("reload refused, the running configuration stays: ") + e.what(),
                      {{"OK", "false"}, {"ERROR", e.what()}});
    } catch (...) {
      // The event is lost; the reply still goes out.
    }
    return failure_reply(e.what());
  } catch (...) {
    ++reloads_refused_;
    return failure_reply("reload failed: an exception that is not a std::exception");
  }
}

bool Daemon::healthy() const {
  const LoopView v = snapshot_.read();
  return loop_running_.load() && v.state != DaemonState::kFaulted;
}

std::vector<std::string> Daemon::joint_names() const {
  const std::lock_guard<std::mutex> lock(control_mutex_);
  return config_.nominal.joint_names();
}

traj::ReferenceLimits Daemon::stream_limits() const {
  const std::lock_guard<std::mutex> lock(control_mutex_);
  return config::reference_limits(config_);
}

nlohmann::json Daemon::status_json() const {
  return status_reply(snapshot_.read(), stats_.snapshot());
}

nlohmann::json Daemon::status_reply(const LoopView& v, const rt::LoopStatisticsSnapshot& st) const {
  const hal::BusCounters bc = bus_->counters();
  nlohmann::json drives = nlohmann::json::array();
  nlohmann::json links = nlohmann::json::array();
  {
    const std::lock_guard<std::mutex> lock(bus_description_mutex_);
    for (const std::string& line : bus_description_) drives.push_back(line);
  }
  for (const std::string& line : bus_->link_report()) links.push_back(line);
  // Each drive's last EMCYs (the event log keeps them), oldest first.
  nlohmann::json emcy = nlohmann::json::array();
  const std::vector<std::vector<EmcyRecord>> history = events_->emcy_history();
  const std::vector<std::string> names = config_.nominal.joint_names();
  for (std::size_t j = 0; j < history.size(); ++j) {
    for (const EmcyRecord& r : history[j]) {
      std::string bytes = hal::protocol::canopen::manufacturer_bytes_text(r.manufacturer);
      bytes.erase(std::remove(bytes.begin(), bytes.end(), ' '), bytes.end());
      emcy.push_back({{"joint", j < names.size() ? names[j] : std::to_string(j + 1)},
                      {"time", r.time},
                      {"code", fmt::format("{:04X}", r.code)},
                      {"text", hal::protocol::canopen::emcy_code_text(r.code)},
                      {"error_register", fmt::format("{:02X}", r.error_register)},
                      {"manufacturer", bytes}});
    }
  }
  nlohmann::json log = nullptr;
  if (log_) {
    const auto lc = log_->counters();
    // Every record not in the file counts as dropped: the ring was full, or a write failed.
    log = {{"path", config_.telemetry.log_path},
           {"rows", lc.written},
           {"dropped", lc.lost},
           {"ring_dropped", lc.dropped},
           {"write_failed", lc.write_failed}};
    if (const std::string e = log_->error(); !e.empty()) log["error"] = e;
  }
  return {
      {"ok", true},
      {"state", to_string(v.state)},
      {"stopping", v.exit_pending},
      {"config", config_.file},
      {"uptime_s",
       start_time_ns_.load() == 0
           ? 0.0
           : static_cast<double>(rt::monotonic_now_ns() - start_time_ns_.load()) * 1e-9},
      {"ticks", st.ticks},
      {"loop_time_s", v.loop_time_s},
      {"rate_hz", config_.loop.rate_hz},
      {"fault", fault_json(v.fault)},
      {"limits", limits_json(config_.safety.guard)},
      {"motion",
       {{"max_velocity_rad_s", vector_json(config_.motion.max_velocity_rad_s)},
        {"max_acceleration_rad_s2", vector_json(config_.motion.max_acceleration_rad_s2)},
        {"stop_max_s", config_.motion.stop_max_s}}},
      {"reloads", {{"applied", reloads_applied_}, {"refused", reloads_refused_}}},
      {"latency",
       {{"wake_ns", latency_json(st.wake_latency)}, {"compute_ns", latency_json(st.compute_time)}}},
      {"overruns", st.overrun_ticks},
      {"missed_periods", st.missed_periods},
      {"joints", config_.nominal.joint_names()},
      {"q", json_vector(v.q)},
      {"dq", json_vector(v.dq)},
      {"qd", json_vector(v.qd)},
      {"tau", json_vector(v.tau)},
      {"rho", json_vector(v.rho)},
      {"log", log},
      {"stream", stream_ ? nlohmann::json{{"session", v.stream.session},
                                          {"active", v.stream.active},
                                          {"applied_sequence", v.stream.applied_sequence},
                                          {"ended", to_string(v.stream.end)}}
                         : nlohmann::json(nullptr)},
      {"bus",
       {{"frames_sent", bc.frames_sent},
        {"frames_received", bc.frames_received},
        {"malformed", bc.malformed_frames},
        {"errors", bc.bus_errors + bc.send_errors},
        {"drives", drives},
        {"interfaces", links},
        {"emcy", emcy},
        {"events_lost", bus_->events_lost()}}}};
}

nlohmann::json Daemon::dump_json() const {
  // Only a latched fault's snapshot is stable: no new fault can freeze until a reset, and reset
  // goes through control_mutex_, which the caller holds.
  const LoopView v = snapshot_.read();
  if (v.state != DaemonState::kFaulted && !stopped_.load()) {
    return error_reply(fmt::format("no latched fault to dump (state {})", to_string(v.state)));
  }
  const safety::Guard& g = *guard_;
  if (g.postmortem_size() == 0) return error_reply("no post-mortem record");
  // The telemetry log's columns and then the torque asked for (safety/guard.hpp), so that
  // `ctracc report` reads the dump as it reads a log.
  const telemetry::TickRecordLayout layout(config_.dof());
  nlohmann::json columns = layout.column_names();
  for (std::size_t j = 1; j <= config_.dof(); ++j) columns.push_back(fmt::format("tau_req{}", j));
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t i = 0; i < g.postmortem_size(); ++i) {
    const auto r = g.postmortem_record(i);
    nlohmann::json row = std::vector<double>(r.begin(), r.end());
    const auto state = telemetry::row_state_name(r[layout.state_index()]);
    row[layout.state_index()] = state ? std::string(*state) : std::string("unknown");
    rows.push_back(std::move(row));
  }
  return {{"ok", true},
          {"fault", fault_json(g.postmortem_fault())},
          {"columns", columns},
          {"rows", rows}};
}

nlohmann::json Daemon::handle(const nlohmann::json& request) noexcept {
  nlohmann::json reply = dispatch(request);
  record_command(request, reply);
  return reply;
}

void Daemon::record_command(const nlohmann::json& request, const nlohmann::json& reply) noexcept {
  try {
    if (!request.is_object() || !request.contains("cmd") || !request["cmd"].is_string()) return;
    const std::string cmd = request["cmd"].get<std::string>();
    // Queries change nothing: only what an operator did is an event.
    if (cmd == "status" || cmd == "stats" || cmd == "metrics" || cmd == "subscribe" ||
        cmd == "dump" || cmd == "events")
      return;
    std::vector<std::pair<std::string, std::string>> fields{{"COMMAND", cmd}};
    std::string who = "a client in the process";
    const auto peer = request.find("peer");
    if (peer != request.end() && peer->is_object() && peer->contains("uid")) {
      const std::string uid = (*peer)["uid"].dump();
      const std::string pid = peer->value("pid", nlohmann::json()).dump();
      who = fmt::format("uid {} (pid {})", uid, pid);
      fields.emplace_back("UID", uid);
      fields.emplace_back("PID", pid);
    }
    const bool ok = reply.value("ok", false);
    fields.emplace_back("OK", ok ? "true" : "false");
    std::string outcome;
    if (ok) {
      outcome = reply.contains("state") && reply["state"].is_string()
                    ? "ok, state " + reply["state"].get<std::string>()
                    : "ok";
    } else {
      const std::string error = reply.value("error", std::string("refused"));
      outcome = "refused: " + error;
      fields.emplace_back("ERROR", error);
    }
    events_->record("command", cmd == "estop" ? 4 : 5,
                    fmt::format("{} from {}: {}", cmd, who, outcome), std::move(fields));
  } catch (...) {
    // An event that cannot be formatted is not worth failing the reply for.
  }
}

nlohmann::json Daemon::events_json(const nlohmann::json& request) const {
  const auto after = request.value("after", std::uint64_t{0});
  const auto max = std::min<std::uint64_t>(request.value("max", std::uint64_t{100}), 10000);
  nlohmann::json list = nlohmann::json::array();
  for (const EventRecord& r : events_->since(after, static_cast<std::size_t>(max)))
    list.push_back(event_json(r));
  return {{"ok", true}, {"events", list}, {"lost", events_->lost()}};
}

nlohmann::json Daemon::dispatch(const nlohmann::json& request) noexcept {
  try {
    if (!request.is_object() || !request.contains("cmd") || !request["cmd"].is_string()) {
      return error_reply("a request is a JSON object with a string \"cmd\"");
    }
    const std::string cmd = request["cmd"].get<std::string>();
    // An estop never waits behind another request (a reload solving its Riccati equation): it
    // touches only the loop's mailbox and the published snapshot.
    if (cmd == "estop") return command(kCommandEstop, "estop");
    if (cmd == "reload") return reload();
    std::lock_guard<std::mutex> lock(control_mutex_);
    if (cmd == "status" || cmd == "stats") return status_json();
    if (cmd == "metrics") return metrics_json();
    if (cmd == "subscribe") return subscribe_json(request);
    if (cmd == "enable") return enable();
    if (cmd == "hold") return hold();
    if (cmd == "teach") return teach();
    if (cmd == "move") return move(request);
    if (cmd == "track") return track();
    if (cmd == "play") return play(request);
    if (cmd == "disable") return command(kCommandDisable, "disable");
    if (cmd == "reset") return command(kCommandReset, "reset");
    if (cmd == "dump") return dump_json();
    if (cmd == "events") return events_json(request);
    if (cmd == "sdo") return sdo(request);
    return error_reply(fmt::format(
        "unknown command '{}' (status, stats, enable, move, track, play, hold, teach, disable, "
        "estop, reset, reload, dump, events, sdo, metrics, subscribe)",
        cmd));
  } catch (const std::exception& e) {
    return failure_reply(e.what());
  } catch (...) {
    return failure_reply("an exception that is not a std::exception");
  }
}

}  // namespace ctracc::app
