// The setpoint stream's wire format (docs/STREAMING.md, "Byte layout, version 1"): the two worked
// examples byte for byte, round trips, every refusal of both decoders with its reason, and
// decoders that survive arbitrary bytes.

#include "ctracc/client/stream_protocol.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace ctracc::client {
namespace {

using Bytes = std::vector<std::uint8_t>;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

// docs/STREAMING.md, "Worked example": sequence 7, client time 1 000 000 000 ns,
// q = (0.5, -0.25), no dq, ddq.
const Bytes kSetpointExample = {
    0x43, 0x54, 0x53, 0x50, 0x01, 0x00, 0x01, 0x00,  // magic 'CTSP', version 1, kind 1
    0x07, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // sequence 7
    0x00, 0xca, 0x9a, 0x3b, 0x00, 0x00, 0x00, 0x00,  // client time 1 000 000 000 ns
    0x02, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // n 2, flags 0, reserved
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe0, 0x3f,  // q 0.5
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xd0, 0xbf,  //   -0.25
};

// Active, streaming, applied sequence 7, tick 1000, loop time 1.0 s, no fault,
// q = (0.5, -0.25), dq = (0, 0), tau = (1.5, -2), qd = (0.5, -0.25), no reason.
const Bytes kStateExample = {
    0x43, 0x54, 0x53, 0x54, 0x01, 0x00, 0x00, 0x08,  // magic 'CTST', version 1, active, streaming
    0x07, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // applied sequence 7
    0xe8, 0x03, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // tick 1000
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf0, 0x3f,  // loop time 1.0 s
    0x00, 0x00, 0xff, 0xff, 0x02, 0x00, 0x00, 0x00,  // no fault, joint -1, n 2, r 0
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe0, 0x3f,  // q 0.5
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xd0, 0xbf,  //   -0.25
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // dq 0
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  //    0
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xf8, 0x3f,  // tau 1.5
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xc0,  //     -2
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xe0, 0x3f,  // qd 0.5
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xd0, 0xbf,  //    -0.25
};

void put16(Bytes& bytes, std::size_t offset, std::uint16_t value) {
  bytes.at(offset) = static_cast<std::uint8_t>(value);
  bytes.at(offset + 1) = static_cast<std::uint8_t>(value >> 8);
}

double get_f64(const Bytes& bytes, std::size_t offset) {
  std::uint64_t bits = 0;
  for (std::size_t i = 0; i < 8; ++i) bits |= std::uint64_t{bytes.at(offset + i)} << (8 * i);
  return std::bit_cast<double>(bits);
}

std::string decode_setpoint(const Bytes& bytes) {
  Setpoint out;
  return decode(bytes, out);
}

std::string decode_state(const Bytes& bytes) {
  StateMessage out;
  return decode(bytes, out);
}

Setpoint example_setpoint() {
  Setpoint s;
  s.sequence = 7;
  s.client_time_ns = 1'000'000'000;
  s.q = {0.5, -0.25};
  return s;
}

StateMessage example_state() {
  StateMessage s;
  s.status = StreamStatus::kActive;
  s.state = ArmState::kStreaming;
  s.applied_sequence = 7;
  s.tick = 1000;
  s.loop_time_s = 1.0;
  s.fault_cause = 0;
  s.fault_joint = -1;
  s.q = {0.5, -0.25};
  s.dq = {0.0, 0.0};
  s.tau = {1.5, -2.0};
  s.qd = {0.5, -0.25};
  return s;
}

std::vector<double> ramp(std::size_t n, double first, double step) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = first + step * static_cast<double>(i);
  return v;
}

// ---------------------------------------------------------------------------------------------
// The worked examples

TEST(StreamProtocol, SetpointWorkedExampleEncodesByteForByte) {
  Bytes out;
  encode(example_setpoint(), out);
  EXPECT_EQ(out, kSetpointExample);
  EXPECT_EQ(out.size(), setpoint_bytes(2, 0));
  EXPECT_EQ(out.size(), 48U);
}

