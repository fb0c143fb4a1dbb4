// ControlClient and the ctraccctl commands against a ControlSocketServer with a fake daemon, and
// against raw sockets that misbehave; the ctraccctl binary as a user runs it.

#include "ctracc/app/control_client.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "../app/run_command.hpp"
#include "ctracc/app/control_socket_server.hpp"
#include "socket_test_support.hpp"

namespace ctracc::app {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

using nlohmann::json;
using test::TempDirectory;
using namespace std::chrono_literals;

const std::string kCtl = CTRACC_BINARY_DIR "/src/app/ctraccctl";

/// Replies the way docs/OPERATIONS.md says the daemon does.
class FakeDaemon : public ControlHandler {
 public:
  json handle(const json& request) noexcept override {
    const std::string cmd = request.at("cmd").get<std::string>();
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      last_cmd_ = cmd;
    }
    if (cmd == "status" || cmd == "stats") {
      return json::parse(R"({"ok": true, "state": "tracking", "ticks": 1000, "fault": null,
        "latency": {"wake_ns": {"p50": 5000, "p99": 9000, "p999": 12000, "max": 20000,
                                "mean": 5100.0, "count": 1000}},
        "overruns": 0, "missed_periods": 0, "joints": ["joint1", "joint2"], "rho": [0.5, 0.5],
        "log": {"path": "/tmp/log.csv", "rows": 100, "dropped": 0}})");
    }
    if (cmd == "enable") return {{"ok", true}, {"state", "approach"}, {"approach_s", 1.25}};
    if (cmd == "reset") return {{"ok", false}, {"error", "nothing to reset: no fault latched"}};
    if (cmd == "reload") {
      return {{"ok", false},
              {"error", "/etc/ctracc/ctracc.yaml: controller.kp: must be positive definite"}};
    }
    if (cmd == "dump") {
      return json::parse(R"({"ok": true,
        "fault": {"cause": "velocity limit", "joint": 2, "value": 11.0, "limit": 10.0},
        "columns": ["t", "qd1", "q1", "dqd1", "dq1", "tau1", "rho1", "state", "tau_req1"],
        "rows": [[0.5, 0.15, 0.1, 0.0, 0.2, 3.0, 0.25, "tracking", 3.0],
                 [0.501, 0.15, 0.1002, 0.0, 0.2, 3.25, 0.25, "tracking", 3.5]]})");
    }
    return {{"ok", true}, {"command", cmd}, {"state", "disabled"}};
  }
  /// The last command handled. The server thread writes it; the test reads it after the
  /// reply came back over the socket, an order ThreadSanitizer cannot see, hence the lock.
  std::string last_cmd() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return last_cmd_;
  }
  void clear_last_cmd() {
    const std::lock_guard<std::mutex> lock(mutex_);
    last_cmd_.clear();
  }

 private:
  mutable std::mutex mutex_;
  std::string last_cmd_;
};

class ControlClientTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ControlSocketServer::Options o;
    o.path = dir.file("ctracc.sock");
    server = std::make_unique<ControlSocketServer>(daemon, o);
    server->start();
  }
  CtlInvocation invocation(const std::string& command) {
    CtlInvocation i;
    i.command = command;
    i.client.socket_path = server->options().path;
    i.client.timeout_s = 5.0;
    return i;
  }
  struct Run {
    int code;
    std::string out, err;
  };
  Run run(const CtlInvocation& i) {
    std::ostringstream out, err;
    const int code = run_ctl_command(i, out, err);
    return {code, out.str(), err.str()};
  }

  TempDirectory dir;
  FakeDaemon daemon;
  std::unique_ptr<ControlSocketServer> server;
};

TEST_F(ControlClientTest, RequestsOnOneConnection) {
  ControlClient client({server->options().path, 5.0});
  EXPECT_EQ(client.request({{"cmd", "status"}})["state"], "tracking");
  EXPECT_EQ(client.request({{"cmd", "enable"}})["approach_s"], 1.25);
  EXPECT_EQ(client.request({{"cmd", "nonsense"}})["command"], "nonsense");
  EXPECT_EQ(server->stats().connections, 1u);
}

