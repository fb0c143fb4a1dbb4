#pragma once
// The link/joint graph of a URDF, checked to be one tree (private to the model module).
//
// urdfdom accepts a kinematic cycle that does not touch the root (links A and B with joints
// A->B and B->A beside a root link): every walk over its Link pointers then runs forever or
// recurses without bound. This tree is built from indices, checked once, and every walk over
// it is a loop bounded by the number of links.

#include <cstddef>
#include <map>
#include <string>
#include <vector>

#include "urdf_document.hpp"

namespace ctracc::model::detail {

inline constexpr std::size_t kNoIndex = static_cast<std::size_t>(-1);

struct KinematicTree {
  std::size_t root = kNoIndex;                         ///< link index
  std::vector<std::size_t> parent_joint;               ///< per link; kNoIndex for the root
  std::vector<std::vector<std::size_t>> child_joints;  ///< per link, ordered by joint name
  std::vector<std::size_t> joint_parent;               ///< per joint: its parent link
  std::vector<std::size_t> joint_child;                ///< per joint: its child link
  std::map<std::string, std::size_t> link_index;       ///< by name (ordered: for listings)
  /// Per link: some joint below it is revolute, continuous or prismatic.
  std::vector<bool> moving_below;

  std::size_t parent_link(std::size_t link) const {
    return parent_joint[link] == kNoIndex ? kNoIndex : joint_parent[parent_joint[link]];
  }
};

/// Throws UrdfError "SOURCE: element: reason" unless the document is one tree: at least one
/// link; link and joint names unique; every joint's parent and child links defined and
/// different; no link the child of two joints; no kinematic cycle; exactly one root link.
KinematicTree build_kinematic_tree(const UrdfDocument& doc, const std::string& source);

}  // namespace ctracc::model::detail
