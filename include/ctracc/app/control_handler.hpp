#pragma once
// What the control socket talks to: the daemon answers one request at a time, off the loop
// thread. Requests and replies are JSON objects (docs/PROTOCOLS.md, "Control socket").

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace ctracc::app {

/// Where one subscription of the control socket stands (docs/OPERATIONS.md, "Subscriptions"):
/// kept by the server per connection, advanced by the handler.
struct SubscriptionCursor {
  double interval_s = 0.1;        ///< how often a sample is pushed
  bool events = true;             ///< the events too
  std::uint64_t after_event = 0;  ///< the last event sequence pushed
  std::uint64_t skipped = 0;      ///< pushes skipped: the client had not read the last one yet
};

/// Implemented by the daemon. handle() is called from the control-socket thread, never from the
/// loop thread; it must not block for long (a reload validates and prepares the new
/// configuration, which takes milliseconds).
class ControlHandler {
 public:
  virtual ~ControlHandler() = default;
  /// `request` is {"cmd": "<name>", ...}. The reply is {"ok": true, ...} or
  /// {"ok": false, "error": "<one line>"}; it never throws.
  virtual nlohmann::json handle(const nlohmann::json& request) noexcept = 0;
  /// A reply of handle() to {"cmd": "subscribe"} with "ok": true and "subscribed": true makes
  /// the connection a subscription: every cursor.interval_s the server sends these lines (JSON
  /// objects, each ending in a newline; never with "ok"), and they advance `cursor`. Default:
  /// none.
  virtual std::string subscription_lines(SubscriptionCursor& cursor) noexcept {
    (void)cursor;
    return {};
  }
};

}  // namespace ctracc::app
