#pragma once
// Temporary files for the telemetry tests (a fresh directory per test binary run).

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>
#include <string>

namespace ctracc::telemetry::testing {

inline std::filesystem::path temp_dir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() /
             ("ctracc-telemetry-test-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::string temp_path(const std::string& name) {
  return (temp_dir() / name).string();
}

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

/// Runs `call` (which should throw at once) on another thread and returns what it threw, or
/// "(no error)". When it is still blocked after 5 s (an open(2) of `fifo` waiting for the other
/// side), opens `fifo` from the other side (`peer_flags`: O_RDONLY frees a writer, O_WRONLY a
/// reader), so that the test ends, and returns "(blocked) " before the outcome.
template <class Call>
std::string error_of_call_on_fifo(Call call, const std::string& fifo, int peer_flags) {
  auto outcome = std::async(std::launch::async, [&]() -> std::string {
    try {
      call();
    } catch (const std::exception& e) {
      return e.what();
    }
    return "(no error)";
  });
  if (outcome.wait_for(std::chrono::seconds(5)) == std::future_status::ready) return outcome.get();
  const int peer = ::open(fifo.c_str(), peer_flags | O_NONBLOCK | O_CLOEXEC);
  std::string result = "(blocked) " + outcome.get();
  if (peer >= 0) ::close(peer);
  return result;
}

/// The number of complete ('\n'-terminated) lines of `text`.
inline std::size_t complete_lines(const std::string& text) {
  std::size_t n = 0;
  for (const char c : text) n += c == '\n' ? 1 : 0;
  return n;
}

}  // namespace ctracc::telemetry::testing
