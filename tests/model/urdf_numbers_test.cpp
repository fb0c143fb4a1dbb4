// Every number the loader reads from a URDF is parsed strictly from the XML text. urdfdom's own
// cast left 0 behind for ixx="abc", "nan" or "1e999" (zeroing that link's whole inertia: the
// PUMA's D11 changed and `ctracc model` exited 0) and reported mass="5.464xyz" or "inf" as
// "mass 0 is not positive".

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "ctracc/model/dynamics.hpp"
#include "ctracc/model/urdf_loader.hpp"

namespace {

using ctracc::model::Chain;
using ctracc::model::load_urdf_string;
using ctracc::model::UrdfError;

// Every attribute the loader reads, each with a value that occurs once in the text.
const std::string kArm = R"(<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="20" velocity="2"/>
    <dynamics damping="0.7" friction="0.8"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0.3 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.11" ixy="0.01" ixz="0.02" iyy="0.12" iyz="0.03" izz="0.13"/>
    </inertial>
  </link>
</robot>
)";

std::string replaced(std::string xml, const std::string& from, const std::string& to) {
  const std::size_t at = xml.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  EXPECT_EQ(xml.find(from, at + 1), std::string::npos) << from << " is not unique";
  if (at != std::string::npos) xml.replace(at, from.size(), to);
  return xml;
}

std::string error_of(const std::string& xml) {
  try {
    load_urdf_string(xml, "arm.urdf");
  } catch (const UrdfError& e) {
    return e.what();
  }
  return "no error";
}

struct Attribute {
  const char* assignment;  ///< as it is in kArm, e.g. "ixx=\"0.11\""
  const char* element;     ///< how the message names it
};

// Scalars: every attribute holding one number.
const Attribute kScalars[] = {
    {"value=\"2.5\"", "link 'l1' <inertial> <mass> value"},
    {"ixx=\"0.11\"", "link 'l1' <inertial> <inertia> ixx"},
    {"ixy=\"0.01\"", "link 'l1' <inertial> <inertia> ixy"},
    {"ixz=\"0.02\"", "link 'l1' <inertial> <inertia> ixz"},
    {"iyy=\"0.12\"", "link 'l1' <inertial> <inertia> iyy"},
    {"iyz=\"0.03\"", "link 'l1' <inertial> <inertia> iyz"},
    {"izz=\"0.13\"", "link 'l1' <inertial> <inertia> izz"},
    {"lower=\"-1.5\"", "joint 'j1' <limit> lower"},
    {"upper=\"1.5\"", "joint 'j1' <limit> upper"},
    {"effort=\"20\"", "joint 'j1' <limit> effort"},
    {"velocity=\"2\"", "joint 'j1' <limit> velocity"},
    {"damping=\"0.7\"", "joint 'j1' <dynamics> damping"},
    {"friction=\"0.8\"", "joint 'j1' <dynamics> friction"},
};

// Triples: xyz and rpy.
const Attribute kVectors[] = {
    {"xyz=\"0 0 0.1\"", "joint 'j1' <origin> xyz"},
    {"rpy=\"0 0 0.2\"", "joint 'j1' <origin> rpy"},
    {"xyz=\"0 0 1\"", "joint 'j1' <axis> xyz"},
    {"xyz=\"0.15 0 0\"", "link 'l1' <inertial> <origin> xyz"},
    {"rpy=\"0 0.3 0\"", "link 'l1' <inertial> <origin> rpy"},
};

std::string with_value(const Attribute& a, const std::string& value) {
  const std::string assignment = a.assignment;
  const std::string name = assignment.substr(0, assignment.find('='));
  return replaced(kArm, assignment, name + "=\"" + value + "\"");
}

TEST(UrdfNumbers, TheArmLoadsWithItsNumbers) {
  const Chain chain = load_urdf_string(kArm, "arm.urdf");
  ASSERT_EQ(chain.dof(), 1u);
  EXPECT_DOUBLE_EQ(chain.joints[0].body.mass, 2.5);
  EXPECT_DOUBLE_EQ(chain.joints[0].limits.lower, -1.5);
  EXPECT_DOUBLE_EQ(chain.joints[0].limits.effort, 20.0);
  EXPECT_DOUBLE_EQ(chain.joints[0].placement.translation().z(), 0.1);
}

