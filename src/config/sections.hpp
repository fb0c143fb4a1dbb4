#pragma once
// The readers of the sections of the configuration file (private to the config module). Each
// reads its keys through YamlMap (FILE: key.path: reason, unknown keys refused, every effective
// value recorded) and checks what ctraccd checks when it starts with the section.

#include <cstddef>
#include <memory>
#include <string>

#include "ctracc/config/config.hpp"
#include "ctracc/traj/reference.hpp"
#include "yaml_reader.hpp"

namespace ctracc::config::detail {

/// A trajectory CSV file is at most this large (it is read whole and splined before start).
inline constexpr std::size_t kMaxTrajectoryFileBytes = std::size_t{16} << 20;
/// A URDF is hashed for Config::values up to this size (the model module bounds what it parses).
inline constexpr std::size_t kMaxHashedFileBytes = std::size_t{64} << 20;

/// `controller` for `n` joints (control::CtraccOptions; the labels rule of docs/CONFIG.md).
control::CtraccOptions read_controller(YamlMap m, std::size_t n);

/// `trajectory` for `n` joints: the keys, then the reference built as ctraccd builds it (the CSV
/// file parsed by traj::CsvReference) and the approach move to its start checked.
/// `built`: the reference ctraccd will build of it (null for a hold where the robot is), for the
/// checks that need the other sections (the reference limits).
TrajectoryConfig read_trajectory(YamlMap m, std::size_t n, std::unique_ptr<traj::Reference>* built);

/// `hal` (hal.sim, hal.socketcan, hal.plantd): the keys, then hal.sim's true robot loaded and
/// its plant built as the sim HAL and ctracc-plantd build them.
HalConfig read_hal(YamlMap m, const Config& c);

/// `safety` for the nominal chain at `rate_hz`, checked by building the guard; `hal_can_brake`:
/// the HAL's drives can be told to brake (disable_action: brake).
SafetyConfig read_safety(YamlMap m, const model::Chain& chain, double rate_hz, HalType hal,
                         bool hal_can_brake);

/// `motion`: the reference limits (defaults from the URDF's <limit velocity>).
/// Defaults below the guard's velocity limits (safety.velocity_limit_rad_s), and refused at or
/// above them.
MotionConfig read_motion(YamlMap m, const model::Chain& chain,
                         const Eigen::VectorXd& guard_velocity_rad_s);

/// `teach`: the teach torque, its walls inside `guard`'s position limits, its damping stable
/// on the `nominal` arm at `rate_hz` with `hal`.
TeachConfig read_teach(YamlMap m, const safety::GuardOptions& guard, const model::Chain& nominal,
                       double rate_hz, HalType hal);

/// The FNV-1a hex of a file's bytes for Config::values ("" when it cannot be read).
std::string file_content_hash(const std::string& path);

}  // namespace ctracc::config::detail
