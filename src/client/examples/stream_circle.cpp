// ctracc-stream-circle: the C++ example of docs/STREAMING.md. Streams a circle on joints 0 and 1
// (circle_motion.hpp) to a holding ctraccd at a fixed rate, then ends the stream. The circle
// starts at the held reference q_d of the daemon's `waiting` message, exactly.
//
//   ctraccctl enable && ctracc-stream-circle --socket /run/ctracc/ctracc.sock.stream
//
// It prints one line: the samples sent, the daemon's reason if it refused the stream, and per
// joint the largest |q measured − q sent| over the replies. The reply to a sample comes when the
// loop takes it, and the reference reaches a sample one client period later (docs/STREAMING.md,
// "What the daemon does with the samples"), so that figure holds about one period of motion
// besides the tracking error. Exit status: 0 streamed and ended, 1 refused or failed, 2 usage.

#include <time.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "circle_motion.hpp"
#include "ctracc/client/stream_client.hpp"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitRefused = 1;
constexpr int kExitUsage = 2;
constexpr std::int64_t kNsPerS = 1'000'000'000;

std::int64_t monotonic_ns() {
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  return static_cast<std::int64_t>(now.tv_sec) * kNsPerS + now.tv_nsec;
}

// Sleeps to an absolute CLOCK_MONOTONIC time: deadlines on one grid do not drift with the time
// each sample takes, as relative sleeps would.
void sleep_until_ns(std::int64_t deadline_ns) {
  timespec until{};
  until.tv_sec = static_cast<time_t>(deadline_ns / kNsPerS);
  until.tv_nsec = static_cast<long>(deadline_ns % kNsPerS);
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &until, nullptr) != 0) {
  }
}

// `outcome`: empty, "refused: <the daemon's reason>" or "failed: <what went wrong>".
std::string summary(std::int64_t sent, const std::string& outcome,
                    const std::vector<double>& max_error) {
  std::ostringstream line;
  line << "ctracc-stream-circle: " << sent << " samples sent";
  if (!outcome.empty()) line << "; " << outcome;
  line << "; max |q_measured - q_sent| per joint (rad):";
  for (const double e : max_error) line << ' ' << e;
  if (max_error.empty()) line << " none";
  return line.str();
}

int run(int argc, char** argv) {
  CLI::App app{
      "ctracc-stream-circle: stream a circle on joints 0 and 1 to ctraccd "
      "(docs/STREAMING.md)"};
  // docs/STREAMING.md: the default is the control socket's path with ".stream" appended.
  std::string socket_path = "/run/ctracc/ctracc.sock.stream";
  double rate_hz = 100.0;
  double duration_s = 5.0;
  double radius_rad = 0.2;
  double period_s = 4.0;
  app.add_option("--socket", socket_path, "the daemon's stream socket")->capture_default_str();
  app.add_option("--rate-hz", rate_hz, "samples per second (at most 10000)")
      ->check(CLI::Range(1e-3, 1e4))
      ->capture_default_str();
  app.add_option("--duration-s", duration_s, "how long to stream, s")
      ->check(CLI::Range(0.0, 1e6))
      ->capture_default_str();
  app.add_option("--radius-rad", radius_rad, "the circle's radius on joints 0 and 1, rad")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--period-s", period_s,
                 "one turn of the circle, s (the radius grows over the first)")
      ->check(CLI::Range(1e-3, 1e6))
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e, std::cout, std::cerr);
    return code == 0 ? kExitOk : kExitUsage;
  }

  std::int64_t sent = 0;
  std::vector<double> max_error;
  try {
    ctracc::client::StreamClient client(socket_path);
    // docs/STREAMING.md: the first setpoint starts at the reference the law holds, q_d (the
    // measured q differs from it by the holding error).
    const std::vector<double> start = client.initial_state().qd;
    const std::size_t dof = start.size();
    max_error.assign(dof, 0.0);
    std::vector<double> q(dof), dq(dof);
    // Samples at t = 0, 1/rate, ..., duration: the first is the held reference itself.
    const auto interval_ns = static_cast<std::int64_t>(std::llround(1e9 / rate_hz));
    const std::int64_t samples = static_cast<std::int64_t>(duration_s * rate_hz + 1e-9) + 1;
    const std::int64_t t0_ns = monotonic_ns();
    // The setpoints sent, by sequence - 1: each reply names the one it answers.
    std::vector<std::vector<double>> sent_q;
    std::uint64_t answered = 0;
    // Sends ahead of the replies and takes them as they come (docs/STREAMING.md: a client that
    // waited for each reply would wait up to a loop tick every time and fall behind its clock).
    const auto take = [&](const ctracc::client::StateMessage& reply) {
      if (reply.status == ctracc::client::StreamStatus::kRefused) return false;
      answered = reply.applied_sequence;
      const std::vector<double>& setpoint = sent_q.at(answered - 1);
      for (std::size_t i = 0; i < dof && i < reply.q.size(); ++i)
        max_error[i] = std::max(max_error[i], std::abs(reply.q[i] - setpoint[i]));
      return true;
    };
    for (std::int64_t k = 0; k < samples; ++k) {
      const std::int64_t deadline_ns = t0_ns + k * interval_ns;
      sleep_until_ns(deadline_ns);
      ctracc::client::examples::circle_motion(static_cast<double>(k * interval_ns) / 1e9, start,
                                              radius_rad, period_s, q, dq);
      // The time stamp is the deadline, not the time of the send: the daemon then interpolates
      // over the intervals the samples were computed for.
      sent_q.push_back(q);
      client.send(deadline_ns, q, dq);
      ++sent;
      while (const std::optional<ctracc::client::StateMessage> reply = client.receive_ready()) {
        if (!take(*reply)) {
          std::cout << summary(sent, "refused: " + reply->reason, max_error) << '\n';
          return kExitRefused;
        }
      }
    }
    while (answered < client.last_sequence()) {
      const ctracc::client::StateMessage reply = client.receive();
      if (!take(reply)) {
        std::cout << summary(sent, "refused: " + reply.reason, max_error) << '\n';
        return kExitRefused;
      }
    }
    client.end();  // answered `refused`, "the client ended the stream": the expected end
  } catch (const ctracc::client::StreamRefusedError& e) {
    std::cout << summary(sent, "refused: " + e.reason(), max_error) << '\n';
    return kExitRefused;
  } catch (const std::exception& e) {
    std::cout << summary(sent, std::string("failed: ") + e.what(), max_error) << '\n';
    return kExitRefused;
  }
  std::cout << summary(sent, "", max_error) << '\n';
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  // What escapes run() (std::bad_alloc, say) ends the program with a line, not an abort.
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ctracc-stream-circle: internal error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "ctracc-stream-circle: internal error\n");
  }
  return 1;
}
