// YAML -> config::Config. Every section is read through YamlMap, which records the keys it
// reads (and their effective values, Config::values), refuses the rest, and names FILE: key.path
// in every error. The sections live in *_section.cpp; this file holds the small ones and the
// order in which they are read.

#include <fmt/format.h>
#include <sys/un.h>

#include <cstdlib>
#include <set>

#include "ctracc/config/config.hpp"
#include "ctracc/config/config_error.hpp"
#include "ctracc/config/reference_limit_check.hpp"
#include "ctracc/telemetry/tick_record_layout.hpp"
#include "ctracc/traj/trajectory_error.hpp"
#include "sections.hpp"
#include "value_text.hpp"
#include "yaml_document.hpp"
#include "yaml_reader.hpp"

namespace ctracc::config {
namespace {

using detail::YamlMap;

RobotConfig read_robot(YamlMap m) {
  RobotConfig r;
  if (!m.has("urdf")) m.fail("urdf", "required key is missing");
  r.urdf = m.path_value("urdf", "");
  r.chain.base_link = m.string("base_link", "");
  r.chain.tip_link = m.string("tip_link", "");
  r.joints = m.strings("joints");
  r.gravity = m.vector("gravity_m_s2", 3, r.gravity);
  m.finish();
  return r;
}

model::Chain load_nominal(YamlMap& root, const RobotConfig& robot) {
  try {
    model::Chain chain = model::load_urdf_file(robot.urdf, robot.chain);
    chain.gravity = robot.gravity;
    if (!robot.joints.empty() && robot.joints != chain.joint_names()) {
      std::string names;
      for (const auto& n : chain.joint_names()) names += (names.empty() ? "" : ", ") + n;
      root.map("robot").fail("joints",
                             fmt::format("do not match the URDF chain's joints ({})", names));
    }
    root.record("robot.urdf.content", detail::file_content_hash(robot.urdf));
    return chain;
  } catch (const model::UrdfError& e) {
    throw ConfigError(root.file(), "robot.urdf", e.what());
  }
}

LoopConfig read_loop(YamlMap m) {
  LoopConfig l;
  l.rate_hz = m.number_in("rate_hz", l.rate_hz, 250.0, 8000.0);
  l.fifo_priority = static_cast<int>(m.integer_in("fifo_priority", l.fifo_priority, 0, 99));
  const YAML::Node cpus = m.node("cpus");
  if (cpus.IsDefined() && !cpus.IsNull()) {
    if (!cpus.IsSequence()) m.fail("cpus", "expected a list of CPU numbers");
    std::set<int> seen;
    for (const auto& c : cpus) {
      long cpu = -1;
      if (!detail::parse_yaml_integer(c, cpu).empty() || cpu < 0 || cpu > 1023) {
        m.fail("cpus", "every entry must be a CPU number 0-1023");
      }
      if (!seen.insert(static_cast<int>(cpu)).second)
        m.fail("cpus", fmt::format("CPU {} is listed twice", cpu));
      l.cpus.push_back(static_cast<int>(cpu));
    }
  }
  std::string cpu_text = "[";
  for (std::size_t i = 0; i < l.cpus.size(); ++i)
    cpu_text += fmt::format("{}{}", i == 0 ? "" : ", ", l.cpus[i]);
  m.record("cpus", cpu_text + "]");
  l.lock_memory = m.boolean("lock_memory", l.lock_memory);
  l.other_thread_stack_bytes = static_cast<std::size_t>(
      m.integer_in("other_thread_stack_kib", static_cast<long>(l.other_thread_stack_bytes / 1024),
                   64, 65536) *
      1024);
  l.stop_ramp_s = m.number_in("stop_ramp_s", l.stop_ramp_s, 0.0, 60.0);
  l.stack_size_bytes = static_cast<std::size_t>(
      m.integer_in("stack_size_kib", static_cast<long>(l.stack_size_bytes / 1024), 64, 65536) *
      1024);
  m.finish();
  return l;
}

TelemetryConfig read_telemetry(YamlMap m, std::size_t n) {
  TelemetryConfig t;
  t.log_path = m.path_value("log_path", "");
  t.decimation = static_cast<std::size_t>(m.integer_in("decimation", 1, 1, 100000));
  const long capacity = m.integer_in("ring_capacity_records", 8192, 16, 1L << 24);
  if ((capacity & (capacity - 1)) != 0)
    m.fail("ring_capacity_records", fmt::format("{} is not a power of two", capacity));
  // One record is a tick of telemetry::TickRecordLayout: 2 + 6 n doubles.
  const std::size_t record_bytes = telemetry::TickRecordLayout(n).width() * sizeof(double);
  if (static_cast<std::size_t>(capacity) > kMaxTelemetryRingBytes / record_bytes) {
    std::size_t largest = 16;
    while (2 * largest <= kMaxTelemetryRingBytes / record_bytes) largest *= 2;
    m.fail("ring_capacity_records",
           fmt::format("{} records of {} bytes ({} joints) need {} bytes, more than the {} MiB "
                       "the ring may lock in memory (at most {} records)",
                       capacity, record_bytes, n, static_cast<std::size_t>(capacity) * record_bytes,
                       kMaxTelemetryRingBytes >> 20, largest));
  }
  t.ring_capacity_records = static_cast<std::size_t>(capacity);
  t.fsync_on_stop = m.boolean("fsync_on_stop", t.fsync_on_stop);
  t.keep_logs =
      static_cast<std::size_t>(m.integer_in("keep_logs", static_cast<long>(t.keep_logs), 0, 100));
  t.event_history = static_cast<std::size_t>(
      m.integer_in("event_history", static_cast<long>(t.event_history), 1, 65536));
  t.emcy_history = static_cast<std::size_t>(
      m.integer_in("emcy_history", static_cast<long>(t.emcy_history), 1, 1024));
  const long events =
      m.integer_in("event_ring_records", static_cast<long>(t.event_ring_records), 16, 65536);
  if ((events & (events - 1)) != 0)
    m.fail("event_ring_records", fmt::format("{} is not a power of two", events));
  t.event_ring_records = static_cast<std::size_t>(events);
  m.finish();
  return t;
}

ControlSocketConfig read_control_socket(YamlMap m) {
  ControlSocketConfig s;
  s.path = m.path_value("path", s.path);
  if (const std::string problem = control_socket_path_problem(s.path); !problem.empty())
    m.fail("path", problem);
  const std::string mode = m.string("mode", "0660");
  char* end = nullptr;
  const unsigned long mode_value = std::strtoul(mode.c_str(), &end, 8);
  if (mode.empty() || mode[0] == '-' || mode[0] == '+' || *end != '\0' || mode_value > 0777)
    m.fail("mode", fmt::format("'{}' is not an octal file mode like 0660", mode));
  s.mode = static_cast<unsigned>(mode_value);
  m.record("mode", fmt::format("{:04o}", s.mode));
  m.finish();
  return s;
}

StreamingConfig read_streaming(YamlMap m, const std::string& control_path, double rate_hz) {
  StreamingConfig s;
  s.enabled = m.boolean("enabled", s.enabled);
  s.socket_path = m.path_value("socket_path", "");
  const std::string path = s.socket_path.empty() ? control_path + ".stream" : s.socket_path;
  const std::string problem = s.enabled ? control_socket_path_problem(path) : std::string();
  if (!problem.empty())
    m.fail("socket_path", s.socket_path.empty() ? problem +
                                                      " (the control socket's path with "
                                                      "'.stream' appended; set it)"
                                                : problem);
  if (s.enabled && path == control_path) m.fail("socket_path", "is the control socket's path");
  s.start_tolerance_rad = m.number_in("start_tolerance_rad", s.start_tolerance_rad, 0.0, 1.0, true);
  s.max_interval_s = m.number_in("max_interval_s", s.max_interval_s, 0.0, 10.0, true);
  s.delay_s = m.number_in("delay_s", s.delay_s, 0.0, 1.0, true);
  s.timeout_intervals = m.number_in("timeout_intervals", s.timeout_intervals, 1.0, 1000.0);
  const long queue = m.integer_in("queue_records", static_cast<long>(s.queue_records), 2, 4096);
  if ((queue & (queue - 1)) != 0)
    m.fail("queue_records", fmt::format("{} is not a power of two", queue));
  s.queue_records = static_cast<std::size_t>(queue);
  // A client at the loop's rate has delay_s × rate setpoints ahead of the reference; twice that
  // leaves room for a burst.
  if (static_cast<double>(queue) < 2.0 * s.delay_s * rate_hz)
    m.fail("queue_records",
           fmt::format("{} records hold less than twice the {:g} setpoints a client at the "
                       "loop's {:g} Hz has ahead of the reference with delay_s {:g}",
                       queue, s.delay_s * rate_hz, rate_hz, s.delay_s));
  m.finish();
  return s;
}

RunConfig read_run(YamlMap m) {
  RunConfig r;
  r.duration_s = m.number_in("duration_s", r.duration_s, 0.0, 1e9, true);
  r.enable_on_start = m.boolean("enable_on_start", r.enable_on_start);
  r.daemon_duration_s = m.number_in("daemon_duration_s", r.daemon_duration_s, 0.0, 1e9);
  m.finish();
  return r;
}

}  // namespace

namespace detail {

std::string file_content_hash(const std::string& path) {
  std::string content;
  std::string error;
  return read_regular_file(path, kMaxHashedFileBytes, content, error) ? fnv1a_hex(content) : "";
}

}  // namespace detail

std::string streaming_path(const Config& config) {
  return config.streaming.socket_path.empty() ? config.control_socket.path + ".stream"
                                              : config.streaming.socket_path;
}

std::string control_socket_path_problem(const std::string& path) {
  // ControlSocketServer binds an AF_UNIX socket: the path and its NUL in sockaddr_un::sun_path.
  constexpr std::size_t kMaxPath = sizeof(sockaddr_un{}.sun_path) - 1;
  if (path.empty()) return "must not be empty";
  if (path.size() > kMaxPath) {
    return fmt::format("'{}' has {} bytes; a Unix socket path has at most {}", path, path.size(),
                       kMaxPath);
  }
  return {};
}

// The approach to a trajectory's start is a reference like every other: within the motion
// limits (docs/CONFIG.md, `motion`). A limit the file gave must be; a default follows them down.
static void fit_approach_within_motion(Config& c) {
  const auto fit = [&](std::vector<double>& approach, bool given, const Eigen::VectorXd& motion,
                       const char* key) {
    for (Eigen::Index i = 0; i < motion.size(); ++i) {
      double& a = approach.size() == 1 ? approach[0] : approach[static_cast<std::size_t>(i)];
      if (a <= motion[i]) continue;
      if (given) {
        throw ConfigError(
            c.file, std::string("trajectory.approach.") + key,
            fmt::format("joint {}: {:g} is above motion.{} ({:g})", i + 1, a, key, motion[i]));
      }
      a = motion[i];
    }
    c.values[std::string("trajectory.approach.") + key] = detail::vector_text(approach);
  };
  fit(c.trajectory.approach.max_velocity_rad_s, c.trajectory.approach_velocity_given,
      c.motion.max_velocity_rad_s, "max_velocity_rad_s");
  fit(c.trajectory.approach.max_acceleration_rad_s2, c.trajectory.approach_acceleration_given,
      c.motion.max_acceleration_rad_s2, "max_acceleration_rad_s2");
}

Config load_config_file(const std::string& path) {
  Config c;
  c.file = path;
  YamlMap root(detail::load_yaml_file(path), path, "", &c.values);
  c.robot = read_robot(root.map("robot"));
  c.nominal = load_nominal(root, c.robot);
  const std::size_t n = c.dof();
  if (n == 0) throw ConfigError(path, "robot.urdf", "the chain has no moving joints");
  c.loop = read_loop(root.map("loop"));
  c.controller = detail::read_controller(root.map("controller"), n);
  std::unique_ptr<traj::Reference> trajectory;
  c.trajectory = detail::read_trajectory(root.map("trajectory"), n, &trajectory);
  c.hal = detail::read_hal(root.map("hal"), c);
  // Who can leave power through brakes: the sim drives when they have them; CiA 402 drives
  // (disable operation, their brakes close); not MIT actuators.
  bool all_cia402 = !c.hal.socketcan.joints.empty();
  for (const hal::SocketCanJointOptions& j : c.hal.socketcan.joints)
    all_cia402 = all_cia402 && j.protocol == hal::DriveProtocol::kCia402;
  const bool can_brake = c.hal.type == HalType::kSim ? c.hal.sim.brake : all_cia402;
  c.safety =
      detail::read_safety(root.map("safety"), c.nominal, c.loop.rate_hz, c.hal.type, can_brake);
  // With brakes the drives start unpowered, their brakes closed, until `enable`.
  c.hal.socketcan.enable_at_start = c.safety.disable_action != safety::DisableAction::kBrake;
  c.motion =
      detail::read_motion(root.map("motion"), c.nominal, c.safety.guard.velocity_limit_rad_s);
  fit_approach_within_motion(c);
  c.teach =
      detail::read_teach(root.map("teach"), c.safety.guard, c.nominal, c.loop.rate_hz, c.hal.type);
  // The configured trajectory within the reference limits (ctraccd checks it again when it
  // starts; a hold where the robot is has nothing to check).
  if (trajectory) {
    std::string problem;
    try {
      problem = reference_limit_problem(c, *trajectory);
    } catch (const traj::TrajectoryError& e) {  // e.g. a horizon too long to sample
      throw ConfigError(path, "trajectory", e.what());
    }
    if (!problem.empty()) throw ConfigError(path, "trajectory", "breaks a limit: " + problem);
  }
  c.telemetry = read_telemetry(root.map("telemetry"), n);
  c.control_socket = read_control_socket(root.map("control_socket"));
  c.streaming = read_streaming(root.map("streaming"), c.control_socket.path, c.loop.rate_hz);
  c.state_dir = root.path_value("state_dir", c.state_dir);
  c.run = read_run(root.map("run"));
  root.finish();
  return c;
}

void validate_controller(const Config& config) {
  try {
    control::Ctracc controller(config.nominal, config.controller);
  } catch (const std::exception& e) {
    throw ConfigError(config.file, "controller", e.what());
  }
}

}  // namespace ctracc::config
