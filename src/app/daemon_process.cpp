#include "ctracc/app/daemon_process.hpp"

#include <fmt/format.h>
#include <pthread.h>
#include <signal.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <initializer_list>
#include <iostream>
#include <memory>
#include <string>

#include "ctracc/app/control_socket_server.hpp"
#include "ctracc/app/signal_wait.hpp"
#include "ctracc/app/stream_server.hpp"
#include "ctracc/app/systemd_notifier.hpp"
#include "ctracc/config/config_error.hpp"
#include "ctracc/hal/joint_bus.hpp"
#include "ctracc/rt/scheduling.hpp"

namespace ctracc::app {
namespace {

// VmRSS and VmHWM of this process, from /proc/self/status ("VmRSS 12345 kB, VmHWM ...").
std::string memory_line() {
  std::ifstream status("/proc/self/status");
  std::string line, rss, hwm;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) rss = line.substr(6);
    if (line.rfind("VmHWM:", 0) == 0) hwm = line.substr(6);
  }
  const auto trim = [](std::string s) {
    s.erase(0, s.find_first_not_of(" \t"));
    return s;
  };
  return fmt::format("resident memory: VmRSS {}, peak VmHWM {}", trim(rss), trim(hwm));
}

}  // namespace

int check_config(const DaemonOptions& options) {
  try {
    const config::Config c = load_daemon_config(options);
    config::validate_controller(c);
    std::cout << options.config_path << ": OK (" << c.dof() << " joints, case "
              << control::to_string(c.controller.control_case) << ", " << c.loop.rate_hz
              << " Hz)\n";
    // The bus-load estimate of hal.socketcan (it fits, or the load above refused the file).
    for (const hal::BusLoadCheck& load : c.hal.socketcan_bus_load)
      std::cout << "bus load: " << load.message << '\n';
    return kExitOk;
  } catch (const std::exception& e) {
    std::cerr << e.what() << '\n';
    return kExitBadConfig;
  }
}

