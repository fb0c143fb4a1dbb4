// YAML -> config::Config. Every section is read through YamlMap, which records the keys it
// reads and refuses the rest, and names FILE: key.path in every error.

#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>
#include <limits>

#include "ctracc/config/config.hpp"
#include "ctracc/config/config_error.hpp"
#include "ctracc/model/dynamics.hpp"
#include "socketcan_section.hpp"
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
    for (const auto& c : cpus) {
      int cpu = -1;
      if (!c.IsScalar() || !YAML::convert<int>::decode(c, cpu) || cpu < 0 || cpu > 1023) {
        m.fail("cpus", "every entry must be a CPU number 0-1023");
      }
      l.cpus.push_back(cpu);
    }
  }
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

control::MembershipOptions read_labels(YamlMap m, const control::MembershipOptions& fallback) {
  control::MembershipOptions o = fallback;
  const YAML::Node centres = m.node("centres");
  if (centres.IsDefined() && !centres.IsNull()) {
    if (!centres.IsSequence() || centres.size() == 0)
      m.fail("centres", "expected a non-empty list of numbers");
    o.centres.clear();
    for (std::size_t i = 0; i < centres.size(); ++i) {
      double c = 0.0;
      if (!YAML::convert<double>::decode(centres[i], c) || !std::isfinite(c))
        m.fail("centres", "expected numbers");
      if (!o.centres.empty() && c <= o.centres.back())
        m.fail("centres", "must be strictly increasing");
      o.centres.push_back(c);
    }
  }
  const YAML::Node sigma = m.node("sigma");
  if (sigma.IsDefined() && !sigma.IsNull()) {
    o.sigmas.clear();
    const auto add = [&](const YAML::Node& n) {
      double s = 0.0;
      if (!YAML::convert<double>::decode(n, s) || !(s > 0.0) || !std::isfinite(s)) {
        m.fail("sigma", "every sigma must be a positive number");
      }
      o.sigmas.push_back(s);
    };
    if (sigma.IsSequence()) {
      for (const auto& s : sigma) add(s);
      if (o.sigmas.size() != o.centres.size())
        m.fail("sigma", fmt::format("expected one sigma or one per centre ({})", o.centres.size()));
    } else {
      add(sigma);
    }
  }
  m.finish();
  return o;
}

std::vector<control::RuleBaseOptions> read_custom_rule_bases(
    YamlMap& fuzzy, std::size_t n, const control::MembershipOptions& pos,
    const control::MembershipOptions& vel) {
  const YAML::Node list = fuzzy.node("rule_bases");
  if (!list.IsDefined() || !list.IsSequence() || list.size() == 0) {
    fuzzy.fail("rule_bases", "structure: custom needs a non-empty list of rule bases");
  }
  std::vector<control::RuleBaseOptions> bases;
  for (std::size_t b = 0; b < list.size(); ++b) {
    YamlMap base(list[b], fuzzy.file(), fuzzy.key_path(fmt::format("rule_bases[{}]", b)));
    control::RuleBaseOptions rb;
    const YAML::Node inputs = base.node("inputs");
    if (!inputs.IsSequence() || inputs.size() == 0)
      base.fail("inputs", "expected a non-empty list like [q1, dq1]");
    for (const auto& in : inputs) {
      const std::string name = in.IsScalar() ? in.Scalar() : "";
      std::size_t digits = name.find_first_of("0123456789");
      const auto signal = control::parse_fuzzy_signal(name.substr(0, digits));
      unsigned long joint = 0;
      try {
        joint = digits == std::string::npos ? 0 : std::stoul(name.substr(digits));
      } catch (const std::exception&) {
        joint = 0;
      }
      if (!signal || joint < 1 || joint > n) {
        base.fail("inputs",
                  fmt::format("'{}' is not a signal q, dq, e or de followed by a joint number 1-{}",
                              name, n));
      }
      const bool velocity_like = *signal == control::FuzzySignal::kVelocity ||
                                 *signal == control::FuzzySignal::kVelocityError;
      rb.inputs.push_back({*signal, joint - 1, velocity_like ? vel : pos});
    }
    const YAML::Node joints = base.node("joints");
    if (!joints.IsSequence() || joints.size() == 0)
      base.fail("joints", "expected a non-empty list of joint numbers");
    for (const auto& j : joints) {
      long joint = 0;
      if (!YAML::convert<long>::decode(j, joint) || joint < 1 ||
          static_cast<std::size_t>(joint) > n) {
        base.fail("joints", fmt::format("joint numbers are 1-{}", n));
      }
      rb.joints.push_back(static_cast<std::size_t>(joint - 1));
    }
    base.finish();
    bases.push_back(std::move(rb));
  }
  return bases;
}

