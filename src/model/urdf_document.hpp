#pragma once
// The parts of a URDF that the loader uses, read from the XML with TinyXML (the parser urdfdom
// itself uses) with every number parsed strictly (private to the model module). urdfdom reads
// the same attributes with a cast that silently leaves 0 for "abc", "nan", "1e999" or
// "5.464xyz"; the loader takes its numbers from here instead.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace ctracc::model::detail {

enum class UrdfJointType { kRevolute, kContinuous, kPrismatic, kFixed, kFloating, kPlanar };

const char* to_string(UrdfJointType type) noexcept;

/// An <origin>: translation in m, roll-pitch-yaw in rad (URDF: R = Rz(yaw) Ry(pitch) Rx(roll)).
struct UrdfOrigin {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();
};

struct UrdfInertial {
  UrdfOrigin origin;
  double mass = 0.0;                                  ///< kg
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< kg·m², symmetric, in the origin frame
};

struct UrdfLimit {
  double lower = 0.0;  ///< rad or m; URDF default 0
  double upper = 0.0;
  double effort = 0.0;    ///< N·m or N
  double velocity = 0.0;  ///< rad/s or m/s
};

struct UrdfLink {
  std::string name;
  std::optional<UrdfInertial> inertial;  ///< absent: a massless frame
};

struct UrdfJoint {
  std::string name;
  UrdfJointType type = UrdfJointType::kFixed;
  std::string parent_link;
  std::string child_link;
  UrdfOrigin origin;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  ///< URDF default (1, 0, 0); not normalised
  std::optional<UrdfLimit> limit;
};

/// The <link> and <joint> children of the document's <robot> element, in document order.
struct UrdfDocument {
  std::vector<UrdfLink> links;
  std::vector<UrdfJoint> joints;
};

/// Parses `xml` (which must have passed check_xml_text: TinyXML recurses per nesting level) and
/// reads every link's <inertial> (<origin> xyz rpy, <mass> value, <inertia> ixx..izz) and every
/// joint's type, <parent>, <child>, <origin>, <axis> xyz, <limit> lower upper effort velocity
/// and <dynamics> damping friction. Throws UrdfError "SOURCE: element: reason" for an XML
/// syntax error, a missing required element or attribute, an element given twice, an unknown
/// joint type and any attribute that is not exactly the finite number(s) it must be, e.g.
/// "arm.urdf: link 'l2' <inertial> <inertia> ixx: 'abc' is not a finite number".
UrdfDocument read_urdf_document(const std::string& xml, const std::string& source);

}  // namespace ctracc::model::detail
