// StreamClient against a fake daemon (a real SOCK_SEQPACKET listening socket in a temporary
// directory, served by a thread that speaks docs/STREAMING.md through stream_protocol), and the
// motion of the ctracc-stream-circle example (circle_motion.hpp).

#include "ctracc/client/stream_client.hpp"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "circle_motion.hpp"
#include "ctracc/client/stream_protocol.hpp"

namespace ctracc::client {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;

/// A fresh directory under the test temp dir, removed with its contents at the end.
class TempDirectory {
 public:
  TempDirectory() {
    std::string pattern = ::testing::TempDir() + "ctracc_client_XXXXXX";
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDirectory() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDirectory(const TempDirectory&) = delete;
  TempDirectory& operator=(const TempDirectory&) = delete;
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

/// What the fake daemon does with a connection.
enum class Behaviour {
  kServe,              ///< `waiting`, then `active` (q = qd = the setpoint) for each; `refused`
                       ///< for end
  kRefuse,             ///< `refused` ("another client owns the stream"), then closes
  kCloseAfterWaiting,  ///< `waiting`, then closes
  kSilent,             ///< `waiting`, then reads setpoints and never answers
  kGarbage,            ///< `waiting`, then answers a setpoint with a setpoint (wrong magic)
  kOversized,          ///< `waiting`, then answers with a 70 000-byte datagram
};

constexpr const char* kOwnedReason = "another client owns the stream";
constexpr const char* kEndedReason = "the client ended the stream";

/// One SEQPACKET listener and the thread that serves its connections, one after the other.
class FakeDaemon {
 public:
  FakeDaemon(std::string path, Behaviour behaviour)
      : path_(std::move(path)), behaviour_(behaviour) {
    listen_fd_ = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (listen_fd_ < 0) throw std::runtime_error("socket failed");
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path_.c_str(), sizeof(address.sun_path) - 1);
    if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0 ||
        ::listen(listen_fd_, 4) != 0)
      throw std::runtime_error(std::string("bind/listen: ") + std::strerror(errno));
    if (::pipe2(stop_, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
    thread_ = std::thread([this] { serve(); });
  }
  ~FakeDaemon() {
    const char byte = 1;
    [[maybe_unused]] const ssize_t ignored = ::write(stop_[1], &byte, 1);
    thread_.join();
    ::close(listen_fd_);
    ::close(stop_[0]);
    ::close(stop_[1]);
  }
  FakeDaemon(const FakeDaemon&) = delete;
  FakeDaemon& operator=(const FakeDaemon&) = delete;

  /// The arm the `waiting` message reports: measured q, and the reference qd it holds, off q by
  /// a holding error (as the daemon's would be under gravity).
  static StateMessage waiting() {
    StateMessage s;
    s.status = StreamStatus::kWaiting;
    s.state = ArmState::kHolding;
    s.tick = 42;
    s.loop_time_s = 0.042;
    s.q = {0.1, -0.2, 0.3};
    s.dq = {0.0, 0.0, 0.0};
    s.tau = {1.0, 2.0, 3.0};
    s.qd = {0.1004, -0.2002, 0.2997};
    return s;
  }

  std::vector<Setpoint> received() const {
    std::lock_guard lock(mutex_);
    return received_;
  }
  /// decode()'s reasons for what the client sent that is not a setpoint (none, in every test).
  std::vector<std::string> invalid() const {
    std::lock_guard lock(mutex_);
    return invalid_;
  }

 private:
  // Waits for `fd` to be readable; false when the test stops the daemon first.
  bool wait_readable(int fd) const {
    std::array<pollfd, 2> fds{pollfd{fd, POLLIN, 0}, pollfd{stop_[0], POLLIN, 0}};
    while (true) {
      const int ready = ::poll(fds.data(), fds.size(), -1);
      if (ready < 0 && errno == EINTR) continue;
      if (ready < 0 || (fds[1].revents & POLLIN) != 0) return false;
      if (fds[0].revents != 0) return true;
    }
  }

  static void send_bytes(int fd, const std::vector<std::uint8_t>& bytes) {
    ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
  }

  static void send_state(int fd, const StateMessage& state) {
    std::vector<std::uint8_t> bytes;
    encode(state, bytes);
    send_bytes(fd, bytes);
  }

  void serve() {
    while (wait_readable(listen_fd_)) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
      if (fd < 0) continue;
      serve_connection(fd);
      ::close(fd);
    }
  }

  void serve_connection(int fd) {
    StateMessage state = waiting();
    if (behaviour_ == Behaviour::kRefuse) {
      state.status = StreamStatus::kRefused;
      state.state = ArmState::kStreaming;
      state.reason = kOwnedReason;
      send_state(fd, state);
      return;
    }
    send_state(fd, state);
    if (behaviour_ == Behaviour::kCloseAfterWaiting) return;
    std::vector<std::uint8_t> buffer(65536);
    while (wait_readable(fd)) {
      const ssize_t n = ::recv(fd, buffer.data(), buffer.size(), 0);
      if (n <= 0) return;  // the client closed
      Setpoint setpoint;
      const std::string why = decode(
          std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)), setpoint);
      {
        std::lock_guard lock(mutex_);
        if (!why.empty()) {
          invalid_.push_back(why);
          return;
        }
        received_.push_back(setpoint);
      }
      switch (behaviour_) {
        case Behaviour::kSilent:
          continue;
        case Behaviour::kGarbage: {
          std::vector<std::uint8_t> bytes;
          encode(setpoint, bytes);
          send_bytes(fd, bytes);
          continue;
        }
        case Behaviour::kOversized:
          send_bytes(fd, std::vector<std::uint8_t>(70'000, 0));
          continue;
        default:
          break;
      }
      ++state.tick;
      state.applied_sequence = setpoint.sequence;
      if (setpoint.kind == SetpointKind::kEnd) {
        state.status = StreamStatus::kRefused;
        state.state = ArmState::kStopping;
        state.reason = kEndedReason;
        send_state(fd, state);
        return;  // docs/STREAMING.md: the socket closes after a `refused` message
      }
      state.status = StreamStatus::kActive;
      state.state = ArmState::kStreaming;
      state.q = setpoint.q;
      state.qd = setpoint.q;  // the reference reached the sample
      send_state(fd, state);
    }
  }

  std::string path_;
  Behaviour behaviour_;
  int listen_fd_ = -1;
  int stop_[2] = {-1, -1};
  mutable std::mutex mutex_;
  std::vector<Setpoint> received_;
  std::vector<std::string> invalid_;
  std::thread thread_;
};

const std::vector<double> kQ = {0.11, -0.19, 0.29};

class StreamClientTest : public ::testing::Test {
 protected:
  TempDirectory dir_;
  std::string path_ = dir_.file("ctracc.sock.stream");
};

TEST_F(StreamClientTest, ReceivesTheInitialState) {
  FakeDaemon daemon(path_, Behaviour::kServe);
  StreamClient client(path_);
  const StateMessage& initial = client.initial_state();
  EXPECT_EQ(initial.status, StreamStatus::kWaiting);
  EXPECT_EQ(initial.state, ArmState::kHolding);
  EXPECT_EQ(initial.applied_sequence, 0U);
  EXPECT_EQ(initial.tick, 42U);
  EXPECT_EQ(initial.q, FakeDaemon::waiting().q);
  EXPECT_EQ(initial.tau, FakeDaemon::waiting().tau);
  EXPECT_EQ(initial.qd, FakeDaemon::waiting().qd);
  EXPECT_NE(initial.qd, initial.q);
  EXPECT_EQ(client.last_sequence(), 0U);
  EXPECT_EQ(client.socket_path(), path_);
}

TEST_F(StreamClientTest, SequencesStartAt1AndTimesIncrease) {
  FakeDaemon daemon(path_, Behaviour::kServe);
  StreamClient client(path_);
  for (std::uint64_t k = 1; k <= 3; ++k) {
    std::vector<double> q = kQ;
    q[0] += 0.001 * static_cast<double>(k);
    const StateMessage reply = client.exchange(q);
    EXPECT_EQ(reply.status, StreamStatus::kActive);
    EXPECT_EQ(reply.state, ArmState::kStreaming);
    EXPECT_EQ(reply.applied_sequence, k);
    EXPECT_EQ(reply.q, q);
    EXPECT_EQ(reply.qd, q);
    EXPECT_EQ(client.last_sequence(), k);
  }
  const std::vector<Setpoint> sent = daemon.received();
  EXPECT_THAT(daemon.invalid(), ::testing::IsEmpty());
  ASSERT_EQ(sent.size(), 3U);
  timespec now{};
  ::clock_gettime(CLOCK_MONOTONIC, &now);
  const std::int64_t now_ns = now.tv_sec * 1'000'000'000LL + now.tv_nsec;
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(sent[i].kind, SetpointKind::kSetpoint);
    EXPECT_EQ(sent[i].sequence, i + 1);
    EXPECT_TRUE(sent[i].dq.empty());
    EXPECT_TRUE(sent[i].ddq.empty());
    // CLOCK_MONOTONIC: within the last 10 s.
    EXPECT_LE(sent[i].client_time_ns, now_ns);
    EXPECT_GT(sent[i].client_time_ns, now_ns - 10'000'000'000LL);
    if (i > 0) {
      EXPECT_GT(sent[i].client_time_ns, sent[i - 1].client_time_ns);
    }
  }
}

TEST_F(StreamClientTest, SendsExplicitTimesVelocitiesAndAccelerations) {
  FakeDaemon daemon(path_, Behaviour::kServe);
  StreamClient client(path_);
  const std::vector<double> dq = {0.5, 0.0, -0.5};
  const std::vector<double> ddq = {1.0, 2.0, 3.0};
  client.send(1'000, kQ);
  client.send(11'000, kQ, dq);
  client.send(21'000, kQ, dq, ddq);
  // Sent ahead of the replies: they come in order.
  for (std::uint64_t k = 1; k <= 3; ++k) EXPECT_EQ(client.receive().applied_sequence, k);
  const std::vector<Setpoint> sent = daemon.received();
  EXPECT_THAT(daemon.invalid(), ::testing::IsEmpty());
  ASSERT_EQ(sent.size(), 3U);
  EXPECT_EQ(sent[0].client_time_ns, 1'000);
  EXPECT_EQ(sent[1].client_time_ns, 11'000);
  EXPECT_EQ(sent[2].client_time_ns, 21'000);
  EXPECT_TRUE(sent[0].dq.empty());
  EXPECT_EQ(sent[1].dq, dq);
  EXPECT_TRUE(sent[1].ddq.empty());
  EXPECT_EQ(sent[2].dq, dq);
  EXPECT_EQ(sent[2].ddq, ddq);
}

TEST_F(StreamClientTest, EndReturnsTheRefusalAndThenTheSocketIsClosed) {
  FakeDaemon daemon(path_, Behaviour::kServe);
  StreamClient client(path_);
  client.exchange(kQ);
  const StateMessage reply = client.end();  // `refused` is returned, not thrown
  EXPECT_EQ(reply.status, StreamStatus::kRefused);
  EXPECT_EQ(reply.reason, kEndedReason);
  EXPECT_EQ(reply.applied_sequence, 2U);
  EXPECT_EQ(client.last_sequence(), 2U);
  const std::vector<Setpoint> sent = daemon.received();
  EXPECT_THAT(daemon.invalid(), ::testing::IsEmpty());
  ASSERT_EQ(sent.size(), 2U);
  EXPECT_EQ(sent[1].kind, SetpointKind::kEnd);
  EXPECT_EQ(sent[1].sequence, 2U);
  EXPECT_GT(sent[1].client_time_ns, sent[0].client_time_ns);
  EXPECT_THROW(client.receive(), StreamClosedError);
}

TEST_F(StreamClientTest, EncodeRefusalSendsNothingAndKeepsTheSequence) {
  FakeDaemon daemon(path_, Behaviour::kServe);
  StreamClient client(path_);
  const std::vector<double> short_dq = {1.0};
  EXPECT_THROW(client.send(kQ, short_dq), std::invalid_argument);
  EXPECT_THROW(client.send(std::vector<double>{}), std::invalid_argument);
  EXPECT_EQ(client.last_sequence(), 0U);
  EXPECT_EQ(client.exchange(kQ).applied_sequence, 1U);
}

TEST_F(StreamClientTest, ReceiveTimeoutIsBounded) {
  FakeDaemon daemon(path_, Behaviour::kSilent);
  StreamClient client(path_);
  client.send(kQ);
  const auto started = std::chrono::steady_clock::now();
  EXPECT_THAT([&] { client.receive(200ms); },
              ::testing::ThrowsMessage<StreamTimeoutError>(HasSubstr("within 200 ms")));
  const auto elapsed = std::chrono::steady_clock::now() - started;
  EXPECT_GE(elapsed, 150ms);
  EXPECT_LE(elapsed, 2s);
}

TEST_F(StreamClientTest, RefusedInitialStateThrowsWithTheReason) {
  FakeDaemon daemon(path_, Behaviour::kRefuse);
  EXPECT_THAT(
      [&] { StreamClient client(path_); },
      ::testing::Throws<StreamRefusedError>(::testing::AllOf(
          ::testing::Property("reason", &StreamRefusedError::reason,
                              ::testing::StrEq(kOwnedReason)),
          ::testing::Property("what", &StreamRefusedError::what,
                              ::testing::AllOf(HasSubstr(kOwnedReason), HasSubstr(path_))))))
      << "no refusal";
}

TEST_F(StreamClientTest, EndOfFileThrowsClosedAndSendRaisesNoSigpipe) {
  FakeDaemon daemon(path_, Behaviour::kCloseAfterWaiting);
  StreamClient client(path_);
  EXPECT_EQ(client.initial_state().status, StreamStatus::kWaiting);
  EXPECT_THAT([&] { client.receive(); },
              ::testing::ThrowsMessage<StreamClosedError>(HasSubstr(path_)));
  // The peer is gone: EPIPE, reported as closed; a SIGPIPE would end this test binary.
  EXPECT_THROW(client.send(kQ), StreamClosedError);
  EXPECT_EQ(client.last_sequence(), 0U);
}

TEST_F(StreamClientTest, InvalidReplyThrowsWithTheDecodersReason) {
  FakeDaemon daemon(path_, Behaviour::kGarbage);
  StreamClient client(path_);
  EXPECT_THAT([&] { client.exchange(kQ); }, ::testing::ThrowsMessage<StreamError>(HasSubstr(
                                                "magic 0x50535443 is not 0x54535443 ('CTST')")));
}

TEST_F(StreamClientTest, OversizedDatagramIsRefusedNotCut) {
  FakeDaemon daemon(path_, Behaviour::kOversized);
  StreamClient client(path_);
  EXPECT_THAT([&] { client.exchange(kQ); },
              ::testing::ThrowsMessage<StreamError>(HasSubstr("longer than the 65536-byte")));
}

TEST_F(StreamClientTest, TooLongPathIsRefusedNamingTheLength) {
  const std::string path = "/tmp/" + std::string(195, 'p');
  EXPECT_THAT([&] { StreamClient client(path); },
              ::testing::ThrowsMessage<StreamError>(HasSubstr("is 200 bytes long")));
  EXPECT_THAT([&] { StreamClient client(path); },
              ::testing::ThrowsMessage<StreamError>(HasSubstr("at most 107")));
  EXPECT_THROW([] { StreamClient client(std::string(sizeof(sockaddr_un::sun_path), 'x')); }(),
               StreamError);
}

TEST_F(StreamClientTest, MissingSocketNamesThePathAndTheError) {
  const std::string path = dir_.file("no-daemon.sock");
  EXPECT_THAT([&] { StreamClient client(path); },
              ::testing::ThrowsMessage<StreamError>(HasSubstr(path)));
  EXPECT_THAT([&] { StreamClient client(path); },
              ::testing::ThrowsMessage<StreamError>(HasSubstr(std::strerror(ENOENT))));
}

TEST_F(StreamClientTest, MovedClientKeepsTheConnection) {
  FakeDaemon daemon(path_, Behaviour::kServe);
  StreamClient first(path_);
  EXPECT_EQ(first.exchange(kQ).applied_sequence, 1U);
  StreamClient second(std::move(first));
  EXPECT_EQ(second.initial_state().tick, 42U);
  EXPECT_EQ(second.exchange(kQ).applied_sequence, 2U);
  EXPECT_THROW(first.receive(), StreamClosedError);  // NOLINT(bugprone-use-after-move)
  const std::string other_path = dir_.file("other.sock.stream");
  FakeDaemon other(other_path, Behaviour::kServe);
  StreamClient third(other_path);
  EXPECT_EQ(third.exchange(kQ).applied_sequence, 1U);
  third = std::move(second);  // closes the connection to `other`
  EXPECT_EQ(third.socket_path(), path_);
  EXPECT_EQ(third.exchange(kQ).applied_sequence, 3U);
  EXPECT_EQ(third.last_sequence(), 3U);
  EXPECT_EQ(daemon.received().size(), 3U);
  EXPECT_EQ(other.received().size(), 1U);
}

// ---------------------------------------------------------------------------------------------
// The example's motion (src/client/examples/circle_motion.hpp)

struct Circle {
  std::vector<double> start;
  double radius;
  double period;
};

const std::vector<Circle> kCircles = {
    {{0.1, -0.2, 0.3, 0.0, 1.0, -1.0}, 0.2, 4.0},
    {{0.0, 0.0}, 0.05, 0.5},
    {{1.5, -1.5, 0.25}, 1.0, 10.0},
};

TEST(CircleMotion, FirstSampleIsTheStartAtRest) {
  for (const Circle& c : kCircles) {
    std::vector<double> q(c.start.size(), 9.0), dq(c.start.size(), 9.0);
    examples::circle_motion(0.0, c.start, c.radius, c.period, q, dq);
    EXPECT_EQ(q, c.start);
    EXPECT_EQ(dq, std::vector<double>(c.start.size(), 0.0));
    // A millisecond later it has barely moved: position and velocity ramp in smoothly.
    examples::circle_motion(1e-3, c.start, c.radius, c.period, q, dq);
    for (std::size_t i = 0; i < q.size(); ++i) {
      EXPECT_NEAR(q[i], c.start[i], 1e-6 * c.radius);
      EXPECT_NEAR(dq[i], 0.0, 1e-3 * c.radius);
    }
  }
}

TEST(CircleMotion, VelocityIsTheDerivativeOfPosition) {
  for (const Circle& c : kCircles) {
    const std::size_t n = c.start.size();
    std::vector<double> q(n), dq(n), q_plus(n), q_minus(n), ignored(n);
    const double h = 1e-5;
    for (int k = 0; k <= 3000; ++k) {
      const double t = 3.0 * c.period * k / 3000.0;  // across the ramp's end at one period
      examples::circle_motion(t, c.start, c.radius, c.period, q, dq);
      examples::circle_motion(t + h, c.start, c.radius, c.period, q_plus, ignored);
      examples::circle_motion(t - h, c.start, c.radius, c.period, q_minus, ignored);
      for (std::size_t i = 0; i < n; ++i) {
        const double finite_difference = (q_plus[i] - q_minus[i]) / (2 * h);
        ASSERT_NEAR(dq[i], finite_difference, 1e-6) << "t = " << t << ", joint " << i;
      }
    }
  }
}

TEST(CircleMotion, VelocityIsBoundedAndOnlyJoints0And1Move) {
  for (const Circle& c : kCircles) {
    const std::size_t n = c.start.size();
    std::vector<double> q(n), dq(n);
    const double bound = 2.0 * std::numbers::pi * c.radius / c.period * 2.0;
    double largest = 0.0;
    for (int k = 0; k <= 5000; ++k) {
      const double t = 5.0 * c.period * k / 5000.0;
      examples::circle_motion(t, c.start, c.radius, c.period, q, dq);
      const double speed = std::hypot(dq[0], dq[1]);
      largest = std::max(largest, speed);
      ASSERT_LE(speed, bound) << "t = " << t;
      ASSERT_LE(std::hypot(q[0] - c.start[0], q[1] - c.start[1]), c.radius + 1e-12);
      for (std::size_t i = 2; i < n; ++i) {
        ASSERT_EQ(q[i], c.start[i]);
        ASSERT_EQ(dq[i], 0.0);
      }
    }
    // Once the radius is reached the circle runs at 2π r / period.
    EXPECT_NEAR(largest, 2.0 * std::numbers::pi * c.radius / c.period, 1e-9);
  }
}

}  // namespace
}  // namespace ctracc::client
