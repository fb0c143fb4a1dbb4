#include "ctracc/app/event_log.hpp"

#include <fmt/format.h>
#include <pthread.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <systemd/sd-journal.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cstdlib>

#include "ctracc/hal/can/error_frame.hpp"
#include "ctracc/hal/drive_fault.hpp"
#include "ctracc/hal/protocol/emcy_text.hpp"
#include "ctracc/hal/protocol/nmt.hpp"

namespace ctracc::app {
namespace {

// systemd sets JOURNAL_STREAM=<dev>:<inode> for a unit whose stderr is the journal
// (systemd.exec(5)); then an event goes to the journal with its fields, and not to stderr too.
bool stderr_is_journal() {
  const char* stream = std::getenv("JOURNAL_STREAM");
  if (stream == nullptr) return false;
  struct stat st {};
  if (fstat(2, &st) != 0) return false;
  return fmt::format("{}:{}", st.st_dev, st.st_ino) == stream;
}

std::string wall_time_now() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  tm utc{};
  gmtime_r(&ts.tv_sec, &utc);
  std::array<char, 32> text{};
  strftime(text.data(), text.size(), "%Y-%m-%dT%H:%M:%S", &utc);
  return fmt::format("{}.{:03d}Z", text.data(), ts.tv_nsec / 1000000);
}

std::string joint_name(const std::vector<std::string>& joints, int j) {
  return j >= 0 && static_cast<std::size_t>(j) < joints.size() ? joints[static_cast<std::size_t>(j)]
                                                               : fmt::format("joint {}", j + 1);
}

// What a drive did (hal::BusEvent), in the operator's words.
// A CAN controller's fault confinement state (ISO 11898-1), from the kernel's error frames.
void describe_link_event(const hal::BusEvent& d, const std::vector<std::string>& interfaces,
                         EventRecord& r) {
  const auto state = static_cast<hal::can::LinkState>(d.value);
  const std::string name =
      d.link < interfaces.size() ? interfaces[d.link] : fmt::format("#{}", d.link + 1);
  r.event = "bus";
  r.fields.emplace_back("INTERFACE", name);
  r.fields.emplace_back("LINK_STATE", hal::can::to_string(state));
  switch (state) {
    case hal::can::LinkState::kBusOff:
      r.priority = 3;
      r.message = fmt::format(
          "CAN interface {}: bus-off, the controller no longer sends or receives (wiring, "
          "termination, bit rate?)",
          name);
      break;
    case hal::can::LinkState::kErrorPassive:
    case hal::can::LinkState::kErrorWarning:
      r.priority = 4;
      r.message = fmt::format("CAN interface {}: controller {} (error counters rising)", name,
                              hal::can::to_string(state));
      break;
    case hal::can::LinkState::kErrorActive:
      r.priority = 5;
      r.message = fmt::format("CAN interface {}: controller error-active again", name);
      break;
  }
}

void describe_drive_event(const hal::BusEvent& d, const std::vector<std::string>& joints,
                          EventRecord& r) {
  namespace canopen = hal::protocol::canopen;
  const int j = static_cast<int>(d.joint);
  const std::string who = fmt::format("'{}' (joint {})", joint_name(joints, j), j + 1);
  r.event = "drive";
  r.fields.emplace_back("JOINT", std::to_string(j + 1));
  r.fields.emplace_back("DRIVE_EVENT", hal::to_string(d.kind));
  switch (d.kind) {
    case hal::BusEventKind::kEmcy: {
      // Code 0000h: the drive's error is reset (CiA 301 7.2.7); anything else is an error.
      r.priority = d.code == 0 ? 5 : 3;
      const std::string text = canopen::emcy_code_text(d.code);
      const std::string bytes =
          canopen::manufacturer_bytes_text(d.manufacturer);  // "01 02 03 04 05"
      r.message = fmt::format(
          "EMCY from {}: {:04X}h {}; error register {:02X}h ({}); manufacturer bytes {}", who,
          d.code, text, d.error_register, canopen::describe_error_register(d.error_register),
          bytes);
      r.fields.emplace_back("EMCY_CODE", fmt::format("{:04X}", d.code));
      r.fields.emplace_back("EMCY_TEXT", text);
      r.fields.emplace_back("ERROR_REGISTER", fmt::format("{:02X}", d.error_register));
      std::string packed = bytes;  // the journal field without the spaces: "0102030405"
      packed.erase(std::remove(packed.begin(), packed.end(), ' '), packed.end());
      r.fields.emplace_back("MANUFACTURER", packed);
      break;
    }
    case hal::BusEventKind::kHeartbeatLost:
      r.priority = 3;
      r.message = fmt::format("heartbeat of {} lost: none for {} ms", who, d.value);
      r.fields.emplace_back("SILENT_MS", std::to_string(d.value));
      break;
    case hal::BusEventKind::kHeartbeatBack:
      r.priority = 5;
      r.message = fmt::format("heartbeat of {} back", who);
      break;
    case hal::BusEventKind::kRestarted:
      r.priority = 3;
      r.message = fmt::format(
          "drive of {} restarted (boot-up message): its configuration is lost, the daemon must "
          "start the bus again",
          who);
      break;
    case hal::BusEventKind::kNmtState:
      r.priority =
          d.nmt_state == static_cast<std::uint8_t>(canopen::NmtState::kOperational) ? 5 : 4;
      r.message =
          fmt::format("drive of {} reports NMT state {} ({:02X}h)", who,
                      canopen::to_string(static_cast<canopen::NmtState>(d.nmt_state)), d.nmt_state);
      r.fields.emplace_back("NMT_STATE",
                            canopen::to_string(static_cast<canopen::NmtState>(d.nmt_state)));
      break;
    case hal::BusEventKind::kLinkState:
      break;  // describe_link_event
  }
}

}  // namespace