int run_daemon_process(const DaemonOptions& options) {
  // Human logs go to standard error (the journal under systemd); standard output carries only
  // the final statistics.
  spdlog::set_default_logger(spdlog::stderr_color_mt("ctraccd"));
  // Signals are taken synchronously by this thread; every thread created from here on inherits
  // the mask, so none of them is interrupted.
  std::unique_ptr<SignalWait> signals;
  try {
    signals = std::make_unique<SignalWait>(std::initializer_list<int>{SIGTERM, SIGINT, SIGHUP});
  } catch (const std::exception& e) {
    std::cerr << "ctraccd: " << e.what() << '\n';
    return kExitRuntime;
  }
  // A telemetry log or client that is a pipe whose reader has gone must be an error return
  // (EPIPE, counted), not the end of a daemon holding an arm.
  signal(SIGPIPE, SIG_IGN);

  config::Config config;
  try {
    config = load_daemon_config(options);
    config::validate_controller(config);
  } catch (const std::exception& e) {
    std::cerr << e.what() << '\n';
    return kExitBadConfig;
  }

  // Every thread's stack is locked in memory below, so none gets glibc's 8 MiB default.
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, config.loop.other_thread_stack_bytes);
  pthread_setattr_default_np(&attr);
  pthread_attr_destroy(&attr);
  if (config.loop.lock_memory) {
    const rt::SetupResult locked = rt::lock_memory();
    if (!locked.ok) spdlog::warn("{} (running on without it)", locked.message);
  }

  int status = kExitOk;
  try {
    Daemon daemon(config, options);
    ControlSocketServerOptions socket_options;
    socket_options.path = config.control_socket.path;
    socket_options.mode = static_cast<mode_t>(config.control_socket.mode);
    ControlSocketServer server(daemon, socket_options);
    server.start();
    // The setpoint stream beside it (docs/STREAMING.md), before the loop starts: its file is
    // made with the umask trick, which needs no other thread creating files yet.
    std::unique_ptr<StreamServer> stream_server;
    if (config.streaming.enabled) {
      StreamServerOptions stream_options;
      stream_options.path = config::streaming_path(config);
      stream_options.mode = static_cast<mode_t>(config.control_socket.mode);
      stream_options.max_interval_s = config.streaming.max_interval_s;
      stream_server = std::make_unique<StreamServer>(daemon, stream_options);
    }
    daemon.start();
    SystemdNotifier notifier;
    // The watchdog is fed only while the loop thread ticks: a hung loop gets the daemon killed
    // (and the drives' heartbeat consumers stop them).
    const auto ping = SystemdNotifier::watchdog_ping_period();
    auto next_ping = std::chrono::steady_clock::now();
    auto next_status = std::chrono::steady_clock::now();
    std::uint64_t ticks_at_last_ping = daemon.published_ticks();
    notifier.ready(fmt::format("{} joints at {:g} Hz", config.dof(), config.loop.rate_hz));
    spdlog::info("ctraccd: {} joints at {:g} Hz from {}; control socket {}{}; {}", config.dof(),
                 config.loop.rate_hz, config.file, socket_options.path,
                 stream_server ? "; stream socket " + stream_server->path() : std::string(),
                 config.run.enable_on_start ? "tracking" : "disabled until enabled");

    // SIGTERM/SIGINT: the first starts the stop (the ramp, or the fault reaction for at most
    // stop_ramp_s), during which the socket keeps serving status and estop; a second one, or the
    // stop's bound passing, ends the loop at once. The loop's exit is what ends this loop.
    bool stopping = false;
    auto stop_deadline = std::chrono::steady_clock::time_point::max();
    bool stop_now_sent = false;
    const auto stop_now = [&](const char* why) {
      if (stop_now_sent) return;
      spdlog::warn("ctraccd: {}: ending the loop now", why);
      daemon.request_stop_now();
      stop_now_sent = true;
      stop_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    };
    while (daemon.loop_running()) {
      // 20 ms: how late the loop's end, the watchdog and the status line are noticed.
      for (int s = signals->wait(std::chrono::milliseconds(20)); s != 0; s = signals->take()) {
        const std::string name = signal_name(s);
        if (s == SIGHUP) {
          // The reload's event is its log, the same as for ctraccctl reload (refused while
          // stopping: then no RELOADING=1, which would follow STOPPING=1).
          if (stopping) {
            daemon.reload();
            continue;
          }
          notifier.reloading("SIGHUP");
          daemon.reload();
          notifier.ready();
        } else if (!stopping) {
          spdlog::info("ctraccd: {}: stopping (a second one ends the loop at once)", name);
          notifier.stopping("ramping the torque to zero");
          daemon.request_stop();
          stopping = true;
          stop_deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(daemon.stop_bound_s()));
        } else {
          stop_now(fmt::format("second {}", name).c_str());
        }
      }
      const auto now = std::chrono::steady_clock::now();
      if (now > stop_deadline) {
        if (!stop_now_sent) {
          stop_now("the stop took longer than its bound");
        } else {
          // The loop ignored a stop-now for 2 s: it is hung (it never blocks by design). The
          // drives' own watchdogs (heartbeat consumers) stop them once the process is gone.
          spdlog::critical("ctraccd: the loop thread does not end; exiting without it");
          std::_Exit(kExitRuntime);
        }
      }
      if (ping && now >= next_ping) {
        const std::uint64_t ticks = daemon.published_ticks();
        if (ticks != ticks_at_last_ping && daemon.loop_running()) notifier.watchdog();
        ticks_at_last_ping = ticks;
        next_ping = now + *ping;
      }
      if (now >= next_status) {
        const LoopView v = daemon.view();
        std::string text = fmt::format("{}, tick {}", to_string(v.state), v.tick);
        if (v.fault.cause != safety::FaultCause::kNone)
          text += fmt::format(", fault: {}", safety::to_string(v.fault.cause));
        notifier.status(text);
        next_status = now + std::chrono::seconds(1);
      }
    }
    if (!stopping) notifier.stopping("the configured duration has ended");
    server.stop();
    std::cout << daemon.stop() << '\n' << "  " << memory_line() << '\n';
  } catch (const config::ConfigError& e) {
    std::cerr << e.what() << '\n';
    status = kExitBadConfig;
  } catch (const std::exception& e) {
    std::cerr << "ctraccd: " << e.what() << '\n';
    status = kExitRuntime;
  }
  return status;
}

}  // namespace ctracc::app
