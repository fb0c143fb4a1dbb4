#include "ctracc/app/plantd_setup.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "ctracc/app/reference_factory.hpp"
#include "ctracc/app/simulated_robot.hpp"
#include "ctracc/config/config_error.hpp"
#include "ctracc/hal/protocol/pdo.hpp"
#include "ctracc/hal/protocol/sdo.hpp"
#include "ctracc/model/urdf_loader.hpp"

namespace ctracc::app {
namespace {

[[noreturn]] void bad(const std::string& option, const std::string& value, const std::string& why) {
  throw PlantdUsageError(fmt::format("--{} {}: {}", option, value, why));
}

double parse_number(const std::string& option, const std::string& value, const std::string& text,
                    double lo, double hi) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno != 0 || !std::isfinite(v))
    bad(option, value, fmt::format("'{}' is not a number", text));
  if (v < lo || v > hi) bad(option, value, fmt::format("{:g} is outside [{:g}, {:g}]", v, lo, hi));
  return v;
}

unsigned long parse_unsigned(const std::string& option, const std::string& value,
                             const std::string& text, unsigned long lo, unsigned long hi) {
  errno = 0;
  char* end = nullptr;
  const unsigned long v = std::strtoul(text.c_str(), &end, 0);  // 0x.. hexadecimal
  if (text.empty() || text[0] == '-' || *end != '\0' || errno != 0)
    bad(option, value, fmt::format("'{}' is not a non-negative integer", text));
  if (v < lo || v > hi) bad(option, value, fmt::format("{} is outside [{}, {}]", v, lo, hi));
  return v;
}

// "X@T" -> X and T (T default 0).
std::pair<std::string, double> split_at(const std::string& option, const std::string& value) {
  const auto at = value.find('@');
  if (at == std::string::npos) return {value, 0.0};
  return {value.substr(0, at), parse_number(option, value, value.substr(at + 1), 0.0, 1e9)};
}

// "X+FOR_S" -> X and FOR_S (empty when there is none). The '+' of an exponent (1e+3) is no
// separator.
std::pair<std::string, std::string> split_plus(const std::string& value) {
  for (std::size_t k = value.find('+'); k != std::string::npos; k = value.find('+', k + 1)) {
    if (k == 0 || (value[k - 1] != 'e' && value[k - 1] != 'E'))
      return {value.substr(0, k), value.substr(k + 1)};
  }
  return {value, ""};
}

// "A:B" -> A and B (B empty when there is no colon; has_b tells the two apart).
struct ColonSplit {
  std::string a, b;
  bool has_b = false;
};
ColonSplit split_colon(const std::string& value) {
  const auto colon = value.find(':');
  if (colon == std::string::npos) return {value, "", false};
  return {value.substr(0, colon), value.substr(colon + 1), true};
}

}  // namespace

