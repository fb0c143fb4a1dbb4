// The CAN link without a kernel CAN stack: error-frame decoding against literal frames, the
// in-memory transport, and the error SocketCanTransport gives where PF_CAN or the interface is
// missing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <string>
#include <vector>

#include "allocation_counter.hpp"
#include "ctracc/hal/can/error_frame.hpp"
#include "ctracc/hal/can/memory_transport.hpp"
#include "ctracc/hal/can/socketcan_transport.hpp"
#include "ctracc/hal/joint_bus.hpp"

namespace ctracc::hal::can {
namespace {

using ::testing::HasSubstr;

CanFrame error_frame(std::uint32_t cls, std::array<std::uint8_t, 8> data) {
  CanFrame f = make_frame(cls, data);
  f.flags = kErrorFrame;
  return f;
}

// Error frames as candump prints them ("20000004 [8] 00 20 ..."): identifier without
// CAN_ERR_FLAG (0x20000000), eight data bytes; meaning per linux/can/error.h.
struct ErrorCase {
  const char* what;
  std::uint32_t cls;
  std::array<std::uint8_t, 8> data;
  std::uint32_t events;
  LinkState state_after;
};

class ErrorFrameTable : public ::testing::TestWithParam<ErrorCase> {};

TEST_P(ErrorFrameTable, DecodesToEventsAndState) {
  const ErrorCase& c = GetParam();
  ErrorFrameInfo info;
  ASSERT_TRUE(decode_error_frame(error_frame(c.cls, c.data), info)) << c.what;
  EXPECT_EQ(info.events, c.events) << c.what;
  LinkHealth health;
  health.apply(info);
  EXPECT_EQ(health.state(), c.state_after) << c.what;
  EXPECT_EQ(health.counters().error_frames, 1u);
}

INSTANTIATE_TEST_SUITE_P(
    Literal, ErrorFrameTable,
    ::testing::Values(
        ErrorCase{
            "bus-off 20000040", 0x040, {0, 0, 0, 0, 0, 0, 0, 0}, kEventBusOff, LinkState::kBusOff},
        ErrorCase{"controller tx-passive 20000004 00 20",
                  0x004,
                  {0, 0x20, 0, 0, 0, 0, 0, 0},
                  kEventErrorPassive,
                  LinkState::kErrorPassive},
        ErrorCase{"controller rx-passive 20000004 00 10",
                  0x004,
                  {0, 0x10, 0, 0, 0, 0, 0, 0},
                  kEventErrorPassive,
                  LinkState::kErrorPassive},
        ErrorCase{"controller rx-warning 20000004 00 04",
                  0x004,
                  {0, 0x04, 0, 0, 0, 0, 0, 0},
                  kEventErrorWarning,
                  LinkState::kErrorWarning},
        ErrorCase{"controller rx-overflow 20000004 00 01",
                  0x004,
                  {0, 0x01, 0, 0, 0, 0, 0, 0},
                  kEventRxOverflow,
                  LinkState::kErrorActive},
        ErrorCase{"restarted 20000100",
                  0x100,
                  {0, 0, 0, 0, 0, 0, 0, 0},
                  kEventRestarted,
                  LinkState::kErrorActive},
        // candump -e output of an error frame (as can-utils prints it): "20000025 [8] 00 40 00 00
        // 00 00 00 00 ERRORFRAME tx-timeout controller-problem{back-to-error-active}
        // no-acknowledgement-on-tx".
        ErrorCase{"tx-timeout+back-to-active+no-ack 20000025 00 40",
                  0x025,
                  {0, 0x40, 0, 0, 0, 0, 0, 0},
                  kEventTxTimeout | kEventErrorActive | kEventNoAck,
                  LinkState::kErrorActive},
        ErrorCase{"protocol stuff error 20000008 00 00 04 0A",
                  0x008,
                  {0, 0, 0x04, 0x0A, 0, 0, 0, 0},
                  kEventProtocol,
                  LinkState::kErrorActive},
        ErrorCase{"bus-off + tx-passive 20000044 00 20",
                  0x044,
                  {0, 0x20, 0, 0, 0, 0, 0, 0},
                  kEventBusOff | kEventErrorPassive,
                  LinkState::kBusOff}));

TEST(ErrorFrame, CountersAndDetailBytes) {
  ErrorFrameInfo info;
  ASSERT_TRUE(
      decode_error_frame(error_frame(0x20C, {0, 0x08, 0x04, 0x0A, 0x00, 0, 0x7F, 0x80}), info));
  EXPECT_TRUE(info.has_counters);
  EXPECT_EQ(info.tx_error_count, 0x7F);
  EXPECT_EQ(info.rx_error_count, 0x80);
  EXPECT_EQ(info.protocol_type, 0x04);      // CAN_ERR_PROT_STUFF
  EXPECT_EQ(info.protocol_location, 0x0A);  // CAN_ERR_PROT_LOC_DATA
  EXPECT_EQ(info.events, kEventErrorWarning | kEventProtocol);
}

TEST(ErrorFrame, RejectsShortAndNonErrorFrames) {
  ErrorFrameInfo info;
  CanFrame short_frame = error_frame(0x040, {});
  short_frame.len = 7;
  EXPECT_FALSE(decode_error_frame(short_frame, info));
  CanFrame data = make_frame(0x040, std::array<std::uint8_t, 8>{});
  EXPECT_FALSE(decode_error_frame(data, info));
}

TEST(LinkHealth, BusOffThenRestartReturnsToErrorActive) {
  LinkHealth h;
  ErrorFrameInfo info;
  ASSERT_TRUE(decode_error_frame(error_frame(0x004, {0, 0x08, 0, 0, 0, 0, 0, 0}), info));
  h.apply(info);
  EXPECT_EQ(h.state(), LinkState::kErrorWarning);
  ASSERT_TRUE(decode_error_frame(error_frame(0x040, {}), info));
  h.apply(info);
  EXPECT_EQ(h.state(), LinkState::kBusOff);
  ASSERT_TRUE(decode_error_frame(error_frame(0x100, {}), info));
  h.apply(info);
  EXPECT_EQ(h.state(), LinkState::kErrorActive);
  EXPECT_EQ(h.counters().bus_off, 1u);
  EXPECT_EQ(h.counters().restarted, 1u);
  EXPECT_EQ(h.counters().error_warning, 1u);
  EXPECT_EQ(h.counters().error_frames, 3u);
}

TEST(FrameChecks, WellFormed) {
  CanFrame f = make_frame(0x7FF, std::array<std::uint8_t, 8>{});
  EXPECT_TRUE(is_well_formed(f));
  f.id = 0x800;
  EXPECT_FALSE(is_well_formed(f));
  f.flags = kExtendedId;
  EXPECT_TRUE(is_well_formed(f));
  f.len = 9;
  EXPECT_FALSE(is_well_formed(f));
  f.flags = kFd;
  f.id = 0x100;
  f.len = 12;
  EXPECT_TRUE(is_well_formed(f));
  f.len = 13;
  EXPECT_FALSE(is_well_formed(f));
  for (std::size_t len : {0u, 8u, 12u, 16u, 20u, 24u, 32u, 48u, 64u})
    EXPECT_TRUE(is_valid_fd_length(len));
  for (std::size_t len : {9u, 10u, 11u, 13u, 33u, 63u, 65u}) EXPECT_FALSE(is_valid_fd_length(len));
}

class EchoPeer : public MemoryTransport::Peer {
 public:
  void on_frame(const CanFrame& f, MemoryTransport& link) noexcept override {
    CanFrame reply = f;
    reply.id = f.id + 1;
    link.inject(reply);
  }
};

TEST(MemoryTransport, PeerRepliesAreDrainedAndErrorFramesDecoded) {
  MemoryTransport link({{"a", "b"}, 16});
  EchoPeer peer;
  link.set_peer(&peer);
  std::array<CanFrame, 3> tx{make_frame(0x100, std::array<std::uint8_t, 2>{1, 2}),
                             make_frame(0x200, std::array<std::uint8_t, 1>{3}, 1),
                             error_frame(0x040, {})};
  tx[2].interface = 1;
  link.inject(tx[2]);  // a bus-off report on interface 1
  std::array<CanFrame, 8> rx{};
  {
    test::NoAllocationScope scope;
    const SendResult s = link.send(std::span<const CanFrame>(tx.data(), 2));
    EXPECT_EQ(s.sent, 2u);
    const ReceiveResult r = link.receive(rx);
    EXPECT_EQ(r.received, 2u);
    EXPECT_EQ(r.events, kEventBusOff);
    EXPECT_EQ(r.status, TransportStatus::kBusOff);
    EXPECT_EQ(scope.allocations(), 0u);
  }
  EXPECT_EQ(rx[0].id, 0x101u);
  EXPECT_EQ(rx[0].interface, 0);
  EXPECT_NE(rx[0].stamp_ns, 0);
  EXPECT_EQ(rx[1].id, 0x201u);
  EXPECT_EQ(rx[1].interface, 1);
  EXPECT_EQ(link.link_state(1), LinkState::kBusOff);
  EXPECT_EQ(link.link_state(0), LinkState::kErrorActive);
  EXPECT_EQ(link.sent().size(), 2u);
  EXPECT_EQ(link.counters(0).frames_sent, 1u);
  EXPECT_EQ(link.counters(1).frames_received, 1u);
}

TEST(MemoryTransport, FullQueueDropsAndCountsAndOutputSpanLimitsDrain) {
  MemoryTransport link({{"a"}, 4});
  for (int i = 0; i < 6; ++i) link.inject(make_frame(0x10 + i, std::array<std::uint8_t, 0>{}));
  EXPECT_EQ(link.pending(), 4u);
  EXPECT_EQ(link.counters(0).rx_dropped, 2u);
  std::array<CanFrame, 3> rx{};
  ReceiveResult r = link.receive(rx);
  EXPECT_EQ(r.received, 3u);
  EXPECT_TRUE(r.more);
  r = link.receive(rx);
  EXPECT_EQ(r.received, 1u);
  EXPECT_FALSE(r.more);
  EXPECT_EQ(rx[0].id, 0x13u);
}

TEST(MemoryTransport, RejectsMalformedFramesAndScriptedFailures) {
  MemoryTransport link;
  CanFrame bad = make_frame(0x900, std::array<std::uint8_t, 1>{0});  // > 11 bits
  SendResult s = link.send(std::span<const CanFrame>(&bad, 1));
  EXPECT_EQ(s.status, TransportStatus::kInvalidFrame);
  EXPECT_EQ(s.sent, 0u);
  link.fail_next_sends(1, TransportStatus::kWouldBlock);
  CanFrame good = make_frame(0x100, std::array<std::uint8_t, 1>{0});
  s = link.send(std::span<const CanFrame>(&good, 1));
  EXPECT_EQ(s.status, TransportStatus::kWouldBlock);
  s = link.send(std::span<const CanFrame>(&good, 1));
  EXPECT_EQ(s.status, TransportStatus::kOk);
  EXPECT_EQ(link.counters(0).send_errors, 2u);
}

bool kernel_has_pf_can() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, 1 /* CAN_RAW */);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}