control::CtraccOptions read_controller(YamlMap m, std::size_t n) {
  control::CtraccOptions o = control::paper_options(n);
  const auto index = static_cast<Eigen::Index>(n);
  const std::string c = m.choice("case", "ctracc", {"ct", "ct_af", "ctracc"});
  o.control_case = *control::parse_control_case(c);
  o.Kp = m.matrix("kp", index, o.Kp);
  o.Kv = m.matrix("kv", index, o.Kv);

  YamlMap hinf = m.map("hinf");
  o.xi = hinf.number_in("xi", o.xi, 0.0, 1e12, true);
  o.Q = hinf.matrix("q", 2 * index, o.Q);
  if (hinf.has("r") && hinf.has("r_inv")) hinf.fail("r", "give r or r_inv, not both");
  if (hinf.has("r")) {
    const Eigen::MatrixXd R = hinf.matrix("r", index, Eigen::MatrixXd());
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(R);
    if (!lu.isInvertible()) hinf.fail("r", "is singular");
    o.R_inv = lu.inverse();
  } else {
    hinf.node("r");
    o.R_inv = hinf.matrix("r_inv", index, o.R_inv);
  }
  hinf.finish();

  YamlMap fuzzy = m.map("fuzzy");
  const control::MembershipOptions pos = read_labels(fuzzy.map("position_labels"), {});
  const control::MembershipOptions vel = read_labels(fuzzy.map("velocity_labels"), {});
  const std::string structure =
      fuzzy.choice("structure", "auto", {"auto", "single", "per_joint", "custom"});
  if (structure == "custom") {
    o.rule_bases = read_custom_rule_bases(fuzzy, n, pos, vel);
  } else {
    fuzzy.node("rule_bases");
    if (fuzzy.has("rule_bases")) fuzzy.fail("rule_bases", "only with structure: custom");
    const bool single = structure == "single" || (structure == "auto" && n <= 2);
    o.rule_bases = single ? control::single_rule_base(n, pos, vel)
                          : control::per_joint_rule_bases(n, pos, vel);
  }
  o.kappa = fuzzy.number_in("kappa", o.kappa, 0.0, 1e12, true);
  o.lambda = fuzzy.number_in("lambda_per_s", o.lambda, 0.0, 1e6);
  o.L = fuzzy.number_in("gain", o.L, 0.0, 1e12, true);
  o.theta_max = fuzzy.number_in("theta_max", o.theta_max, 0.0, 1e12, true);
  o.theta_initial = fuzzy.number_in("theta_initial", o.theta_initial, 0.0, o.theta_max);
  fuzzy.finish();
  m.finish();
  return o;
}