void apply_fault_option(sim::InjectedFaults& f, const std::string& option, const std::string& value,
                        std::size_t dof, std::span<const hal::DriveProtocol> protocols) {
  const auto joint = [&](const std::string& text) {
    return static_cast<int>(parse_unsigned(option, value, text, 1, dof) - 1);
  };
  // The injections into the CiA 402 object dictionary or NMT have no MIT counterpart; the same
  // refusal as the YAML's, before sim::PlantDrives would refuse it with less context.
  const auto cia402_joint = [&](const std::string& text) {
    const int k = joint(text);
    if (static_cast<std::size_t>(k) < protocols.size() &&
        protocols[static_cast<std::size_t>(k)] != hal::DriveProtocol::kCia402) {
      bad(option, value,
          fmt::format("joint {} is an MIT joint; this fault needs a CiA 402 drive", k + 1));
    }
    return k;
  };
  if (option == "drop-replies") {
    const auto [x, t] = split_at(option, value);
    f.drop_fraction = parse_number(option, value, x, 0.0, 1.0);
    f.drop_after_s = t;
  } else if (option == "delay-replies") {
    const auto [x, t] = split_at(option, value);
    f.delay_s = parse_number(option, value, x, 0.0, 10.0);
    f.delay_after_s = t;
  } else if (option == "silence") {
    const auto at = value.find('@');
    if (at != std::string::npos && value.substr(at + 1) == "power-on") {
      f.silent_joint = joint(value.substr(0, at));
      f.silent_from_power_on = true;
      f.silent_after_s = 0.0;
    } else {
      const auto [x, t] = split_at(option, value);
      f.silent_joint = joint(x);
      f.silent_from_power_on = false;  // a time replaces the YAML's from_power_on
      f.silent_after_s = t;
    }
  } else if (option == "mute-heartbeat") {
    const auto [head, for_s] = split_plus(value);
    const auto [x, t] = split_at(option, head);
    f.mute_heartbeat_joint = cia402_joint(x);
    f.mute_heartbeat_after_s = t;
    if (head.size() < value.size()) {
      const double d = parse_number(option, value, for_s, 0.0, 1e9);
      if (!(d > 0.0)) bad(option, value, "FOR_S must be > 0 (leave +FOR_S out for ever)");
      f.mute_heartbeat_for_s = d;
    }
  } else if (option == "mode-stuck") {
    f.mode_stuck_joint = cia402_joint(value);
  } else if (option == "sdo-abort") {
    const ColonSplit j = split_colon(value);
    if (!j.has_b) bad(option, value, "give JOINT:INDEX[:CODE]; the object INDEX is missing");
    const ColonSplit ic = split_colon(j.b);
    const int k = cia402_joint(j.a);
    const auto index = static_cast<std::uint16_t>(parse_unsigned(option, value, ic.a, 1, 0xFFFF));
    f.sdo_abort_joint = k;
    f.sdo_abort_index = index;
    if (ic.has_b) {
      f.sdo_abort_code =
          static_cast<std::uint32_t>(parse_unsigned(option, value, ic.b, 1, 0xFFFFFFFFUL));
    }
  } else if (option == "device-type") {
    const ColonSplit j = split_colon(value);
    f.device_type_joint = cia402_joint(j.a);
    if (j.has_b) {
      f.device_type =
          static_cast<std::uint32_t>(parse_unsigned(option, value, j.b, 0, 0xFFFFFFFFUL));
    }
  } else if (option == "drive-fault") {
    const auto [x, t] = split_at(option, value);
    const auto colon = x.find(':');
    f.fault_joint = joint(x.substr(0, colon));
    if (colon != std::string::npos) {
      f.fault_code =
          static_cast<std::uint16_t>(parse_unsigned(option, value, x.substr(colon + 1), 1, 0xFFFF));
    }
    f.fault_after_s = t;
  } else if (option == "stop-after") {
    f.stop_after_s = parse_number(option, value, value, 0.0, 1e9);
  } else if (option == "seed") {
    f.seed = parse_unsigned(option, value, value, 0, ~0UL);
  } else {
    throw PlantdUsageError("unknown fault option --" + option);
  }
}

std::vector<std::string> describe_faults(const sim::InjectedFaults& f,
                                         const std::vector<hal::SocketCanJointOptions>& joints) {
  const auto joint = [&](int k) {
    const auto i = static_cast<std::size_t>(k);
    if (i < joints.size() && !joints[i].name.empty())
      return fmt::format("joint {} ({})", k + 1, joints[i].name);
    return fmt::format("joint {}", k + 1);
  };
  std::vector<std::string> lines;
  if (f.drop_fraction > 0) {
    lines.push_back(fmt::format("drop replies: {:g} of the cyclic replies from {:g} s (seed {})",
                                f.drop_fraction, f.drop_after_s, f.seed));
  }
  if (f.delay_s > 0) {
    lines.push_back(fmt::format("delay replies: every cyclic reply {:g} s late from {:g} s",
                                f.delay_s, f.delay_after_s));
  }
  if (f.silent_joint >= 0) {
    lines.push_back(
        f.silent_from_power_on
            ? fmt::format("silence: {} from power-on (not even a boot-up message)",
                          joint(f.silent_joint))
            : fmt::format("silence: {} from {:g} s", joint(f.silent_joint), f.silent_after_s));
  }
  if (f.mute_heartbeat_joint >= 0) {
    lines.push_back(fmt::format("mute heartbeat: {} produces no heartbeat from {:g} s {}",
                                joint(f.mute_heartbeat_joint), f.mute_heartbeat_after_s,
                                f.mute_heartbeat_for_s < sim::InjectedFaults::kNever
                                    ? fmt::format("for {:g} s", f.mute_heartbeat_for_s)
                                    : std::string("for ever")));
  }
  if (f.mode_stuck_joint >= 0) {
    lines.push_back(
        fmt::format("mode stuck: {} from power-on (6061h stays 0 \"no mode\" whatever 6060h says)",
                    joint(f.mode_stuck_joint)));
  }
  if (f.sdo_abort_joint >= 0) {
    lines.push_back(fmt::format(
        "SDO abort: {} from power-on aborts every download to {:04X}h with {:08X}h ({})",
        joint(f.sdo_abort_joint), f.sdo_abort_index, f.sdo_abort_code,
        hal::protocol::canopen::abort_code_text(f.sdo_abort_code)));
  }
  if (f.device_type_joint >= 0) {
    lines.push_back(fmt::format("device type: {} reports {:08X}h as its 1000h",
                                joint(f.device_type_joint), f.device_type));
  }
  if (f.fault_joint >= 0) {
    lines.push_back(fmt::format("drive fault: {} at {:g} s, code {:04X}h", joint(f.fault_joint),
                                f.fault_after_s, f.fault_code));
  }
  if (f.stop_after_s < sim::InjectedFaults::kNever) {
    lines.push_back(fmt::format("stop: no drive transmits anything from {:g} s", f.stop_after_s));
  }
  return lines;
}

