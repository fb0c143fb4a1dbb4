#include "ctracc/hal/can/memory_transport.hpp"

#include <time.h>

#include "ctracc/hal/can/monotonic_clock.hpp"
#include "ctracc/hal/joint_bus.hpp"

namespace ctracc::hal::can {

MemoryTransport::MemoryTransport(Options options) : names_(std::move(options.interfaces)) {
  if (names_.empty()) throw HalError("MemoryTransport: no interface configured");
  if (names_.size() > 255) throw HalError("MemoryTransport: more than 255 interfaces");
  if (options.capacity == 0) throw HalError("MemoryTransport: capacity must be positive");
  health_.resize(names_.size());
  ring_.resize(options.capacity);
  sent_.reserve(options.capacity);
}

bool MemoryTransport::inject(const CanFrame& frame) noexcept {
  if (frame.interface >= names_.size()) return false;
  if (count_ == ring_.size()) {
    ++health_[frame.interface].counters().rx_dropped;
    return false;
  }
  ring_[(head_ + count_) % ring_.size()] = frame;
  ++count_;
  return true;
}

SendResult MemoryTransport::send(std::span<const CanFrame> frames) noexcept {
  SendResult result;
  if (fail_calls_ > 0) {
    --fail_calls_;
    result.status = fail_status_;
    for (const CanFrame& f : frames) {
      if (f.interface < names_.size()) ++health_[f.interface].counters().send_errors;
    }
    return result;
  }
  for (const CanFrame& f : frames) {
    if (f.interface >= names_.size() || (!f.is_error() && !is_well_formed(f))) {
      result.status = TransportStatus::kInvalidFrame;
      if (f.interface < names_.size()) ++health_[f.interface].counters().send_errors;
      continue;
    }
    ++health_[f.interface].counters().frames_sent;
    ++result.sent;
    if (sent_.size() < sent_.capacity()) sent_.push_back(f);
    if (peer_ != nullptr) peer_->on_frame(f, *this);
  }
  return result;
}

ReceiveResult MemoryTransport::receive(std::span<CanFrame> out) noexcept {
  ReceiveResult result;
  const std::int64_t now = monotonic_ns();
  while (count_ > 0) {
    if (result.received == out.size()) {
      result.more = true;
      break;
    }
    CanFrame f = ring_[head_];
    head_ = (head_ + 1) % ring_.size();
    --count_;
    if (f.stamp_ns == 0) f.stamp_ns = now;
    LinkHealth& h = health_[f.interface];
    if (f.is_error()) {
      ErrorFrameInfo info;
      if (decode_error_frame(f, info)) {
        result.events |= h.apply(info);
      } else {
        ++h.counters().receive_errors;
      }
      continue;
    }
    out[result.received++] = f;
    ++h.counters().frames_received;
  }
  for (const LinkHealth& h : health_) {
    if (h.state() == LinkState::kBusOff) result.status = TransportStatus::kBusOff;
  }
  return result;
}

bool MemoryTransport::wait_readable(std::int64_t timeout_ns) noexcept {
  if (count_ > 0) return true;
  // Nothing can arrive while we wait (the peer only runs inside send()): just let the time pass,
  // so that set-up timeouts behave as on a real bus.
  if (timeout_ns > 0) {
    timespec ts{static_cast<time_t>(timeout_ns / 1'000'000'000),
                static_cast<long>(timeout_ns % 1'000'000'000)};
    nanosleep(&ts, nullptr);
  }
  return count_ > 0;
}

}  // namespace ctracc::hal::can