TEST(UrdfNumbers, EveryScalarIsParsedStrictly) {
  const std::pair<const char*, const char*> kBad[] = {
      {"abc", "'abc' is not a finite number"},
      {"nan", "'nan' is not a finite number"},
      {"inf", "'inf' is not a finite number"},
      {"-inf", "'-inf' is not a finite number"},
      {"1e999", "'1e999' is outside the range of a double"},
      {"1e-999", "'1e-999' is outside the range of a double"},
      {"5.464xyz", "'5.464xyz' is not a finite number"},
      {"0x10", "'0x10' is not a finite number"},
      {"1,5", "'1,5' is not a finite number"},
      {"+-1", "'+-1' is not a finite number"},
      {"", "'' is not a number"},
      {"2.5 ", "'2.5 ' is not a finite number"},
      {" 2", "' 2' is not a finite number"},
      {"1 2", "'1 2' is not a finite number"},
  };
  for (const Attribute& a : kScalars) {
    for (const auto& [value, reason] : kBad) {
      EXPECT_EQ(error_of(with_value(a, value)),
                std::string("arm.urdf: ") + a.element + ": " + reason)
          << a.assignment << " -> " << value;
    }
  }
}

TEST(UrdfNumbers, EveryTripleIsParsedStrictly) {
  const std::pair<const char*, const char*> kBad[] = {
      {"abc 0 0", "'abc 0 0': 'abc' is not a finite number"},
      {"0 nan 0", "'0 nan 0': 'nan' is not a finite number"},
      {"0 0 1e999", "'0 0 1e999': '1e999' is outside the range of a double"},
      {"0 0 1x", "'0 0 1x': '1x' is not a finite number"},
      {"0 0", "'0 0' has 2 numbers, 3 expected"},
      {"0 0 0 0", "'0 0 0 0' has 4 numbers, 3 expected"},
      {"", "'' has 0 numbers, 3 expected"},
      {"0,0,0", "'0,0,0': '0,0,0' is not a finite number"},
      {"0\t0 0", "'0\\t0 0': '0\\t0' is not a finite number"},
  };
  for (const Attribute& a : kVectors) {
    for (const auto& [value, reason] : kBad) {
      EXPECT_EQ(error_of(with_value(a, value)),
                std::string("arm.urdf: ") + a.element + ": " + reason)
          << a.assignment << " -> " << value;
    }
  }
}

TEST(UrdfNumbers, WhatStrictParsingAccepts) {
  // A leading '+', ".5", "5.", exponents, subnormals; in triples, any number of spaces around
  // and between the numbers.
  std::string xml = replaced(kArm, "value=\"2.5\"", "value=\"+2.5e0\"");
  xml = replaced(xml, "xyz=\"0 0 0.1\"", "xyz=\"  0   .0 1e-1 \"");
  xml = replaced(xml, "ixy=\"0.01\"", "ixy=\"1e-310\"");
  xml = replaced(xml, "effort=\"20\"", "effort=\"20.\"");
  const Chain chain = load_urdf_string(xml, "arm.urdf");
  EXPECT_EQ(chain.joints[0].body.mass, 2.5);
  EXPECT_EQ(chain.joints[0].placement.translation().z(), 0.1);
  EXPECT_EQ(chain.joints[0].limits.effort, 20.0);
}

