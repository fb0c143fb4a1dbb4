// ctracc-scope against a running ctraccd on the sim HAL, with real clients: an HTTP client for
// the page, Chart.js, the event stream and /metrics, and Debian's Prometheus server scraping
// /metrics and answering a query over its HTTP API.

#include <arpa/inet.h>
#include <gmock/gmock.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "../app/run_command.hpp"
#include "daemon_process.hpp"
#include "daemon_yaml.hpp"
#include "headless_chromium.hpp"

namespace {

using ctracc::test::ChildProcess;
using ctracc::test::DaemonProcess;
using ctracc::test::DaemonYaml;
using nlohmann::json;
using ::testing::HasSubstr;

std::string temp_dir(const std::string& name) {
  const std::string dir =
      ::testing::TempDir() + "/ctracc_scope_" + name + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// ctracc-scope on a free loopback port; the port from its first line on stdout.
class Scope {
 public:
  Scope(const std::string& socket, const std::string& dir, std::vector<std::string> extra = {})
      : process_(arguments(socket, std::move(extra)), dir + "/scope_out.txt",
                 dir + "/scope_err.txt") {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    const std::regex line("on http://127\\.0\\.0\\.1:([0-9]+)/");
    while (std::chrono::steady_clock::now() < deadline && process_.running()) {
      std::smatch m;
      const std::string out = process_.out();
      if (std::regex_search(out, m, line)) {
        port_ = std::stoi(m[1]);
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  int port() const { return port_; }
  ChildProcess& process() { return process_; }
  httplib::Result get(const std::string& path) {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(5, 0);
    return c.Get(path.c_str());
  }

 private:
  static std::vector<std::string> arguments(const std::string& socket,
                                            std::vector<std::string> extra) {
    std::vector<std::string> a = {CTRACC_BINARY_DIR "/src/scope/ctracc-scope",
                                  "--socket",
                                  socket,
                                  "--listen",
                                  "127.0.0.1:0",
                                  "--poll-interval",
                                  "0.05"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  ChildProcess process_;
  int port_ = 0;
};

// name{labels} -> value of every sample line.
std::map<std::string, double> samples(const std::string& text) {
  std::map<std::string, double> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::size_t space = line.rfind(' ');
    out[line.substr(0, space)] = line.substr(space + 1) == "+Inf"
                                     ? std::numeric_limits<double>::infinity()
                                     : std::stod(line.substr(space + 1));
  }
  return out;
}

std::string daemon_config(const std::string& dir) {
  DaemonYaml y;  // its overrun streak is long (daemon_yaml.hpp): the page is the subject here
  ctracc::test::write_daemon_yaml(dir + "/ctracc.yaml", y);
  return dir + "/ctracc.yaml";
}

TEST(Scope, ServesThePageChartJsEventsAndMetricsOfARunningDaemon) {
  const std::string dir = temp_dir("serve");
  DaemonProcess d(daemon_config(dir), dir, {"--enable"});
  ASSERT_TRUE(d.wait_for_state("tracking", 30)) << d.file("stderr.txt");
  Scope scope(d.socket_path(), dir);
  ASSERT_GT(scope.port(), 0) << scope.process().err();

  auto page = scope.get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_EQ(page->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_THAT(page->body, HasSubstr("<script src=\"/chart.js\"></script>"));
  EXPECT_THAT(page->body, HasSubstr("new EventSource('/events')"));
  EXPECT_THAT(page->body, ::testing::Not(HasSubstr("http://")));  // nothing from elsewhere
  EXPECT_THAT(page->body, ::testing::Not(HasSubstr("https://")));

  auto chart = scope.get("/chart.js");
  ASSERT_TRUE(chart);
  std::ifstream f("/usr/share/javascript/chart.js/chart.min.js", std::ios::binary);
  std::ostringstream bytes;
  bytes << f.rdbuf();
  EXPECT_EQ(chart->body, bytes.str());  // Debian's file, byte for byte

  // Two samples from the event stream: consecutive sequence numbers, the daemon's state.
  {
    httplib::Client c("127.0.0.1", scope.port());
    std::string received;
    std::vector<json> events;
    c.Get("/events", [&](const char* data, std::size_t n) {
      received.append(data, n);
      for (std::size_t end; (end = received.find("\n\n")) != std::string::npos;) {
        const std::string block = received.substr(0, end);
        received.erase(0, end + 2);
        if (block.rfind("event: sample\ndata: ", 0) == 0)
          events.push_back(json::parse(block.substr(20)));
      }
      return events.size() < 2;  // then close
    });
    ASSERT_EQ(events.size(), 2u);
    EXPECT_EQ(events[1]["sequence"].get<int>(), events[0]["sequence"].get<int>() + 1);
    EXPECT_EQ(events[0]["state"], "tracking");
    EXPECT_EQ(events[0]["joints"], json({"joint1", "joint2"}));
    EXPECT_EQ(events[0]["effort_limit_Nm"], json({250.0, 150.0}));  // the URDF's
    EXPECT_GT(events[1]["loop_time_s"].get<double>(), events[0]["loop_time_s"].get<double>());
  }

  // /metrics: the loop's counters agree with the daemon's own status, the histogram is
  // cumulative and ends at its count.
  auto metrics = scope.get("/metrics");
  ASSERT_TRUE(metrics);
  EXPECT_EQ(metrics->get_header_value("Content-Type"), "text/plain; version=0.0.4; charset=utf-8");
  const auto s = samples(metrics->body);
  const json status = d.command("status");
  EXPECT_EQ(s.at("ctracc_up"), 1.0);
  const double ticks = s.at("ctracc_loop_ticks_total");
  EXPECT_GT(ticks, 100.0);
  EXPECT_LE(ticks, status["ticks"].get<double>());  // the scope's sample is older
  EXPECT_EQ(s.at("ctracc_state{state=\"tracking\"}"), 1.0);
  EXPECT_EQ(s.at("ctracc_fault_latched"), 0.0);
  double previous = 0.0;
  for (const char* le :
       {"1e-05", "2e-05", "5e-05", "0.0001", "0.0002", "0.0005", "0.001", "0.002"}) {
    const double n =
        s.at(std::string("ctracc_loop_wake_latency_seconds_bucket{le=\"") + le + "\"}");
    EXPECT_GE(n, previous) << le;
    previous = n;
  }
  EXPECT_EQ(s.at("ctracc_loop_wake_latency_seconds_bucket{le=\"+Inf\"}"),
            s.at("ctracc_loop_wake_latency_seconds_count"));
  EXPECT_EQ(s.at("ctracc_loop_wake_latency_seconds_count"), ticks);  // one per tick, one snapshot
  // The mean wake latency from _sum / _count is the daemon's mean (same histogram).
  EXPECT_GT(s.at("ctracc_loop_wake_latency_seconds_sum"), 0.0);
  // Tracking the paper's trajectory at kp 40000: the RMS error is small but not zero.
  const double rms = s.at("ctracc_joint_tracking_error_rms_radians{joint=\"joint1\"}");
  EXPECT_GT(rms, 0.0);
  EXPECT_LT(rms, 0.05);

  // An estop shows as a latched fault and one fault by cause.
  ASSERT_TRUE(d.command("estop").value("ok", false));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  std::map<std::string, double> after;
  while (std::chrono::steady_clock::now() < deadline) {
    after = samples(scope.get("/metrics")->body);
    if (after.at("ctracc_fault_latched") == 1.0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(after.at("ctracc_fault_latched"), 1.0);
  EXPECT_EQ(after.at("ctracc_state{state=\"faulted\"}"), 1.0);
  EXPECT_EQ(after.at("ctracc_faults_total{cause=\"emergency stop\"}"), 1.0);
  EXPECT_EQ(after.at("ctracc_faults_total{cause=\"velocity limit\"}"), 0.0);

  // The daemon goes away: ctracc_up 0, and the scope keeps serving.
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(30), 0) << d.file("stderr.txt");
  const auto down_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  std::string down;
  while (std::chrono::steady_clock::now() < down_deadline) {
    down = scope.get("/metrics")->body;
    if (down.find("\nctracc_up 0\n") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_THAT(down, HasSubstr("\nctracc_up 0\n"));
  EXPECT_THAT(down, ::testing::Not(HasSubstr("ctracc_loop_ticks_total")));
  EXPECT_GT(samples(down).at("ctracc_scope_poll_failures_total"), 0.0);

  scope.process().signal(SIGTERM);
  EXPECT_EQ(scope.process().wait_exit(10), 0) << scope.process().err();
}

TEST(Scope, RefusesBadOptionsAndTooManyEventStreams) {
  const std::string dir = temp_dir("options");
  const std::string scope_bin = CTRACC_BINARY_DIR "/src/scope/ctracc-scope";
  for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
           {"--listen nowhere", "--listen: 'nowhere' is not ADDRESS:PORT"},
           {"--listen 127.0.0.1:http", "--listen: 'http' is not a port"},
           {"--listen 127.0.0.1:70000", "--listen: port 70000 is out of range [0, 65535]"},
           {"--listen 192.0.2.1:9880", "--listen: cannot listen on 192.0.2.1:9880"},
           {"--poll-interval 0", "--poll-interval: 0 is out of range [0.01, 10]"},
           {"--chartjs /nonexistent.js", "--chartjs: cannot read /nonexistent.js"}}) {
    std::vector<std::string> a = {scope_bin, "--socket", dir + "/none.sock"};
    std::istringstream words(args);
    for (std::string w; words >> w;) a.push_back(w);
    ChildProcess q(a, dir + "/out.txt", dir + "/err.txt");
    EXPECT_EQ(q.wait_exit(10), 2) << args;
    EXPECT_THAT(q.err(), HasSubstr(message)) << args;
  }
  // No daemon behind it: it serves anyway, ctracc_up 0; one event stream at most here.
  Scope scope(dir + "/none.sock", dir, {"--max-event-clients", "1"});
  ASSERT_GT(scope.port(), 0) << scope.process().err();
  EXPECT_THAT(scope.get("/metrics")->body, HasSubstr("\nctracc_up 0\n"));
  std::atomic<bool> first_open{false}, release{false};
  std::thread first([&] {
    httplib::Client c("127.0.0.1", scope.port());
    c.Get("/events", [&](const char*, std::size_t) {
      first_open = true;
      return !release.load();
    });
  });
  while (!first_open) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  auto second = scope.get("/events");
  ASSERT_TRUE(second);
  EXPECT_EQ(second->status, 503);
  EXPECT_THAT(second->body, HasSubstr("1 event streams are open, the most it serves"));
  release = true;
  first.join();
  scope.process().signal(SIGTERM);
  EXPECT_EQ(scope.process().wait_exit(10), 0);
}

// The page in a real browser: headless Chromium (Debian's) loads it, Chart.js from /chart.js,
// follows /events, and the page shows the banner with the daemon's state and one row of plots
// per joint, whose charts hold the samples received (the rows are made only once Chart.js has
// drawn them: `new Chart` runs before the row is added, so without a working Chart.js there is
// no row). The test asks the page itself, over the DevTools protocol, until it shows that.
TEST(Scope, APageInHeadlessChromiumShowsTheStateAndThePlots) {
  if (ctracc::test::run_command("command -v chromium").status != 0) GTEST_SKIP() << "no chromium";
  const std::string dir = temp_dir("chromium");
  DaemonProcess d(daemon_config(dir), dir, {"--enable"});
  ASSERT_TRUE(d.wait_for_state("tracking", 30)) << d.file("stderr.txt");
  Scope scope(d.socket_path(), dir);
  ASSERT_GT(scope.port(), 0) << scope.process().err();
  {
    ctracc::test::HeadlessChromium browser(dir);
    const auto opened = browser.open("http://127.0.0.1:" + std::to_string(scope.port()) + "/", 60);
    ASSERT_FALSE(opened) << *opened << "\n" << browser.err();
    // What the page shows: the banner, which joint rows exist, the info line, and how many
    // points the first joint's position chart holds (Chart.getChart: Chart.js 3's registry).
    const std::string what_it_shows = R"js((() => {
      const b = document.getElementById('banner');
      const row = j => document.getElementById('joint-' + j);
      const canvas = row(0) && row(0).querySelector('canvas');
      const chart = canvas && Chart.getChart(canvas);
      return {banner_class: b.className, banner: b.textContent,
              rows: [0, 1, 2].map(j => row(j) !== null),
              info: document.getElementById('info').textContent,
              position_points: chart ? chart.data.datasets[1].data.length : 0};
    })())js";
    // The banner shows the daemon's state, and its fault once one latched: on two loaded cores
    // an ASan-built daemon beside a starting browser has latched a velocity-limit fault (its
    // simulated arm ran on held torques through missed periods), and the page must say so.
    nlohmann::json page;
    std::string expected;
    bool faulted = false;
    const auto shows = [&] {
      return page.is_object() && page["banner"].is_string() &&
             page["banner"].get<std::string>().rfind(expected, 0) == 0 &&
             (faulted || page["banner"] == expected) && page["position_points"].get<int>() >= 5;
    };
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      const json status = d.command("status");
      faulted = status.contains("fault") && status["fault"].is_object();
      expected = "state " + status.value("state", "?") +
                 (faulted ? " | FAULT: " + status["fault"].value("cause", "?") : "");
      page = browser.evaluate(what_it_shows, 10);
      if (shows()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    ASSERT_TRUE(page.is_object()) << browser.err();
    EXPECT_TRUE(shows()) << "expected a banner starting \"" << expected << "\": " << page.dump();
    EXPECT_EQ(page["banner_class"], faulted ? "faulted" : "ok") << page.dump();
    if (faulted) std::printf("the daemon had latched a fault: %s\n", expected.c_str());
    EXPECT_EQ(page["rows"], json::array({true, true, false})) << page.dump();  // two joints
    EXPECT_GE(page["position_points"].get<int>(), 5) << page.dump();
    EXPECT_THAT(
        page["info"].get<std::string>(),
        ::testing::MatchesRegex("wake latency p99 [0-9.]+ us, overruns [0-9]+, sample [0-9]+"))
        << page.dump();
  }
  scope.process().signal(SIGTERM);
  EXPECT_EQ(scope.process().wait_exit(10), 0);
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(30), 0);
}

// A port that was free a moment ago (Prometheus takes an address, not a socket).
int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t n = sizeof a;
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n) != 0) {
    if (fd >= 0) ::close(fd);
    return 0;
  }
  const int port = ntohs(a.sin_port);
  ::close(fd);
  return port;
}

TEST(Scope, PrometheusScrapesItAndAnswersQueriesOnTheDaemonsMetrics) {
  const std::string dir = temp_dir("prometheus");
  DaemonProcess d(daemon_config(dir), dir, {"--enable"});
  ASSERT_TRUE(d.wait_for_state("tracking", 30)) << d.file("stderr.txt");
  Scope scope(d.socket_path(), dir);
  ASSERT_GT(scope.port(), 0) << scope.process().err();
  const int port = free_port();
  ASSERT_GT(port, 0);
  {
    std::ofstream config(dir + "/prometheus.yml");
    config << "global:\n  scrape_interval: 1s\n  scrape_timeout: 1s\n"
              "scrape_configs:\n  - job_name: ctracc\n    static_configs:\n"
              "      - targets: ['127.0.0.1:"
           << scope.port() << "']\n";
  }
  ChildProcess prometheus({"/usr/bin/prometheus", "--config.file=" + dir + "/prometheus.yml",
                           "--storage.tsdb.path=" + dir + "/tsdb",
                           "--web.listen-address=127.0.0.1:" + std::to_string(port)},
                          dir + "/prometheus_out.txt", dir + "/prometheus_err.txt");
  httplib::Client api("127.0.0.1", port);
  api.set_read_timeout(5, 0);
  const auto query = [&](const std::string& promql) -> json {
    const auto r = api.Get("/api/v1/query", httplib::Params{{"query", promql}}, httplib::Headers{});
    if (!r || r->status != 200) return nullptr;
    const json j = json::parse(r->body, nullptr, false);
    if (!j.is_object() || j.value("status", "") != "success") return nullptr;
    const json& result = j["data"]["result"];
    return result.empty() ? nullptr : result;
  };
  // Until two scrapes are in: the ticks then and their rate.
  json ticks, rate, p99, state;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline && prometheus.running()) {
    ticks = query("ctracc_loop_ticks_total{job=\"ctracc\"}");
    rate = query("irate(ctracc_loop_ticks_total[10s])");  // the last two scrapes
    if (ticks.is_array() && rate.is_array()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  ASSERT_TRUE(ticks.is_array()) << prometheus.err();
  EXPECT_GT(std::stod(ticks[0]["value"][1].get<std::string>()), 0.0);
  EXPECT_EQ(ticks[0]["metric"]["instance"], "127.0.0.1:" + std::to_string(scope.port()));
  ASSERT_TRUE(rate.is_array()) << prometheus.err();
  // 1 kHz: the ticks between the last two scrapes over the scrapes' own time stamps. The scope
  // answers a scrape from its last poll (every 50 ms here), so each end may be a poll interval
  // plus scheduling old, which over a 1 s interval allows tens of percent either way.
  const double ticks_per_s = std::stod(rate[0]["value"][1].get<std::string>());
  EXPECT_GT(ticks_per_s, 500.0);
  EXPECT_LT(ticks_per_s, 1500.0);
  // The buckets parse as a histogram: a p99 of the wake latency, within the buckets' range.
  p99 = query("histogram_quantile(0.99, ctracc_loop_wake_latency_seconds_bucket)");
  ASSERT_TRUE(p99.is_array());
  const double p99_s = std::stod(p99[0]["value"][1].get<std::string>());
  EXPECT_GT(p99_s, 0.0);
  EXPECT_LE(p99_s, 0.002);
  state = query("ctracc_state == 1");
  ASSERT_TRUE(state.is_array());
  ASSERT_EQ(state.size(), 1u);
  EXPECT_EQ(state[0]["metric"]["state"], "tracking");
  EXPECT_TRUE(query("up{job=\"ctracc\"} == 1").is_array());  // Prometheus's own view of it

  prometheus.signal(SIGTERM);
  prometheus.wait_exit(20);
  scope.process().signal(SIGTERM);
  EXPECT_EQ(scope.process().wait_exit(10), 0);
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(30), 0);
}

}  // namespace