std::vector<std::string> journal_fields(const EventRecord& r) {
  std::vector<std::string> out;
  out.push_back("MESSAGE=" + r.message);
  out.push_back(fmt::format("PRIORITY={}", r.priority));
  out.push_back("SYSLOG_IDENTIFIER=ctraccd");
  out.push_back("CTRACC_EVENT=" + r.event);
  out.push_back(fmt::format("CTRACC_SEQUENCE={}", r.sequence));
  for (const auto& [key, value] : r.fields) {
    // Journal field names: upper-case letters, digits and underscores (sd_journal_print(3)).
    std::string name = "CTRACC_";
    for (char c : key) {
      const auto u = static_cast<unsigned char>(c);
      name += std::isalnum(u) ? static_cast<char>(std::toupper(u)) : '_';
    }
    name += '=';
    name += value;
    out.push_back(std::move(name));
  }
  return out;
}

EventRecord describe_loop_event(const LoopEvent& e, const std::vector<std::string>& joints,
                                const std::vector<std::string>& interfaces) {
  EventRecord r;
  r.fields.emplace_back("TICK", std::to_string(e.tick));
  r.fields.emplace_back("LOOP_TIME_S", fmt::format("{:.3f}", e.loop_time_s));
  switch (e.kind) {
    case LoopEventKind::kState:
      r.event = "state";
      r.priority = e.to == DaemonState::kFaulted ? 4 : 5;
      r.message = fmt::format("state {} -> {} (t = {:.3f} s)", to_string(e.from), to_string(e.to),
                              e.loop_time_s);
      r.fields.emplace_back("FROM_STATE", to_string(e.from));
      r.fields.emplace_back("STATE", to_string(e.to));
      break;
    case LoopEventKind::kFault:
      r.event = "fault";
      r.priority = 3;
      r.message = "fault latched: " + safety::describe(e.fault);
      if (e.fault.joint >= 0) {
        r.message += " on " + joint_name(joints, e.fault.joint);
        r.fields.emplace_back("JOINT", std::to_string(e.fault.joint + 1));
      }
      r.fields.emplace_back("CAUSE", safety::to_string(e.fault.cause));
      r.fields.emplace_back("VALUE", fmt::format("{:.17g}", e.fault.value));
      r.fields.emplace_back("LIMIT", fmt::format("{:.17g}", e.fault.limit));
      if (e.fault.code != 0) r.fields.emplace_back("CODE", fmt::format("0x{:x}", e.fault.code));
      if (e.fault.cause == safety::FaultCause::kDriveFault) {
        const std::string text = hal::describe_drive_fault(e.fault.code);
        r.message += ": " + text;
        r.fields.emplace_back("CODE_TEXT", text);
      }
      break;
    case LoopEventKind::kOverruns:
      r.event = "overruns";
      r.priority = 4;
      r.message = fmt::format("{} loop period{} missed since the last report (t = {:.3f} s)",
                              e.count, e.count == 1 ? "" : "s", e.loop_time_s);
      r.fields.emplace_back("MISSED_PERIODS", std::to_string(e.count));
      break;
    case LoopEventKind::kDrive:
      if (e.drive.kind == hal::BusEventKind::kLinkState) {
        describe_link_event(e.drive, interfaces, r);
      } else {
        describe_drive_event(e.drive, joints, r);
      }
      break;
  }
  return r;
}

EventLog::EventLog(const Options& options, std::vector<std::string> joint_names)
    : options_(options),
      joints_(std::move(joint_names)),
      ring_(rt::SpscRingOptions{options.ring_records}, kLoopEventWidth),
      emcy_(joints_.size()) {
  switch (options_.sink) {
    case Options::Sink::kAuto:
      journal_ = stderr_is_journal();
      break;
    case Options::Sink::kJournal:
      journal_ = true;
      break;
    default:
      journal_ = false;
  }
}

