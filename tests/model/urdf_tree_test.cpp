// A URDF must be one tree. urdfdom accepts a kinematic cycle that does not touch its root (links
// A and B each the child of the other, beside a root link); the loader used to walk it forever
// (--base A), grow memory without bound (--tip A) or recurse until the stack overflowed (fixed
// joints). Every malformed tree is now one UrdfError, and every walk is bounded.

#include <gtest/gtest.h>

#include <string>

#include "ctracc/model/urdf_loader.hpp"
#include "small_stack_thread.hpp"

namespace {

using ctracc::model::Chain;
using ctracc::model::load_urdf_file;
using ctracc::model::load_urdf_string;
using ctracc::model::UrdfError;
using ctracc::model::UrdfLoadOptions;

const std::string kFixtures = CTRACC_SOURCE_DIR "/tests/fixtures/urdf/";

UrdfLoadOptions chain_options(const std::string& base, const std::string& tip) {
  UrdfLoadOptions options;
  options.base_link = base;
  options.tip_link = tip;
  return options;
}

std::string error_of_file(const std::string& path, const UrdfLoadOptions& options = {}) {
  try {
    load_urdf_file(path, options);
  } catch (const UrdfError& e) {
    return e.what();
  }
  return "no error";
}

std::string error_of(const std::string& xml, const UrdfLoadOptions& options = {}) {
  try {
    load_urdf_string(xml, "tree.urdf", options);
  } catch (const UrdfError& e) {
    return e.what();
  }
  return "no error";
}

std::string link(const std::string& name) {
  return "<link name=\"" + name +
         "\"><inertial><mass value=\"1\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" "
         "iyz=\"0\" izz=\"0.1\"/></inertial></link>";
}

std::string joint(const std::string& name, const std::string& type, const std::string& parent,
                  const std::string& child) {
  std::string limit = type == "fixed" ? "" : "<limit effort=\"1\" velocity=\"1\"/>";
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent +
         "\"/><child link=\"" + child + "\"/><origin xyz=\"0.1 0 0\"/><axis xyz=\"0 0 1\"/>" +
         limit + "</joint>";
}

std::string robot(const std::string& body) {
  return "<?xml version=\"1.0\"?><robot name=\"t\">" + body + "</robot>";
}

TEST(UrdfTree, RevoluteCycleIsRefusedWhateverTheBaseAndTip) {
  const std::string path = kFixtures + "kinematic_cycle.urdf";
  const std::string expected =
      path + ": joint 'b_to_a': closes the kinematic cycle A -> B -> A; a URDF must be a tree";
  EXPECT_EQ(error_of_file(path), expected);
  EXPECT_EQ(error_of_file(path, chain_options("A", "")), expected);  // spun forever
  EXPECT_EQ(error_of_file(path, chain_options("", "A")), expected);  // grew memory
  EXPECT_EQ(error_of_file(path, chain_options("A", "B")), expected);
  EXPECT_EQ(error_of_file(path, chain_options("base_link", "B")), expected);
}

TEST(UrdfTree, FixedCycleIsRefused) {
  const std::string path = kFixtures + "kinematic_cycle_fixed.urdf";
  // Recursed through the fixed joints until the stack overflowed.
  EXPECT_EQ(
      error_of_file(path, chain_options("A", "")),
      path + ": joint 'b_to_a': closes the kinematic cycle A -> B -> A; a URDF must be a tree");
}

TEST(UrdfTree, CycleWithoutAnyRootAndCycleWithABranchBelowIt) {
  // No root at all (urdfdom would say "No root link found"): the cycle is the reason.
  EXPECT_EQ(error_of(robot(link("A") + link("B") + joint("ab", "revolute", "A", "B") +
                           joint("ba", "revolute", "B", "A"))),
            "tree.urdf: joint 'ba': closes the kinematic cycle A -> B -> A; a URDF must be a tree");
  // A link hanging below a three-link cycle beside a proper root: the walk up from the hanging
  // link finds the cycle, printed from its alphabetically first link.
  EXPECT_EQ(
      error_of(robot(link("root") + link("P") + link("Q") + link("R") + link("below") +
                     joint("pq", "revolute", "P", "Q") + joint("qr", "revolute", "Q", "R") +
                     joint("rp", "fixed", "R", "P") + joint("to_below", "revolute", "R", "below"))),
      "tree.urdf: joint 'rp': closes the kinematic cycle P -> Q -> R -> P; a URDF must be a "
      "tree");
}

TEST(UrdfTree, LongCycleIsListedShortened) {
  std::string body = link("root");
  for (int i = 0; i < 20; ++i) body += link("c" + std::to_string(100 + i));
  for (int i = 0; i < 20; ++i) {
    body += joint("j" + std::to_string(100 + i), "revolute", "c" + std::to_string(100 + i),
                  "c" + std::to_string(100 + (i + 1) % 20));
  }
  EXPECT_EQ(error_of(robot(body)),
            "tree.urdf: joint 'j119': closes the kinematic cycle c100 -> c101 -> c102 -> c103 -> "
            "c104 -> c105 -> c106 -> c107 -> ... (20 links) -> c100; a URDF must be a tree");
}

TEST(UrdfTree, JointThatIsItsOwnParent) {
  EXPECT_EQ(error_of(robot(link("base") + link("A") + joint("j", "revolute", "base", "A") +
                           joint("self", "revolute", "A", "A"))),
            "tree.urdf: joint 'self': link 'A' is its own parent (a kinematic cycle)");
}

TEST(UrdfTree, MissingParentOrChildLink) {
  EXPECT_EQ(error_of(robot(link("base") + joint("j", "revolute", "base", "ghost"))),
            "tree.urdf: joint 'j': child link 'ghost' is not defined");
  EXPECT_EQ(error_of(robot(link("base") + joint("j", "revolute", "ghost", "base"))),
            "tree.urdf: joint 'j': parent link 'ghost' is not defined");
}

TEST(UrdfTree, LinkWithTwoParents) {
  EXPECT_EQ(
      error_of(robot(link("base") + link("A") + link("B") + joint("j1", "revolute", "base", "A") +
                     joint("j2", "revolute", "base", "B") + joint("j3", "revolute", "A", "B"))),
      "tree.urdf: link 'B' is the child of two joints, 'j2' and 'j3': a closed loop, which a "
      "serial chain cannot represent");
}

TEST(UrdfTree, LongNamesAreShortenedInMessages) {
  const std::string huge(100000, 'n');
  EXPECT_EQ(error_of(robot(link("base") + link(huge) + joint("j1", "revolute", "base", huge) +
                           joint("j2", "revolute", "base", huge))),
            "tree.urdf: link '" + std::string(40, 'n') +
                "...' is the child of two joints, 'j1' and 'j2': a closed loop, which a serial "
                "chain cannot represent");
}

TEST(UrdfTree, TwoRoots) {
  EXPECT_EQ(error_of(robot(link("base") + link("A") + link("island") +
                           joint("j1", "revolute", "base", "A"))),
            "tree.urdf: links 'base' and 'island' both have no parent joint: a URDF is one tree "
            "with one root link");
}

TEST(UrdfTree, DuplicateNamesAndNoLinks) {
  EXPECT_EQ(
      error_of(robot(link("base") + link("A") + link("A") + joint("j1", "revolute", "base", "A"))),
      "tree.urdf: two links are named 'A'");
  EXPECT_EQ(
      error_of(robot(link("base") + link("A") + link("B") + joint("j1", "revolute", "base", "A") +
                     joint("j1", "revolute", "A", "B"))),
      "tree.urdf: two joints are named 'j1'");
  EXPECT_EQ(error_of(robot("")), "tree.urdf: <robot> has no <link>");
}

TEST(UrdfTree, BaseNotAnAncestorOfTip) {
  const std::string two_branches =
      robot(link("base") + link("A") + link("B") + joint("ja", "revolute", "base", "A") +
            joint("jb", "revolute", "base", "B"));
  EXPECT_EQ(error_of(two_branches, chain_options("A", "B")),
            "tree.urdf: tip link 'B' is not below base link 'A'");
  EXPECT_EQ(error_of(two_branches, chain_options("B", "base")),
            "tree.urdf: tip link 'base' is not below base link 'B'");
}

// A chain of 3000 links (one moving joint at the end, fixed ones before it) loads on a thread
// with the daemon's smallest stack: the walks, the merge of the fixed links and the release of
// urdfdom's model (whose links own their children: N nested destructor calls) are all loops.
// Before, this crashed on a 64 KiB stack.
TEST(UrdfTree, LongChainLoadsOnA64KiBStack) {
  constexpr int kLinks = 3000;
  std::string body;
  for (int i = 0; i <= kLinks; ++i) body += link("l" + std::to_string(i));
  for (int i = 0; i < kLinks - 1; ++i) {
    body += joint("j" + std::to_string(i), "fixed", "l" + std::to_string(i),
                  "l" + std::to_string(i + 1));
  }
  body += joint("last", "revolute", "l" + std::to_string(kLinks - 1), "l" + std::to_string(kLinks));
  const std::string xml = robot(body);
  Chain chain;
  ctracc::test::run_with_stack(ctracc::test::kDaemonMinThreadStackBytes,
                               [&] { chain = load_urdf_string(xml, "long.urdf"); });
  ASSERT_EQ(chain.dof(), 1u);
  EXPECT_EQ(chain.base_link, "l0");
  EXPECT_EQ(chain.tip_link, "l3000");
  // The fixed links before the moving joint are the static base; the joint moves one link.
  EXPECT_DOUBLE_EQ(chain.joints[0].body.mass, 1.0);
  // 2999 fixed origins of 0.1 m each, then the moving joint's own 0.1 m.
  EXPECT_NEAR(chain.joints[0].placement.translation().x(), 0.1 * kLinks, 1e-9);
}

}  // namespace