traj::SinusoidReferenceOptions read_sinusoids(YamlMap& t, const std::string& key, std::size_t n) {
  traj::SinusoidReferenceOptions o;
  const YAML::Node list = t.node(key);
  if (!list.IsDefined() || list.IsNull()) {
    if (n != o.joints.size()) {
      t.fail(
          key,
          fmt::format(
              "the default is the paper's two-joint trajectory; give one entry per joint ({})", n));
    }
    return o;
  }
  if (!list.IsSequence() || list.size() != n)
    t.fail(key, fmt::format("expected a list of {} joints", n));
  o.joints.clear();
  for (std::size_t j = 0; j < n; ++j) {
    YamlMap joint(list[j], t.file(), t.key_path(fmt::format("{}[{}]", key, j)));
    traj::SinusoidJoint sj;
    sj.offset = joint.number("offset_rad", 0.0);
    const YAML::Node terms = joint.node("terms");
    if (terms.IsDefined() && !terms.IsNull()) {
      if (!terms.IsSequence()) joint.fail("terms", "expected a list of {omega_rad_s, cos, sin}");
      for (std::size_t k = 0; k < terms.size(); ++k) {
        YamlMap term(terms[k], t.file(), joint.key_path(fmt::format("terms[{}]", k)));
        traj::SinusoidTerm st;
        st.omega_rad_s = term.number_in("omega_rad_s", 1.0, 0.0, 1e6);
        st.a_cos = term.number("cos", 0.0);
        st.b_sin = term.number("sin", 0.0);
        term.finish();
        sj.terms.push_back(st);
      }
    }
    joint.finish();
    o.joints.push_back(sj);
  }
  return o;
}

TrajectoryConfig read_trajectory(YamlMap m, std::size_t n) {
  TrajectoryConfig t;
  const auto index = static_cast<Eigen::Index>(n);
  const std::string type = m.choice("type", "sinusoids", {"sinusoids", "csv", "hold"});
  t.type = type == "csv"    ? TrajectoryType::kCsv
           : type == "hold" ? TrajectoryType::kHold
                            : TrajectoryType::kSinusoids;
  if (t.type == TrajectoryType::kSinusoids) {
    t.sinusoids = read_sinusoids(m, "sinusoids", n);
  } else {
    m.node("sinusoids");
    if (m.has("sinusoids")) m.fail("sinusoids", "only with type: sinusoids");
  }
  t.csv_file = m.path_value("csv_file", "");
  if (t.type == TrajectoryType::kCsv && t.csv_file.empty())
    m.fail("csv_file", "type csv needs csv_file");
  if (t.type != TrajectoryType::kCsv && !t.csv_file.empty())
    m.fail("csv_file", "only with type: csv");
  t.hold_position = m.vector("hold_position_rad", index, Eigen::VectorXd());
  if (m.has("period_s")) t.period_s = m.number_in("period_s", 0.0, 0.0, 1e9, true);
  YamlMap approach = m.map("approach");
  const Eigen::VectorXd vmax =
      approach.vector("max_velocity_rad_s", index, Eigen::VectorXd::Constant(index, 0.5));
  const Eigen::VectorXd amax =
      approach.vector("max_acceleration_rad_s2", index, Eigen::VectorXd::Constant(index, 1.0));
  for (Eigen::Index i = 0; i < index; ++i) {
    if (!(vmax[i] > 0.0)) approach.fail("max_velocity_rad_s", "every limit must be positive");
    if (!(amax[i] > 0.0)) approach.fail("max_acceleration_rad_s2", "every limit must be positive");
  }
  t.approach.max_velocity_rad_s.assign(vmax.data(), vmax.data() + index);
  t.approach.max_acceleration_rad_s2.assign(amax.data(), amax.data() + index);
  t.approach.min_duration_s =
      approach.number_in("min_duration_s", t.approach.min_duration_s, 0.0, 3600.0);
  approach.finish();
  m.finish();
  return t;
}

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
  YamlMap encoder = m.map("encoder");
  s.plant.encoder.position_resolution_rad = encoder.number_in("resolution_rad", 0.0, 0.0, 1.0);
  s.plant.encoder.position_noise_rad = encoder.number_in("position_noise_rad", 0.0, 0.0, 1.0);
  s.plant.encoder.velocity_noise_rad_s = encoder.number_in("velocity_noise_rad_s", 0.0, 0.0, 100.0);
  s.plant.encoder.seed = static_cast<std::uint64_t>(encoder.integer_in("seed", 1, 0, 1L << 62));
  encoder.finish();
  s.plant.substeps = static_cast<int>(m.integer_in("substeps", s.plant.substeps, 1, 10000));
  s.initial_position = m.vector("initial_position_rad", index, Eigen::VectorXd());
  if (m.has("feedback_stops_after_s"))
    s.feedback_stops_after_s = m.number_in("feedback_stops_after_s", 0.0, 0.0, 1e9);
  else
    m.node("feedback_stops_after_s");
  m.finish();
  return s;
}

