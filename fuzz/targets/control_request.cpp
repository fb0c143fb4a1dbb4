// The control socket's request handling without the socket: control_reply_line(), the pure
// function ControlSocketServer calls for every request line, with a handler that answers like
// the daemon's (Daemon::handle needs a running daemon: a loop thread, a HAL, a configuration,
// too heavy per input; it only looks at the string "cmd", which reaches it unchanged here).
// Properties: the reply is one line of JSON, an object with a boolean "ok"; the handler is asked
// exactly when the line is an object with a string "cmd" (`malformed` says the same); a refusal
// carries a one-line "error" without nlohmann's raw exception text ("[json.exception...")
// unless the request itself holds that text (a parse error quotes the bytes where it stopped).
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "ctracc/app/control_handler.hpp"
#include "ctracc/app/control_socket_server.hpp"
#include "fuzz_support.hpp"

namespace {

class DaemonLikeHandler final : public ctracc::app::ControlHandler {
 public:
  int calls = 0;
  nlohmann::json last_reply;

  nlohmann::json handle(const nlohmann::json& request) noexcept override {
    ++calls;
    last_reply = answer(request);
    return last_reply;
  }

 private:
  static nlohmann::json answer(const nlohmann::json& request) {
    const std::string cmd = request["cmd"].get<std::string>();
    if (cmd == "status") return {{"ok", true}, {"state", "disabled"}, {"ticks", 0}};
    if (cmd == "enable") return {{"ok", true}};
    // The two defects control_reply_line() must catch itself.
    if (cmd == "bad-reply") return nlohmann::json::array({1, 2});
    if (cmd == "no-ok") return {{"ok", "yes"}};
    // As the daemon does: the unknown command named in the error.
    return {{"ok", false}, {"error", "unknown command '" + cmd + "'"}};
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string line(reinterpret_cast<const char*>(data), size);
  DaemonLikeHandler handler;
  bool malformed = false;
  const std::string reply = ctracc::app::control_reply_line(handler, line, malformed);

  CTRACC_FUZZ_CHECK(reply.find('\n') == std::string::npos);
  CTRACC_FUZZ_CHECK(nlohmann::json::accept(reply));
  const nlohmann::json parsed = nlohmann::json::parse(reply);
  CTRACC_FUZZ_CHECK(parsed.is_object());
  CTRACC_FUZZ_CHECK(parsed.contains("ok") && parsed["ok"].is_boolean());
  CTRACC_FUZZ_CHECK(malformed == (handler.calls == 0));
  CTRACC_FUZZ_CHECK(handler.calls <= 1);
  if (!parsed["ok"].get<bool>()) {
    CTRACC_FUZZ_CHECK(parsed.contains("error") && parsed["error"].is_string());
    const std::string error = parsed["error"].get<std::string>();
    CTRACC_FUZZ_CHECK(!error.empty());
    CTRACC_FUZZ_CHECK(error.find("[json.exception") == std::string::npos ||
                      line.find("[json.exception") != std::string::npos);
  }
  if (handler.calls == 1 && handler.last_reply.is_object() && handler.last_reply.contains("ok") &&
      handler.last_reply["ok"].is_boolean()) {
    CTRACC_FUZZ_CHECK(parsed == handler.last_reply);  // passed on unchanged
  }
  return 0;
}
