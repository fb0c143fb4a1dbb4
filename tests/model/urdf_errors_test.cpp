// Every defect of a URDF gives one UrdfError naming the file, the element and the reason.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "ctracc/model/urdf_loader.hpp"

namespace {

using ctracc::model::load_urdf_file;
using ctracc::model::load_urdf_string;
using ctracc::model::UrdfError;
using ctracc::model::UrdfLoadOptions;

// A valid three-link arm with a fixed tool; tests break one thing at a time.
std::string arm(const std::string& j2_type = "revolute", const std::string& l2_mass = "2.0",
                const std::string& l2_inertia =
                    "ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"",
                const std::string& j2_axis = "0 0 1", const std::string& extra = "") {
  return R"(<?xml version="1.0"?><robot name="arm"><link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="j2" type=")" +
         j2_type + R"("><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/>
    <axis xyz=")" +
         j2_axis + R"("/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <link name="l2"><inertial><mass value=")" +
         l2_mass + R"("/><inertia )" + l2_inertia + R"(/></inertial></link>
  <joint name="tool" type="fixed"><parent link="l2"/><child link="tool0"/><origin xyz="0.2 0 0"/></joint>
  <link name="tool0"/>)" +
         extra + "</robot>";
}

std::string error_of(const std::string& xml, const UrdfLoadOptions& options = {}) {
  try {
    load_urdf_string(xml, "arm.urdf", options);
  } catch (const UrdfError& e) {
    return e.what();
  }
  return "no error";
}

TEST(UrdfErrors, TheValidArmLoads) {
  const auto chain = load_urdf_string(arm(), "arm.urdf");
  EXPECT_EQ(chain.dof(), 2u);
  EXPECT_EQ(chain.base_link, "base");
  EXPECT_EQ(chain.tip_link, "tool0");
}

TEST(UrdfErrors, MissingFile) {
  EXPECT_THAT([&] { load_urdf_file("/nonexistent/robot.urdf"); },
              ::testing::ThrowsMessage<UrdfError>(::testing::StrEq(
                  "/nonexistent/robot.urdf: cannot read: No such file or directory")));
}

TEST(UrdfErrors, XmlSyntaxError) {
  // Found by the loader's own check of the text, with the line of each tag.
  EXPECT_EQ(error_of("<robot name=\"x\">\n<link name=\"a\">\n</robot>"),
            "arm.urdf: line 3: end tag '</robot>' does not close <link> of line 2");
}

TEST(UrdfErrors, WhatOnlyUrdfdomChecksIsStillRefused) {
  // The loader does not read <mimic>; urdfdom does, and its reason is kept.
  std::string xml = arm();
  const std::string child = "<child link=\"l2\"/>";
  xml.insert(xml.find(child) + child.size(), "<mimic/>");
  EXPECT_EQ(error_of(xml), "arm.urdf: not a valid URDF: joint mimic: no mimic joint specified");
}

TEST(UrdfErrors, NoSuchLink) {
  UrdfLoadOptions options;
  options.tip_link = "gripper";
  EXPECT_EQ(error_of(arm(), options),
            "arm.urdf: no link named 'gripper' (links: base, l1, l2, tool0)");
  options = {};
  options.base_link = "nowhere";
  EXPECT_EQ(error_of(arm(), options),
            "arm.urdf: no link named 'nowhere' (links: base, l1, l2, tool0)");
}

TEST(UrdfErrors, TipNotBelowBase) {
  UrdfLoadOptions options;
  options.base_link = "l2";
  options.tip_link = "l1";
  EXPECT_EQ(error_of(arm(), options), "arm.urdf: tip link 'l1' is not below base link 'l2'");
}

TEST(UrdfErrors, NonPositiveMass) {
  EXPECT_EQ(error_of(arm("revolute", "-1")),
            "arm.urdf: link 'l2' <inertial>: mass -1 is not positive");
  EXPECT_EQ(error_of(arm("revolute", "0")),
            "arm.urdf: link 'l2' <inertial>: mass 0 is not positive");
}

