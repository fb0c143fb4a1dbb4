#include "urdf_document.hpp"

#include <fmt/format.h>
#include <tinyxml.h>

#include <array>

#include "ctracc/model/urdf_loader.hpp"
#include "strict_number.hpp"

namespace ctracc::model::detail {
namespace {

std::optional<UrdfJointType> joint_type_from(std::string_view text) {
  constexpr std::array kTypes{UrdfJointType::kRevolute,  UrdfJointType::kContinuous,
                              UrdfJointType::kPrismatic, UrdfJointType::kFixed,
                              UrdfJointType::kFloating,  UrdfJointType::kPlanar};
  for (const UrdfJointType type : kTypes) {
    if (text == to_string(type)) return type;
  }
  return std::nullopt;
}

class DocumentReader {
 public:
  explicit DocumentReader(const std::string& source) : source_(source) {}

  UrdfDocument read(const std::string& xml) {
    TiXmlDocument doc;
    doc.Parse(xml.c_str());
    if (doc.Error()) {
      fail(fmt::format("line {}: XML syntax error: {}", doc.ErrorRow(), doc.ErrorDesc()));
    }
    // urdfdom takes the document's first <robot> element, and its direct <link> and <joint>
    // children.
    const TiXmlElement* robot = doc.FirstChildElement("robot");
    if (robot == nullptr) fail("no <robot> element");
    UrdfDocument result;
    for (const TiXmlElement* e = robot->FirstChildElement("link"); e != nullptr;
         e = e->NextSiblingElement("link")) {
      result.links.push_back(read_link(*e));
    }
    for (const TiXmlElement* e = robot->FirstChildElement("joint"); e != nullptr;
         e = e->NextSiblingElement("joint")) {
      result.joints.push_back(read_joint(*e));
    }
    return result;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw UrdfError(fmt::format("{}: {}", source_, what));
  }

  std::string name_of(const TiXmlElement& e, const char* kind) const {
    const char* name = e.Attribute("name");
    if (name == nullptr) fail(fmt::format("line {}: <{}> without a name attribute", e.Row(), kind));
    return name;
  }

  // The element's only child called `name`, or null. urdfdom reads the first and ignores the
  // rest; a second one is refused here rather than silently ignored.
  const TiXmlElement* only_child(const TiXmlElement& parent, const char* name,
                                 const std::string& where) const {
    const TiXmlElement* child = parent.FirstChildElement(name);
    if (child == nullptr) return nullptr;
    if (const TiXmlElement* second = child->NextSiblingElement(name)) {
      fail(fmt::format("{}: more than one <{}> (lines {} and {})", where, name, child->Row(),
                       second->Row()));
    }
    return child;
  }

  const TiXmlElement& required_child(const TiXmlElement& parent, const char* name,
                                     const std::string& where) const {
    const TiXmlElement* child = only_child(parent, name, where);
    if (child == nullptr) fail(fmt::format("{}: <{}> is missing", where, name));
    return *child;
  }

  // where: the element, e.g. "link 'l2' <inertial> <mass>".
  double number(const TiXmlElement& e, const char* attribute, const std::string& where,
                std::optional<double> fallback) const {
    const char* text = e.Attribute(attribute);
    if (text == nullptr) {
      if (fallback) return *fallback;
      fail(fmt::format("{}: attribute {} is missing", where, attribute));
    }
    double value = 0.0;
    const std::string reason = parse_finite_number(text, value);
    if (!reason.empty()) fail(fmt::format("{} {}: {}", where, attribute, reason));
    return value;
  }

  std::optional<Eigen::Vector3d> vector3(const TiXmlElement& e, const char* attribute,
                                         const std::string& where) const {
    const char* text = e.Attribute(attribute);
    if (text == nullptr) return std::nullopt;
    Eigen::Vector3d v;
    const std::string reason = parse_finite_numbers(text, {v.data(), 3});
    if (!reason.empty()) fail(fmt::format("{} {}: {}", where, attribute, reason));
    return v;
  }

  UrdfOrigin origin(const TiXmlElement& parent, const std::string& where) const {
    UrdfOrigin o;
    const TiXmlElement* e = only_child(parent, "origin", where);
    if (e == nullptr) return o;
    const std::string here = where + " <origin>";
    o.xyz = vector3(*e, "xyz", here).value_or(Eigen::Vector3d::Zero());
    o.rpy = vector3(*e, "rpy", here).value_or(Eigen::Vector3d::Zero());
    return o;
  }

