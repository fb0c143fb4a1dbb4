#include "ctracc/app/event_log.hpp"

#include <fmt/format.h>
#include <pthread.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <systemd/sd-journal.h>
#include <time.h>

#include <array>
#include <cctype>
#include <chrono>
#include <cstdlib>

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
    out.push_back(name + "=" + value);
  }
  return out;
}

EventRecord describe_loop_event(const LoopEvent& e, const std::vector<std::string>& joints) {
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
      break;
    case LoopEventKind::kOverruns:
      r.event = "overruns";
      r.priority = 4;
      r.message = fmt::format("{} loop period{} missed since the last report (t = {:.3f} s)",
                              e.count, e.count == 1 ? "" : "s", e.loop_time_s);
      r.fields.emplace_back("MISSED_PERIODS", std::to_string(e.count));
      break;
  }
  return r;
}

EventLog::EventLog(Options options, std::vector<std::string> joint_names)
    : options_(options),
      joints_(std::move(joint_names)),
      ring_(rt::SpscRingOptions{options.ring_records}, kLoopEventWidth) {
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
  while (ring_.try_pop(record))
    emit(describe_loop_event(decode_loop_event(record.data()), joints_));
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

void EventLog::emit(EventRecord r) {
  r.time = wall_time_now();
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    r.sequence = ++sequence_;
    history_.push_back(r);
    while (history_.size() > options_.history) history_.pop_front();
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
