// ControlSocketServer against a fake ControlHandler, driven by raw socket clients that behave and
// misbehave: many at once, pipelined, byte by byte, malformed, oversized, silent, vanishing.

#include "ctracc/app/control_socket_server.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ctracc/app/control_client.hpp"
#include "socket_test_support.hpp"

namespace ctracc::app {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

using nlohmann::json;
using test::RawClient;
using test::TempDirectory;
using namespace std::chrono_literals;

/// Echoes the request; a few commands misbehave on purpose.
class FakeHandler : public ControlHandler {
 public:
  json handle(const json& request) noexcept override {
    calls.fetch_add(1);
    const std::string cmd = request.at("cmd").get<std::string>();
    {
      std::lock_guard lock(mutex);
      commands.push_back(cmd);
    }
    if (cmd == "no_ok") return json{{"state", "tracking"}};
    if (cmd == "array") return json::array({1, 2});
    if (cmd == "big") return json{{"ok", true}, {"blob", std::string(1 << 20, 'x')}};
    if (cmd == "bad_utf8")
      return json{{"ok", true},
                  {"text", std::string("a\xff"
                                       "b")}};
    if (cmd == "fail") return json{{"ok", false}, {"error", "refused on purpose"}};
    if (cmd == "subscribe") {
      return json{{"ok", true},
                  {"subscribed", true},
                  {"interval_s", request.value("interval_s", 0.05)},
                  {"events", true},
                  {"after", 7}};
    }
    return json{{"ok", true}, {"echo", request}};
  }
  // Each push: its number, the cursor's event position (then advanced by 2) and skips.
  std::string subscription_lines(SubscriptionCursor& cursor) noexcept override {
    const int n = pushes.fetch_add(1) + 1;
    const std::string line = json{{"push", n},
                                  {"after", cursor.after_event},
                                  {"skipped", cursor.skipped},
                                  {"blob", std::string(push_bytes, 'x')}}
                                 .dump() +
                             "\n";
    cursor.after_event += 2;
    return line;
  }
  std::atomic<int> pushes{0};
  std::size_t push_bytes = 0;
  std::atomic<int> calls{0};
  std::mutex mutex;
  std::vector<std::string> commands;
};

class ControlSocketServerTest : public ::testing::Test {
 protected:
  ControlSocketServer::Options options(mode_t mode = 0660) {
    ControlSocketServer::Options o;
    o.path = dir.file("ctracc.sock");
    o.mode = mode;
    return o;
  }
  TempDirectory dir;
  FakeHandler handler;
};

json reply_of(RawClient& client, const std::string& request) {
  EXPECT_TRUE(client.send_all(request));
  const auto line = client.read_line();
  EXPECT_TRUE(line.has_value()) << "no reply to " << request;
  return line ? json::parse(*line) : json();
}

TEST_F(ControlSocketServerTest, AnswersOneRequestPerLine) {
  ControlSocketServer server(handler, options());
  server.start();
  EXPECT_TRUE(server.running());
  RawClient client(server.options().path);
  ASSERT_TRUE(client.connected());
  // The handler gets the request with the peer's credentials as the kernel has them.
  const json peer = {{"uid", ::getuid()}, {"pid", ::getpid()}};
  const json reply = reply_of(client, "{\"cmd\": \"status\"}\n");
  EXPECT_EQ(reply, json({{"ok", true}, {"echo", {{"cmd", "status"}, {"peer", peer}}}}));
  // The same connection takes further requests; CR LF line ends are accepted; a peer the
  // client claims is replaced by the real one.
  EXPECT_EQ(
      reply_of(client, "{\"cmd\":\"enable\",\"x\":1,\"peer\":{\"uid\":0,\"pid\":1}}\r\n")["echo"],
      json({{"cmd", "enable"}, {"x", 1}, {"peer", peer}}));
  EXPECT_EQ(handler.calls.load(), 2);
  EXPECT_EQ(server.stats().requests, 2u);
  EXPECT_EQ(server.stats().connections, 1u);
}

TEST_F(ControlSocketServerTest, MalformedRequestsGetAnErrorAndTheConnectionStays) {
  ControlSocketServer server(handler, options());
  server.start();
  RawClient client(server.options().path);
  ASSERT_TRUE(client.connected());
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"status\n", "request is not JSON"},
      {"{\"cmd\": \"status\"\n", "request is not JSON"},
      {"\n", "request is not JSON"},
      {"[\"status\"]\n", "not a JSON object but array"},
      {"42\n", "not a JSON object but number"},
      {"\"status\"\n", "not a JSON object but string"},
      {"{}\n", "request has no \"cmd\""},
      {"{\"command\": \"status\"}\n", "request has no \"cmd\""},
      {"{\"cmd\": 3}\n", "\"cmd\" is not a string"},
      {"{\"cmd\": \"a\xff\"}\n", "request is not JSON"},  // invalid UTF-8
      // Valid JSON text, but beyond double: malformed, not an internal error (a fuzz finding).
      {"{\"cmd\": \"status\", \"n\": 1e400}\n",
       "request is not JSON: number overflow parsing '1e400'"},
  };
  for (const auto& [request, expected] : cases) {
    const json reply = reply_of(client, request);
    EXPECT_EQ(reply["ok"], false) << request;
    EXPECT_THAT(reply["error"].get<std::string>(), HasSubstr(expected))
        << request << " -> " << reply.dump();
  }
  EXPECT_EQ(handler.calls.load(), 0);
  EXPECT_EQ(server.stats().malformed, cases.size());
  EXPECT_EQ(reply_of(client, "{\"cmd\": \"status\"}\n")["ok"], true);
}

