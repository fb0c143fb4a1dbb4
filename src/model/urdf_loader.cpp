// URDF -> serial Chain.
//
// The text is checked first (xml_text_check: size, characters, markup, nesting depth), then read
// with TinyXML into a UrdfDocument with every number parsed strictly (urdf_document), then
// checked to be one tree (kinematic_tree), then handed to urdfdom for everything else it
// validates (geometry, materials, ...). The chain is built from the document and the tree, not
// from urdfdom's Link pointers: every walk is a loop bounded by the number of links, and
// everything urdfdom does not check (positive mass, physical inertia, non-zero axis, a serial
// path, supported joint types) is checked here. Every defect becomes one UrdfError naming the
// file, the element and the reason.

#include "ctracc/model/urdf_loader.hpp"

#include <console_bridge/console.h>
#include <fmt/format.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <mutex>

#include "kinematic_tree.hpp"
#include "rigid_body_merge.hpp"
#include "strict_number.hpp"
#include "urdf_document.hpp"
#include "urdf_text_file.hpp"
#include "xml_text_check.hpp"

namespace ctracc::model {
namespace {

using detail::KinematicTree;
using detail::kNoIndex;
using detail::UrdfDocument;
using detail::UrdfJoint;
using detail::UrdfJointType;

// Captures urdfdom's console_bridge messages for the duration of one parse, so that its reason
// for rejecting a file ends up in our exception instead of on stderr.
class CapturedParserLog final : public console_bridge::OutputHandler {
 public:
  CapturedParserLog() {
    previous_ = console_bridge::getOutputHandler();
    console_bridge::useOutputHandler(this);
  }
  ~CapturedParserLog() override { console_bridge::useOutputHandler(previous_); }
  CapturedParserLog(const CapturedParserLog&) = delete;
  CapturedParserLog& operator=(const CapturedParserLog&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR && first_error_.empty()) {
      first_error_ = text;
    }
  }
  const std::string& first_error() const { return first_error_; }

