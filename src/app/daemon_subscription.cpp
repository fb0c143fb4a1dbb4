// Subscriptions on the control socket (docs/OPERATIONS.md, "Subscriptions"): after
// {"cmd": "subscribe"} the connection carries, every interval, the loop's published state and
// the events since the last push. Off the loop: the server's thread reads the snapshot the loop
// publishes every tick and the event log's history.

#include <cmath>
#include <string>

#include "ctracc/app/daemon.hpp"
#include "ctracc/app/json_eigen.hpp"
#include "ctracc/safety/fault.hpp"

namespace ctracc::app {
namespace {

// s: at least one sample per 10 ms (the server's poll is not finer), at most every 10 s.
constexpr double kMinInterval = 0.01;
constexpr double kMaxInterval = 10.0;
// Events pushed at most per sample; more wait for the next one (none is lost while the event
// log's history holds them).
constexpr std::size_t kMaxEventsPerPush = 100;

}  // namespace

nlohmann::json Daemon::subscribe_json(const nlohmann::json& request) const {
  double interval = 0.1;
  if (request.contains("interval_s")) {
    const nlohmann::json& i = request["interval_s"];
    if (!i.is_number() || !(i.get<double>() >= kMinInterval && i.get<double>() <= kMaxInterval)) {
      return {{"ok", false}, {"error", "subscribe: interval_s must be a number in [0.01, 10] (s)"}};
    }
    interval = i.get<double>();
  }
  bool events = true;
  if (request.contains("events")) {
    if (!request["events"].is_boolean())
      return {{"ok", false}, {"error", "subscribe: events must be true or false"}};
    events = request["events"].get<bool>();
  }
  return {{"ok", true},
          {"command", "subscribe"},
          {"subscribed", true},
          {"interval_s", interval},
          {"events", events},
          {"after", events_->last_sequence()},
          {"joints", config_.nominal.joint_names()}};
}

std::string Daemon::subscription_lines(SubscriptionCursor& cursor) noexcept {
  try {
    const LoopView v = snapshot_.read();
    nlohmann::json fault = nullptr;
    if (v.fault.cause != safety::FaultCause::kNone) fault = safety::to_string(v.fault.cause);
    std::string out = nlohmann::json{{"sample",
                                      {{"tick", v.tick},
                                       {"loop_time_s", v.loop_time_s},
                                       {"state", to_string(v.state)},
                                       {"fault", fault},
                                       {"q", json_vector(v.q)},
                                       {"dq", json_vector(v.dq)},
                                       {"qd", json_vector(v.qd)},
                                       {"tau", json_vector(v.tau)},
                                       {"rho", json_vector(v.rho)},
                                       {"skipped", cursor.skipped}}}}
                          .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    out += '\n';
    if (cursor.events) {
      for (const EventRecord& r : events_->since(cursor.after_event, kMaxEventsPerPush)) {
        out += nlohmann::json{{"event", event_json(r)}}.dump(
            -1, ' ', false, nlohmann::json::error_handler_t::replace);
        out += '\n';
        cursor.after_event = r.sequence;
      }
    }
    return out;
  } catch (...) {
    return {};  // nothing this time; the next push tries again
  }
}

}  // namespace ctracc::app
