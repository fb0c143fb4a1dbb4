#include "ctracc/app/stream_channel.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

namespace ctracc::app {

const char* to_string(StreamEnd end) noexcept {
  switch (end) {
    case StreamEnd::kNone:
      return "none";
    case StreamEnd::kClientEnded:
      return "client ended";
    case StreamEnd::kServerRefused:
      return "refused";
    case StreamEnd::kTimeout:
      return "timeout";
    case StreamEnd::kLimits:
      return "limits";
    case StreamEnd::kStartTooFar:
      return "start too far";
    case StreamEnd::kState:
      return "state";
    case StreamEnd::kPreempted:
      return "preempted";
    case StreamEnd::kQueueFull:
      return "queue full";
  }
  return "unknown";
}

StreamChannel::StreamChannel(std::size_t dof, std::size_t queue_records)
    : dof_(dof), ring_(rt::SpscRingOptions{queue_records}, record_size(dof)) {
  notify_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (notify_fd_ < 0) throw std::system_error(errno, std::generic_category(), "eventfd");
}

StreamChannel::~StreamChannel() {
  if (notify_fd_ >= 0) ::close(notify_fd_);
}

void StreamChannel::notify() noexcept {
  const std::uint64_t one = 1;
  // EAGAIN only when the counter would overflow 2^64 - 2: the server is woken anyway.
  [[maybe_unused]] const ssize_t n = ::write(notify_fd_, &one, sizeof one);
}

}  // namespace ctracc::app