 private:
  console_bridge::OutputHandler* previous_ = nullptr;
  std::string first_error_;
};

std::mutex g_parser_mutex;  // console_bridge's handler is process-global

// urdfdom's links own their children (shared_ptr), so dropping a model frees a chain of N links
// by N nested destructor calls, and a cycle not at all. Cutting every parent-to-child pointer
// first leaves each link owned by the model's map alone.
void release_model(urdf::ModelInterfaceSharedPtr& model) {
  for (auto& [name, link] : model->links_) {
    link->child_links.clear();
    link->child_joints.clear();
    link->parent_joint.reset();
  }
  model->root_link_.reset();
  model.reset();
}

int urdfdom_type(UrdfJointType type) {
  switch (type) {
    case UrdfJointType::kRevolute:
      return urdf::Joint::REVOLUTE;
    case UrdfJointType::kContinuous:
      return urdf::Joint::CONTINUOUS;
    case UrdfJointType::kPrismatic:
      return urdf::Joint::PRISMATIC;
    case UrdfJointType::kFixed:
      return urdf::Joint::FIXED;
    case UrdfJointType::kFloating:
      return urdf::Joint::FLOATING;
    case UrdfJointType::kPlanar:
      return urdf::Joint::PLANAR;
  }
  return urdf::Joint::UNKNOWN;
}

// urdfdom checks what the loader does not read (visual and collision geometry, materials, mimic
// joints, ...). It parses the same text with the same TinyXML, so it must see the same links
// and joints; a difference would mean the chain is built from something urdfdom reads otherwise.
void validate_with_urdfdom(const std::string& xml, const std::string& source,
                           const UrdfDocument& doc) {
  urdf::ModelInterfaceSharedPtr model;
  std::string parser_error;
  {
    std::lock_guard<std::mutex> lock(g_parser_mutex);
    CapturedParserLog log;
    model = urdf::parseURDF(xml);
    parser_error = log.first_error();
  }
  if (!model) {
    throw UrdfError(fmt::format("{}: not a valid URDF: {}", source,
                                parser_error.empty() ? "urdfdom rejected it" : parser_error));
  }
  bool same =
      model->links_.size() == doc.links.size() && model->joints_.size() == doc.joints.size();
  for (std::size_t j = 0; same && j < doc.joints.size(); ++j) {
    const auto it = model->joints_.find(doc.joints[j].name);
    same = it != model->joints_.end() && it->second->type == urdfdom_type(doc.joints[j].type) &&
           it->second->parent_link_name == doc.joints[j].parent_link &&
           it->second->child_link_name == doc.joints[j].child_link;
  }
  const std::size_t urdfdom_links = model->links_.size();
  const std::size_t urdfdom_joints = model->joints_.size();
  release_model(model);
  if (!same) {
    throw UrdfError(fmt::format(
        "{}: urdfdom reads {} links and {} joints where the loader reads {} and {}, or joints "
        "of other types or links",
        source, urdfdom_links, urdfdom_joints, doc.links.size(), doc.joints.size()));
  }
}

// URDF <origin>: R = Rz(yaw) Ry(pitch) Rx(roll), computed as urdfdom does (a quaternion from
// the half angles, normalised), so that chains come out as they did when urdfdom's numbers were
// used.
Eigen::Isometry3d to_isometry(const detail::UrdfOrigin& origin) {
  const double phi = origin.rpy.x() / 2.0;
  const double the = origin.rpy.y() / 2.0;
  const double psi = origin.rpy.z() / 2.0;
  double x =
      std::sin(phi) * std::cos(the) * std::cos(psi) - std::cos(phi) * std::sin(the) * std::sin(psi);
  double y =
      std::cos(phi) * std::sin(the) * std::cos(psi) + std::sin(phi) * std::cos(the) * std::sin(psi);
  double z =
      std::cos(phi) * std::cos(the) * std::sin(psi) - std::sin(phi) * std::sin(the) * std::cos(psi);
  double w =
      std::cos(phi) * std::cos(the) * std::cos(psi) + std::sin(phi) * std::sin(the) * std::sin(psi);
  const double s = std::sqrt(x * x + y * y + z * z + w * w);
  if (s == 0.0) {
    x = y = z = 0.0;
    w = 1.0;
  } else {
    x /= s;
    y /= s;
    z /= s;
    w /= s;
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = origin.xyz;
  T.linear() = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  return T;
}

bool is_finite(const Eigen::Isometry3d& T) {
  return T.matrix().allFinite();
}

bool is_moving(UrdfJointType type) {
  return type == UrdfJointType::kRevolute || type == UrdfJointType::kContinuous ||
         type == UrdfJointType::kPrismatic;
}

bool is_finite(const RigidBodyInertia& body) {
  return std::isfinite(body.mass) && body.com.allFinite() && body.inertia_com.allFinite();
}

class ChainBuilder {
 public:
  ChainBuilder(const UrdfDocument& doc, const KinematicTree& tree, const std::string& source)
      : doc_(doc), tree_(tree), source_(source) {}

  Chain build(const UrdfLoadOptions& options) {
    const std::size_t base =
        options.base_link.empty() ? tree_.root : resolve_link(options.base_link);
    base_name_ = link_name(base);
    const std::size_t tip =
        options.tip_link.empty() ? default_tip(base) : resolve_link(options.tip_link);
    const std::vector<std::size_t> path = path_from(base, tip);

    Chain chain;
    chain.source = source_;
    chain.base_link = base_name_;
    chain.tip_link = link_name(tip);

    // Pose of the link being visited in the frame of the last moving joint (or of the base).
    Eigen::Isometry3d link_in_body = Eigen::Isometry3d::Identity();
    detail::RigidBodyAccumulator body;
    for (std::size_t k = 1; k < path.size(); ++k) {
      const std::size_t link = path[k];
      const std::size_t j = tree_.parent_joint[link];
      const UrdfJoint& joint = doc_.joints[j];
      const Eigen::Isometry3d origin = to_isometry(joint.origin);
      if (!is_finite(origin))
        fail(fmt::format("joint {} <origin>: not a finite pose", q(joint.name)));
      if (is_moving(joint.type)) {
        if (!chain.joints.empty()) chain.joints.back().body = body.result();
        body = detail::RigidBodyAccumulator{};
        chain.joints.push_back(make_joint(joint, link_in_body * origin));
        link_in_body = Eigen::Isometry3d::Identity();
      } else if (joint.type == UrdfJointType::kFixed) {
        link_in_body = link_in_body * origin;
      } else {
        fail(
            fmt::format("joint {}: type {} cannot be part of a serial chain of revolute, "
                        "continuous and prismatic joints",
                        q(joint.name), to_string(joint.type)));
      }
      if (chain.joints.empty()) continue;  // still on the static base: inertia irrelevant
      add_inertial(body, link, link_in_body);
      // Everything rigidly attached to this link off the path belongs to the same body.
      const std::size_t next = k + 1 < path.size() ? path[k + 1] : kNoIndex;
      for (const std::size_t child : tree_.child_joints[link]) {
        if (next != kNoIndex && tree_.joint_child[child] == next) continue;
        if (next == kNoIndex && is_moving(doc_.joints[child].type)) continue;  // beyond the tip
        merge_fixed_subtree(body, child, link_in_body, chain.tip_link);
      }
    }
    if (chain.joints.empty()) {
      fail(
          fmt::format("no revolute, continuous or prismatic joint between base link {} and tip "
                      "link {}",
                      q(base_name_), q(chain.tip_link)));
    }
    chain.joints.back().body = body.result();
    chain.tip_placement = link_in_body;
    check_finite(chain);
    return chain;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw UrdfError(fmt::format("{}: {}", source_, what));
  }

  const std::string& link_name(std::size_t link) const { return doc_.links[link].name; }

  // A name in a message: quoted, and shortened (a name may be megabytes long).
  static std::string q(const std::string& name) { return detail::quoted_for_message(name); }

  std::size_t child_link(std::size_t joint) const { return tree_.joint_child[joint]; }

  std::size_t resolve_link(const std::string& name) const {
    const auto it = tree_.link_index.find(name);
    if (it == tree_.link_index.end()) {
      // Sorted, as urdfdom's map lists them; at most 20 (a URDF may have thousands).
      constexpr std::size_t kListed = 20;
      std::string names;
      std::size_t listed = 0;
      for (const auto& [link, index] : tree_.link_index) {
        if (listed == kListed) {
          names += fmt::format(", ... ({} links)", tree_.link_index.size());
          break;
        }
        names += (names.empty() ? "" : ", ") + detail::shortened_for_message(link);
        ++listed;
      }
      fail(fmt::format("no link named {} (links: {})", q(name), names));
    }
    return it->second;
  }

  // Follow the only branch that leads to moving joints; at its end, follow a unique fixed
  // chain (a tool flange, say) to its leaf. The tree is acyclic (kinematic_tree), so each loop
  // ends within as many steps as there are links.
  std::size_t default_tip(std::size_t base) const {
    std::size_t link = base;
    for (;;) {
      std::vector<std::size_t> moving_branches;
      for (const std::size_t child : tree_.child_joints[link]) {
        if (is_moving(doc_.joints[child].type) || tree_.moving_below[child_link(child)])
          moving_branches.push_back(child);
      }
      if (moving_branches.size() > 1) {
        fail(
            fmt::format("the tip link is ambiguous: below link {} the tree branches into joints "
                        "{} and {}; name the tip link explicitly",
                        q(link_name(link)), q(doc_.joints[moving_branches[0]].name),
                        q(doc_.joints[moving_branches[1]].name)));
      }
      if (moving_branches.empty()) break;
      link = child_link(moving_branches.front());
    }
    while (tree_.child_joints[link].size() == 1) link = child_link(tree_.child_joints[link][0]);
    return link;
  }

  std::vector<std::size_t> path_from(std::size_t base, std::size_t tip) const {
    std::vector<std::size_t> reversed;
    std::size_t link = tip;
    while (link != kNoIndex && link != base && reversed.size() <= doc_.links.size()) {
      reversed.push_back(link);
      link = tree_.parent_link(link);
    }
    if (link != base) {
      fail(fmt::format("tip link {} is not below base link {}", q(link_name(tip)),
                       q(link_name(base))));
    }
    reversed.push_back(base);
    return {reversed.rbegin(), reversed.rend()};
  }

  Joint make_joint(const UrdfJoint& urdf_joint, const Eigen::Isometry3d& placement) const {
    Joint joint;
    joint.name = urdf_joint.name;
    joint.child_link = urdf_joint.child_link;
    joint.placement = placement;
    joint.type = urdf_joint.type == UrdfJointType::kPrismatic    ? JointType::kPrismatic
                 : urdf_joint.type == UrdfJointType::kContinuous ? JointType::kContinuous
                                                                 : JointType::kRevolute;
    const Eigen::Vector3d& axis = urdf_joint.axis;
    // Scaled by the largest component: xyz="1e300 0 0" is a direction although its squared norm
    // overflows. (Not Eigen's stableNorm, whose blocked kernel takes 34 KB of stack under ASan.)
    const double scale = axis.cwiseAbs().maxCoeff();
    const double norm = scale > 0.0 ? scale * (axis / scale).norm() : 0.0;
    if (!axis.allFinite() || !(norm >= 1e-12)) {
      fail(fmt::format("joint {} <axis>: xyz=\"{} {} {}\" is not a direction", q(joint.name),
                       axis.x(), axis.y(), axis.z()));
    }
    joint.axis = std::isfinite(axis.squaredNorm()) ? axis.normalized()
                                                   : Eigen::Vector3d(axis / scale).normalized();
    if (urdf_joint.limit) {
      const detail::UrdfLimit& l = *urdf_joint.limit;
      if (l.effort < 0.0 || l.velocity < 0.0) {
        fail(fmt::format("joint {} <limit>: effort {} and velocity {} must not be negative",
                         q(joint.name), l.effort, l.velocity));
      }
      joint.limits.effort = l.effort;
      joint.limits.velocity = l.velocity;
      if (joint.type != JointType::kContinuous) {
        if (l.lower > l.upper) {
          fail(fmt::format("joint {} <limit>: lower {} is above upper {}", q(joint.name), l.lower,
                           l.upper));
        }
        joint.limits.has_position_limits = true;
        joint.limits.lower = l.lower;
        joint.limits.upper = l.upper;
      }
    }
    return joint;
  }

  void add_inertial(detail::RigidBodyAccumulator& body, std::size_t link,
                    const Eigen::Isometry3d& link_in_body) const {
    const auto& inertial = doc_.links[link].inertial;
    if (!inertial) return;  // a massless frame
    const std::string where = fmt::format("link {} <inertial>", q(link_name(link)));
    if (!(inertial->mass > 0.0)) {
      fail(fmt::format("{}: mass {} is not positive", where, inertial->mass));
    }
    const Eigen::Matrix3d& I = inertial->inertia;
    const Eigen::Isometry3d frame = to_isometry(inertial->origin);
    if (!is_finite(frame)) fail(fmt::format("{} <origin>: not a finite pose", where));
    const std::string defect = detail::inertia_defect(I);
    if (!defect.empty()) fail(fmt::format("{}: {}", where, defect));
    const Eigen::Isometry3d inertial_in_body = link_in_body * frame;
    const Eigen::Matrix3d R = inertial_in_body.linear();
    body.add(inertial->mass, inertial_in_body.translation(), R * I * R.transpose());
  }

  // Depth first with an explicit stack, children in the tree's order: the same order (and so
  // the same sums) as a recursive walk, without recursion on the depth of the URDF.
  void merge_fixed_subtree(detail::RigidBodyAccumulator& body, std::size_t first_joint,
                           const Eigen::Isometry3d& parent_in_body, const std::string& tip) const {
    struct Pending {
      std::size_t joint;
      Eigen::Isometry3d parent_in_body;
    };
    std::vector<Pending> stack{{first_joint, parent_in_body}};
    while (!stack.empty()) {
      const Pending pending = stack.back();
      stack.pop_back();
      const UrdfJoint& joint = doc_.joints[pending.joint];
      if (joint.type != UrdfJointType::kFixed) {
        fail(
            fmt::format("joint {} ({}) branches off the chain at link {}: a serial chain from "
                        "{} to {} cannot carry it",
                        q(joint.name), to_string(joint.type),
                        q(link_name(tree_.joint_parent[pending.joint])), q(base_name_), q(tip)));
      }
      const Eigen::Isometry3d link_in_body = pending.parent_in_body * to_isometry(joint.origin);
      const std::size_t child = child_link(pending.joint);
      add_inertial(body, child, link_in_body);
      const auto& grandchildren = tree_.child_joints[child];
      for (auto it = grandchildren.rbegin(); it != grandchildren.rend(); ++it) {
        stack.push_back({*it, link_in_body});
      }
    }
  }

  // Each number was finite, but sums and products of large ones need not be (xyz="1e308 0 0"
  // twice in a row, a mass of 1e300 kg at 1e10 m).
  void check_finite(const Chain& chain) const {
    for (const Joint& joint : chain.joints) {
      if (!is_finite(joint.placement)) {
        fail(fmt::format("joint {}: its pose overflows (origins too large)", q(joint.name)));
      }
      if (!is_finite(joint.body)) {
        fail(
            fmt::format("joint {}: the inertia of the body it moves overflows (masses, "
                        "inertias or offsets too large)",
                        q(joint.name)));
      }
    }
    if (!is_finite(chain.tip_placement)) {
      fail(fmt::format("link {}: its pose overflows (origins too large)", q(chain.tip_link)));
    }
  }

  const UrdfDocument& doc_;
  const KinematicTree& tree_;
  const std::string& source_;
  std::string base_name_;
};

}  // namespace

Chain load_urdf_string(const std::string& xml, const std::string& source_name,
                       const UrdfLoadOptions& options) {
  detail::check_xml_text(xml, source_name);
  const UrdfDocument doc = detail::read_urdf_document(xml, source_name);
  const KinematicTree tree = detail::build_kinematic_tree(doc, source_name);
  validate_with_urdfdom(xml, source_name, doc);
  return ChainBuilder(doc, tree, source_name).build(options);
}

Chain load_urdf_file(const std::string& path, const UrdfLoadOptions& options) {
  return load_urdf_string(detail::read_urdf_text(path), path, options);
}

}  // namespace ctracc::model