TEST_F(ControlSocketServerTest, ARequestSplitAcrossWritesAndPipelinedRequests) {
  ControlSocketServer server(handler, options());
  server.start();
  RawClient client(server.options().path);
  ASSERT_TRUE(client.connected());
  const std::string request = "{\"cmd\": \"status\", \"n\": 1}\n";
  for (char byte : request) {
    ASSERT_TRUE(client.send_all(std::string(1, byte)));
    std::this_thread::sleep_for(2ms);
  }
  auto line = client.read_line();
  ASSERT_TRUE(line);
  EXPECT_EQ(json::parse(*line)["echo"]["n"], 1);

  // Three requests in one write, the third split with the next write.
  ASSERT_TRUE(
      client.send_all("{\"cmd\":\"a\",\"n\":2}\n{\"cmd\":\"b\",\"n\":3}\n{\"cmd\":\"c\",\"n\""));
  ASSERT_TRUE(client.send_all(":4}\n"));
  for (int n = 2; n <= 4; ++n) {
    line = client.read_line();
    ASSERT_TRUE(line);
    EXPECT_EQ(json::parse(*line)["echo"]["n"], n);
  }
  EXPECT_FALSE(client.read_line(100ms)) << "one reply per request";
}

TEST_F(ControlSocketServerTest, ManyClientsAtOnceEachGetTheirOwnRepliesInOrder) {
  auto o = options();
  o.max_clients = 12;
  ControlSocketServer server(handler, o);
  server.start();
  constexpr int kClients = 12;
  constexpr int kRequests = 40;
  std::atomic<int> good{0};
  std::vector<std::thread> threads;
  for (int c = 0; c < kClients; ++c) {
    threads.emplace_back([&, c] {
      RawClient client(o.path);
      if (!client.connected()) return;
      // Half of the clients pipeline all their requests, the other half ping-pong.
      if (c % 2 == 0) {
        std::string all;
        for (int r = 0; r < kRequests; ++r) {
          all += json{{"cmd", "status"}, {"client", c}, {"seq", r}}.dump() + "\n";
        }
        if (!client.send_all(all)) return;
      }
      for (int r = 0; r < kRequests; ++r) {
        if (c % 2 == 1) {
          if (!client.send_all(json{{"cmd", "status"}, {"client", c}, {"seq", r}}.dump() + "\n")) {
            return;
          }
        }
        const auto line = client.read_line();
        if (!line) return;
        const json reply = json::parse(*line);
        if (reply["echo"]["client"] == c && reply["echo"]["seq"] == r) good.fetch_add(1);
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(good.load(), kClients * kRequests);
  EXPECT_EQ(handler.calls.load(), kClients * kRequests);
  EXPECT_EQ(server.stats().connections, static_cast<std::uint64_t>(kClients));
}

// At the limit a new client is let in and the connection idle the longest is closed to make
// room, told why (the old server turned the newcomer away: 16 idle clients locked the operator
// out).
TEST_F(ControlSocketServerTest, AtTheLimitTheLongestIdleConnectionMakesRoom) {
  auto o = options();
  o.max_clients = 2;
  ControlSocketServer server(handler, o);
  server.start();
  RawClient a(o.path), b(o.path);
  ASSERT_TRUE(a.connected() && b.connected());
  EXPECT_EQ(reply_of(a, "{\"cmd\":\"status\"}\n")["ok"], true);
  EXPECT_EQ(reply_of(b, "{\"cmd\":\"status\"}\n")["ok"], true);  // a is now the longest idle
  RawClient c(o.path);
  ASSERT_TRUE(c.connected());
  EXPECT_EQ(reply_of(c, "{\"cmd\":\"estop\"}\n")["echo"]["cmd"], "estop");
  const auto line = a.read_line();
  ASSERT_TRUE(line);
  EXPECT_EQ(json::parse(*line),
            json::parse(R"({"ok": false, "error": "too many clients (2 connected): this )"
                        R"(connection, the longest idle, is closed to make room for a new one; )"
                        R"(try again", "retry": true})"));
  EXPECT_TRUE(a.wait_eof());
  EXPECT_EQ(server.stats().rejected_clients, 1u);
  // b is answered again, so c is now the longest idle: the next newcomer makes c go.
  EXPECT_EQ(reply_of(b, "{\"cmd\":\"status\"}\n")["ok"], true);
  RawClient d(o.path);
  EXPECT_EQ(reply_of(d, "{\"cmd\":\"status\"}\n")["ok"], true);
  EXPECT_TRUE(c.wait_eof());
  EXPECT_EQ(reply_of(b, "{\"cmd\":\"status\"}\n")["ok"], true);
}

// A request that already arrived on the connection chosen to make room is answered before it
// is closed: a client at the limit never loses an executed request's reply nor has one dropped.
TEST_F(ControlSocketServerTest, TheRequestOfAConnectionClosedToMakeRoomIsAnsweredFirst) {
  auto o = options();
  o.max_clients = 1;
  ControlSocketServer server(handler, o);
  server.start();
  for (int round = 0; round < 50; ++round) {
    RawClient first(o.path);
    ASSERT_TRUE(first.send_all("{\"cmd\":\"estop\",\"n\":" + std::to_string(round) + "}\n"));
    RawClient second(o.path);  // may arrive before the server read first's request
    ASSERT_TRUE(second.send_all("{\"cmd\":\"status\"}\n"));
    const auto reply = first.read_line();
    ASSERT_TRUE(reply) << round;
    EXPECT_EQ(json::parse(*reply)["echo"]["n"], round) << *reply;
    const auto other = second.read_line();
    ASSERT_TRUE(other);
    EXPECT_EQ(json::parse(*other)["ok"], true);
  }
}

// Quick clients (connect, one request, close) in a loop: a connection that closed is reaped in
// the same poll round, before new ones are accepted. The old server reaped it a round late and
// refused about half the requests of 12 such clients with "too many clients".
TEST_F(ControlSocketServerTest, QuickClientsAreAllAnswered) {
  ControlSocketServer server(handler, options());  // max_clients 16
  server.start();
  constexpr int kClients = 12;
  constexpr int kRequests = 200;
  std::atomic<int> answered{0}, refused{0};
  std::vector<std::thread> threads;
  for (int c = 0; c < kClients; ++c) {
    threads.emplace_back([&, c] {
      for (int r = 0; r < kRequests; ++r) {
        RawClient client(server.options().path);
        if (!client.send_all(json{{"cmd", "status"}, {"c", c}, {"r", r}}.dump() + "\n")) {
          refused.fetch_add(1);
          continue;
        }
        const auto line = client.read_line();
        const json reply = line ? json::parse(*line, nullptr, false) : json();
        if (reply.is_object() && reply.value("ok", false) && reply["echo"]["c"] == c &&
            reply["echo"]["r"] == r) {
          answered.fetch_add(1);
        } else {
          refused.fetch_add(1);
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(answered.load(), kClients * kRequests);
  EXPECT_EQ(refused.load(), 0);
  EXPECT_EQ(server.stats().rejected_clients, 0u);
}

TEST_F(ControlSocketServerTest, AClientVanishingMidLineIsForgottenAndOthersAreServed) {
  ControlSocketServer server(handler, options());
  server.start();
  {
    RawClient quitter(server.options().path);
    ASSERT_TRUE(quitter.send_all("{\"cmd\": \"sta"));
  }  // closed mid-line
  {
    // Half-closed after a complete request and a partial one: the complete one is answered.
    RawClient half(server.options().path);
    ASSERT_TRUE(half.send_all("{\"cmd\": \"first\"}\n{\"cmd\": \"sec"));
    half.shutdown_write();
    const auto line = half.read_line();
    ASSERT_TRUE(line);
    EXPECT_EQ(json::parse(*line)["echo"]["cmd"], "first");
    EXPECT_TRUE(half.wait_eof());
  }
  RawClient other(server.options().path);
  EXPECT_EQ(reply_of(other, "{\"cmd\":\"status\"}\n")["ok"], true);
  std::lock_guard lock(handler.mutex);
  EXPECT_EQ(handler.commands, (std::vector<std::string>{"first", "status"}));
}

TEST_F(ControlSocketServerTest, ALineOverTheLimitIsRefusedAndTheClientDisconnected) {
  auto o = options();
  o.max_line_bytes = 1024;
  ControlSocketServer server(handler, o);
  server.start();
  {
    // No newline at all: refused as soon as the limit is passed.
    RawClient client(o.path);
    ASSERT_TRUE(client.send_all(std::string(3000, ' ')));
    const auto line = client.read_line();
    ASSERT_TRUE(line);
    EXPECT_EQ(json::parse(*line)["error"], "request line longer than 1024 bytes");
    EXPECT_TRUE(client.wait_eof());
  }
  {
    // A complete line of 1025 bytes is refused; exactly 1024 bytes are accepted.
    const std::string head = "{\"cmd\":\"status\",\"pad\":\"";
    const std::string exact = head + std::string(1024 - head.size() - 2, 'p') + "\"}";
    ASSERT_EQ(exact.size(), 1024u);
    RawClient client(o.path);
    EXPECT_EQ(reply_of(client, exact + "\n")["ok"], true);
    const std::string over = head + std::string(1025 - head.size() - 2, 'p') + "\"}";
    EXPECT_EQ(reply_of(client, over + "\n")["ok"], false);
    EXPECT_TRUE(client.wait_eof());
  }
  EXPECT_EQ(server.stats().oversized, 2u);
  EXPECT_EQ(handler.calls.load(), 1);
  RawClient after(o.path);
  EXPECT_EQ(reply_of(after, "{\"cmd\":\"status\"}\n")["ok"], true);
}

TEST_F(ControlSocketServerTest, TheDefaultLimitIs64KiB) {
  ControlSocketServer server(handler, options());
  server.start();
  RawClient client(server.options().path);
  const std::string head = "{\"cmd\":\"status\",\"pad\":\"";
  const std::string fits = head + std::string(65536 - head.size() - 2, 'p') + "\"}";
  ASSERT_EQ(fits.size(), 65536u);
  EXPECT_EQ(reply_of(client, fits + "\n")["ok"], true);
  ASSERT_TRUE(client.send_all(std::string(70000, 'p')));
  const auto line = client.read_line();
  ASSERT_TRUE(line);
  EXPECT_EQ(json::parse(*line)["error"], "request line longer than 65536 bytes");
}

TEST_F(ControlSocketServerTest, AClientThatNeverFinishesALineTimesOut) {
  auto o = options();
  o.idle_timeout_s = 0.3;
  ControlSocketServer server(handler, o);
  server.start();
  RawClient silent(o.path);
  RawClient dribbler(o.path);
  const auto start = std::chrono::steady_clock::now();
  // The dribbler sends a byte every 50 ms but never a newline: bytes are no progress.
  std::thread drip([&] {
    for (int i = 0; i < 20; ++i) {
      if (!dribbler.send_all(" ")) return;
      std::this_thread::sleep_for(50ms);
    }
  });
  const auto line = silent.read_line(3s);
  ASSERT_TRUE(line);
  EXPECT_THAT(json::parse(*line)["error"].get<std::string>(), HasSubstr("idle timeout"));
  EXPECT_TRUE(silent.wait_eof());
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(waited_s, 0.25);
  EXPECT_LT(waited_s, 2.0);
  EXPECT_TRUE(dribbler.wait_eof(3s));
  drip.join();
  EXPECT_EQ(server.stats().timeouts, 2u);
  // A client that keeps sending requests is not idle.
  RawClient busy(o.path);
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(reply_of(busy, "{\"cmd\":\"status\"}\n")["ok"], true);
    std::this_thread::sleep_for(100ms);
  }
}

TEST_F(ControlSocketServerTest, ALargeReplyReachesASlowReaderWhole) {
  ControlSocketServer server(handler, options());
  server.start();
  RawClient slow(server.options().path);
  ASSERT_TRUE(slow.send_all("{\"cmd\":\"big\"}\n"));
  std::this_thread::sleep_for(200ms);  // the server's send buffer fills; it waits for us
  RawClient other(server.options().path);
  EXPECT_EQ(reply_of(other, "{\"cmd\":\"status\"}\n")["ok"], true) << "not blocked by the slow one";
  const auto line = slow.read_line(10s);
  ASSERT_TRUE(line);
  EXPECT_EQ(json::parse(*line)["blob"].get<std::string>().size(), std::size_t{1} << 20);
}

TEST_F(ControlSocketServerTest, AClientThatDoesNotReadIsEventuallyDropped) {
  auto o = options();
  o.idle_timeout_s = 0.5;
  ControlSocketServer server(handler, o);
  server.start();
  RawClient hog(o.path);
  // Ask for 1 MiB replies without ever reading: the server holds one reply, not all of them.
  std::thread writer([&] {
    for (int i = 0; i < 64; ++i) {
      if (!hog.send_all("{\"cmd\":\"big\"}\n")) return;
    }
  });
  std::this_thread::sleep_for(1500ms);
  EXPECT_LE(handler.calls.load(), 8) << "replies are produced only as fast as they are read";
  EXPECT_GE(server.stats().timeouts, 1u);
  writer.join();  // its sends fail once the server has closed the connection
  hog.close();
  RawClient other(o.path);
  EXPECT_EQ(reply_of(other, "{\"cmd\":\"status\"}\n")["ok"], true);
}

// A subscription: after the reply, a push every interval with the cursor the handler advanced;
// requests on the same connection are still answered; a subscriber that stops reading gets
// its pushes skipped (counted), never queued, and then its idle timeout.
TEST_F(ControlSocketServerTest, ASubscriptionPushesEveryIntervalAndSkipsWhileUnread) {
  auto o = options();
  o.idle_timeout_s = 1.0;
  ControlSocketServer server(handler, o);
  server.start();
  RawClient client(o.path);
  const json reply = reply_of(client, "{\"cmd\":\"subscribe\",\"interval_s\":0.05}\n");
  EXPECT_EQ(reply["subscribed"], true);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<json> pushes;
  while (pushes.size() < 6) {
    const auto line = client.read_line();
    ASSERT_TRUE(line.has_value());
    pushes.push_back(json::parse(*line));
  }
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (std::size_t k = 0; k < pushes.size(); ++k) {
    EXPECT_EQ(pushes[k]["push"], k + 1);
    EXPECT_EQ(pushes[k]["after"], 7 + 2 * k);  // from the reply's "after", as advanced
    EXPECT_EQ(pushes[k]["skipped"], 0);
  }
  // Six pushes at 50 ms: the first 50 ms after the reply, the sixth after 300 ms.
  EXPECT_GE(took, 0.25);
  EXPECT_LT(took, 2.0);
  // A request between pushes is answered on the same connection.
  ASSERT_TRUE(client.send_all("{\"cmd\":\"status\"}\n"));
  bool answered = false;
  for (int k = 0; k < 20 && !answered; ++k) {
    const auto line = client.read_line();
    ASSERT_TRUE(line.has_value());
    answered = json::parse(*line).contains("ok");
  }
  EXPECT_TRUE(answered);

  // A subscriber that never reads, with pushes of 256 KiB: the socket buffer fills, then the
  // pushes are skipped (counted by the cursor) and the connection times out; no memory grows.
  handler.push_bytes = 256 * 1024;
  RawClient hog(o.path);
  ASSERT_TRUE(hog.send_all("{\"cmd\":\"subscribe\",\"interval_s\":0.01}\n"));
  const int before = handler.pushes.load();
  std::this_thread::sleep_for(1500ms);
  EXPECT_GE(server.stats().timeouts, 1u);
  const int pushed = handler.pushes.load() - before;
  EXPECT_LT(pushed, 50) << "pushes are made only as fast as they are read";  // 150 intervals
}

TEST_F(ControlSocketServerTest, HandlerRepliesAreCheckedAndSerialisedSafely) {
  ControlSocketServer server(handler, options());
  server.start();
  RawClient client(server.options().path);
  json reply = reply_of(client, "{\"cmd\":\"no_ok\"}\n");
  EXPECT_EQ(reply["ok"], false);
  EXPECT_THAT(reply["error"].get<std::string>(), HasSubstr("no boolean \"ok\""));
  EXPECT_EQ(reply_of(client, "{\"cmd\":\"array\"}\n")["ok"], false);
  reply = reply_of(client, "{\"cmd\":\"bad_utf8\"}\n");
  EXPECT_EQ(reply["text"],
            "a\xEF\xBF\xBD"
            "b");  // U+FFFD replaces the invalid byte
  reply = reply_of(client, "{\"cmd\":\"fail\"}\n");
  EXPECT_EQ(reply, json::parse(R"({"ok": false, "error": "refused on purpose"})"));
}

TEST_F(ControlSocketServerTest, TheSocketFileHasTheConfiguredMode) {
  for (const mode_t mode : {mode_t{0660}, mode_t{0600}, mode_t{0666}}) {
    for (const mode_t mask : {mode_t{0}, mode_t{077}}) {
      const mode_t old_mask = ::umask(mask);
      ControlSocketServer server(handler, options(mode));
      server.start();
      ::umask(old_mask);
      EXPECT_TRUE(test::is_socket(server.options().path));
      EXPECT_EQ(test::file_mode(server.options().path), mode) << std::oct << mode << " " << mask;
      server.stop();
    }
  }
}

TEST_F(ControlSocketServerTest, StopJoinsAndRemovesTheSocketFile) {
  ControlSocketServer server(handler, options());
  server.start();
  RawClient client(server.options().path);  // an open connection does not delay stop()
  ASSERT_TRUE(client.send_all("{\"cmd\": \"sta"));
  server.stop();
  EXPECT_FALSE(server.running());
  EXPECT_FALSE(std::filesystem::exists(server.options().path));
  EXPECT_TRUE(client.wait_eof());
  server.stop();   // twice is fine
  server.start();  // and it can start again
  RawClient again(server.options().path);
  EXPECT_EQ(reply_of(again, "{\"cmd\":\"status\"}\n")["ok"], true);
}

TEST_F(ControlSocketServerTest, StopLeavesASocketFileThatIsNoLongerOurs) {
  ControlSocketServer server(handler, options());
  server.start();
  const std::string path = server.options().path;
  ASSERT_EQ(::unlink(path.c_str()), 0);
  { std::ofstream(path) << "someone else's\n"; }
  server.stop();
  EXPECT_TRUE(std::filesystem::exists(path));
}

// A socket file bound by a process that is gone (nobody listening).
void make_stale_socket(const std::string& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address), 0);
  ::close(fd);
  ASSERT_TRUE(test::is_socket(path));
}

TEST_F(ControlSocketServerTest, AStaleSocketFileIsReplaced) {
  const auto o = options();
  make_stale_socket(o.path);
  ControlSocketServer server(handler, o);
  ASSERT_NO_THROW(server.start());
  RawClient client(o.path);
  EXPECT_EQ(reply_of(client, "{\"cmd\":\"status\"}\n")["ok"], true);
}

TEST_F(ControlSocketServerTest, ALiveSocketIsRefusedAndKeepsWorking) {
  ControlSocketServer first(handler, options());
  first.start();
  FakeHandler other_handler;
  ControlSocketServer second(other_handler, options());
  EXPECT_THAT([&] { second.start(); },
              ::testing::ThrowsMessage<ControlSocketError>(::testing::AllOf(
                  HasSubstr("another process is listening"), HasSubstr(options().path))))
      << "a second server took over a live socket";
  EXPECT_FALSE(second.running());
  second.stop();  // must not remove the first server's socket
  RawClient client(options().path);
  EXPECT_EQ(reply_of(client, "{\"cmd\":\"status\"}\n")["ok"], true);
  EXPECT_EQ(handler.calls.load(), 1);
  EXPECT_EQ(other_handler.calls.load(), 0);
}

void expect_start_error(ControlHandler& handler, const ControlSocketServer::Options& o,
                        const std::string& expected) {
  ControlSocketServer server(handler, o);
  EXPECT_THAT([&] { server.start(); },
              ::testing::ThrowsMessage<ControlSocketError>(HasSubstr(expected)))
      << "started at " << o.path;
}

TEST_F(ControlSocketServerTest, BadPathsAreRefusedWithTheReason) {
  auto o = options();
  { std::ofstream(o.path) << "not a socket\n"; }
  expect_start_error(handler, o, "exists and is not a socket");
  EXPECT_TRUE(std::filesystem::is_regular_file(o.path)) << "an unrelated file is never removed";

  o.path = dir.file("missing/ctracc.sock");
  expect_start_error(handler, o, "its directory does not exist");

  o.path = dir.path() + "/" + std::string(120, 'x') + ".sock";
  expect_start_error(handler, o, "longer than 107 bytes");

  o.path.clear();
  expect_start_error(handler, o, "the path is empty");

  o = options();
  o.idle_timeout_s = 0.0;
  expect_start_error(handler, o, "idle_timeout_s");
}

TEST_F(ControlSocketServerTest, RandomBytesFromManyClientsNeverStopTheServer) {
  auto o = options();
  o.max_line_bytes = 512;
  ControlSocketServer server(handler, o);
  server.start();
  std::vector<std::thread> threads;
  std::atomic<int> replies{0};
  std::atomic<int> bad_lines{0};
  for (int c = 0; c < 6; ++c) {
    threads.emplace_back([&, c] {
      std::mt19937 rng(static_cast<unsigned>(c));
      for (int round = 0; round < 20; ++round) {
        RawClient client(o.path);
        std::string bytes;
        const int n = static_cast<int>(rng() % 600);
        for (int i = 0; i < n; ++i) bytes += static_cast<char>(rng() % 8 == 0 ? '\n' : rng() % 256);
        client.send_all(bytes);
        if (round % 3 == 0) continue;  // gone without reading
        client.shutdown_write();
        while (const auto line = client.read_line(2s)) {
          const json reply = json::parse(*line, nullptr, false);
          (reply.is_object() && reply.contains("ok") ? replies : bad_lines).fetch_add(1);
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_GT(replies.load(), 0);
  EXPECT_EQ(bad_lines.load(), 0) << "every reply line is a JSON object with \"ok\"";
  RawClient after(o.path);
  EXPECT_EQ(reply_of(after, "{\"cmd\":\"status\"}\n")["ok"], true);
}

// The attack: for 3 s, 8 threads open connections that sit idle, send random bytes, lines over
// the limit, half a request, or ask for a 1 MiB reply and close mid-reply, holding up to 4
// connections each (twice max_clients in all). Meanwhile the operator sends estop in a loop,
// through ControlClient with its retry: every estop is answered, at once.
TEST_F(ControlSocketServerTest, AnEstopIsAlwaysAnsweredUnderAttack) {
  auto o = options();
  o.max_line_bytes = 4096;
  ControlSocketServer server(handler, o);
  server.start();
  std::atomic<bool> attacking{true};
  std::atomic<int> attacks{0};
  std::vector<std::thread> attackers;
  for (int a = 0; a < 8; ++a) {
    attackers.emplace_back([&, a] {
      std::mt19937 rng(static_cast<unsigned>(1000 + a));
      std::vector<std::unique_ptr<RawClient>> held;
      while (attacking.load()) {
        auto client = std::make_unique<RawClient>(o.path);
        attacks.fetch_add(1);
        switch (rng() % 5) {
          case 0:
            break;  // idle
          case 1: {
            std::string bytes(rng() % 2000, '\0');
            for (char& c : bytes) c = static_cast<char>(rng() % 256);
            client->send_all(bytes);
            break;
          }
          case 2:
            client->send_all(std::string(8000 + rng() % 8000, 'x'));  // over the line limit
            break;
          case 3:
            client->send_all("{\"cmd\": \"sta");  // half a request
            break;
          default:
            client->send_all("{\"cmd\":\"big\"}\n");  // then closed without reading
            client->close();
        }
        held.push_back(std::move(client));
        if (held.size() > 4) held.erase(held.begin() + static_cast<long>(rng() % held.size()));
        std::this_thread::sleep_for(std::chrono::microseconds(rng() % 2000));
      }
    });
  }
  int estops = 0, answered = 0;
  double slowest_s = 0.0;
  // At least 3 s of attack and at least 11 estops (under the sanitizers on a loaded machine an
  // estop can take half a second: a count within a fixed time would measure the machine).
  const auto end = std::chrono::steady_clock::now() + 3s;
  const auto give_up = std::chrono::steady_clock::now() + 60s;
  while ((std::chrono::steady_clock::now() < end || estops <= 10) &&
         std::chrono::steady_clock::now() < give_up) {
    CtlInvocation estop;
    estop.command = "estop";
    estop.client.socket_path = o.path;
    estop.client.timeout_s = 5.0;
    std::ostringstream out, err;
    const auto start = std::chrono::steady_clock::now();
    const int code = run_ctl_command(estop, out, err);
    slowest_s = std::max(
        slowest_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    ++estops;
    if (code == kCtlExitOk) {
      ++answered;
    } else {
      ADD_FAILURE() << "estop " << estops << ": exit " << code << ": " << err.str();
    }
    std::this_thread::sleep_for(10ms);
  }
  attacking = false;
  for (auto& t : attackers) t.join();
  EXPECT_GT(estops, 10);
  EXPECT_EQ(answered, estops);
  EXPECT_LT(slowest_s, 3.0);  // typically 0.25 s on a loaded 2-core machine
  EXPECT_GT(attacks.load(), 4 * 16) << "more attacking connections than slots";
  std::cout << estops << " estops answered under " << attacks.load()
            << " attacking connections; slowest " << slowest_s << " s\n";
  RawClient after(o.path);
  EXPECT_EQ(reply_of(after, "{\"cmd\":\"status\"}\n")["ok"], true);
}

TEST(ControlReplyLine, ParsesAndValidatesWithoutASocket) {
  FakeHandler handler;
  bool malformed = false;
  EXPECT_EQ(json::parse(control_reply_line(handler, "{\"cmd\":\"x\"}", malformed)),
            json::parse(R"({"ok":true,"echo":{"cmd":"x"}})"));
  EXPECT_FALSE(malformed);
  const std::string error = control_reply_line(handler, "nonsense", malformed);
  EXPECT_TRUE(malformed);
  EXPECT_THAT(error, Not(HasSubstr("\n")));
  EXPECT_EQ(json::parse(error)["ok"], false);
}

}  // namespace
}  // namespace ctracc::app