PlantdSetup make_plantd(const config::Config& c, const PlantdOptions& options) {
  if (c.hal.socketcan.joints.empty()) {
    throw config::ConfigError(c.file, "hal.socketcan",
                              "ctracc-plantd emulates the drives of this section; it is missing");
  }
  PlantdSetup setup;
  sim::PlantDrivesOptions o;
  o.joints = c.hal.socketcan.joints;
  const std::vector<std::string> names = c.nominal.joint_names();
  for (std::size_t k = 0; k < o.joints.size() && k < names.size(); ++k) o.joints[k].name = names[k];

  // Interfaces in the order of first appearance among the joints (as SocketCanBus opens them).
  for (const auto& j : o.joints) {
    if (std::find(setup.interfaces.begin(), setup.interfaces.end(), j.interface) ==
        setup.interfaces.end()) {
      setup.interfaces.push_back(j.interface);
    }
  }
  if (!options.interfaces.empty()) {
    if (options.interfaces.size() != setup.interfaces.size()) {
      std::string list;
      for (const auto& i : setup.interfaces) list += (list.empty() ? "" : ", ") + i;
      throw PlantdUsageError(fmt::format(
          "--interface given {} times; the configuration uses {} interface(s) ({}), give one "
          "replacement for each, in that order",
          options.interfaces.size(), setup.interfaces.size(), list));
    }
    for (auto& j : o.joints) {
      const auto it = std::find(setup.interfaces.begin(), setup.interfaces.end(), j.interface);
      j.interface = options.interfaces[static_cast<std::size_t>(it - setup.interfaces.begin())];
    }
    setup.interfaces = options.interfaces;
  }
  o.interfaces = setup.interfaces;
  o.settings = c.hal.plantd;
  std::vector<hal::DriveProtocol> protocols;
  for (const auto& j : o.joints) protocols.push_back(j.protocol);
  for (const auto& [option, value] : options.faults)
    apply_fault_option(o.settings.faults, option, value, c.dof(), protocols);
  // RK4 steps of at most period / hal.sim.substeps (what the in-process sim uses), however the
  // interval between two events is cut: the plant gets one sub-step per piece.
  o.max_step_s = 1.0 / (c.loop.rate_hz * c.hal.sim.plant.substeps);

  // The true plant, as make_bus() builds it for hal type sim.
  const auto n = static_cast<Eigen::Index>(c.dof());
  const Eigen::VectorXd q0 = simulated_start_position(c);
  sim::PlantOptions plant_options = c.hal.sim.plant;
  plant_options.substeps = 1;
  sim::Plant plant(load_simulated_robot(c), plant_options);
  plant.reset(q0, Eigen::VectorXd::Zero(n));

  for (std::size_t k = 0; k < o.joints.size(); ++k) {
    const auto& j = o.joints[k];
    std::string line = fmt::format("{}: {} {} {} on {}", j.name, hal::to_string(j.protocol),
                                   j.protocol == hal::DriveProtocol::kCia402 ? "node" : "motor",
                                   j.node_id, j.interface);
    if (j.protocol == hal::DriveProtocol::kCia402) {
      for (const auto& p : j.cia402.pdo.tpdos)
        line += "; stored " + hal::protocol::cia402::describe(
                                  hal::protocol::cia402::make_pdo_map(p, true, j.node_id));
    } else {
      line += fmt::format("; replies to {:03X}h", j.mit.master_id);
    }
    line += fmt::format("; starts at q = {:.4f} rad", q0[static_cast<Eigen::Index>(k)]);
    setup.description += (setup.description.empty() ? "" : "\n") + line;
  }
  setup.fault_schedule = describe_faults(o.settings.faults, o.joints);
  setup.drives = std::make_unique<sim::PlantDrives>(std::move(plant), std::move(o));
  return setup;
}

}  // namespace ctracc::app