TEST(UrdfNumbers, RequiredAttributesAndElements) {
  EXPECT_EQ(error_of(replaced(kArm, " effort=\"20\"", "")),
            "arm.urdf: joint 'j1' <limit>: attribute effort is missing");
  EXPECT_EQ(error_of(replaced(kArm, " izz=\"0.13\"", "")),
            "arm.urdf: link 'l1' <inertial> <inertia>: attribute izz is missing");
  EXPECT_EQ(error_of(replaced(kArm, "<mass value=\"2.5\"/>", "")),
            "arm.urdf: link 'l1' <inertial>: <mass> is missing");
  EXPECT_EQ(error_of(replaced(kArm, "<axis xyz=\"0 0 1\"/>", "<axis/>")),
            "arm.urdf: joint 'j1' <axis>: attribute xyz is missing");
  EXPECT_EQ(error_of(replaced(
                kArm, "<limit lower=\"-1.5\" upper=\"1.5\" effort=\"20\" velocity=\"2\"/>", "")),
            "arm.urdf: joint 'j1' (revolute): <limit> is missing (required for revolute and "
            "prismatic joints)");
  EXPECT_EQ(error_of(replaced(kArm, "type=\"revolute\"", "type=\"hinge\"")),
            "arm.urdf: joint 'j1': type 'hinge' is not one of revolute, continuous, prismatic, "
            "fixed, floating, planar");
  EXPECT_EQ(error_of(replaced(kArm, "<child link=\"l1\"/>", "")),
            "arm.urdf: joint 'j1': <child> is missing");
}

TEST(UrdfNumbers, AnElementGivenTwiceIsRefused) {
  // urdfdom silently reads the first of each.
  EXPECT_EQ(error_of(replaced(kArm, "<mass value=\"2.5\"/>",
                              "<mass value=\"2.5\"/>\n<mass value=\"9\"/>")),
            "arm.urdf: link 'l1' <inertial>: more than one <mass> (lines 14 and 15)");
  EXPECT_EQ(error_of(replaced(kArm, "<axis xyz=\"0 0 1\"/>",
                              "<axis xyz=\"0 0 1\"/><axis xyz=\"1 0 0\"/>")),
            "arm.urdf: joint 'j1': more than one <axis> (lines 7 and 7)");
}

TEST(UrdfNumbers, OverflowingSumsAreRefused) {
  // Each number is finite; the pose of the joint after two of them is not.
  const std::string xml =
      replaced(kArm, "</robot>",
               "<joint name=\"j2\" type=\"fixed\"><parent link=\"l1\"/><child link=\"l2\"/>"
               "<origin xyz=\"0 0 1.7e308\"/></joint><joint name=\"j3\" type=\"fixed\">"
               "<parent link=\"l2\"/><child link=\"l3\"/><origin xyz=\"0 0 1.7e308\"/></joint>"
               "<link name=\"l2\"/><link name=\"l3\"/></robot>");
  EXPECT_EQ(error_of(xml), "arm.urdf: link 'l3': its pose overflows (origins too large)");
  // A huge axis is still a direction.
  const Chain chain = load_urdf_string(with_value(kVectors[2], "0 0 1e300"), "arm.urdf");
  EXPECT_EQ(chain.joints[0].axis, Eigen::Vector3d::UnitZ());
}

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// The case as reported: the PUMA 560's link 2 with a malformed ixx.
TEST(UrdfNumbers, PumaWithAMalformedInertiaIsRefused) {
  const std::string puma = read_file(CTRACC_SOURCE_DIR "/config/urdf/puma560.urdf");
  const std::string ixx = "ixx=\"0.13\"";
  ASSERT_EQ(puma.find(ixx), puma.rfind(ixx));
  ctracc::model::Dynamics dynamics(load_urdf_string(puma, "puma560.urdf"));
  Eigen::MatrixXd D(6, 6);
  dynamics.mass_matrix(Eigen::VectorXd::Zero(6), D);
  // The value with link 2's inertia as written (urdfdom's "abc" left 2.6605961356250014).
  EXPECT_NEAR(D(0, 0), 3.1845961356250005, 1e-12);
  for (const char* bad : {"abc", "nan", "1e999"}) {
    std::string xml = puma;
    xml.replace(xml.find(ixx), ixx.size(), std::string("ixx=\"") + bad + "\"");
    EXPECT_EQ(error_of(xml).substr(10),
              std::string("link 'link2' <inertial> <inertia> ixx: '") + bad + "' " +
                  (std::string(bad) == "1e999" ? "is outside the range of a double"
                                               : "is not a finite number"));
  }
}

}  // namespace