TEST_F(ControlClientTest, StatusIsPrintedAsText) {
  const Run r = run(invocation("status"));
  EXPECT_EQ(r.code, kCtlExitOk);
  EXPECT_EQ(r.err, "");
  EXPECT_THAT(r.out, HasSubstr("state:        tracking\n"));
  EXPECT_THAT(r.out, HasSubstr("wake latency: p50 5.0 us  p99 9.0 us  p99.9 12.0 us  max 20.0 us"))
      << r.out;
  EXPECT_THAT(r.out, HasSubstr("fault:        none\n"));
  EXPECT_EQ(daemon.last_cmd(), "status");
}

TEST_F(ControlClientTest, StatsJsonIsTheReplyObjectAsIs) {
  auto i = invocation("stats");
  i.json = true;
  const Run r = run(i);
  EXPECT_EQ(r.code, kCtlExitOk);
  EXPECT_EQ(daemon.last_cmd(), "stats");
  ASSERT_FALSE(r.out.empty());
  EXPECT_EQ(r.out.back(), '\n');
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << "one line";
  EXPECT_EQ(json::parse(r.out), daemon.handle({{"cmd", "stats"}}));
}

TEST_F(ControlClientTest, CommandRepliesAreOneLine) {
  Run r = run(invocation("enable"));
  EXPECT_EQ(r.code, kCtlExitOk);
  EXPECT_EQ(r.out, "enable: ok, state approach, approach move 1.25 s\n");
  r = run(invocation("estop"));
  EXPECT_EQ(r.out, "estop: ok, state disabled\n");
  EXPECT_EQ(daemon.last_cmd(), "estop");
  r = run(invocation("disable"));
  EXPECT_EQ(r.code, kCtlExitOk);
  EXPECT_EQ(daemon.last_cmd(), "disable");
}

TEST_F(ControlClientTest, ARefusalIsTheErrorOnStderrAndExitCode1) {
  Run r = run(invocation("reload"));
  EXPECT_EQ(r.code, kCtlExitFailed);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err,
            "ctraccctl: reload: /etc/ctracc/ctracc.yaml: controller.kp: must be positive "
            "definite\n");
  auto i = invocation("reset");
  i.json = true;
  r = run(i);
  EXPECT_EQ(r.code, kCtlExitFailed);
  EXPECT_EQ(json::parse(r.out)["ok"], false) << "--json prints the refusal too";
  EXPECT_EQ(r.err, "ctraccctl: reset: nothing to reset: no fault latched\n");
}

TEST_F(ControlClientTest, DumpWritesCsvToStdoutOrAFile) {
  const std::string csv =
      "t,qd1,q1,dqd1,dq1,tau1,rho1,state,tau_req1\n"
      "0.5,0.15,0.1,0,0.2,3,0.25,tracking,3\n"
      "0.501,0.15,0.1002,0,0.2,3.25,0.25,tracking,3.5\n";
  Run r = run(invocation("dump"));
  EXPECT_EQ(r.code, kCtlExitOk);
  EXPECT_EQ(r.out, csv);
  auto i = invocation("dump");
  i.out_file = dir.file("postmortem.csv");
  r = run(i);
  EXPECT_EQ(r.code, kCtlExitOk);
  EXPECT_EQ(test::read_whole_file(i.out_file), csv);
  EXPECT_EQ(r.out,
            "wrote 2 post-mortem records (fault: velocity limit on joint 2: value 11, "
            "limit 10) to " +
                i.out_file + "\n");
  i.out_file = dir.file("missing/postmortem.csv");
  r = run(i);
  EXPECT_EQ(r.code, kCtlExitFailed);
  EXPECT_THAT(r.err, HasSubstr("cannot write " + i.out_file));
}