TEST(StreamProtocol, SetpointWorkedExampleDecodes) {
  Setpoint s;
  s.dq = {9.0};  // stale values are cleared
  ASSERT_EQ(decode(kSetpointExample, s), "");
  EXPECT_EQ(s.kind, SetpointKind::kSetpoint);
  EXPECT_EQ(s.sequence, 7U);
  EXPECT_EQ(s.client_time_ns, 1'000'000'000);
  EXPECT_EQ(s.q, (std::vector<double>{0.5, -0.25}));
  EXPECT_TRUE(s.dq.empty());
  EXPECT_TRUE(s.ddq.empty());
}

TEST(StreamProtocol, StateWorkedExampleEncodesByteForByte) {
  Bytes out;
  encode(example_state(), out);
  EXPECT_EQ(out, kStateExample);
  EXPECT_EQ(out.size(), state_bytes(2, 0));
  EXPECT_EQ(out.size(), 104U);
}

TEST(StreamProtocol, StateWorkedExampleDecodes) {
  StateMessage s;
  ASSERT_EQ(decode(kStateExample, s), "");
  EXPECT_EQ(s.status, StreamStatus::kActive);
  EXPECT_EQ(s.state, ArmState::kStreaming);
  EXPECT_STREQ(to_string(s.state), "streaming");
  EXPECT_EQ(s.applied_sequence, 7U);
  EXPECT_EQ(s.tick, 1000U);
  EXPECT_EQ(s.loop_time_s, 1.0);
  EXPECT_EQ(s.fault_cause, 0);
  EXPECT_EQ(s.fault_joint, -1);
  EXPECT_EQ(s.q, (std::vector<double>{0.5, -0.25}));
  EXPECT_EQ(s.dq, (std::vector<double>{0.0, 0.0}));
  EXPECT_EQ(s.tau, (std::vector<double>{1.5, -2.0}));
  EXPECT_EQ(s.qd, (std::vector<double>{0.5, -0.25}));
  EXPECT_EQ(s.reason, "");
}

// ---------------------------------------------------------------------------------------------
// Round trips

TEST(StreamProtocol, SetpointRoundTripsWithVelocityAndAcceleration) {
  for (const std::size_t n : {std::size_t{1}, std::size_t{7}, kMaxStreamJoints}) {
    for (const int vectors : {0, 1, 2, 3}) {  // bit 0: dq, bit 1: ddq
      Setpoint in;
      in.sequence = 0x0102030405060708ULL;
      in.client_time_ns = -123'456'789'012LL;  // any monotonic clock: negative is fine
      in.q = ramp(n, -1.5, 0.01);
      if (vectors & 1) in.dq = ramp(n, 0.25, -0.003);
      if (vectors & 2) in.ddq = ramp(n, -4.0, 0.125);
      Bytes bytes;
      encode(in, bytes);
      const std::uint16_t flags = static_cast<std::uint16_t>(vectors);
      ASSERT_EQ(bytes.size(), setpoint_bytes(n, flags));
      EXPECT_EQ(bytes.size(), 32 + 8 * n * (1 + (vectors & 1) + ((vectors >> 1) & 1)));
      EXPECT_EQ(bytes[26], flags);
      Setpoint out;
      ASSERT_EQ(decode(bytes, out), "") << n << " joints, vectors " << vectors;
      EXPECT_EQ(out.kind, in.kind);
      EXPECT_EQ(out.sequence, in.sequence);
      EXPECT_EQ(out.client_time_ns, in.client_time_ns);
      EXPECT_EQ(out.q, in.q);
      EXPECT_EQ(out.dq, in.dq);
      EXPECT_EQ(out.ddq, in.ddq);
    }
  }
}

TEST(StreamProtocol, StateRoundTripsWith64JointsAFaultAndAReason) {
  StateMessage in;
  in.status = StreamStatus::kRefused;
  in.state = ArmState::kStopping;
  in.applied_sequence = 41;
  in.tick = 0xfedcba9876543210ULL;
  in.loop_time_s = 12345.678;
  in.fault_cause = 7;
  in.fault_joint = 63;
  in.q = ramp(kMaxStreamJoints, 0.1, 0.02);
  in.dq = ramp(kMaxStreamJoints, -0.5, 0.001);
  in.tau = ramp(kMaxStreamJoints, 30.0, -1.0);
  in.qd = ramp(kMaxStreamJoints, 0.1005, 0.0199);  // a tracking error off q
  in.reason = "joint 3: q̇ = 2.5 rad/s beyond the limit 2 rad/s";
  Bytes bytes;
  encode(in, bytes);
  ASSERT_EQ(bytes.size(), state_bytes(kMaxStreamJoints, in.reason.size()));
  EXPECT_EQ(bytes.size(), 40 + 32 * kMaxStreamJoints + in.reason.size());
  StateMessage out;
  ASSERT_EQ(decode(bytes, out), "");
  EXPECT_EQ(out.status, in.status);
  EXPECT_EQ(out.state, in.state);
  EXPECT_EQ(out.applied_sequence, in.applied_sequence);
  EXPECT_EQ(out.tick, in.tick);
  EXPECT_EQ(out.loop_time_s, in.loop_time_s);
  EXPECT_EQ(out.fault_cause, in.fault_cause);
  EXPECT_EQ(out.fault_joint, in.fault_joint);
  EXPECT_EQ(out.q, in.q);
  EXPECT_EQ(out.dq, in.dq);
  EXPECT_EQ(out.tau, in.tau);
  EXPECT_EQ(out.qd, in.qd);
  EXPECT_EQ(out.reason, in.reason);
}

TEST(StreamProtocol, StateQdIsTheFourthVectorAndRoundTrips) {
  for (const std::size_t n : {std::size_t{1}, std::size_t{6}, kMaxStreamJoints}) {
    StateMessage in = example_state();
    in.status = StreamStatus::kWaiting;
    in.state = ArmState::kHolding;
    in.q = ramp(n, 0.25, 0.01);
    in.dq.assign(n, 0.0);
    in.tau = ramp(n, -3.0, 0.5);
    in.qd = ramp(n, 0.2503, 0.0099);  // the held reference, off q by the holding error
    Bytes bytes;
    encode(in, bytes);
    ASSERT_EQ(bytes.size(), state_bytes(n, 0));
    // docs/STREAMING.md: q, dq, tau, then qd, at offset 40 + 24 n.
    for (std::size_t i = 0; i < n; ++i)
      EXPECT_EQ(get_f64(bytes, 40 + 24 * n + 8 * i), in.qd[i]) << n << " joints, joint " << i;
    StateMessage out;
    out.qd = {9.0};  // stale values are replaced
    ASSERT_EQ(decode(bytes, out), "") << n << " joints";
    EXPECT_EQ(out.q, in.q);
    EXPECT_EQ(out.tau, in.tau);
    EXPECT_EQ(out.qd, in.qd);
  }
  // No joints (a refused connection): qd is empty too.
  StateMessage in;
  in.status = StreamStatus::kRefused;
  in.reason = "another client owns the stream";
  Bytes bytes;
  encode(in, bytes);
  EXPECT_EQ(bytes.size(), 40 + in.reason.size());
  StateMessage out;
  out.qd = {1.0};
  ASSERT_EQ(decode(bytes, out), "");
  EXPECT_TRUE(out.qd.empty());
  EXPECT_EQ(out.reason, in.reason);
}

TEST(StreamProtocol, EveryStatusAndArmStateRoundTrips) {
  for (int status = 0; status <= 2; ++status) {
    for (int state = 0; state <= 8; ++state) {
      StateMessage in = example_state();
      in.status = static_cast<StreamStatus>(status);
      in.state = static_cast<ArmState>(state);
      Bytes bytes;
      encode(in, bytes);
      StateMessage out;
      ASSERT_EQ(decode(bytes, out), "");
      EXPECT_EQ(out.status, in.status);
      EXPECT_EQ(out.state, in.state);
      EXPECT_STRNE(to_string(out.state), "unknown");
    }
  }
}

TEST(StreamProtocol, EndMessageIsThe32ByteHeaderAlone) {
  Setpoint end;
  end.kind = SetpointKind::kEnd;
  end.sequence = 8;
  end.client_time_ns = 1'010'000'000;
  end.q = {1.0, 2.0};  // ignored: an end message carries no joints
  end.dq = {3.0};      // nor flags (not refused either: only a setpoint's sizes are checked)
  Bytes bytes;
  encode(end, bytes);
  const Bytes expected = {
      0x43, 0x54, 0x53, 0x50, 0x01, 0x00, 0x02, 0x00,  // magic, version, kind 2
      0x08, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // sequence 8
      0x80, 0x60, 0x33, 0x3c, 0x00, 0x00, 0x00, 0x00,  // 1 010 000 000 ns
      0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,  // n 0, flags 0, reserved
  };
  EXPECT_EQ(bytes.size(), 32U);
  EXPECT_EQ(bytes.size(), kSetpointHeaderBytes);
  EXPECT_EQ(bytes, expected);
  Setpoint out;
  out.q = {5.0};
  ASSERT_EQ(decode(bytes, out), "");
  EXPECT_EQ(out.kind, SetpointKind::kEnd);
  EXPECT_EQ(out.sequence, 8U);
  EXPECT_EQ(out.client_time_ns, 1'010'000'000);
  EXPECT_TRUE(out.q.empty());
  EXPECT_TRUE(out.dq.empty());
  EXPECT_TRUE(out.ddq.empty());
}

// ---------------------------------------------------------------------------------------------
// Refusals of the setpoint decoder

struct Refusal {
  const char* name;
  Bytes bytes;
  const char* reason;  // a substring of decode()'s reason
};

Bytes setpoint_with(std::size_t offset, std::uint16_t value) {
  Bytes b = kSetpointExample;
  put16(b, offset, value);
  return b;
}

Bytes end_message() {
  Setpoint end;
  end.kind = SetpointKind::kEnd;
  end.sequence = 8;
  Bytes b;
  encode(end, b);
  return b;
}

std::vector<Refusal> setpoint_refusals() {
  std::vector<Refusal> r;
  r.push_back({"empty", {}, "0 bytes: shorter than the 32-byte setpoint header"});
  r.push_back({"short", Bytes(kSetpointExample.begin(), kSetpointExample.begin() + 31),
               "31 bytes: shorter than the 32-byte setpoint header"});
  r.push_back(
      {"magic", setpoint_with(0, 0x5443 + 1), "magic 0x50535444 is not 0x50535443 ('CTSP')"});
  r.push_back({"state magic", kStateExample, "magic 0x54535443 is not 0x50535443"});
  r.push_back({"version 0", setpoint_with(4, 0), "version 0 is not 1"});
  r.push_back({"version 2", setpoint_with(4, 2), "version 2 is not 1"});
  r.push_back({"kind 0", setpoint_with(6, 0), "kind 0 is neither 1 (setpoint) nor 2 (end)"});
  r.push_back({"kind 3", setpoint_with(6, 3), "kind 3 is neither 1 (setpoint) nor 2 (end)"});
  r.push_back({"flag bit 2", setpoint_with(26, 0x0004), "flags 0x0004 set bits other than"});
  r.push_back({"flag bit 15", setpoint_with(26, 0x8001), "flags 0x8001 set bits other than"});
  {
    Bytes b = kSetpointExample;
    b[31] = 1;
    r.push_back({"reserved", b, "the reserved field (bytes 28-31) is not 0"});
  }
  {
    Bytes b = kSetpointExample;
    b[28] = 0x80;
    r.push_back({"reserved low byte", b, "the reserved field (bytes 28-31) is not 0"});
  }
  {
    Bytes b = setpoint_with(24, 0);
    b.resize(32);
    r.push_back({"0 joints", b, "0 joints; 1 to 64 are allowed"});
  }
  {
    Bytes b = setpoint_with(24, 65);
    b.resize(32 + 8 * 65);
    r.push_back({"65 joints", b, "65 joints; 1 to 64 are allowed"});
  }
  r.push_back({"one byte long",
               [] {
                 Bytes b = kSetpointExample;
                 b.push_back(0);
                 return b;
               }(),
               "49 bytes for 2 joints with flags 0x0: 48 expected"});
  r.push_back({"one double short", Bytes(kSetpointExample.begin(), kSetpointExample.end() - 8),
               "40 bytes for 2 joints with flags 0x0: 48 expected"});
  r.push_back({"dq flagged, absent", setpoint_with(26, kHasVelocity),
               "48 bytes for 2 joints with flags 0x1: 64 expected"});
  r.push_back({"ddq flagged, absent", setpoint_with(26, kHasVelocity | kHasAcceleration),
               "48 bytes for 2 joints with flags 0x3: 80 expected"});
  {
    Bytes b = end_message();
    put16(b, 24, 2);
    r.push_back({"end with joints", b, "an end message is the 32-byte header alone"});
  }
  {
    Bytes b = end_message();
    put16(b, 26, kHasVelocity);
    r.push_back({"end with flags", b, "an end message is the 32-byte header alone"});
  }
  {
    Bytes b = end_message();
    b.resize(40);
    r.push_back({"end with a body", b, "an end message is the 32-byte header alone"});
  }
  return r;
}

TEST(StreamProtocol, SetpointDecoderRefusesWithItsReason) {
  for (const Refusal& refusal : setpoint_refusals()) {
    SCOPED_TRACE(refusal.name);
    EXPECT_THAT(decode_setpoint(refusal.bytes), HasSubstr(refusal.reason));
  }
}

// ---------------------------------------------------------------------------------------------
// Refusals of the state decoder

Bytes state_with(std::size_t offset, std::uint16_t value) {
  Bytes b = kStateExample;
  put16(b, offset, value);
  return b;
}

std::vector<Refusal> state_refusals() {
  std::vector<Refusal> r;
  r.push_back({"empty", {}, "0 bytes: shorter than the 40-byte state header"});
  r.push_back({"short", Bytes(kStateExample.begin(), kStateExample.begin() + 39),
               "39 bytes: shorter than the 40-byte state header"});
  r.push_back({"setpoint magic", kSetpointExample, "magic 0x50535443 is not 0x54535443 ('CTST')"});
  r.push_back({"magic", state_with(2, 0x0054), "magic 0x00545443 is not 0x54535443 ('CTST')"});
  r.push_back({"version 0", state_with(4, 0), "version 0 is not 1"});
  r.push_back({"version 2", state_with(4, 2), "version 2 is not 1"});
  {
    Bytes b = kStateExample;
    b[6] = 3;
    r.push_back({"status 3", b, "stream status 3 is not 0, 1 or 2"});
  }
  {
    Bytes b = kStateExample;
    b[6] = 255;
    r.push_back({"status 255", b, "stream status 255 is not 0, 1 or 2"});
  }
  {
    Bytes b = kStateExample;
    b[7] = 10;
    r.push_back({"state 10", b, "arm state 10 is not 0 to 9"});
  }
  {
    Bytes b = state_with(36, 65);
    b.resize(40 + 32 * 65);
    r.push_back({"65 joints", b, "65 joints; at most 64"});
  }
  {
    Bytes b = state_with(38, 241);
    b.resize(b.size() + 241, 'x');
    r.push_back({"reason of 241 bytes", b, "a reason of 241 bytes; at most 240"});
  }
  r.push_back({"reason announced, absent", state_with(38, 5),
               "104 bytes for 2 joints and a 5-byte reason: 109 expected"});
  r.push_back({"one double short", Bytes(kStateExample.begin(), kStateExample.end() - 8),
               "96 bytes for 2 joints and a 0-byte reason: 104 expected"});
  r.push_back({"qd absent (the layout before qd)",
               Bytes(kStateExample.begin(), kStateExample.end() - 16),
               "88 bytes for 2 joints and a 0-byte reason: 104 expected"});
  r.push_back({"one joint more announced", state_with(36, 3),
               "104 bytes for 3 joints and a 0-byte reason: 136 expected"});
  return r;
}

TEST(StreamProtocol, StateDecoderRefusesWithItsReason) {
  for (const Refusal& refusal : state_refusals()) {
    SCOPED_TRACE(refusal.name);
    EXPECT_THAT(decode_state(refusal.bytes), HasSubstr(refusal.reason));
  }
}

TEST(StreamProtocol, StateWithA240ByteReasonDecodes) {
  StateMessage in = example_state();
  in.reason = std::string(kMaxReasonBytes, 'r');
  Bytes bytes;
  encode(in, bytes);
  StateMessage out;
  ASSERT_EQ(decode(bytes, out), "");
  EXPECT_EQ(out.reason, in.reason);
}

// ---------------------------------------------------------------------------------------------
// Refusals of the encoders

TEST(StreamProtocol, SetpointEncoderRefusesWhatCannotBeSent) {
  Bytes out;
  Setpoint s = example_setpoint();
  s.q.clear();
  EXPECT_THAT([&] { encode(s, out); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("a setpoint has 0 joints; 1 to 64")));
  s.q.assign(65, 0.0);
  EXPECT_THAT([&] { encode(s, out); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("a setpoint has 65 joints; 1 to 64")));
  s = example_setpoint();
  s.dq = {1.0};
  EXPECT_THAT([&] { encode(s, out); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("dq has 1 values for 2 joints")));
  s.dq = {1.0, 2.0, 3.0};
  EXPECT_THAT([&] { encode(s, out); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("dq has 3 values for 2 joints")));
  s.dq.clear();
  s.ddq = {1.0};
  EXPECT_THAT([&] { encode(s, out); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("ddq has 1 values for 2 joints")));
  s.q.assign(64, 0.0);
  s.dq.assign(64, 0.0);
  s.ddq.assign(64, 0.0);
  EXPECT_NO_THROW(encode(s, out));
  EXPECT_EQ(out.size(), 32U + 3 * 8 * 64);
}

TEST(StreamProtocol, StateEncoderRefusesUnequalVectors) {
  Bytes out;
  StateMessage s = example_state();
  s.tau = {1.0};
  EXPECT_THAT([&] { encode(s, out); }, ThrowsMessage<std::invalid_argument>(
                                           HasSubstr("q, dq, tau, qd of 2, 2, 1, 2 values")));
  s = example_state();
  s.qd = {1.0};
  EXPECT_THAT([&] { encode(s, out); }, ThrowsMessage<std::invalid_argument>(
                                           HasSubstr("q, dq, tau, qd of 2, 2, 2, 1 values")));
  s.qd = {1.0, 2.0, 3.0};
  EXPECT_THAT([&] { encode(s, out); }, ThrowsMessage<std::invalid_argument>(
                                           HasSubstr("q, dq, tau, qd of 2, 2, 2, 3 values")));
  s.qd.clear();  // a state message without qd is not the layout either
  EXPECT_THAT([&] { encode(s, out); }, ThrowsMessage<std::invalid_argument>(
                                           HasSubstr("q, dq, tau, qd of 2, 2, 2, 0 values")));
  s.q.assign(65, 0.0);
  s.dq.assign(65, 0.0);
  s.tau.assign(65, 0.0);
  s.qd.assign(65, 0.0);
  EXPECT_THAT([&] { encode(s, out); }, ThrowsMessage<std::invalid_argument>(
                                           HasSubstr("q, dq, tau, qd of 65, 65, 65, 65 values")));
}

// ---------------------------------------------------------------------------------------------
// A long reason is cut at a UTF-8 character boundary

std::string encoded_reason(const std::string& reason) {
  StateMessage in = example_state();
  in.reason = reason;
  Bytes bytes;
  encode(in, bytes);
  StateMessage out;
  EXPECT_EQ(decode(bytes, out), "");
  EXPECT_EQ(bytes.size(), state_bytes(2, out.reason.size()));
  return out.reason;
}

TEST(StreamProtocol, LongReasonIsCutAtACharacterBoundary) {
  // ASCII: cut at 240 exactly.
  EXPECT_EQ(encoded_reason(std::string(300, 'a')), std::string(240, 'a'));
  // 239 ASCII bytes, then "é" (2 bytes: C3 A9) straddling byte 240: the whole "é" goes.
  EXPECT_EQ(encoded_reason(std::string(239, 'a') + "é" + "tail"), std::string(239, 'a'));
  // 80 "€" (3 bytes each) end exactly at 240: kept whole.
  std::string euros;
  for (int i = 0; i < 81; ++i) euros += "€";
  std::string eighty;
  for (int i = 0; i < 80; ++i) eighty += "€";
  EXPECT_EQ(encoded_reason(euros), eighty);
  // 238 ASCII bytes, then a 4-byte "𝜃" (bytes 238-241): cut before it.
  EXPECT_EQ(encoded_reason(std::string(238, 'a') + "𝜃"), std::string(238, 'a'));
  // 237 + "𝜃" ends at 241: cut before it too.
  EXPECT_EQ(encoded_reason(std::string(237, 'a') + "𝜃" + "b"), std::string(237, 'a'));
  // 236 + "𝜃" ends at exactly 240: kept.
  EXPECT_EQ(encoded_reason(std::string(236, 'a') + "𝜃" + "b"), std::string(236, 'a') + "𝜃");
  // A reason within the limit is kept as it is, whatever its bytes.
  EXPECT_EQ(encoded_reason("short"), "short");
}

// ---------------------------------------------------------------------------------------------
// Arbitrary bytes: never a crash, either a message (which encodes back to the same bytes) or a
// reason

void check_decoders(const Bytes& bytes) {
  Setpoint setpoint;
  const std::string setpoint_reason = decode(bytes, setpoint);
  if (setpoint_reason.empty()) {
    Bytes again;
    encode(setpoint, again);
    ASSERT_EQ(again, bytes) << "a decoded setpoint encodes to other bytes";
  }
  StateMessage state;
  const std::string state_reason = decode(bytes, state);
  if (state_reason.empty()) {
    Bytes again;
    encode(state, again);
    ASSERT_EQ(again, bytes) << "a decoded state message encodes to other bytes";
  }
  // The magics differ: no datagram is both.
  ASSERT_FALSE(setpoint_reason.empty() && state_reason.empty());
}

TEST(StreamProtocol, RandomBytesNeverCrashTheDecoders) {
  std::mt19937_64 random(20240611);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<std::size_t> length(0, 2000);
  std::bernoulli_distribution with_header(0.5);
  for (int i = 0; i < 10'000; ++i) {
    Bytes bytes(length(random));
    for (auto& b : bytes) b = static_cast<std::uint8_t>(byte(random));
    // Half of them with a valid magic and version, so that the deeper checks are reached.
    if (with_header(random) && bytes.size() >= 8) {
      const Bytes& model = (i % 2 == 0) ? kSetpointExample : kStateExample;
      std::copy(model.begin(), model.begin() + 6, bytes.begin());
    }
    ASSERT_NO_FATAL_FAILURE(check_decoders(bytes)) << "random string " << i;
  }
}

TEST(StreamProtocol, SingleByteMutationsNeverCrashTheDecoders) {
  std::vector<Bytes> valid = {kSetpointExample, kStateExample, end_message()};
  {
    Setpoint s;
    s.sequence = 3;
    s.client_time_ns = 5;
    s.q = ramp(6, 0.0, 0.1);
    s.dq = ramp(6, 1.0, 0.1);
    s.ddq = ramp(6, 2.0, 0.1);
    encode(s, valid.emplace_back());
  }
  {
    StateMessage s = example_state();
    s.status = StreamStatus::kRefused;
    s.reason = "another client owns the stream";
    encode(s, valid.emplace_back());
  }
  std::mt19937_64 random(7);
  std::uniform_int_distribution<int> delta(1, 255);
  int decoded = 0;
  for (int i = 0; i < 10'000; ++i) {
    Bytes bytes = valid[static_cast<std::size_t>(i) % valid.size()];
    std::uniform_int_distribution<std::size_t> position(0, bytes.size() - 1);
    auto& b = bytes[position(random)];
    b = static_cast<std::uint8_t>(b + delta(random));  // always another value
    ASSERT_NO_FATAL_FAILURE(check_decoders(bytes)) << "mutation " << i;
    Setpoint setpoint;
    StateMessage state;
    if (decode(bytes, setpoint).empty() || decode(bytes, state).empty()) ++decoded;
  }
  // Mutations of the values (most of the bytes) still decode: the test reached both outcomes.
  EXPECT_GT(decoded, 1000);
  EXPECT_LT(decoded, 10'000);
}

}  // namespace
}  // namespace ctracc::client
