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

}  // namespace

void apply_fault_option(sim::InjectedFaults& f, const std::string& option, const std::string& value,
                        std::size_t dof) {
  const auto joint = [&](const std::string& text) {
    return static_cast<int>(parse_unsigned(option, value, text, 1, dof) - 1);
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
    const auto [x, t] = split_at(option, value);
    f.silent_joint = joint(x);
    f.silent_after_s = t;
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
  for (const auto& [option, value] : options.faults)
    apply_fault_option(o.settings.faults, option, value, c.dof());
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
  setup.drives = std::make_unique<sim::PlantDrives>(std::move(plant), std::move(o));
  return setup;
}

}  // namespace ctracc::app