TEST_F(ControlClientTest, UsageErrors) {
  Run r = run(invocation("bogus"));
  EXPECT_EQ(r.code, kCtlExitUsage);
  EXPECT_EQ(r.err, "ctraccctl: unknown command 'bogus'\n");
  auto i = invocation("status");
  i.out_file = "x.csv";
  EXPECT_EQ(run(i).code, kCtlExitUsage);
}

TEST(ControlClient, NoDaemonIsExitCode3WithOneClearLine) {
  TempDirectory dir;
  CtlInvocation i;
  i.command = "status";
  i.client.socket_path = dir.file("ctracc.sock");
  std::ostringstream out, err;
  EXPECT_EQ(run_ctl_command(i, out, err), kCtlExitNoDaemon);
  EXPECT_EQ(err.str(), "ctraccctl: ctraccd is not running: no control socket at " +
                           i.client.socket_path + "\n");
  EXPECT_EQ(out.str(), "");

  // A stale socket file: nobody listening.
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, i.client.socket_path.c_str(), sizeof address.sun_path - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
  ::close(fd);
  std::ostringstream err2;
  EXPECT_EQ(run_ctl_command(i, out, err2), kCtlExitNoDaemon);
  EXPECT_THAT(err2.str(), HasSubstr("nobody is listening on " + i.client.socket_path))
      << err2.str();
  EXPECT_THROW(ControlClient({i.client.socket_path, 1.0}), ControlConnectError);
}

// A listening socket run by the test itself: the daemon's side misbehaving.
class RawServer {
 public:
  explicit RawServer(const std::string& path) {
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path.c_str(), sizeof address.sun_path - 1);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
    EXPECT_EQ(::listen(fd_, 4), 0);
  }
  ~RawServer() { ::close(fd_); }
  /// Accepts one connection, reads one line, then sends `reply` and closes.
  std::thread serve_once(std::string reply) {
    return std::thread([this, reply] {
      const int c = ::accept(fd_, nullptr, nullptr);
      char buffer[4096];
      std::string got;
      while (got.find('\n') == std::string::npos) {
        const ssize_t n = ::recv(c, buffer, sizeof buffer, 0);
        if (n < 0 && errno == EINTR) continue;  // not the client's doing: read on
        if (n <= 0) break;
        got.append(buffer, static_cast<std::size_t>(n));
      }
      received = got;
      if (!reply.empty()) ::send(c, reply.data(), reply.size(), MSG_NOSIGNAL);
      ::close(c);
    });
  }
  std::string received;

 private:
  int fd_ = -1;
};

TEST(ControlClient, ExchangeFailuresAreControlClientErrors) {
  TempDirectory dir;
  const std::string path = dir.file("ctracc.sock");
  RawServer raw(path);
  {
    std::thread t = raw.serve_once("this is not json\n");
    ControlClient client({path, 5.0});
    EXPECT_THAT(
        [&] {
          client.request({{"cmd", "status"}});
        },
        ::testing::ThrowsMessage<ControlClientError>(HasSubstr("malformed reply")))
        << "accepted a malformed reply";
    t.join();
    EXPECT_EQ(raw.received, "{\"cmd\":\"status\"}\n") << "the request on the wire";
  }
  for (const auto& [reply, expected] : std::vector<std::pair<std::string, std::string>>{
           {"", "closed the connection without a reply"},
           {"{\"ok\": tr", "closed the connection in the middle of a reply"},
           {"[1, 2]\n", "not an object with a boolean \"ok\""},
           {"{\"state\": \"x\"}\n", "not an object with a boolean \"ok\""}}) {
    std::thread t = raw.serve_once(reply);
    ControlClient client({path, 5.0});
    // A ControlClientError, but not the ControlConnectError of an unreachable daemon.
    EXPECT_THAT(
        [&] {
          client.request({{"cmd", "status"}});
        },
        ::testing::Throws<ControlClientError>(::testing::AllOf(
            Not(::testing::WhenDynamicCastTo<const ControlConnectError&>(::testing::_)),
            ::testing::Property("what", &ControlClientError::what, HasSubstr(expected)))))
        << "reply " << ::testing::PrintToString(reply);
    t.join();
  }
}

