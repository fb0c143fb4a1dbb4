#pragma once
// The daemon's event log (docs/OPERATIONS.md, "Events"): what happened, when it happened, where
// an operator looks for it. The loop's events (state changes, faults, overruns) come through a
// lock-free ring that a thread of this class drains every 10 ms; the other threads' events
// (operator commands with the peer's uid and pid, reloads, streams) are recorded directly. Each
// event goes to the systemd journal with structured fields (CTRACC_EVENT=fault, CTRACC_JOINT=2,
// ...) when stderr is the journal (systemd's JOURNAL_STREAM), else to stderr as one line; and
// the last `history` events are kept for `ctraccctl events`.

#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "ctracc/app/loop_event.hpp"
#include "ctracc/rt/spsc_ring.hpp"
#include "ctracc/safety/fault.hpp"

namespace ctracc::app {

/// One event as the operator sees it.
struct EventRecord {
  std::uint64_t sequence = 0;  ///< 1, 2, ... since start
  std::string time;            ///< wall-clock time, UTC, ISO 8601 with milliseconds
  std::string event;           ///< state, fault, overruns, command, reload, stream
  int priority = 6;            ///< syslog priority: 3 err, 4 warning, 5 notice, 6 info
  std::string message;         ///< one line
  /// Structured fields without the CTRACC_ prefix, upper case: {"STATE", "holding"}.
  std::vector<std::pair<std::string, std::string>> fields;
};

/// {"sequence", "time", "event", "priority", "message", "fields": {NAME: value}}: an event as
/// the control socket gives it (`events`, subscriptions).
nlohmann::json event_json(const EventRecord& record);

/// One EMCY of a drive as `ctraccctl status` shows it (bus.emcy): when the event log took it,
/// and what the drive sent (CiA 301 7.2.7).
struct EmcyRecord {
  std::string time;                            ///< as EventRecord::time
  std::uint16_t code = 0;                      ///< emergency error code
  std::uint8_t error_register = 0;             ///< 1001h at the time
  std::array<std::uint8_t, 5> manufacturer{};  ///< the manufacturer-specific bytes
};

/// The journal fields of `record` (MESSAGE=, PRIORITY=, SYSLOG_IDENTIFIER=ctraccd,
/// CTRACC_EVENT=, CTRACC_SEQUENCE=, then CTRACC_<field>= for each field).
std::vector<std::string> journal_fields(const EventRecord& record);

/// The operator's words for a loop event ("state holding -> teach", "fault: ..."), with its
/// fields and priority; joint numbers as the configuration counts them (1, 2, ...).
EventRecord describe_loop_event(const LoopEvent& event, const std::vector<std::string>& joints,
                                const std::vector<std::string>& interfaces = {});

struct EventLogOptions {
  std::size_t history = 256;      ///< events kept for `ctraccctl events`
  std::size_t emcy_history = 16;  ///< EMCYs kept per drive for `ctraccctl status`
  /// The bus's interfaces, for the words of a link-state event (else "#N").
  std::vector<std::string> interfaces;
  std::size_t ring_records = 256;  ///< the loop's ring (a power of two)
  /// Where events go: kAuto = the journal when stderr is the journal, else stderr.
  enum class Sink { kAuto, kStderr, kJournal, kNone } sink = Sink::kAuto;
};

class EventLog {
 public:
  using Options = EventLogOptions;
  EventLog(const Options& options, std::vector<std::string> joint_names);
  ~EventLog();  ///< stop()
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;

  /// The loop's side: one kLoopEventWidth record per event, pushed without allocation or lock.
  rt::SpscRing<double>& ring() noexcept { return ring_; }

  void start();
  /// Drains the ring and stops the thread (idempotent).
  void stop();

  /// Any thread but the loop: an event of another thread (a command, a reload).
  void record(std::string event, int priority, std::string message,
              std::vector<std::pair<std::string, std::string>> fields = {});

  /// Per joint, the last EMCYs (events "drive" with DRIVE_EVENT emcy), oldest first.
  std::vector<std::vector<EmcyRecord>> emcy_history() const;
  /// Up to `max` events with a sequence after `after`, oldest first.
  std::vector<EventRecord> since(std::uint64_t after, std::size_t max) const;
  /// Loop events lost to a full ring.
  std::uint64_t lost() const noexcept { return ring_.counters().overflows; }
  /// The sequence of the last event recorded (0: none yet), after taking the loop's events still
  /// in its ring: what a subscription starting now has already missed.
  std::uint64_t last_sequence();
  /// Faults latched since start, by cause (indexed by safety::FaultCause), as the fault events
  /// came through the ring (one lost to a full ring is not counted, but is in lost()).
  std::array<std::uint64_t, safety::kFaultCauseCount> faults_by_cause() const noexcept;

 private:
  void run();
  void drain();
  /// `emcy` not null: the record is that drive event's EMCY, kept in its joint's history too.
  void emit(EventRecord record, const hal::BusEvent* emcy = nullptr);

  Options options_;
  std::vector<std::string> joints_;
  rt::SpscRing<double> ring_;
  bool journal_ = false;
  // One consumer of the ring at a time: the thread, or record(), which drains the loop's events
  // first so that they come before a command whose reply waited for them.
  std::mutex drain_mutex_;
  mutable std::mutex mutex_;
  std::deque<EventRecord> history_;
  std::vector<std::deque<EmcyRecord>> emcy_;  ///< per joint
  std::uint64_t sequence_ = 0;
  std::array<std::atomic<std::uint64_t>, safety::kFaultCauseCount> faults_by_cause_{};
  std::atomic<bool> stopping_{false};
  std::thread thread_;
};

}  // namespace ctracc::app