HalConfig read_hal(YamlMap m, std::size_t n, const std::string& nominal_urdf, double rate_hz) {
  HalConfig h;
  h.source_text = YAML::Dump(m.raw());
  const std::string type = m.choice("type", "sim", {"sim", "socketcan"});
  h.type = type == "socketcan" ? HalType::kSocketCan : HalType::kSim;
  // hal.sim is read with either type: with socketcan it is the plant ctracc-plantd emulates.
  h.sim = read_sim_plant(m.map("sim"), n, nominal_urdf);
  if (m.has("socketcan")) {
    h.socketcan = detail::read_socketcan_section(m.map("socketcan"), n, rate_hz);
    h.socketcan_bus_load = detail::socketcan_bus_load(h.socketcan);
  } else {
    m.node("socketcan");
    if (h.type == HalType::kSocketCan)
      m.fail("socketcan", "type socketcan needs the hal.socketcan section (docs/CONFIG.md)");
  }
  h.plantd = detail::read_plantd_section(m.map("plantd"), n);
  m.finish();
  return h;
}

SafetyConfig read_safety(YamlMap m, const model::Chain& chain, double rate_hz) {
  const std::size_t n = chain.dof();
  const auto index = static_cast<Eigen::Index>(n);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  SafetyConfig s;
  safety::GuardOptions& g = s.guard;
  Eigen::VectorXd effort(index), lower(index), upper(index), velocity(index);
  for (std::size_t j = 0; j < n; ++j) {
    const model::JointLimits& l = chain.joints[j].limits;
    const auto i = static_cast<Eigen::Index>(j);
    effort[i] = l.effort;
    lower[i] = l.has_position_limits ? l.lower : -kInf;
    upper[i] = l.has_position_limits ? l.upper : kInf;
    velocity[i] = l.velocity > 0.0 ? l.velocity : kInf;
  }
  g.effort_limit_Nm = m.vector("effort_limit_Nm", index, effort);
  for (std::size_t j = 0; j < n; ++j) {
    if (!(g.effort_limit_Nm[static_cast<Eigen::Index>(j)] > 0.0)) {
      m.fail("effort_limit_Nm", fmt::format("joint {} ({}) has no positive effort limit: give one "
                                            "here or in the URDF's <limit effort>",
                                            j + 1, chain.joints[j].name));
    }
  }
  g.position_lower_rad = m.vector("position_lower_rad", index, lower);
  g.position_upper_rad = m.vector("position_upper_rad", index, upper);
  for (Eigen::Index i = 0; i < index; ++i) {
    if (g.position_lower_rad[i] > g.position_upper_rad[i])
      m.fail("position_lower_rad", fmt::format("joint {}: lower above upper", i + 1));
  }
  g.velocity_limit_rad_s = m.vector("velocity_limit_rad_s", index, velocity);
  g.tracking_error_limit_rad =
      m.vector("tracking_error_limit_rad", index, Eigen::VectorXd::Constant(index, 0.5));
  for (Eigen::Index i = 0; i < index; ++i) {
    if (!(g.velocity_limit_rad_s[i] > 0.0))
      m.fail("velocity_limit_rad_s", "every limit must be positive");
    if (!(g.tracking_error_limit_rad[i] > 0.0))
      m.fail("tracking_error_limit_rad", "every limit must be positive");
  }
  g.stale_feedback_ticks =
      static_cast<int>(m.integer_in("stale_feedback_ticks", g.stale_feedback_ticks, 1, 100000));
  g.overrun_streak_limit =
      static_cast<int>(m.integer_in("overrun_streak_limit", g.overrun_streak_limit, 1, 100000));
  g.bus_error_streak_limit =
      static_cast<int>(m.integer_in("bus_error_streak_limit", g.bus_error_streak_limit, 1, 100000));
  const std::string reaction = m.choice("reaction", "damping", {"damping", "zero_torque"});
  g.reaction =
      reaction == "damping" ? safety::FaultReaction::kDamping : safety::FaultReaction::kZeroTorque;
  g.damping_Nms = m.vector("damping_Nms", index, Eigen::VectorXd::Constant(index, 5.0));
  // The damping reaction τ = −d q̇, held over a period dt, is itself a discrete loop on the
  // joint's inertia D_jj: it is stable only for d < 2 D_jj / dt (checked at q = 0, with the
  // nominal model).
  model::Dynamics dynamics(chain);
  Eigen::MatrixXd D(index, index);
  dynamics.mass_matrix(Eigen::VectorXd::Zero(index), D);
  for (Eigen::Index i = 0; i < index; ++i) {
    if (g.damping_Nms[i] < 0.0) m.fail("damping_Nms", "must not be negative");
    const double stable_below = 2.0 * D(i, i) * rate_hz;
    if (g.damping_Nms[i] >= stable_below) {
      m.fail("damping_Nms",
             fmt::format(
                 "joint {}: {:g} N m s/rad would make the damping reaction unstable at {:g} Hz "
                 "(it needs d < 2 D_jj / dt = {:.3g} for D_jj = {:.3g} kg m^2)",
                 i + 1, g.damping_Nms[i], rate_hz, stable_below, D(i, i)));
    }
  }
  g.postmortem_ticks = static_cast<std::size_t>(m.integer_in("postmortem_ticks", 500, 1, 100000));
  g.period_s = 1.0 / rate_hz;
  m.finish();
  return s;
}

}  // namespace