TEST(ControlClient, ASilentDaemonTimesOut) {
  TempDirectory dir;
  const std::string path = dir.file("ctracc.sock");
  RawServer raw(path);  // listens, never accepts: the kernel completes the connect
  ControlClient client({path, 0.3});
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THAT(
      [&] {
        client.request({{"cmd", "status"}});
      },
      ::testing::ThrowsMessage<ControlClientError>(
          HasSubstr("no reply from ctraccd on " + path + " within 0.3 s")))
      << "no timeout";
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(waited, 0.28);
  EXPECT_LT(waited, 3.0);
  // Through ctraccctl's command: exit code 1.
  CtlInvocation i;
  i.command = "status";
  i.client = {path, 0.2};
  std::ostringstream out, err;
  EXPECT_EQ(run_ctl_command(i, out, err), kCtlExitFailed);
  EXPECT_THAT(err.str(), HasSubstr("ctraccctl: status: no reply"));
}

// The operator's estop gets through while max_clients (16) connections sit idle or hold half a
// request: the old server turned the 17th away and ctraccctl printed "Broken pipe".
TEST_F(ControlClientTest, AnEstopGetsThroughMaxIdleClients) {
  std::vector<std::unique_ptr<test::RawClient>> idle;
  for (int i = 0; i < 16; ++i) {
    idle.push_back(std::make_unique<test::RawClient>(server->options().path));
    ASSERT_TRUE(idle.back()->connected());
    if (i % 2 == 1) {
      ASSERT_TRUE(idle.back()->send_all("{\"cmd\": \"sta"));
    }
  }
  std::this_thread::sleep_for(50ms);  // all accepted
  for (int round = 0; round < 3; ++round) {
    const Run r = run(invocation("estop"));
    EXPECT_EQ(r.code, kCtlExitOk) << r.err;
    EXPECT_EQ(r.err, "");
    EXPECT_EQ(daemon.last_cmd(), "estop");
    daemon.clear_last_cmd();
  }
  // The binary too, as the operator runs it.
  const auto r = test::run_command(kCtl + " --socket " + server->options().path + " estop");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(daemon.last_cmd(), "estop");
  // The first estop made room by closing one idle connection; the later ones took its slot.
  EXPECT_EQ(server->stats().rejected_clients, 1u);
}

// A daemon that closes the connection with an error line before reading the request (as the
// server does to the connection idle the longest): ctraccctl prints that line, not "Broken
// pipe"; with "retry": true it tries again on a new connection, at most 5 times.
TEST(ControlClient, AClosedConnectionsLastWordIsTheAnswer) {
  TempDirectory dir;
  const std::string path = dir.file("ctracc.sock");
  const int listener = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
  ASSERT_EQ(::bind(listener, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
  ASSERT_EQ(::listen(listener, 16), 0);
  std::atomic<int> accepted{0};
  const std::string notice =
      R"({"ok": false, "error": "too many clients (16 connected): this connection, the longest )"
      R"(idle, is closed to make room for a new one; try again", "retry": true})"
      "\n";
  std::thread fake([&] {
    for (int i = 0; i < 6; ++i) {
      const int fd = ::accept(listener, nullptr, nullptr);
      if (fd < 0) return;
      accepted.fetch_add(1);
      [[maybe_unused]] const ssize_t n = ::send(fd, notice.data(), notice.size(), MSG_NOSIGNAL);
      ::close(fd);  // before the request is read: the client's send may fail with EPIPE
    }
  });
  CtlInvocation i;
  i.command = "estop";
  i.client = {path, 5.0};
  std::ostringstream out, err;
  EXPECT_EQ(run_ctl_command(i, out, err), kCtlExitFailed);
  EXPECT_EQ(err.str(),
            "ctraccctl: estop: too many clients (16 connected): this connection, the longest "
            "idle, is closed to make room for a new one; try again\n");
  EXPECT_EQ(accepted.load(), 5) << "retried on new connections, 5 attempts in all";
  ::shutdown(listener, SHUT_RDWR);
  ::close(listener);
  fake.join();
}

