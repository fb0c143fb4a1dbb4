// `trajectory` -> TrajectoryConfig, then the reference built as ctraccd builds it
// (app::make_trajectory: the same traj classes and options) and the approach move to its start
// planned with the configured limits, so that a file ctraccd would refuse at start or at
// `ctraccctl enable` is refused here.

#include <fmt/format.h>

#include <memory>
#include <sstream>

#include "ctracc/traj/csv_reference.hpp"
#include "ctracc/traj/hold_reference.hpp"
#include "ctracc/traj/quintic_move.hpp"
#include "ctracc/traj/sinusoid_reference.hpp"
#include "ctracc/traj/trajectory_error.hpp"
#include "sections.hpp"
#include "value_text.hpp"
#include "yaml_document.hpp"

namespace ctracc::config::detail {
namespace {

// Terms of one joint's sinusoid trajectory: each costs a sin and a cos per tick.
constexpr std::size_t kMaxSinusoidTerms = 256;

std::string sinusoids_text(const traj::SinusoidReferenceOptions& o) {
  std::string s = "[";
  for (std::size_t j = 0; j < o.joints.size(); ++j) {
    s += fmt::format("{}{{offset_rad: {}, terms: [", j == 0 ? "" : ", ",
                     number_text(o.joints[j].offset));
    for (std::size_t k = 0; k < o.joints[j].terms.size(); ++k) {
      const traj::SinusoidTerm& t = o.joints[j].terms[k];
      s += fmt::format("{}{{omega_rad_s: {}, cos: {}, sin: {}}}", k == 0 ? "" : ", ",
                       number_text(t.omega_rad_s), number_text(t.a_cos), number_text(t.b_sin));
    }
    s += "]}";
  }
  return s + "]";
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
      if (terms.size() > kMaxSinusoidTerms) {
        joint.fail("terms", fmt::format("{} terms, at most {} (each is evaluated every tick)",
                                        terms.size(), kMaxSinusoidTerms));
      }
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

// The reference of app::make_trajectory (for type hold without a position: none, it is where
// the robot is).
std::unique_ptr<traj::Reference> build_reference(const TrajectoryConfig& t, std::size_t n,
                                                 YamlMap& m) {
  try {
    switch (t.type) {
      case TrajectoryType::kSinusoids: {
        traj::SinusoidReferenceOptions o = t.sinusoids;
        if (t.period_s) o.period_s = *t.period_s;
        return std::make_unique<traj::SinusoidReference>(o);
      }
      case TrajectoryType::kCsv: {
        std::string content;
        std::string error;
        if (!read_regular_file(t.csv_file, kMaxTrajectoryFileBytes, content, error))
          m.fail("csv_file", fmt::format("{}: {}", t.csv_file, error));
        m.record("csv_file.content", fnv1a_hex(content));
        traj::CsvReferenceOptions o;
        o.path = t.csv_file;
        o.expected_dof = n;
        std::istringstream in(content);
        try {
          return std::make_unique<traj::CsvReference>(in, t.csv_file, o);
        } catch (const traj::TrajectoryError& e) {
          m.fail("csv_file", e.what());
        }
      }
      case TrajectoryType::kHold:
        if (t.hold_position.size() == 0) return nullptr;
        return std::make_unique<traj::HoldReference>(traj::HoldReferenceOptions{t.hold_position});
    }
  } catch (const traj::TrajectoryError& e) {
    throw ConfigError(m.file(), m.path(), e.what());
  }
  return nullptr;
}

}  // namespace

TrajectoryConfig read_trajectory(YamlMap m, std::size_t n,
                                 std::unique_ptr<traj::Reference>* built) {
  TrajectoryConfig t;
  const auto index = static_cast<Eigen::Index>(n);
  const std::string type = m.choice("type", "sinusoids", {"sinusoids", "csv", "hold"});
  t.type = type == "csv"    ? TrajectoryType::kCsv
           : type == "hold" ? TrajectoryType::kHold
                            : TrajectoryType::kSinusoids;
  if (t.type == TrajectoryType::kSinusoids) {
    t.sinusoids = read_sinusoids(m, "sinusoids", n);
    m.record("sinusoids", sinusoids_text(t.sinusoids));
  } else {
    m.node("sinusoids");
    if (m.has("sinusoids")) m.fail("sinusoids", "only with type: sinusoids");
    m.record("sinusoids", "");
  }
  t.csv_file = m.path_value("csv_file", "");
  if (t.type == TrajectoryType::kCsv && t.csv_file.empty())
    m.fail("csv_file", "type csv needs csv_file");
  if (t.type != TrajectoryType::kCsv && !t.csv_file.empty())
    m.fail("csv_file", "only with type: csv");
  t.hold_position = m.vector("hold_position_rad", index, Eigen::VectorXd());
  if (m.has("period_s")) {
    t.period_s = m.number_in("period_s", 0.0, 0.0, 1e9, true);
  } else {
    m.node("period_s");
    m.record("period_s", "");
  }
  YamlMap approach = m.map("approach");
  // 1 rad/s: the default trajectory (the paper's) starts at 0.6 rad/s, which the move must reach
  // (lowered to the motion limits where they are lower: the config loader).
  const Eigen::VectorXd vmax =
      approach.vector("max_velocity_rad_s", index, Eigen::VectorXd::Constant(index, 1.0));
  const Eigen::VectorXd amax =
      approach.vector("max_acceleration_rad_s2", index, Eigen::VectorXd::Constant(index, 1.0));
  for (Eigen::Index i = 0; i < index; ++i) {
    if (!(vmax[i] > 0.0)) approach.fail("max_velocity_rad_s", "every limit must be positive");
    if (!(amax[i] > 0.0)) approach.fail("max_acceleration_rad_s2", "every limit must be positive");
  }
  t.approach_velocity_given = approach.has("max_velocity_rad_s");
  t.approach_acceleration_given = approach.has("max_acceleration_rad_s2");
  t.approach.max_velocity_rad_s.assign(vmax.data(), vmax.data() + index);
  t.approach.max_acceleration_rad_s2.assign(amax.data(), amax.data() + index);
  // traj::QuinticMove needs 0 < min_duration_s <= max_duration_s (600 s, not configurable).
  t.approach.min_duration_s = approach.number_in("min_duration_s", t.approach.min_duration_s, 0.0,
                                                 t.approach.max_duration_s, true);
  approach.finish();
  m.finish();

  // What ctraccd builds at start (with run.enable_on_start) or at the first enable.
  std::unique_ptr<traj::Reference> reference = build_reference(t, n, m);
  if (reference) {
    traj::MoveBoundary start{Eigen::VectorXd(index), Eigen::VectorXd(index),
                             Eigen::VectorXd(index)};
    reference->sample(0.0, start.q, start.dq, start.ddq);
    try {
      // Arriving with the trajectory's start velocity and acceleration must be possible
      // within the approach limits from anywhere, in particular from the start itself.
      const traj::QuinticMove move(traj::MoveBoundary::at_rest(start.q), start, t.approach);
    } catch (const traj::TrajectoryError& e) {
      throw ConfigError(m.file(), approach.path(), e.what());
    }
  }
  *built = std::move(reference);
  return t;
}

}  // namespace ctracc::config::detail
