#pragma once
// The typed configuration of ctraccd and of the offline tools, parsed once from one YAML file
// (docs/CONFIG.md documents every key). Sections map onto the Options structs of the modules.

#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ctracc/control/ctracc.hpp"
#include "ctracc/control/teach_torque.hpp"
#include "ctracc/hal/bus_load.hpp"
#include "ctracc/hal/socketcan_options.hpp"
#include "ctracc/model/chain.hpp"
#include "ctracc/model/urdf_loader.hpp"
#include "ctracc/safety/guard.hpp"
#include "ctracc/sim/drive_emulator_options.hpp"
#include "ctracc/sim/plant.hpp"
#include "ctracc/traj/quintic_move.hpp"
#include "ctracc/traj/sinusoid_reference.hpp"

namespace ctracc::config {

/// `robot`: the nominal model the controller uses.
struct RobotConfig {
  std::string urdf;                 ///< absolute or relative to the YAML file
  model::UrdfLoadOptions chain;     ///< base_link, tip_link
  std::vector<std::string> joints;  ///< if given, must equal the chain's joint names
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};
};

/// `loop`: rate and scheduling of the loop thread.
struct LoopConfig {
  double rate_hz = 1000.0;  ///< 250 … 8000
  int fifo_priority = 0;    ///< SCHED_FIFO priority 1–99; 0 = normal scheduling
  std::vector<int> cpus;    ///< CPU affinity; empty = any
  bool lock_memory = true;  ///< mlockall(MCL_CURRENT | MCL_FUTURE)
  std::size_t stack_size_bytes = std::size_t{512} * 1024;
  /// Stack of every other thread of the daemon (they are locked in memory too).
  std::size_t other_thread_stack_bytes = std::size_t{256} * 1024;
  double stop_ramp_s = 0.5;  ///< torque ramp to zero on stop (SIGTERM, disable), s
};

enum class TrajectoryType { kSinusoids, kCsv, kHold };

/// `trajectory`: the desired motion, and the approach move to its start.
struct TrajectoryConfig {
  TrajectoryType type = TrajectoryType::kSinusoids;
  traj::SinusoidReferenceOptions sinusoids;  ///< default: the paper's qd1, qd2
  std::string csv_file;                      ///< type csv
  Eigen::VectorXd hold_position;             ///< type hold; empty = hold where the robot is
  std::optional<double> period_s;            ///< for the eq. (24) metrics; default: derived
  traj::QuinticMoveOptions approach;         ///< limits of the move to the start
  /// The file gave approach.max_velocity_rad_s / max_acceleration_rad_s2; absent, they are
  /// 1 (rad/s, rad/s²) or the motion limits where those are lower.
  bool approach_velocity_given = false;
  bool approach_acceleration_given = false;
};

/// `hal.sim`: the in-process simulated plant.
struct SimPlantConfig {
  std::string urdf;  ///< the "true" robot (separate from robot.urdf)
  sim::PlantOptions plant;
  /// Initial state; empty = the trajectory's start (q(0) = qd(0), q̇(0) = 0 as in the paper).
  Eigen::VectorXd initial_position;
  /// Fault injection: feedback stops refreshing from this plant time on (infinite = never).
  double feedback_stops_after_s = std::numeric_limits<double>::infinity();
  /// The simulated drives have holding brakes: unpowered, they hold the joints still.
  bool brake = true;
};

enum class HalType { kSim, kSocketCan };

struct HalConfig {
  HalType type = HalType::kSim;
  SimPlantConfig sim;
  /// `hal.socketcan`: the drives on the CAN bus (required with type socketcan; ctracc-plantd
  /// emulates them). Validated; loop_rate_hz is loop.rate_hz; joint names are left empty (the
  /// users fill in robot.joints). No joints when the section is absent.
  hal::SocketCanBusOptions socketcan;
  /// Worst-case bus load of `socketcan` per interface (all within max_bus_utilization).
  std::vector<hal::BusLoadCheck> socketcan_bus_load;
  /// `hal.plantd`: what ctracc-plantd adds to the drives it emulates (fault injection).
  sim::DriveEmulatorSettings plantd;
  /// The section as read (YAML text): a reload refuses any change of it (needs a restart).
  std::string source_text;
};

/// `safety`: the guard's limits (defaults from the URDF's <limit>) and reaction.
struct SafetyConfig {
  safety::GuardOptions guard;  ///< sized for the chain; period_s from loop.rate_hz
  /// How disable and a stop leave power once at rest; default kBrake where the HAL's drives
  /// have brakes (hal.sim.brake), kRamp otherwise.
  safety::DisableAction disable_action = safety::DisableAction::kRamp;
  double brake_delay_s = 0.2;  ///< kBrake: the law holds this long while the brakes close
};

/// `motion`: the limits every reference is planned or checked with (moves, stops), below the
/// guard's, which latch a fault.
struct MotionConfig {
  Eigen::VectorXd max_velocity_rad_s;       ///< default: 80 % of the guard's, else 1; below it
  Eigen::VectorXd max_acceleration_rad_s2;  ///< default 4
  double stop_max_s = 10.0;                 ///< the longest a stop's deceleration may take
};

/// `teach`: hand guiding (ctraccctl teach): gravity compensation, damping, soft-limit walls.
struct TeachConfig {
  control::TeachTorqueOptions torque;  ///< the walls at the guard's limits less the margin
  double wall_margin_rad = 0.1;        ///< the walls sit this far inside safety.position_*
  double blend_s = 0.2;                ///< entering teach, the torque blends over this long
};

