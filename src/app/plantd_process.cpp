#include "ctracc/app/plantd_process.hpp"

#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <iostream>
#include <limits>
#include <memory>
#include <vector>

#include "ctracc/app/signal_wait.hpp"
#include "ctracc/app/systemd_notifier.hpp"
#include "ctracc/config/config_error.hpp"
#include "ctracc/hal/can/socketcan_transport.hpp"
#include "ctracc/rt/monotonic_clock.hpp"
#include "ctracc/rt/scheduling.hpp"

namespace ctracc::app {
namespace {

// CLOCK_MONOTONIC, the clock of the frames' stamps and of the emulation's schedule.
std::int64_t now_ns() noexcept {
  return rt::monotonic_now_ns();
}

// The longest the loop sleeps without a frame: the resolution of heartbeats, consumer
// timeouts and the fault schedule. Not shorter: every wake-up costs a context switch, which is
// dear in the test VM (QEMU TCG).
constexpr std::int64_t kMaxSleepNs = 10'000'000;

std::string vector_text(const Eigen::VectorXd& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += fmt::format("{}{:.4f}", i ? ", " : "", v[i]);
  return s + "]";
}

}  // namespace

int run_plantd_process(const PlantdOptions& options) {
  // SIGTERM/SIGINT end the emulation loop at its next wake-up (signalfd, beside the CAN sockets).
  std::unique_ptr<SignalWait> signals;
  try {
    signals = std::make_unique<SignalWait>(std::initializer_list<int>{SIGTERM, SIGINT});
  } catch (const std::exception& e) {
    std::cerr << "ctracc-plantd: " << e.what() << '\n';
    return kPlantdExitRuntime;
  }

  PlantdSetup setup;
  config::Config config;
  try {
    config = config::load_config_file(options.config_path);
    setup = make_plantd(config, options);
  } catch (const std::exception& e) {
    std::cerr << e.what() << '\n';
    return kPlantdExitBadConfig;
  }

  std::unique_ptr<hal::can::SocketCanTransport> transport;
  try {
    hal::can::SocketCanTransport::Options t;
    for (const std::string& name : setup.interfaces) {
      t.interfaces.push_back({name, {}});  // no filter: NMT, SYNC, SDO, RPDOs, commands, heartbeats
      for (const auto& io : config.hal.socketcan.interfaces) {
        if (io.name == name && io.fd_frames) t.fd_frames = true;
      }
    }
    t.receive_buffer_bytes = config.hal.socketcan.receive_buffer_bytes;
    t.kernel_timestamps = true;  // the plant is integrated to each SYNC's arrival
    transport = std::make_unique<hal::can::SocketCanTransport>(std::move(t));
  } catch (const std::exception& e) {
    std::cerr << "ctracc-plantd: " << e.what() << '\n';
    return kPlantdExitRuntime;
  }
  if (options.fifo_priority > 0) {
    const rt::SetupResult r = rt::set_fifo_priority(options.fifo_priority);
    if (!r.ok) std::cerr << "ctracc-plantd: " << r.message << " (running on without it)\n";
  }

  sim::PlantDrives& drives = *setup.drives;
  const std::int64_t start_ns = now_ns();
  drives.power_on(start_ns);
  std::string interfaces;
  for (const auto& i : setup.interfaces) interfaces += (interfaces.empty() ? "" : ", ") + i;
  std::cerr << fmt::format("ctracc-plantd: {} drives on {} from {}\n{}\n", drives.dof(), interfaces,
                           config.file, setup.description);
  if (!setup.fault_schedule.empty()) {
    std::cerr << "ctracc-plantd: injected faults (times in s from the first cyclic exchange):\n";
    for (const std::string& line : setup.fault_schedule) std::cerr << "  " << line << '\n';
  }
  std::cerr << "ctracc-plantd: ready" << std::endl;
  SystemdNotifier notifier;
  notifier.ready(fmt::format("{} drives on {}", drives.dof(), interfaces));

  std::vector<pollfd> fds;
  for (std::size_t i = 0; i < transport->interface_count(); ++i)
    fds.push_back({transport->native_handle(i), POLLIN, 0});
  fds.push_back({signals->fd(), POLLIN, 0});
  std::array<hal::can::CanFrame, 256> rx{}, tx{};
  std::array<sim::PlantDrives::Event, 64> events{};
  std::uint64_t send_failures = 0, receive_errors = 0;
  const std::int64_t end_ns = options.duration_s
                                  ? start_ns + static_cast<std::int64_t>(*options.duration_s * 1e9)
                                  : std::numeric_limits<std::int64_t>::max();
  std::string stop_reason = "--duration elapsed";

  std::uint64_t iterations = 0;
  std::int64_t work_ns = 0;  // inside the emulation (frames, timers, due frames)
  for (bool run = true; run;) {
    ++iterations;
    const std::int64_t now = now_ns();
    const std::int64_t wake = std::min({drives.next_due_ns(), now + kMaxSleepNs, end_ns});
    const int timeout_ms = wake <= now ? 0 : static_cast<int>((wake - now + 999'999) / 1'000'000);
    if (::poll(fds.data(), fds.size(), timeout_ms) < 0 && errno != EINTR) {
      std::cerr << "ctracc-plantd: poll: " << std::strerror(errno) << '\n';
      break;
    }
    if (fds.back().revents & POLLIN) {
      for (int s = signals->take(); s != 0; s = signals->take()) {
        stop_reason = signal_name(s);
        run = false;
      }
    }
    const std::int64_t work_start = now_ns();
    for (;;) {
      const hal::can::ReceiveResult r = transport->receive(rx);
      const std::int64_t t = now_ns();
      for (std::size_t k = 0; k < r.received; ++k)
        drives.on_frame(rx[k], rx[k].stamp_ns != 0 ? std::min(rx[k].stamp_ns, t) : t);
      if (r.status != hal::can::TransportStatus::kOk) ++receive_errors;
      if (!r.more) break;
    }
    const std::int64_t t = now_ns();
    drives.poll(t);
    for (;;) {
      const std::size_t n = drives.take_due(t, tx);
      if (n == 0) break;
      const hal::can::SendResult s =
          transport->send(std::span<const hal::can::CanFrame>(tx.data(), n));
      send_failures += n - s.sent;
      if (n < tx.size()) break;
    }
    work_ns += now_ns() - work_start;
    for (;;) {
      const std::size_t n = drives.take_events(events);
      for (std::size_t k = 0; k < n; ++k) {
        std::cerr << fmt::format("ctracc-plantd: [{:9.3f} s] {}\n",
                                 static_cast<double>(events[k].time_ns - start_ns) * 1e-9,
                                 drives.describe(events[k]));
      }
      if (n < events.size()) break;
    }
    std::cerr.flush();
    if (t >= end_ns) run = false;
  }
  notifier.stopping(stop_reason);

  const sim::PlantDrivesCounters& c = drives.counters();
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double cpu_s = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                       static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) * 1e-6;
  std::cout << fmt::format(
                   "ctracc-plantd stopped ({}) after {:.3f} s\n"
                   "  frames: {} in, {} out, {} SYNCs; replies dropped {}, delayed {}; frames "
                   "suppressed {}; send failures {}, receive errors {}, queue overflows {}\n"
                   "  loop: {} wake-ups, {:.1f} us of emulation work per wake-up; process CPU "
                   "{:.3f} s\n"
                   "  plant: {:.3f} s integrated ({} integrations, {} failures, {} gaps "
                   "clipped), q = {} rad, dq = {} rad/s, tau = {} N m",
                   stop_reason, static_cast<double>(now_ns() - start_ns) * 1e-9, c.frames_in,
                   c.frames_out, c.syncs, c.replies_dropped, c.replies_delayed, c.frames_suppressed,
                   send_failures, receive_errors, c.queue_overflows, iterations,
                   iterations ? static_cast<double>(work_ns) / iterations * 1e-3 : 0.0, cpu_s,
                   drives.plant().time(), c.integrations, c.integration_failures, c.gaps_clipped,
                   vector_text(drives.plant().q()), vector_text(drives.plant().dq()),
                   vector_text(drives.torque_Nm()))
            << std::endl;
  return kPlantdExitOk;
}

}  // namespace ctracc::app