  UrdfLink read_link(const TiXmlElement& e) const {
    UrdfLink link;
    link.name = name_of(e, "link");
    const std::string where = fmt::format("link {}", quoted_for_message(link.name));
    const TiXmlElement* inertial = only_child(e, "inertial", where);
    if (inertial == nullptr) return link;
    const std::string in_where = where + " <inertial>";
    UrdfInertial in;
    in.origin = origin(*inertial, in_where);
    const TiXmlElement& mass = required_child(*inertial, "mass", in_where);
    in.mass = number(mass, "value", in_where + " <mass>", std::nullopt);
    const TiXmlElement& inertia = required_child(*inertial, "inertia", in_where);
    const std::string i_where = in_where + " <inertia>";
    const double ixx = number(inertia, "ixx", i_where, std::nullopt);
    const double ixy = number(inertia, "ixy", i_where, std::nullopt);
    const double ixz = number(inertia, "ixz", i_where, std::nullopt);
    const double iyy = number(inertia, "iyy", i_where, std::nullopt);
    const double iyz = number(inertia, "iyz", i_where, std::nullopt);
    const double izz = number(inertia, "izz", i_where, std::nullopt);
    in.inertia << ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz;
    link.inertial = in;
    return link;
  }

  std::string link_reference(const TiXmlElement& joint, const char* which,
                             const std::string& where) const {
    const TiXmlElement& e = required_child(joint, which, where);
    const char* link = e.Attribute("link");
    if (link == nullptr) fail(fmt::format("{} <{}>: attribute link is missing", where, which));
    return link;
  }

  UrdfJoint read_joint(const TiXmlElement& e) const {
    UrdfJoint joint;
    joint.name = name_of(e, "joint");
    const std::string where = fmt::format("joint {}", quoted_for_message(joint.name));
    const char* type = e.Attribute("type");
    if (type == nullptr) fail(where + ": attribute type is missing");
    const auto parsed_type = joint_type_from(type);
    if (!parsed_type) {
      fail(fmt::format(
          "{}: type {} is not one of revolute, continuous, prismatic, fixed, floating, planar",
          where, quoted_for_message(type)));
    }
    joint.type = *parsed_type;
    joint.parent_link = link_reference(e, "parent", where);
    joint.child_link = link_reference(e, "child", where);
    joint.origin = origin(e, where);
    if (const TiXmlElement* axis = only_child(e, "axis", where)) {
      const auto xyz = vector3(*axis, "xyz", where + " <axis>");
      if (!xyz) fail(where + " <axis>: attribute xyz is missing");
      joint.axis = *xyz;
    }
    if (const TiXmlElement* limit = only_child(e, "limit", where)) {
      const std::string l_where = where + " <limit>";
      UrdfLimit l;
      l.lower = number(*limit, "lower", l_where, 0.0);
      l.upper = number(*limit, "upper", l_where, 0.0);
      l.effort = number(*limit, "effort", l_where, std::nullopt);
      l.velocity = number(*limit, "velocity", l_where, std::nullopt);
      joint.limit = l;
    } else if (joint.type == UrdfJointType::kRevolute || joint.type == UrdfJointType::kPrismatic) {
      fail(fmt::format("{} ({}): <limit> is missing (required for revolute and prismatic joints)",
                       where, to_string(joint.type)));
    }
    // Not used by the chain, but read (and so checked) like the rest: a <dynamics> that says
    // damping="abc" is as wrong as a mass that does.
    if (const TiXmlElement* dynamics = only_child(e, "dynamics", where)) {
      number(*dynamics, "damping", where + " <dynamics>", 0.0);
      number(*dynamics, "friction", where + " <dynamics>", 0.0);
    }
    return joint;
  }

  const std::string& source_;
};

}  // namespace

const char* to_string(UrdfJointType type) noexcept {
  switch (type) {
    case UrdfJointType::kRevolute:
      return "revolute";
    case UrdfJointType::kContinuous:
      return "continuous";
    case UrdfJointType::kPrismatic:
      return "prismatic";
    case UrdfJointType::kFixed:
      return "fixed";
    case UrdfJointType::kFloating:
      return "floating";
    case UrdfJointType::kPlanar:
      return "planar";
  }
  return "unknown";
}

UrdfDocument read_urdf_document(const std::string& xml, const std::string& source) {
  return DocumentReader(source).read(xml);
}

}  // namespace ctracc::model::detail