Config load_config_file(const std::string& path) {
  if (!std::filesystem::exists(path)) throw ConfigError(path, "", "no such file");
  YamlMap root(detail::load_yaml_file(path), path, "");
  Config c;
  c.file = path;
  c.robot = read_robot(root.map("robot"));
  c.nominal = load_nominal(root, c.robot);
  const std::size_t n = c.dof();
  c.loop = read_loop(root.map("loop"));
  c.controller = read_controller(root.map("controller"), n);
  c.trajectory = read_trajectory(root.map("trajectory"), n);
  c.hal = read_hal(root.map("hal"), n, c.robot.urdf, c.loop.rate_hz);
  c.safety = read_safety(root.map("safety"), c.nominal, c.loop.rate_hz);
  YamlMap telemetry = root.map("telemetry");
  c.telemetry.log_path = telemetry.path_value("log_path", "");
  c.telemetry.decimation =
      static_cast<std::size_t>(telemetry.integer_in("decimation", 1, 1, 100000));
  const long capacity = telemetry.integer_in("ring_capacity_records", 8192, 16, 1L << 24);
  if ((capacity & (capacity - 1)) != 0)
    telemetry.fail("ring_capacity_records", fmt::format("{} is not a power of two", capacity));
  c.telemetry.ring_capacity_records = static_cast<std::size_t>(capacity);
  c.telemetry.fsync_on_stop = telemetry.boolean("fsync_on_stop", c.telemetry.fsync_on_stop);
  telemetry.finish();
  YamlMap socket = root.map("control_socket");
  c.control_socket.path = socket.path_value("path", c.control_socket.path);
  const std::string mode = socket.string("mode", "0660");
  char* end = nullptr;
  const unsigned long mode_value = std::strtoul(mode.c_str(), &end, 8);
  if (mode.empty() || *end != '\0' || mode_value > 0777)
    socket.fail("mode", fmt::format("'{}' is not an octal file mode like 0660", mode));
  c.control_socket.mode = static_cast<unsigned>(mode_value);
  socket.finish();
  c.state_dir = root.path_value("state_dir", c.state_dir);
  YamlMap run = root.map("run");
  c.run.duration_s = run.number_in("duration_s", c.run.duration_s, 0.0, 1e9, true);
  c.run.enable_on_start = run.boolean("enable_on_start", c.run.enable_on_start);
  c.run.daemon_duration_s = run.number_in("daemon_duration_s", c.run.daemon_duration_s, 0.0, 1e9);
  run.finish();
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
