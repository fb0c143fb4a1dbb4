// Latency of the setpoint stream (docs/STREAMING.md) beside a plain loopback ping-pong, in one
// run: (1) two processes exchanging datagrams of the stream's sizes over a SOCK_SEQPACKET
// socketpair, one round trip per period; (2) a StreamClient against a running ctraccd, one
// setpoint per period (the hold position, so nothing moves), from the send to the reply, which
// the daemon sends once the loop has published the tick that took the setpoint. The reply
// therefore waits for the next loop tick: at 1 kHz about half a period on average. The
// reference reaches the setpoint streaming.delay_s after its time stamp (not measured here: it
// is the configured delay). Not a Google Benchmark: its own main.
//   bench_stream_latency --socket PATH.stream [--rate-hz 1000] [--samples 5000]
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "ctracc/client/stream_client.hpp"

namespace {

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void sleep_until(std::int64_t t) {
  const timespec ts{static_cast<time_t>(t / 1'000'000'000), static_cast<long>(t % 1'000'000'000)};
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

void report(const char* what, std::vector<double> us) {
  std::sort(us.begin(), us.end());
  auto at = [&](double p) {
    return us[static_cast<std::size_t>(p * static_cast<double>(us.size() - 1))];
  };
  std::printf("%-34s n %zu  p50 %8.1f us  p99 %8.1f us  max %8.1f us\n", what, us.size(), at(0.5),
              at(0.99), us.back());
}

// Round trips of `bytes`-byte datagrams to a forked echo process, one per period.
std::vector<double> ping_pong(std::size_t bytes, std::size_t reply_bytes, double rate_hz,
                              std::size_t samples) {
  int fds[2];
  if (socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0, fds) != 0) {
    std::perror("socketpair");
    std::exit(1);
  }
  const pid_t child = fork();
  if (child == 0) {
    ::close(fds[0]);
    std::vector<std::uint8_t> in(65536), out(reply_bytes, 0x5a);
    while (::recv(fds[1], in.data(), in.size(), 0) > 0)
      if (::send(fds[1], out.data(), out.size(), MSG_NOSIGNAL) < 0) break;
    _exit(0);
  }
  ::close(fds[1]);
  std::vector<std::uint8_t> out(bytes, 0xa5), in(65536);
  std::vector<double> us;
  const auto period = static_cast<std::int64_t>(1e9 / rate_hz);
  const std::int64_t t0 = now_ns() + period;
  for (std::size_t k = 0; k < samples; ++k) {
    sleep_until(t0 + static_cast<std::int64_t>(k) * period);
    const std::int64_t a = now_ns();
    if (::send(fds[0], out.data(), out.size(), 0) < 0 ||
        ::recv(fds[0], in.data(), in.size(), 0) <= 0)
      break;
    us.push_back(static_cast<double>(now_ns() - a) * 1e-3);
  }
  ::close(fds[0]);
  waitpid(child, nullptr, 0);
  return us;
}

}  // namespace

int main(int argc, char** argv) {
  std::string socket;
  double rate_hz = 1000.0;
  std::size_t samples = 5000;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i];
    if (key == "--socket")
      socket = argv[i + 1];
    else if (key == "--rate-hz")
      rate_hz = std::atof(argv[i + 1]);
    else if (key == "--samples")
      samples = static_cast<std::size_t>(std::atol(argv[i + 1]));
    else {
      std::fprintf(stderr, "bench_stream_latency: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  if (socket.empty() || !(rate_hz > 0.0) || samples < 10) {
    std::fprintf(stderr,
                 "usage: bench_stream_latency --socket PATH [--rate-hz HZ] [--samples N]\n");
    return 2;
  }
  try {
    ctracc::client::StreamClient client(socket);
    const std::vector<double> hold = client.initial_state().qd;
    const std::size_t setpoint = ctracc::client::setpoint_bytes(hold.size(), 0);
    const std::size_t state = ctracc::client::state_bytes(hold.size(), 0);
    std::printf("rate %.0f Hz, %zu round trips each, %zu joints (setpoint %zu bytes, state %zu)\n",
                rate_hz, samples, hold.size(), setpoint, state);
    std::vector<double> us;
    const auto period = static_cast<std::int64_t>(1e9 / rate_hz);
    const std::int64_t t0 = now_ns() + period;
    for (std::size_t k = 0; k < samples; ++k) {
      const std::int64_t t = t0 + static_cast<std::int64_t>(k) * period;
      sleep_until(t);
      const std::int64_t a = now_ns();
      client.send(t, hold);
      const ctracc::client::StateMessage s = client.receive(std::chrono::milliseconds(1000));
      if (s.status != ctracc::client::StreamStatus::kActive) {
        std::fprintf(stderr, "bench_stream_latency: refused after %zu: %s\n", k, s.reason.c_str());
        return 1;
      }
      us.push_back(static_cast<double>(now_ns() - a) * 1e-3);
    }
    client.end();
    const std::vector<double> pp = ping_pong(setpoint, state, rate_hz, samples);
    report("loopback ping-pong (2 processes)", pp);
    report("setpoint -> tick -> state reply", us);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_stream_latency: %s\n", e.what());
    return 1;
  }
  return 0;
}
