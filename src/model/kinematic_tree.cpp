#include "kinematic_tree.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "ctracc/model/urdf_loader.hpp"
#include "strict_number.hpp"

namespace ctracc::model::detail {
namespace {

bool is_moving(UrdfJointType type) {
  return type == UrdfJointType::kRevolute || type == UrdfJointType::kContinuous ||
         type == UrdfJointType::kPrismatic;
}

class TreeBuilder {
 public:
  TreeBuilder(const UrdfDocument& doc, const std::string& source) : doc_(doc), source_(source) {}

  KinematicTree build() {
    if (doc_.links.empty()) fail("<robot> has no <link>");
    index_links();
    std::map<std::string, std::size_t> joints_by_name;
    for (std::size_t j = 0; j < doc_.joints.size(); ++j) {
      const auto [it, inserted] = joints_by_name.emplace(doc_.joints[j].name, j);
      if (!inserted) fail(fmt::format("two joints are named {}", name(doc_.joints[j].name)));
    }
    const std::size_t n = doc_.links.size();
    tree_.parent_joint.assign(n, kNoIndex);
    tree_.child_joints.assign(n, {});
    tree_.joint_parent.assign(doc_.joints.size(), kNoIndex);
    tree_.joint_child.assign(doc_.joints.size(), kNoIndex);
    // In joint-name order, as urdfdom builds its tree: child lists come out sorted by name.
    for (const auto& [joint_name, j] : joints_by_name) connect(j);
    const std::vector<std::size_t> order = reachable_from_roots();
    if (order.size() != n) fail_cycle(order);
    check_single_root();
    mark_moving_below(order);
    return std::move(tree_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw UrdfError(fmt::format("{}: {}", source_, what));
  }

  static std::string name(const std::string& s) { return quoted_for_message(s); }

  void index_links() {
    for (std::size_t l = 0; l < doc_.links.size(); ++l) {
      const auto [it, inserted] = tree_.link_index.emplace(doc_.links[l].name, l);
      if (!inserted) fail(fmt::format("two links are named {}", name(doc_.links[l].name)));
    }
  }

  std::size_t link_named(const std::string& link, const UrdfJoint& joint, const char* role) const {
    const auto it = tree_.link_index.find(link);
    if (it == tree_.link_index.end()) {
      fail(fmt::format("joint {}: {} link {} is not defined", name(joint.name), role, name(link)));
    }
    return it->second;
  }

  void connect(std::size_t j) {
    const UrdfJoint& joint = doc_.joints[j];
    const std::size_t parent = link_named(joint.parent_link, joint, "parent");
    const std::size_t child = link_named(joint.child_link, joint, "child");
    if (parent == child) {
      fail(fmt::format("joint {}: link {} is its own parent (a kinematic cycle)", name(joint.name),
                       name(joint.child_link)));
    }
    if (tree_.parent_joint[child] != kNoIndex) {
      // urdfdom keeps only the last parent of such a link, silently opening the loop.
      fail(fmt::format(
          "link {} is the child of two joints, {} and {}: a closed loop, which a serial chain "
          "cannot represent",
          name(joint.child_link), name(doc_.joints[tree_.parent_joint[child]].name),
          name(joint.name)));
    }
    tree_.parent_joint[child] = j;
    tree_.joint_parent[j] = parent;
    tree_.joint_child[j] = child;
    tree_.child_joints[parent].push_back(j);
  }

  // Breadth-first from every root (explicit queue); a link on a cycle, or below one, has a
  // parent but is never reached.
  std::vector<std::size_t> reachable_from_roots() const {
    std::vector<std::size_t> order;
    order.reserve(doc_.links.size());
    for (std::size_t l = 0; l < doc_.links.size(); ++l) {
      if (tree_.parent_joint[l] == kNoIndex) order.push_back(l);
    }
    for (std::size_t next = 0; next < order.size(); ++next) {
      for (const std::size_t j : tree_.child_joints[order[next]]) {
        order.push_back(tree_.joint_child[j]);
      }
    }
    return order;
  }

  [[noreturn]] void fail_cycle(const std::vector<std::size_t>& reached) const {
    const std::size_t n = doc_.links.size();
    std::vector<bool> in_tree(n, false);
    for (const std::size_t l : reached) in_tree[l] = true;
    // Every unreached link has one parent, so following parents from one of them must come back
    // to a link already seen within n steps: the cycle.
    std::size_t start = 0;
    while (in_tree[start]) ++start;
    std::vector<std::size_t> step_of(n, kNoIndex);
    std::vector<std::size_t> walk;
    std::size_t link = start;
    while (step_of[link] == kNoIndex) {
      step_of[link] = walk.size();
      walk.push_back(link);
      link = tree_.parent_link(link);
    }
    // walk[step_of[link] ..] is the cycle, child to parent; print it parent to child, starting
    // at its alphabetically first link.
    std::vector<std::size_t> cycle(walk.begin() + static_cast<std::ptrdiff_t>(step_of[link]),
                                   walk.end());
    std::reverse(cycle.begin(), cycle.end());
    const auto first = std::min_element(cycle.begin(), cycle.end(), [&](auto a, auto b) {
      return doc_.links[a].name < doc_.links[b].name;
    });
    std::rotate(cycle.begin(), first, cycle.end());
    constexpr std::size_t kShown = 8;
    std::string path;
    for (std::size_t k = 0; k < cycle.size() && k < kShown; ++k) {
      path += shortened_for_message(doc_.links[cycle[k]].name) + " -> ";
    }
    if (cycle.size() > kShown) path += fmt::format("... ({} links) -> ", cycle.size());
    path += shortened_for_message(doc_.links[cycle.front()].name);
    const std::size_t closing = tree_.parent_joint[cycle.front()];
    fail(fmt::format("joint {}: closes the kinematic cycle {}; a URDF must be a tree",
                     name(doc_.joints[closing].name), path));
  }

  void check_single_root() {
    for (std::size_t l = 0; l < doc_.links.size(); ++l) {
      if (tree_.parent_joint[l] != kNoIndex) continue;
      if (tree_.root != kNoIndex) {
        fail(fmt::format(
            "links {} and {} both have no parent joint: a URDF is one tree with one root link",
            name(doc_.links[tree_.root].name), name(doc_.links[l].name)));
      }
      tree_.root = l;
    }
  }

  // `order` lists parents before children, so one backward pass sees every child first.
  void mark_moving_below(const std::vector<std::size_t>& order) {
    tree_.moving_below.assign(doc_.links.size(), false);
    for (auto it = order.rbegin(); it != order.rend(); ++it) {
      for (const std::size_t j : tree_.child_joints[*it]) {
        if (is_moving(doc_.joints[j].type) || tree_.moving_below[tree_.joint_child[j]]) {
          tree_.moving_below[*it] = true;
        }
      }
    }
  }

  const UrdfDocument& doc_;
  const std::string& source_;
  KinematicTree tree_;
};

}  // namespace

KinematicTree build_kinematic_tree(const UrdfDocument& doc, const std::string& source) {
  return TreeBuilder(doc, source).build();
}

}  // namespace ctracc::model::detail