/// `run`: how long a run lasts.
struct RunConfig {
  double duration_s = 20.0;  ///< `ctracc sim`: the simulated time
  bool enable_on_start =
      false;  ///< ctraccd: approach and track at once, without `ctraccctl enable`
  /// ctraccd: stop by itself after tracking this long (0 = run until stopped).
  double daemon_duration_s = 0.0;
};

/// Memory the loop-to-writer telemetry ring may take (it is locked by mlockall with the rest of
/// the daemon): ring_capacity_records × (1 + 6 n) doubles at most this many bytes.
inline constexpr std::size_t kMaxTelemetryRingBytes = std::size_t{64} << 20;
/// Memory of the guard's post-mortem buffers (a ring and its frozen copy, locked too):
/// 2 × postmortem_ticks × (1 + 5 n) doubles at most this many bytes.
inline constexpr std::size_t kMaxPostmortemBytes = std::size_t{16} << 20;

/// `telemetry`: the CSV log of the daemon.
struct TelemetryConfig {
  std::string log_path;  ///< empty = no log
  std::size_t decimation = 1;
  std::size_t ring_capacity_records = 8192;  ///< power of two, within kMaxTelemetryRingBytes
  bool fsync_on_stop = true;
  /// How many previous runs' logs are kept next to the current one (0 … 100).
  std::size_t keep_logs = 5;
  /// Events kept for `ctraccctl events` (docs/OPERATIONS.md, "Events").
  std::size_t event_history = 256;
  /// EMCYs kept per drive for `ctraccctl status` (bus.emcy).
  std::size_t emcy_history = 16;
  /// The loop's event ring (a power of two): events the loop may report faster than the event
  /// log's thread drains them (every 10 ms).
  std::size_t event_ring_records = 256;
};

/// `control_socket`: where ctraccctl reaches the daemon.
struct ControlSocketConfig {
  std::string path = "/run/ctracc/ctracc.sock";
  unsigned mode = 0660;
};

/// `streaming`: the setpoint stream of applications (docs/STREAMING.md).
struct StreamingConfig {
  bool enabled = true;
  /// Empty in the file: the control socket's path with ".stream" appended (streaming_path()).
  std::string socket_path;
  /// How far the first setpoint may be from the held position, rad (per joint).
  double start_tolerance_rad = 0.001;
  /// The reference follows the client's time stamps this far behind, s.
  double delay_s = 0.015;
  /// The longest interval between two setpoints' time stamps, s; a longer one is refused.
  double max_interval_s = 0.1;
  /// The stream times out after this many of its last interval without a setpoint.
  double timeout_intervals = 3.0;
  /// Setpoints the server may queue for the loop (a power of two).
  std::size_t queue_records = 256;
};

/// The whole file.
struct Config {
  std::string file;  ///< the YAML file it came from
  RobotConfig robot;
  model::Chain nominal;  ///< robot.urdf loaded (the sizes below were checked against it)
  LoopConfig loop;
  control::CtraccOptions controller;
  TrajectoryConfig trajectory;
  HalConfig hal;
  SafetyConfig safety;
  MotionConfig motion;
  TeachConfig teach;
  TelemetryConfig telemetry;
  ControlSocketConfig control_socket;
  StreamingConfig streaming;
  std::string state_dir = "/var/lib/ctracc";  ///< Θ is saved here on stop
  RunConfig run;
  /// Every leaf key the loader read, present in the file or defaulted, with the canonical text
  /// of its effective value: numbers as {:.17g}, vectors [a, b], matrices [[a, b], [c, d]],
  /// strings verbatim, paths resolved, booleans true/false, lists of mappings as one entry in
  /// flow style. Keys are the paths of error messages ("controller.kp", "hal.sim.urdf");
  /// "robot.urdf.content", "hal.sim.urdf.content" and (type csv) "trajectory.csv_file.content"
  /// hold the 64-bit FNV-1a (hex) of those files. Two loads have equal maps exactly when their
  /// effective configurations are equal (a reload compares them key by key).
  std::map<std::string, std::string> values;

  std::size_t dof() const { return nominal.dof(); }
};

/// Where the stream endpoint is: streaming.socket_path, else control_socket.path + ".stream".
std::string streaming_path(const Config& config);

/// Loads and validates a configuration file: unknown or duplicate keys, wrong types, values out
/// of range, matrices of the wrong size, unreadable URDFs, and everything ctraccd would refuse
/// when it starts with it (hal.sim's plant, the trajectory with its CSV file and approach
/// limits, the guard, the control socket path, hal.socketcan as hal::plan_bus() checks it) — all
/// refused with ConfigError ("FILE: key.path: reason"; docs/CONFIG.md). Does not build the
/// controller (see validate_controller).
Config load_config_file(const std::string& path);

/// Why `path` cannot be the control socket's (empty, or longer than the 107 bytes of
/// sockaddr_un::sun_path without its NUL), or "" when it can. load_config_file applies it to
/// control_socket.path; a command-line override needs the same check.
std::string control_socket_path_problem(const std::string& path);

/// Builds the controller once to check what only construction can (the Riccati equation (12)
/// has a stabilizing solution); throws ConfigError naming `controller`.
void validate_controller(const Config& config);

}  // namespace ctracc::config