EventLog::~EventLog() {
  stop();
}

void EventLog::start() {
  if (thread_.joinable()) return;
  stopping_.store(false);
  thread_ = std::thread([this] { run(); });
}

void EventLog::stop() {
  if (thread_.joinable()) {
    stopping_.store(true);
    thread_.join();
  }
  drain();  // what the loop pushed last
}

void EventLog::run() {
  pthread_setname_np(pthread_self(), "ctracc-events");
  // The loop does not signal (no system call in the tick): a 10 ms poll is what an operator
  // sees as at once. (A sleep, not a condition variable: the stop waits at most one poll.)
  while (!stopping_.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    drain();
  }
}

void EventLog::drain() {
  const std::lock_guard<std::mutex> consumer(drain_mutex_);
  std::array<double, kLoopEventWidth> record{};
  while (ring_.try_pop(record)) {
    const LoopEvent e = decode_loop_event(record.data());
    const bool emcy = e.kind == LoopEventKind::kDrive && e.drive.kind == hal::BusEventKind::kEmcy;
    if (e.kind == LoopEventKind::kFault) {
      const auto cause = static_cast<std::size_t>(e.fault.cause);
      if (cause < faults_by_cause_.size())
        faults_by_cause_[cause].fetch_add(1, std::memory_order_relaxed);
    }
    emit(describe_loop_event(e, joints_, options_.interfaces), emcy ? &e.drive : nullptr);
  }
}

void EventLog::record(std::string event, int priority, std::string message,
                      std::vector<std::pair<std::string, std::string>> fields) {
  EventRecord r;
  r.event = std::move(event);
  r.priority = priority;
  r.message = std::move(message);
  r.fields = std::move(fields);
  // What the loop reported before this (the state change a command waited for) comes first.
  drain();
  emit(std::move(r));
}

void EventLog::emit(EventRecord r, const hal::BusEvent* emcy) {
  r.time = wall_time_now();
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    r.sequence = ++sequence_;
    history_.push_back(r);
    while (history_.size() > options_.history) history_.pop_front();
    if (emcy != nullptr && emcy->joint < emcy_.size()) {
      std::deque<EmcyRecord>& h = emcy_[emcy->joint];
      h.push_back(EmcyRecord{r.time, emcy->code, emcy->error_register, emcy->manufacturer});
      while (h.size() > options_.emcy_history) h.pop_front();
    }
  }
  if (options_.sink == Options::Sink::kNone) return;
  if (journal_) {
    const std::vector<std::string> fields = journal_fields(r);
    std::vector<iovec> iov;
    iov.reserve(fields.size());
    for (const std::string& f : fields) iov.push_back(iovec{const_cast<char*>(f.data()), f.size()});
    if (sd_journal_sendv(iov.data(), static_cast<int>(iov.size())) == 0) return;
    // No journal after all (a socket gone): stderr keeps the event.
  }
  const std::string line = fmt::format("{}: {}", r.event, r.message);
  if (r.priority <= 3) {
    spdlog::error("{}", line);
  } else if (r.priority == 4) {
    spdlog::warn("{}", line);
  } else {
    spdlog::info("{}", line);
  }
}

nlohmann::json event_json(const EventRecord& record) {
  nlohmann::json fields = nlohmann::json::object();
  for (const auto& [name, value] : record.fields) fields[name] = value;
  return {{"sequence", record.sequence}, {"time", record.time},       {"event", record.event},
          {"priority", record.priority}, {"message", record.message}, {"fields", fields}};
}

std::uint64_t EventLog::last_sequence() {
  drain();
  const std::lock_guard<std::mutex> lock(mutex_);
  return sequence_;
}

std::array<std::uint64_t, safety::kFaultCauseCount> EventLog::faults_by_cause() const noexcept {
  std::array<std::uint64_t, safety::kFaultCauseCount> out{};
  for (std::size_t c = 0; c < out.size(); ++c)
    out[c] = faults_by_cause_[c].load(std::memory_order_relaxed);
  return out;
}

std::vector<std::vector<EmcyRecord>> EventLog::emcy_history() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::vector<EmcyRecord>> out;
  for (const std::deque<EmcyRecord>& h : emcy_) out.emplace_back(h.begin(), h.end());
  return out;
}

std::vector<EventRecord> EventLog::since(std::uint64_t after, std::size_t max) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::vector<EventRecord> out;
  for (const EventRecord& r : history_) {
    if (r.sequence <= after) continue;
    if (out.size() == max) break;
    out.push_back(r);
  }
  return out;
}

}  // namespace ctracc::app