TEST(SocketCanTransport, MissingCanSupportOrInterfaceNamesTheInterface) {
  SocketCanTransport::Options o;
  o.interfaces = {{"ctraccnx0", {}}};  // never exists
  const auto open_missing = [&] { SocketCanTransport t(o); };
  if (kernel_has_pf_can()) {
    EXPECT_THAT(open_missing, ::testing::ThrowsMessage<HalError>(::testing::AllOf(
                                  HasSubstr("'ctraccnx0'"), HasSubstr("does not exist"))))
        << "opening a nonexistent CAN interface succeeded";
  } else {
    // This machine: socket(PF_CAN) fails with EAFNOSUPPORT.
    EXPECT_THAT(open_missing, ::testing::ThrowsMessage<HalError>(::testing::AllOf(
                                  HasSubstr("'ctraccnx0'"), HasSubstr("socket(PF_CAN"),
                                  HasSubstr("no SocketCAN support"))))
        << "opening a nonexistent CAN interface succeeded";
  }
}

TEST(SocketCanTransport, RejectsBadOptions) {
  SocketCanTransport::Options o;
  EXPECT_THROW(SocketCanTransport{o}, HalError);  // no interface
  o.interfaces = {{"this_name_is_too_long_for_ifnamsiz", {}}};
  EXPECT_THROW(SocketCanTransport{o}, HalError);
}

}  // namespace
}  // namespace ctracc::hal::can
