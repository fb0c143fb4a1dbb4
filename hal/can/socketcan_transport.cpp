#include "ctracc/hal/can/socketcan_transport.hpp"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <system_error>

#include "ctracc/common/errno_text.hpp"
#include "ctracc/hal/joint_bus.hpp"

namespace ctracc::hal::can {

namespace {

[[noreturn]] void fail(const std::string& iface, const std::string& what, int err) {
  std::string msg =
      "CAN interface '" + iface + "': " + what + " failed: " + common::errno_text(err);
  if (err == EAFNOSUPPORT || err == EPROTONOSUPPORT) {
    msg +=
        " -- this kernel has no SocketCAN support (PF_CAN/CAN_RAW); load the can and can_raw "
        "modules (modprobe can_raw) or run inside the vcan test VM";
  }
  throw HalError(msg);
}

std::int64_t clock_ns(clockid_t clock) noexcept {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Control buffer large enough for a timestamp (3 timespecs for SO_TIMESTAMPING) and the
// SO_RXQ_OVFL drop counter.
constexpr std::size_t kControlBytes =
    CMSG_SPACE(3 * sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t)) + 64;

}  // namespace

const char* to_string(TransportStatus status) noexcept {
  switch (status) {
    case TransportStatus::kOk:
      return "ok";
    case TransportStatus::kWouldBlock:
      return "would-block";
    case TransportStatus::kInvalidFrame:
      return "invalid-frame";
    case TransportStatus::kBusOff:
      return "bus-off";
    case TransportStatus::kIoError:
      return "io-error";
  }
  return "unknown";
}

const char* to_string(TimestampSource source) noexcept {
  switch (source) {
    case TimestampSource::kNone:
      return "none";
    case TimestampSource::kTimestamping:
      return "SO_TIMESTAMPING";
    case TimestampSource::kTimestampNs:
      return "SO_TIMESTAMPNS";
    case TimestampSource::kTimestamp:
      return "SO_TIMESTAMP";
  }
  return "unknown";
}

struct SocketCanTransport::Socket {
  std::string name;
  int fd = -1;
  int rcvbuf = 0;
  TimestampSource stamps = TimestampSource::kNone;
  std::uint32_t last_drop_count = 0;
  LinkHealth health;
  // Preallocated sendmmsg/recvmmsg state (batch_size entries each).
  std::vector<canfd_frame> tx_wire, rx_wire;
  std::vector<iovec> tx_iov, rx_iov;
  std::vector<mmsghdr> tx_msgs, rx_msgs;
  std::vector<unsigned char> rx_control;

