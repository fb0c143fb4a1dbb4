// The event log: a loop event survives its trip through the ring's doubles; the operator's
// words and the journal's fields for each kind (names upper case, CTRACC_ prefixed, sanitised);
// the history keeps the last N in order; a full ring loses events and counts them; and the
// loop's events come before a command recorded after them.

#include "ctracc/app/event_log.hpp"

#include <gtest/gtest.h>

#include <array>
#include <string>

namespace {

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
  EXPECT_NE(f.message.find("fault latched: "), std::string::npos) << f.message;
  EXPECT_NE(f.message.find(" on elbow"), std::string::npos) << f.message;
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
