// ctracc-scope: a read-only web view of a running ctraccd (docs/SCOPE.md). The logic is in
// ctracc::scope::ScopeServer; this main parses the command line and ends on SIGTERM/SIGINT.

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <thread>

#include "ctracc/app/build_info.hpp"
#include "ctracc/app/control_socket_server.hpp"
#include "ctracc/app/guarded_main.hpp"
#include "ctracc/app/signal_wait.hpp"
#include "ctracc/scope/scope_server.hpp"

namespace {

int run_main(int argc, char** argv) {
  ctracc::scope::ScopeOptions options;
  options.socket_path = ctracc::app::kDefaultControlSocketPath;
  std::string listen = "127.0.0.1:9880";
  CLI::App app{"ctracc-scope: a read-only web view of a running ctraccd (plots, /metrics)"};
  app.set_version_flag("--version", ctracc::app::version_text("ctracc-scope"),
                       "print the version and git revision");
  app.add_option("--socket", options.socket_path, "ctraccd's control socket")
      ->capture_default_str();
  app.add_option("--listen", listen,
                 "ADDRESS:PORT to serve on (port 0: any free one, printed); loopback by default")
      ->capture_default_str();
  app.add_option("--poll-interval", options.poll_interval_s,
                 "how often ctraccd is asked, s (0.01 ... 10)")
      ->capture_default_str();
  app.add_option("--window", options.window_s, "the tracking-error RMS window, s (0.1 ... 3600)")
      ->capture_default_str();
  app.add_option("--chartjs", options.chartjs_path, "Chart.js (Debian's libjs-chart.js)")
      ->capture_default_str();
  app.add_option("--max-event-clients", options.max_event_clients,
                 "open /events streams at most (1 ... 64)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  const std::size_t colon = listen.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == listen.size()) {
    std::cerr << "ctracc-scope: --listen: '" << listen << "' is not ADDRESS:PORT\n";
    return 2;
  }
  options.host = listen.substr(0, colon);
  if (options.host.size() > 2 && options.host.front() == '[' && options.host.back() == ']')
    options.host = options.host.substr(1, options.host.size() - 2);  // [::1]:9880
  try {
    std::size_t used = 0;
    options.port = std::stoi(listen.substr(colon + 1), &used);
    if (used != listen.size() - colon - 1) throw std::invalid_argument("trailing characters");
  } catch (const std::exception&) {
    std::cerr << "ctracc-scope: --listen: '" << listen.substr(colon + 1) << "' is not a port\n";
    return 2;
  }

  try {
    // Before any thread: the signals stay blocked in all of them and are taken here.
    ctracc::app::SignalWait signals({SIGTERM, SIGINT});
    std::signal(SIGPIPE, SIG_IGN);  // a browser that goes away mid-stream
    ctracc::scope::ScopeServer server(options);
    std::printf("ctracc-scope: serving ctraccd at %s on http://%s:%d/\n",
                options.socket_path.c_str(), options.host.c_str(), server.port());
    std::fflush(stdout);
    std::atomic<bool> stopped{false};
    std::thread waiter([&] {
      while (signals.wait(std::chrono::milliseconds(200)) == 0) {
        if (stopped) return;
      }
      server.stop();
    });
    server.run();
    stopped = true;
    waiter.join();
  } catch (const ctracc::scope::ScopeError& e) {
    std::cerr << "ctracc-scope: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ctracc-scope: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return ctracc::app::guarded_main("ctracc-scope", run_main, argc, argv);
}