  ~Socket() {
    if (fd >= 0) ::close(fd);
  }
};

SocketCanTransport::SocketCanTransport(Options options) : options_(std::move(options)) {
  if (options_.interfaces.empty())
    throw HalError("SocketCanTransport: no CAN interface configured");
  if (options_.interfaces.size() > kMaxInterfaces) {
    throw HalError("SocketCanTransport: " + std::to_string(options_.interfaces.size()) +
                   " interfaces configured, at most " + std::to_string(kMaxInterfaces) +
                   " are supported");
  }
  if (options_.batch_size == 0) options_.batch_size = 1;
  const std::size_t batch = options_.batch_size;

  for (const auto& cfg : options_.interfaces) {
    auto s = std::make_unique<Socket>();
    s->name = cfg.name;
    if (cfg.name.empty() || cfg.name.size() >= IFNAMSIZ) {
      throw HalError("CAN interface '" + cfg.name + "': name must have 1 to " +
                     std::to_string(IFNAMSIZ - 1) + " characters");
    }
    for (const auto& other : sockets_) {
      if (other->name == cfg.name) throw HalError("CAN interface '" + cfg.name + "' listed twice");
    }
    // The socket first: on a kernel without PF_CAN this is the call that says so.
    s->fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (s->fd < 0) fail(cfg.name, "socket(PF_CAN, SOCK_RAW, CAN_RAW)", errno);

    const unsigned int ifindex = ::if_nametoindex(cfg.name.c_str());
    if (ifindex == 0) {
      const int err = errno;
      throw HalError("CAN interface '" + cfg.name + "' does not exist (if_nametoindex: " +
                     common::errno_text(err) + "); create it, e.g. 'ip link add dev " + cfg.name +
                     " type vcan && ip link set " + cfg.name + " up'");
    }

    if (!cfg.filters.empty()) {
      if (cfg.filters.size() > CAN_RAW_FILTER_MAX) {
        throw HalError("CAN interface '" + cfg.name + "': " + std::to_string(cfg.filters.size()) +
                       " receive filters, the kernel accepts at most " +
                       std::to_string(CAN_RAW_FILTER_MAX));
      }
      std::vector<can_filter> filters;
      filters.reserve(cfg.filters.size());
      for (const auto& f : cfg.filters) {
        can_filter k{};
        // Match the identifier format and exclude remote frames: the flag bits are part of the
        // mask (Documentation/networking/can.rst, "RAW socket option CAN_RAW_FILTER").
        k.can_id = f.extended ? ((f.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (f.id & CAN_SFF_MASK);
        k.can_mask = (f.extended ? (f.mask & CAN_EFF_MASK) : (f.mask & CAN_SFF_MASK)) |
                     CAN_EFF_FLAG | CAN_RTR_FLAG;
        filters.push_back(k);
      }
      if (::setsockopt(s->fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                       static_cast<socklen_t>(filters.size() * sizeof(can_filter))) != 0) {
        fail(cfg.name, "setsockopt(CAN_RAW_FILTER)", errno);
      }
    }

    const can_err_mask_t err_mask = options_.error_mask & CAN_ERR_MASK;
    if (::setsockopt(s->fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) != 0) {
      fail(cfg.name, "setsockopt(CAN_RAW_ERR_FILTER)", errno);
    }
    if (options_.fd_frames) {
      const int on = 1;
      if (::setsockopt(s->fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on)) != 0) {
        fail(cfg.name, "setsockopt(CAN_RAW_FD_FRAMES) (CAN FD)", errno);
      }
    }
    if (options_.receive_buffer_bytes > 0) {
      const int bytes = options_.receive_buffer_bytes;
      if (::setsockopt(s->fd, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof(bytes)) != 0) {
        fail(cfg.name, "setsockopt(SO_RCVBUF)", errno);
      }
    }
    socklen_t len = sizeof(s->rcvbuf);
    if (::getsockopt(s->fd, SOL_SOCKET, SO_RCVBUF, &s->rcvbuf, &len) != 0) s->rcvbuf = 0;

    // Count of frames the kernel dropped because the receive queue was full, as a cmsg.
    const int on = 1;
    (void)::setsockopt(s->fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof(on));

    if (options_.kernel_timestamps) {
      const int ts_flags = SOF_TIMESTAMPING_RX_SOFTWARE | SOF_TIMESTAMPING_SOFTWARE;
      if (::setsockopt(s->fd, SOL_SOCKET, SO_TIMESTAMPING, &ts_flags, sizeof(ts_flags)) == 0) {
        s->stamps = TimestampSource::kTimestamping;
      } else if (::setsockopt(s->fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on)) == 0) {
        s->stamps = TimestampSource::kTimestampNs;
      } else if (::setsockopt(s->fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof(on)) == 0) {
        s->stamps = TimestampSource::kTimestamp;
      }
    }

    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(ifindex);
    if (::bind(s->fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
      fail(cfg.name, "bind()", errno);
    }

    s->tx_wire.resize(batch);
    s->rx_wire.resize(batch);
    s->tx_iov.resize(batch);
    s->rx_iov.resize(batch);
    s->tx_msgs.resize(batch);
    s->rx_msgs.resize(batch);
    s->rx_control.resize(batch * kControlBytes);
    for (std::size_t k = 0; k < batch; ++k) {
      s->rx_iov[k].iov_base = &s->rx_wire[k];
      s->rx_iov[k].iov_len = sizeof(canfd_frame);
      s->tx_iov[k].iov_base = &s->tx_wire[k];
    }
    sockets_.push_back(std::move(s));
  }
}

SocketCanTransport::~SocketCanTransport() = default;

std::size_t SocketCanTransport::interface_count() const noexcept {
  return sockets_.size();
}

const std::string& SocketCanTransport::interface_name(std::size_t index) const noexcept {
  return sockets_[index]->name;
}

SendResult SocketCanTransport::send(std::span<const CanFrame> frames) noexcept {
  SendResult result;
  const std::size_t batch = options_.batch_size;
  for (std::size_t i = 0; i < sockets_.size(); ++i) {
    Socket& s = *sockets_[i];
    std::size_t pos = 0;
    bool blocked = false;
    while (pos < frames.size() && !blocked) {
      std::size_t n = 0;
      for (; pos < frames.size() && n < batch; ++pos) {
        const CanFrame& f = frames[pos];
        if (f.interface != i) continue;
        canfd_frame& w = s.tx_wire[n];
        std::memset(&w, 0, sizeof(w));
        if (f.is_error()) {
          // Only virtual buses accept these (used by tests to inject controller errors).
          if (f.len != 8 || (f.id & ~CAN_ERR_MASK) != 0) {
            result.status = TransportStatus::kInvalidFrame;
            ++s.health.counters().send_errors;
            continue;
          }
          w.can_id = CAN_ERR_FLAG | f.id;
        } else {
          if (!is_well_formed(f) || (f.is_fd() && !options_.fd_frames)) {
            result.status = TransportStatus::kInvalidFrame;
            ++s.health.counters().send_errors;
            continue;
          }
          w.can_id =
              f.id | (f.is_extended() ? CAN_EFF_FLAG : 0u) | (f.is_remote() ? CAN_RTR_FLAG : 0u);
        }
        w.len = f.len;
        if (f.is_fd()) {
          w.flags = CANFD_FDF | ((f.flags & kBitRateSwitch) ? CANFD_BRS : 0) |
                    ((f.flags & kErrorState) ? CANFD_ESI : 0);
        }
        std::memcpy(w.data, f.data.data(), f.len);
        s.tx_iov[n].iov_len = f.is_fd() ? CANFD_MTU : CAN_MTU;
        msghdr& h = s.tx_msgs[n].msg_hdr;
        h = msghdr{};
        h.msg_iov = &s.tx_iov[n];
        h.msg_iovlen = 1;
        ++n;
      }
      std::size_t done = 0;
      while (done < n) {
        const int r = ::sendmmsg(s.fd, s.tx_msgs.data() + done, static_cast<unsigned>(n - done),
                                 MSG_DONTWAIT);
        if (r > 0) {
          done += static_cast<std::size_t>(r);
          continue;
        }
        if (r < 0 && errno == EINTR) continue;
        const int err = r < 0 ? errno : EAGAIN;
        s.health.counters().send_errors += n - done;
        if (err == EAGAIN || err == EWOULDBLOCK || err == ENOBUFS) {
          if (result.status == TransportStatus::kOk) result.status = TransportStatus::kWouldBlock;
        } else {
          result.status = TransportStatus::kIoError;
        }
        blocked = true;
        break;
      }
      s.health.counters().frames_sent += done;
      result.sent += done;
    }
    if (blocked) {
      // Frames of this interface after the failure are not attempted; count them as unsent.
      for (; pos < frames.size(); ++pos) {
        if (frames[pos].interface == i) ++s.health.counters().send_errors;
      }
    }
  }
  for (const CanFrame& f : frames) {
    if (f.interface >= sockets_.size()) result.status = TransportStatus::kInvalidFrame;
  }
  return result;
}

ReceiveResult SocketCanTransport::receive(std::span<CanFrame> out) noexcept {
  ReceiveResult result;
  // Kernel timestamps are CLOCK_REALTIME; shift them onto CLOCK_MONOTONIC with the offset of
  // this instant (error: the clock slew since reception, negligible within one tick).
  const std::int64_t mono_now = clock_ns(CLOCK_MONOTONIC);
  const std::int64_t offset = mono_now - clock_ns(CLOCK_REALTIME);
  const std::size_t batch = options_.batch_size;

  for (std::size_t i = 0; i < sockets_.size(); ++i) {
    Socket& s = *sockets_[i];
    for (;;) {
      const std::size_t room = out.size() - result.received;
      if (room == 0) {
        result.more = true;
        break;
      }
      const std::size_t want = std::min(batch, room);
      for (std::size_t k = 0; k < want; ++k) {
        msghdr& h = s.rx_msgs[k].msg_hdr;
        h = msghdr{};
        h.msg_iov = &s.rx_iov[k];
        h.msg_iovlen = 1;
        h.msg_control = s.rx_control.data() + k * kControlBytes;
        h.msg_controllen = kControlBytes;
        s.rx_msgs[k].msg_len = 0;
      }
      const int r =
          ::recvmmsg(s.fd, s.rx_msgs.data(), static_cast<unsigned>(want), MSG_DONTWAIT, nullptr);
      if (r < 0) {
        const int err = errno;
        if (err == EINTR) continue;
        if (err != EAGAIN && err != EWOULDBLOCK) {
          ++s.health.counters().receive_errors;
          result.status = TransportStatus::kIoError;
        }
        break;
      }
      for (int k = 0; k < r; ++k) {
        mmsghdr& m = s.rx_msgs[static_cast<std::size_t>(k)];
        const canfd_frame& w = s.rx_wire[static_cast<std::size_t>(k)];
        if (m.msg_len != CAN_MTU && m.msg_len != CANFD_MTU) {
          ++s.health.counters().receive_errors;
          continue;
        }
        std::int64_t stamp = mono_now;
        for (cmsghdr* c = CMSG_FIRSTHDR(&m.msg_hdr); c != nullptr; c = CMSG_NXTHDR(&m.msg_hdr, c)) {
          if (c->cmsg_level != SOL_SOCKET) continue;
          if (c->cmsg_type == SO_TIMESTAMPING || c->cmsg_type == SO_TIMESTAMPNS) {
            timespec ts{};  // SO_TIMESTAMPING: ts[0] is the software stamp
            std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
            if (ts.tv_sec != 0 || ts.tv_nsec != 0) {
              stamp = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec + offset;
            }
          } else if (c->cmsg_type == SO_TIMESTAMP) {
            timeval tv{};
            std::memcpy(&tv, CMSG_DATA(c), sizeof(tv));
            stamp = static_cast<std::int64_t>(tv.tv_sec) * 1'000'000'000 +
                    static_cast<std::int64_t>(tv.tv_usec) * 1000 + offset;
          } else if (c->cmsg_type == SO_RXQ_OVFL) {
            std::uint32_t drops = 0;
            std::memcpy(&drops, CMSG_DATA(c), sizeof(drops));
            if (drops != s.last_drop_count) {
              s.health.counters().rx_dropped += drops - s.last_drop_count;  // modulo 2^32
              s.last_drop_count = drops;
              result.events |= kEventRxOverflow;
            }
          }
        }
        if ((w.can_id & CAN_ERR_FLAG) != 0) {
          CanFrame e;
          e.flags = kErrorFrame;
          e.id = w.can_id & CAN_ERR_MASK;
          e.len = std::min<std::uint8_t>(w.len, 8);
          e.interface = static_cast<std::uint8_t>(i);
          e.stamp_ns = stamp;
          std::memcpy(e.data.data(), w.data, e.len);
          ErrorFrameInfo info;
          if (decode_error_frame(e, info)) {
            result.events |= s.health.apply(info);
          } else {
            ++s.health.counters().receive_errors;
          }
          continue;
        }
        CanFrame& f = out[result.received];
        f.flags = 0;
        if ((w.can_id & CAN_EFF_FLAG) != 0) {
          f.flags |= kExtendedId;
          f.id = w.can_id & CAN_EFF_MASK;
        } else {
          f.id = w.can_id & CAN_SFF_MASK;
        }
        if ((w.can_id & CAN_RTR_FLAG) != 0) f.flags |= kRemote;
        const std::size_t max_len = m.msg_len == CANFD_MTU ? kFdMaxLength : kClassicMaxLength;
        f.len = static_cast<std::uint8_t>(std::min<std::size_t>(w.len, max_len));
        if (m.msg_len == CANFD_MTU) {
          f.flags |= kFd;
          if ((w.flags & CANFD_BRS) != 0) f.flags |= kBitRateSwitch;
          if ((w.flags & CANFD_ESI) != 0) f.flags |= kErrorState;
        }
        f.interface = static_cast<std::uint8_t>(i);
        f.stamp_ns = stamp;
        std::memcpy(f.data.data(), w.data, f.len);
        ++result.received;
        ++s.health.counters().frames_received;
      }
      if (static_cast<std::size_t>(r) < want) break;  // queue drained
    }
    if (s.health.state() == LinkState::kBusOff && result.status == TransportStatus::kOk) {
      result.status = TransportStatus::kBusOff;
    }
  }
  return result;
}

bool SocketCanTransport::wait_readable(std::int64_t timeout_ns) noexcept {
  std::array<pollfd, kMaxInterfaces> fds{};
  const std::size_t n = sockets_.size();
  for (std::size_t i = 0; i < n; ++i) {
    fds[i].fd = sockets_[i]->fd;
    fds[i].events = POLLIN;
  }
  timespec ts{};
  if (timeout_ns > 0) {
    ts.tv_sec = static_cast<time_t>(timeout_ns / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(timeout_ns % 1'000'000'000);
  }
  for (;;) {
    const int r = ::ppoll(fds.data(), n, &ts, nullptr);
    if (r < 0 && errno == EINTR) continue;
    return r > 0;
  }
}

LinkCounters SocketCanTransport::counters(std::size_t index) const noexcept {
  return sockets_[index]->health.counters();
}

LinkState SocketCanTransport::link_state(std::size_t index) const noexcept {
  return sockets_[index]->health.state();
}

int SocketCanTransport::receive_buffer_bytes(std::size_t index) const noexcept {
  return sockets_[index]->rcvbuf;
}

TimestampSource SocketCanTransport::timestamp_source(std::size_t index) const noexcept {
  return sockets_[index]->stamps;
}

int SocketCanTransport::native_handle(std::size_t index) const noexcept {
  return sockets_[index]->fd;
}

}  // namespace ctracc::hal::can
