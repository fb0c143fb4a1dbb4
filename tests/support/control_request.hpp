#pragma once
// One request to a running ctraccd over its control socket (one JSON line out, one reply line
// back), as the end-to-end tests send it without starting ctraccctl.

#include <sys/socket.h>
#include <sys/time.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <nlohmann/json.hpp>
#include <string>

namespace ctracc::test {

/// The reply object; null when the socket is not there (yet), the daemon does not answer
/// within `timeout_s`, or the reply is not JSON.
inline nlohmann::json control_request(const std::string& socket_path, const nlohmann::json& req,
                                      int timeout_s = 5) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return nullptr;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, socket_path.c_str(), sizeof addr.sun_path - 1);
  timeval tv{timeout_s, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::string reply;
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) {
    const std::string line = req.dump() + "\n";
    if (write(fd, line.data(), line.size()) == static_cast<ssize_t>(line.size())) {
      char buf[8192];
      ssize_t n = 0;
      while (reply.find('\n') == std::string::npos && (n = read(fd, buf, sizeof buf)) > 0)
        reply.append(buf, static_cast<std::size_t>(n));
    }
  }
  close(fd);
  if (reply.empty()) return nullptr;
  try {
    return nlohmann::json::parse(reply.substr(0, reply.find('\n')));
  } catch (const nlohmann::json::exception&) {
    return nullptr;
  }
}

}  // namespace ctracc::test
