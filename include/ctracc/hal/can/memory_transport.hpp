#pragma once
// In-memory CAN transport: what a bus sends goes to a Peer (the in-process drive emulation,
// sim::PlantDrivesPeer, or a test's own peer), what the peer injects comes back on receive(). Same
// contract as SocketCanTransport (error frames decoded into LinkHealth, no allocation after
// construction), so protocol and bus code are tested without a kernel CAN stack. Not thread-safe:
// use it from one thread (the peer runs inside send()).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "ctracc/hal/can/transport.hpp"

namespace ctracc::hal::can {

class MemoryTransport final : public CanTransport {
 public:
  struct Options {
    std::vector<std::string> interfaces{"mem0"};
    std::size_t capacity = 4096;  ///< frames queued for receive(), and frames kept in the sent log
  };

  /// Sees every frame the transport sends, synchronously, and may inject replies.
  class Peer {
   public:
    virtual ~Peer() = default;
    virtual void on_frame(const CanFrame& frame, MemoryTransport& link) noexcept = 0;
  };

  MemoryTransport() : MemoryTransport(Options{}) {}
  explicit MemoryTransport(Options options);

  void set_peer(Peer* peer) noexcept { peer_ = peer; }

  /// rt-safe. Queues a frame for receive() (a peer's reply, an error frame, garbage). Frames with
  /// stamp_ns = 0 get CLOCK_MONOTONIC at receive(). False (and counted as dropped) when full.
  bool inject(const CanFrame& frame) noexcept;
  std::size_t pending() const noexcept { return count_; }

  /// Every frame sent since the last clear_sent(), in order (up to Options::capacity).
  const std::vector<CanFrame>& sent() const noexcept { return sent_; }
  void clear_sent() noexcept { sent_.clear(); }

  /// The next `calls` send() calls accept nothing and return `status` (to test error paths).
  void fail_next_sends(std::size_t calls, TransportStatus status) noexcept {
    fail_calls_ = calls;
    fail_status_ = status;
  }

  std::size_t interface_count() const noexcept override { return names_.size(); }
  const std::string& interface_name(std::size_t index) const noexcept override {
    return names_[index];
  }
  SendResult send(std::span<const CanFrame> frames) noexcept override;  // rt-safe
  ReceiveResult receive(std::span<CanFrame> out) noexcept override;     // rt-safe
  bool wait_readable(std::int64_t timeout_ns) noexcept override;
  LinkCounters counters(std::size_t index) const noexcept override {
    return health_[index].counters();
  }
  LinkState link_state(std::size_t index) const noexcept override { return health_[index].state(); }

 private:
  std::vector<std::string> names_;
  std::vector<LinkHealth> health_;
  std::vector<CanFrame> ring_;
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  std::vector<CanFrame> sent_;
  Peer* peer_ = nullptr;
  std::size_t fail_calls_ = 0;
  TransportStatus fail_status_ = TransportStatus::kOk;
};

}  // namespace ctracc::hal::can
