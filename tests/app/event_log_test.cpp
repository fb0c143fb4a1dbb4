// The event log: a loop event survives its trip through the ring's doubles; the operator's
// words and the journal's fields for each kind (names upper case, CTRACC_ prefixed, sanitised);
// the history keeps the last N in order; a full ring loses events and counts them; and the
// loop's events come before a command recorded after them.

#include "ctracc/app/event_log.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <string>

#include "ctracc/hal/can/error_frame.hpp"

namespace {

using ::testing::HasSubstr;

using ctracc::app::DaemonState;
using ctracc::app::EventLog;
using ctracc::app::EventLogOptions;
using ctracc::app::EventRecord;
using ctracc::app::LoopEvent;
using ctracc::app::LoopEventKind;

LoopEvent fault_event() {
  LoopEvent e;
  e.kind = LoopEventKind::kFault;
  e.tick = 123456789012ULL;
  e.loop_time_s = 2.034;
  e.fault.cause = ctracc::safety::FaultCause::kTrackingError;
  e.fault.joint = 1;
  e.fault.value = 0.1234;
  e.fault.limit = 0.1;
  e.fault.code = 0x2310;
  return e;
}

void push(EventLog& log, const LoopEvent& e) {
  std::array<double, ctracc::app::kLoopEventWidth> r{};
  ctracc::app::encode_loop_event(e, r.data());
  log.ring().try_push(r);
}

TEST(EventLog, ALoopEventSurvivesTheRing) {
  std::array<double, ctracc::app::kLoopEventWidth> r{};
  ctracc::app::encode_loop_event(fault_event(), r.data());
  const LoopEvent back = ctracc::app::decode_loop_event(r.data());
  EXPECT_EQ(back.kind, LoopEventKind::kFault);
  EXPECT_EQ(back.tick, 123456789012ULL);
  EXPECT_EQ(back.fault.cause, ctracc::safety::FaultCause::kTrackingError);
  EXPECT_EQ(back.fault.joint, 1);
  EXPECT_DOUBLE_EQ(back.fault.value, 0.1234);
  EXPECT_EQ(back.fault.code, 0x2310u);
  LoopEvent overruns;
  overruns.kind = LoopEventKind::kOverruns;
  overruns.count = 17;
  ctracc::app::encode_loop_event(overruns, r.data());
  EXPECT_EQ(ctracc::app::decode_loop_event(r.data()).count, 17u);
}

TEST(EventLog, WordsAndJournalFieldsOfEachKind) {
  const EventRecord f = ctracc::app::describe_loop_event(fault_event(), {"shoulder", "elbow"});
  EXPECT_EQ(f.event, "fault");
  EXPECT_EQ(f.priority, 3);
  EXPECT_THAT(f.message, HasSubstr("fault latched: "));
  EXPECT_THAT(f.message, HasSubstr(" on elbow"));
  EventRecord numbered = f;
  numbered.sequence = 7;
  numbered.fields.emplace_back("odd key-1", "x");
  const std::vector<std::string> j = ctracc::app::journal_fields(numbered);
  const auto has = [&](const std::string& field) {
    return std::find(j.begin(), j.end(), field) != j.end();
  };
  EXPECT_TRUE(has("PRIORITY=3"));
  EXPECT_TRUE(has("SYSLOG_IDENTIFIER=ctraccd"));
  EXPECT_TRUE(has("CTRACC_EVENT=fault"));
  EXPECT_TRUE(has("CTRACC_SEQUENCE=7"));
  EXPECT_TRUE(has("CTRACC_JOINT=2"));  // joints count from 1, as in the configuration
  EXPECT_TRUE(has("CTRACC_CODE=0x2310"));
  EXPECT_TRUE(has("CTRACC_VALUE=0.1234"));
  EXPECT_TRUE(has("CTRACC_ODD_KEY_1=x"));  // journal field names: A-Z, 0-9, _
  EXPECT_EQ(j.front(), "MESSAGE=" + f.message);

  LoopEvent s;
  s.kind = LoopEventKind::kState;
  s.from = DaemonState::kHolding;
  s.to = DaemonState::kTeach;
  s.loop_time_s = 1.5;
  const EventRecord st = ctracc::app::describe_loop_event(s, {});
  EXPECT_EQ(st.message, "state holding -> teach (t = 1.500 s)");
  EXPECT_EQ(st.priority, 5);
  s.to = DaemonState::kFaulted;
  EXPECT_EQ(ctracc::app::describe_loop_event(s, {}).priority, 4);
  LoopEvent o;
  o.kind = LoopEventKind::kOverruns;
  o.count = 3;
  o.loop_time_s = 10.0;
  EXPECT_EQ(ctracc::app::describe_loop_event(o, {}).message,
            "3 loop periods missed since the last report (t = 10.000 s)");
}

LoopEvent emcy_event(std::uint32_t joint, std::uint16_t code) {
  LoopEvent e;
  e.kind = LoopEventKind::kDrive;
  e.tick = 4242;
  e.loop_time_s = 16.968;
  e.drive.kind = ctracc::hal::BusEventKind::kEmcy;
  e.drive.joint = joint;
  e.drive.code = code;
  e.drive.error_register = 0x03;
  e.drive.manufacturer = {0xAA, 0x0B, 0x00, 0xDD, 0xFF};
  return e;
}

TEST(EventLog, ADriveEventSurvivesTheRingWithAllItsBytes) {
  std::array<double, ctracc::app::kLoopEventWidth> r{};
  LoopEvent e = emcy_event(5, 0x2310);
  e.drive.value = 4000000000u;  // a u32 near its top is exact too
  e.drive.nmt_state = 0x7F;
  ctracc::app::encode_loop_event(e, r.data());
  const LoopEvent back = ctracc::app::decode_loop_event(r.data());
  EXPECT_EQ(back.kind, LoopEventKind::kDrive);
  EXPECT_EQ(back.tick, 4242u);
  EXPECT_EQ(back.drive.kind, ctracc::hal::BusEventKind::kEmcy);
  EXPECT_EQ(back.drive.joint, 5u);
  EXPECT_EQ(back.drive.code, 0x2310);
  EXPECT_EQ(back.drive.error_register, 0x03);
  EXPECT_EQ(back.drive.manufacturer, e.drive.manufacturer);
  EXPECT_EQ(back.drive.value, 4000000000u);
  EXPECT_EQ(back.drive.nmt_state, 0x7F);
}

TEST(EventLog, DriveEventsInWordsWithTheirJournalFields) {
  const std::vector<std::string> joints = {"shoulder", "elbow"};
  const EventRecord e = ctracc::app::describe_loop_event(emcy_event(1, 0x2310), joints);
  EXPECT_EQ(e.event, "drive");
  EXPECT_EQ(e.priority, 3);
  EXPECT_EQ(e.message,
            "EMCY from 'elbow' (joint 2): 2310h continuous over-current (current, device output "
            "side); error register 03h (generic, current); manufacturer bytes AA 0B 00 DD FF");
  const std::vector<std::string> j = ctracc::app::journal_fields(e);
  const auto has = [&](const std::string& field) {
    return std::find(j.begin(), j.end(), field) != j.end();
  };
  EXPECT_TRUE(has("CTRACC_EVENT=drive"));
  EXPECT_TRUE(has("CTRACC_DRIVE_EVENT=emcy"));
  EXPECT_TRUE(has("CTRACC_JOINT=2"));
  EXPECT_TRUE(has("CTRACC_EMCY_CODE=2310"));
  EXPECT_TRUE(has("CTRACC_EMCY_TEXT=continuous over-current (current, device output side)"));
  EXPECT_TRUE(has("CTRACC_ERROR_REGISTER=03"));
  EXPECT_TRUE(has("CTRACC_MANUFACTURER=AA0B00DDFF"));
  // The reset of the error is a notice, not an error.
  EXPECT_EQ(ctracc::app::describe_loop_event(emcy_event(0, 0x0000), joints).priority, 5);

  LoopEvent h;
  h.kind = LoopEventKind::kDrive;
  h.drive.kind = ctracc::hal::BusEventKind::kHeartbeatLost;
  h.drive.joint = 0;
  h.drive.value = 251;
  EXPECT_EQ(ctracc::app::describe_loop_event(h, joints).message,
            "heartbeat of 'shoulder' (joint 1) lost: none for 251 ms");
  h.drive.kind = ctracc::hal::BusEventKind::kNmtState;
  h.drive.nmt_state = 0x7F;
  const EventRecord n = ctracc::app::describe_loop_event(h, joints);
  EXPECT_EQ(n.message, "drive of 'shoulder' (joint 1) reports NMT state pre-operational (7Fh)");
  EXPECT_EQ(n.priority, 4);

  // A drive fault names its code in words.
  LoopEvent f = fault_event();
  f.fault.cause = ctracc::safety::FaultCause::kDriveFault;
  const EventRecord fr = ctracc::app::describe_loop_event(f, joints);
  EXPECT_THAT(fr.message,
              HasSubstr(": EMCY 2310h continuous over-current (current, device output side)"))
      << fr.message;
}

TEST(EventLog, ControllerStatesInWordsNameTheInterface) {
  LoopEvent e;
  e.kind = LoopEventKind::kDrive;
  e.drive.kind = ctracc::hal::BusEventKind::kLinkState;
  e.drive.link = 1;
  e.drive.value = static_cast<std::uint32_t>(ctracc::hal::can::LinkState::kBusOff);
  std::array<double, ctracc::app::kLoopEventWidth> r{};
  ctracc::app::encode_loop_event(e, r.data());
  const LoopEvent back = ctracc::app::decode_loop_event(r.data());
  EXPECT_EQ(back.drive.link, 1u);
  const EventRecord b = ctracc::app::describe_loop_event(back, {"j1"}, {"can0", "can1"});
  EXPECT_EQ(b.event, "bus");
  EXPECT_EQ(b.priority, 3);
  EXPECT_EQ(b.message,
            "CAN interface can1: bus-off, the controller no longer sends or receives (wiring, "
            "termination, bit rate?)");
  const std::vector<std::string> j = ctracc::app::journal_fields(b);
  EXPECT_NE(std::find(j.begin(), j.end(), "CTRACC_LINK_STATE=bus-off"), j.end());
  EXPECT_NE(std::find(j.begin(), j.end(), "CTRACC_INTERFACE=can1"), j.end());
  e.drive.value = static_cast<std::uint32_t>(ctracc::hal::can::LinkState::kErrorPassive);
  EXPECT_EQ(ctracc::app::describe_loop_event(e, {}, {"can0", "can1"}).message,
            "CAN interface can1: controller error-passive (error counters rising)");
  e.drive.value = static_cast<std::uint32_t>(ctracc::hal::can::LinkState::kErrorActive);
  const EventRecord a = ctracc::app::describe_loop_event(e, {}, {});
  EXPECT_EQ(a.message, "CAN interface #2: controller error-active again");
  EXPECT_EQ(a.priority, 5);
}

TEST(EventLog, EachDriveKeepsItsLastEmcys) {
  EventLogOptions o;
  o.emcy_history = 2;
  o.ring_records = 16;
  o.sink = EventLogOptions::Sink::kNone;
  EventLog log(o, {"j1", "j2"});
  push(log, emcy_event(1, 0x2310));
  push(log, emcy_event(0, 0x3210));
  push(log, emcy_event(1, 0x0000));
  push(log, emcy_event(1, 0x4310));
  LoopEvent h;
  h.kind = LoopEventKind::kDrive;
  h.drive.kind = ctracc::hal::BusEventKind::kHeartbeatLost;
  h.drive.joint = 1;
  push(log, h);                      // not an EMCY: not in the history
  push(log, emcy_event(7, 0x2310));  // a joint the log does not know: only in the events
  log.start();
  log.stop();
  const std::vector<std::vector<ctracc::app::EmcyRecord>> hist = log.emcy_history();
  ASSERT_EQ(hist.size(), 2u);
  ASSERT_EQ(hist[0].size(), 1u);
  EXPECT_EQ(hist[0][0].code, 0x3210);
  ASSERT_EQ(hist[1].size(), 2u);  // the last 2 of 3
  EXPECT_EQ(hist[1][0].code, 0x0000);
  EXPECT_EQ(hist[1][1].code, 0x4310);
  // Each with what the drive sent and when the log took it (the time of its event).
  const std::vector<EventRecord> all = log.since(0, 100);
  EXPECT_EQ(all.size(), 6u);
  EXPECT_EQ(hist[1][1].time, all[3].time);
  EXPECT_EQ(hist[1][1].error_register, emcy_event(1, 0x4310).drive.error_register);
  EXPECT_EQ(hist[1][1].manufacturer, emcy_event(1, 0x4310).drive.manufacturer);
}

TEST(EventLog, HistoryKeepsTheLastInOrderAndLoopEventsComeFirst) {
  EventLogOptions o;
  o.history = 3;
  o.ring_records = 16;
  o.sink = EventLogOptions::Sink::kNone;
  EventLog log(o, {"j1", "j2"});
  LoopEvent s;
  s.from = DaemonState::kDisabled;
  s.to = DaemonState::kHolding;
  push(log, s);  // not drained yet: the thread is not running
  log.record("command", 5, "enable from uid 0 (pid 1): ok, state holding");
  std::vector<EventRecord> all = log.since(0, 100);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].event, "state");  // before the command that waited for it
  EXPECT_EQ(all[1].event, "command");
  EXPECT_EQ(all[1].sequence, all[0].sequence + 1);
  for (int k = 0; k < 5; ++k) log.record("reload", 5, "reload " + std::to_string(k));
  all = log.since(0, 100);
  ASSERT_EQ(all.size(), 3u);  // the last 3
  EXPECT_EQ(all[0].message, "reload 2");
  EXPECT_EQ(all[2].message, "reload 4");
  EXPECT_EQ(all[2].sequence, 7u);
  EXPECT_EQ(log.since(6, 100).size(), 1u);
  EXPECT_EQ(log.since(0, 2).size(), 2u);
  EXPECT_EQ(all[0].time.size(), std::string("2026-12-18T00:00:00.000Z").size()) << all[0].time;
}

TEST(EventLog, AFullRingLosesEventsAndCountsThem) {
  EventLogOptions o;
  o.ring_records = 16;
  o.sink = EventLogOptions::Sink::kNone;
  EventLog log(o, {});
  for (int k = 0; k < 20; ++k) push(log, fault_event());
  EXPECT_EQ(log.lost(), 4u);
  log.start();
  log.stop();
  EXPECT_EQ(log.since(0, 100).size(), 16u);
}

}  // namespace