// The binary, as a user runs it.

TEST_F(ControlClientTest, TheBinary) {
  const std::string socket = " --socket " + server->options().path;
  auto r = test::run_command(kCtl + socket + " status");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("state:        tracking\n"));
  r = test::run_command(kCtl + socket + " stats --json");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(json::parse(r.out)["ticks"], 1000);
  r = test::run_command(kCtl + socket + " --timeout 2 reload");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.err, HasSubstr("controller.kp: must be positive definite"));
  const std::string csv = dir.file("dump.csv");
  r = test::run_command(kCtl + socket + " dump --out " + csv);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(test::read_whole_file(csv).substr(0, 43),
            "t,qd1,q1,dqd1,dq1,tau1,rho1,state,tau_req1\n");
  for (const char* cmd : {"enable", "disable", "estop"}) {
    r = test::run_command(kCtl + socket + " " + cmd);
    EXPECT_EQ(r.status, 0) << cmd << ": " << r.err;
    EXPECT_EQ(daemon.last_cmd(), cmd);
  }
}

TEST(ControlClient, TheBinaryExitCodes) {
  auto r = test::run_command(kCtl + " --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, HasSubstr("/run/ctracc/ctracc.sock")) << "the default socket";
  for (const char* bad : {"", "bogus", "status extra", "status --out x.csv", "--timeout 0 status",
                          "--socket", "stats --jsn", "--bogus status", "status --bogus"}) {
    r = test::run_command(kCtl + " " + bad);
    EXPECT_EQ(r.status, 2) << "'" << bad << "': " << r.err;
    EXPECT_FALSE(r.err.empty()) << bad;
  }
  // Every placeholder in the help says what is wanted (FILE, SECONDS, ...), not CLI11's types.
  for (const char* sub : {"", "status", "move", "play", "events", "sdo", "dump"}) {
    r = test::run_command(kCtl + " " + sub + " --help");
    EXPECT_EQ(r.status, 0) << sub;
    for (const char* cli11 : {" TEXT", " FLOAT", " UINT", " INT"})
      EXPECT_THAT(r.out, Not(HasSubstr(cli11))) << sub << " --help:\n" << r.out;
  }
  r = test::run_command(kCtl + " move --help");
  EXPECT_THAT(r.out, HasSubstr("--duration SECONDS"));
  EXPECT_THAT(r.out, HasSubstr("--to Q1,Q2,... REQUIRED"));
  // An unknown word is named, with the commands there are (not CLI11's "A subcommand is
  // required").
  const std::string commands =
      "; the commands: status, enable, move, track, play, hold, teach, disable, estop, reset, "
      "reload, stats, dump, events, sdo, subscribe, watch (ctraccctl --help)\n";
  r = test::run_command(kCtl + " bogus");
  EXPECT_EQ(r.err, "ctraccctl: unknown command 'bogus'" + commands);
  r = test::run_command(kCtl);
  EXPECT_EQ(r.err, "ctraccctl: a command is required" + commands);
  r = test::run_command(kCtl + " --bogus status");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err, "ctraccctl: unknown option '--bogus' (ctraccctl --help)\n");
  TempDirectory dir;
  r = test::run_command(kCtl + " --socket " + dir.file("none.sock") + " status");
  EXPECT_EQ(r.status, 3);
  EXPECT_EQ(r.err, "ctraccctl: ctraccd is not running: no control socket at " +
                       dir.file("none.sock") + "\n");
  EXPECT_EQ(r.out, "");
}

}  // namespace
}  // namespace ctracc::app
