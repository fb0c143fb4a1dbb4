// `hal` -> HalConfig: hal.sim (the true robot and its plant), hal.socketcan and hal.plantd
// (socketcan_section.cpp). hal.sim is read and checked with either type: with socketcan it is
// the plant ctracc-plantd emulates.

#include <fmt/format.h>

#include <limits>

#include "ctracc/model/urdf_loader.hpp"
#include "ctracc/sim/plant.hpp"
#include "ctracc/traj/csv_reference.hpp"
#include "ctracc/traj/hold_reference.hpp"
#include "ctracc/traj/quintic_move.hpp"
#include "ctracc/traj/sinusoid_reference.hpp"
#include "ctracc/traj/trajectory_error.hpp"
#include "sections.hpp"
#include "socketcan_section.hpp"
#include "value_text.hpp"

namespace ctracc::config::detail {
namespace {

// Terms of the simulated disturbance: each costs a sin per plant sub-step.
constexpr std::size_t kMaxDisturbanceTerms = 64;

SimPlantConfig read_sim_plant(YamlMap m, std::size_t n, const std::string& default_urdf) {
  SimPlantConfig s;
  const auto index = static_cast<Eigen::Index>(n);
  s.urdf = m.path_value("urdf", default_urdf);
  YamlMap friction = m.map("friction");
  s.plant.friction.coulomb_Nm = friction.vector("coulomb_Nm", index, Eigen::VectorXd::Zero(index));
  s.plant.friction.viscous_Nms =
      friction.vector("viscous_Nms", index, Eigen::VectorXd::Zero(index));
  for (Eigen::Index i = 0; i < index; ++i) {
    if (s.plant.friction.coulomb_Nm[i] < 0) friction.fail("coulomb_Nm", "must not be negative");
    if (s.plant.friction.viscous_Nms[i] < 0) friction.fail("viscous_Nms", "must not be negative");
  }
  const std::string sign = friction.choice("sign", "smooth", {"smooth", "hard"});
  s.plant.friction.sign = sign == "hard" ? sim::SignModel::kHard : sim::SignModel::kSmooth;
  s.plant.friction.smooth_velocity_rad_s = friction.number_in(
      "smooth_velocity_rad_s", s.plant.friction.smooth_velocity_rad_s, 0.0, 1e3, true);
  friction.finish();
  const YAML::Node dist = m.node("disturbance");
  if (dist.IsDefined() && !dist.IsNull()) {
    if (!dist.IsSequence())
      m.fail("disturbance", "expected a list of {joint, amplitude_Nm, omega_rad_s, phase_rad}");
    if (dist.size() > kMaxDisturbanceTerms) {
      m.fail("disturbance", fmt::format("{} terms, at most {} (each is evaluated every sub-step)",
                                        dist.size(), kMaxDisturbanceTerms));
    }
    for (std::size_t k = 0; k < dist.size(); ++k) {
      YamlMap term(dist[k], m.file(), m.key_path(fmt::format("disturbance[{}]", k)));
      sim::DisturbanceTerm d;
      d.joint = static_cast<std::size_t>(term.integer_in("joint", 0, 1, static_cast<long>(n)) - 1);
      if (!term.has("joint")) term.fail("joint", "required key is missing");
      d.amplitude_Nm = term.number("amplitude_Nm", 0.0);
      d.angular_frequency_rad_s = term.number_in("omega_rad_s", 0.0, 0.0, 1e6);
      d.phase_rad = term.number("phase_rad", 0.0);
      term.finish();
      s.plant.disturbance.terms.push_back(d);
    }
  }
  std::string text = "[";
  for (const sim::DisturbanceTerm& d : s.plant.disturbance.terms) {
    text += fmt::format("{}{{joint: {}, amplitude_Nm: {}, omega_rad_s: {}, phase_rad: {}}}",
                        text.size() == 1 ? "" : ", ", d.joint + 1, number_text(d.amplitude_Nm),
                        number_text(d.angular_frequency_rad_s), number_text(d.phase_rad));
  }
  m.record("disturbance", text + "]");
  const YAML::Node pushes = m.node("external_torque");
  if (pushes.IsDefined() && !pushes.IsNull()) {
    if (!pushes.IsSequence())
      m.fail("external_torque", "expected a list of {joint, torque_Nm, start_s, end_s}");
    if (pushes.size() > kMaxDisturbanceTerms) {
      m.fail("external_torque", fmt::format("{} entries, at most {} (each is evaluated every "
                                            "sub-step)",
                                            pushes.size(), kMaxDisturbanceTerms));
    }
    for (std::size_t k = 0; k < pushes.size(); ++k) {
      YamlMap entry(pushes[k], m.file(), m.key_path(fmt::format("external_torque[{}]", k)));
      sim::ExternalTorque e;
      if (!entry.has("joint")) entry.fail("joint", "required key is missing");
      e.joint = static_cast<std::size_t>(entry.integer_in("joint", 1, 1, static_cast<long>(n)) - 1);
      e.torque_Nm = entry.number_in("torque_Nm", 0.0, -1e6, 1e6);
      e.start_s = entry.number_in("start_s", 0.0, 0.0, 1e9);
      e.end_s = entry.number_in("end_s", e.start_s, 0.0, 1e9);
      if (!(e.end_s > e.start_s)) entry.fail("end_s", "must be after start_s");
      entry.finish();
      s.plant.disturbance.pushes.push_back(e);
    }
  }
  text = "[";
  for (const sim::ExternalTorque& e : s.plant.disturbance.pushes) {
    text += fmt::format("{}{{joint: {}, torque_Nm: {}, start_s: {}, end_s: {}}}",
                        text.size() == 1 ? "" : ", ", e.joint + 1, number_text(e.torque_Nm),
                        number_text(e.start_s), number_text(e.end_s));
  }
  m.record("external_torque", text + "]");
  YamlMap encoder = m.map("encoder");
  s.plant.encoder.position_resolution_rad = encoder.number_in("resolution_rad", 0.0, 0.0, 1.0);
  s.plant.encoder.position_noise_rad = encoder.number_in("position_noise_rad", 0.0, 0.0, 1.0);
  s.plant.encoder.velocity_noise_rad_s = encoder.number_in("velocity_noise_rad_s", 0.0, 0.0, 100.0);
  s.plant.encoder.seed = static_cast<std::uint64_t>(encoder.integer_in("seed", 1, 0, 1L << 62));
  encoder.finish();
  s.plant.substeps = static_cast<int>(m.integer_in("substeps", s.plant.substeps, 1, 10000));
  s.initial_position = m.vector("initial_position_rad", index, Eigen::VectorXd());
  if (m.has("feedback_stops_after_s")) {
    s.feedback_stops_after_s = m.number_in("feedback_stops_after_s", 0.0, 0.0, 1e9);
  } else {
    m.node("feedback_stops_after_s");
    m.record("feedback_stops_after_s", number_text(s.feedback_stops_after_s));
  }
  s.brake = m.boolean("brake", s.brake);
  m.finish();
  return s;
}

// What app::load_simulated_robot and the sim HAL build: the true robot with the nominal chain's
// links and gravity, and the plant on it.
void check_sim_plant(const YamlMap& sim, const SimPlantConfig& s, const Config& c) {
  model::Chain truth;
  try {
    truth = model::load_urdf_file(s.urdf, c.robot.chain);
  } catch (const model::UrdfError& e) {
    throw ConfigError(sim.file(), sim.key_path("urdf"), e.what());
  }
  sim.record("urdf.content", file_content_hash(s.urdf));
  if (truth.joint_names() != c.nominal.joint_names())
    throw ConfigError(sim.file(), sim.key_path("urdf"), "its joints differ from robot.urdf's");
  truth.gravity = c.robot.gravity;
  try {
    const sim::Plant plant(std::move(truth), s.plant);
  } catch (const std::exception& e) {
    throw ConfigError(sim.file(), sim.path(), e.what());
  }
}

// ctracc sim and the plant of ctracc-plantd start at rest at initial_position_rad and approach
// the trajectory's start from there (traj::ApproachThenTrack).
void check_initial_approach(const YamlMap& sim, const SimPlantConfig& s, const Config& c) {
  if (s.initial_position.size() == 0) return;
  const auto n = static_cast<Eigen::Index>(c.dof());
  const TrajectoryConfig& t = c.trajectory;
  traj::MoveBoundary goal{Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n)};
  try {
    switch (t.type) {
      case TrajectoryType::kSinusoids:
        traj::SinusoidReference(t.sinusoids).sample(0.0, goal.q, goal.dq, goal.ddq);
        break;
      case TrajectoryType::kCsv: {
        traj::CsvReferenceOptions o;
        o.path = t.csv_file;
        o.expected_dof = c.dof();
        traj::CsvReference(o).sample(0.0, goal.q, goal.dq, goal.ddq);
        break;
      }
      case TrajectoryType::kHold:
        goal = traj::MoveBoundary::at_rest(t.hold_position.size() > 0 ? t.hold_position
                                                                      : s.initial_position);
        break;
    }
    const traj::QuinticMove move(traj::MoveBoundary::at_rest(s.initial_position), goal, t.approach);
  } catch (const traj::TrajectoryError& e) {
    throw ConfigError(
        sim.file(), sim.key_path("initial_position_rad"),
        fmt::format("the approach from here to the trajectory's start: {}", e.what()));
  }
}

}  // namespace

HalConfig read_hal(YamlMap m, const Config& c) {
  const std::size_t n = c.dof();
  HalConfig h;
  h.source_text = YAML::Dump(m.raw());
  const std::string type = m.choice("type", "sim", {"sim", "socketcan"});
  h.type = type == "socketcan" ? HalType::kSocketCan : HalType::kSim;
  YamlMap sim = m.map("sim");
  h.sim = read_sim_plant(sim, n, c.robot.urdf);
  if (m.has("socketcan")) {
    h.socketcan = read_socketcan_section(m.map("socketcan"), n, c.loop.rate_hz);
    h.socketcan_bus_load = socketcan_bus_load(h.socketcan);
  } else {
    m.node("socketcan");
    if (h.type == HalType::kSocketCan)
      m.fail("socketcan", "type socketcan needs the hal.socketcan section (docs/CONFIG.md)");
  }
  h.plantd = read_plantd_section(m.map("plantd"), n, h.socketcan);
  m.finish();
  check_sim_plant(sim, h.sim, c);
  check_initial_approach(sim, h.sim, c);
  return h;
}

}  // namespace ctracc::config::detail