TEST(UrdfErrors, InertiaNotPositiveSemiDefinite) {
  const std::string msg = error_of(
      arm("revolute", "2", "ixx=\"0.1\" ixy=\"0.5\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\""));
  EXPECT_EQ(msg.rfind("arm.urdf: link 'l2' <inertial>: inertia is not positive semi-definite "
                      "(principal moments -0.4",
                      0),
            0u)
      << msg;
}

TEST(UrdfErrors, InertiaViolatesTriangleInequality) {
  const std::string msg = error_of(
      arm("revolute", "2", "ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.5\""));
  EXPECT_EQ(msg,
            "arm.urdf: link 'l2' <inertial>: inertia violates the triangle inequality I1 + I2 >= "
            "I3 (principal moments 0.1, 0.1, 0.5 kg·m²)");
}

TEST(UrdfErrors, ZeroAxis) {
  EXPECT_EQ(
      error_of(arm("revolute", "2",
                   "ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"", "0 0 0")),
      "arm.urdf: joint 'j2' <axis>: xyz=\"0 0 0\" is not a direction");
}

TEST(UrdfErrors, UnsupportedJointTypeOnThePath) {
  EXPECT_EQ(error_of(arm("floating")),
            "arm.urdf: joint 'j2': type floating cannot be part of a serial chain of revolute, "
            "continuous and prismatic joints");
}

TEST(UrdfErrors, BranchingBetweenBaseAndTip) {
  const std::string side_arm =
      R"(<joint name="side" type="revolute"><parent link="l1"/><child link="s1"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint><link name="s1"/>)";
  // Without an explicit tip the tree's two moving branches make the tip ambiguous ...
  EXPECT_EQ(error_of(arm("revolute", "2.0",
                         "ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"",
                         "0 0 1", side_arm)),
            "arm.urdf: the tip link is ambiguous: below link 'l1' the tree branches into joints "
            "'j2' and 'side'; name the tip link explicitly");
  // ... and with one, the other branch would ride on the chain unmodelled.
  UrdfLoadOptions options;
  options.tip_link = "tool0";
  EXPECT_EQ(error_of(arm("revolute", "2.0",
                         "ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"",
                         "0 0 1", side_arm),
                     options),
            "arm.urdf: joint 'side' (revolute) branches off the chain at link 'l1': a serial chain "
            "from 'base' to 'tool0' cannot carry it");
}

TEST(UrdfErrors, ClosedLoop) {
  // A second parent for tool0 closes a loop (urdfdom alone would keep one parent silently).
  const std::string loop =
      R"(<joint name="loop" type="revolute"><parent link="l1"/><child link="tool0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>)";
  const std::string msg = error_of(
      arm("revolute", "2.0", "ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"",
          "0 0 1", loop));
  EXPECT_EQ(msg,
            "arm.urdf: link 'tool0' is the child of two joints, 'loop' and 'tool': a closed loop, "
            "which a serial chain cannot represent");
}

TEST(UrdfErrors, NoMovingJoint) {
  UrdfLoadOptions options;
  options.base_link = "l2";
  EXPECT_EQ(error_of(arm(), options),
            "arm.urdf: no revolute, continuous or prismatic joint between base link 'l2' and tip "
            "link 'tool0'");
}

TEST(UrdfErrors, FixedSideBranchesAreMergedIntoTheirBody) {
  // A 1 kg sensor fixed to l2 off the path adds to l2's body; the tip stays tool0.
  const std::string sensor =
      R"(<joint name="cam_mount" type="fixed"><parent link="l2"/><child link="cam"/><origin xyz="0 0.1 0"/></joint>
    <link name="cam"><inertial><mass value="1"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>)";
  UrdfLoadOptions options;
  options.tip_link = "tool0";
  const auto chain = load_urdf_string(
      arm("revolute", "2.0", "ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"",
          "0 0 1", sensor),
      "arm.urdf", options);
  EXPECT_DOUBLE_EQ(chain.joints[1].body.mass, 3.0);
  EXPECT_NEAR(chain.joints[1].body.com.y(), 0.1 / 3.0, 1e-15);
}

}  // namespace
