#include "ctracc/app/reload_plan.hpp"

#include <fmt/format.h>

#include <string_view>

namespace ctracc::app {
namespace {

bool under(std::string_view key, std::string_view section) {
  return key.size() > section.size() && key.substr(0, section.size()) == section &&
         key[section.size()] == '.';
}

void classify(const std::string& key, ReloadPlan& plan) {
  if (under(key, "controller")) {
    plan.applied.push_back(key);
    plan.controller_changed = true;
  } else if (under(key, "safety") && key != "safety.postmortem_ticks" &&
             key != "safety.disable_action" && key != "safety.brake_delay_s") {
    // The post-mortem ring is sized (and locked in memory) at start; how power is left belongs
    // to the state machine, built at start.
    plan.applied.push_back(key);
    plan.limits_changed = true;
  } else if (under(key, "motion")) {
    plan.applied.push_back(key);
    plan.motion_changed = true;
  } else if (under(key, "teach")) {
    plan.applied.push_back(key);
    plan.teach_changed = true;
  } else if (under(key, "trajectory")) {
    // Swapping the reference under a moving arm would make the desired position jump.
    plan.next_enable.push_back(key);
  } else {
    plan.refused.push_back(key);
  }
}

}  // namespace

ReloadPlan plan_reload(const std::map<std::string, std::string>& running,
                       const std::map<std::string, std::string>& next) {
  ReloadPlan plan;
  // Both maps are sorted by key: one merge pass finds the changed, added and removed keys.
  auto a = running.begin();
  auto b = next.begin();
  while (a != running.end() || b != next.end()) {
    if (b == next.end() || (a != running.end() && a->first < b->first)) {
      classify(a->first, plan);
      ++a;
    } else if (a == running.end() || b->first < a->first) {
      classify(b->first, plan);
      ++b;
    } else {
      if (a->second != b->second) classify(a->first, plan);
      ++a;
      ++b;
    }
  }
  return plan;
}

std::string ReloadPlan::refusal(const std::string& file) const {
  std::string keys;
  for (const std::string& k : refused) keys += (keys.empty() ? "" : ", ") + k;
  return fmt::format("{}: {}: changed; needs a restart (nothing applied)", file, keys);
}

}  // namespace ctracc::app
