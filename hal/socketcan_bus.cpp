#include "ctracc/hal/socketcan_bus.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "bus_text.hpp"
#include "cia402_channel.hpp"
#include "ctracc/hal/can/monotonic_clock.hpp"
#include "ctracc/hal/can/socketcan_transport.hpp"
#include "ctracc/hal/protocol/nmt.hpp"
#include "ctracc/hal/protocol/sync.hpp"
#include "drive_channel.hpp"
#include "mit_channel.hpp"

namespace ctracc::hal {

namespace canopen = protocol::canopen;
using detail::to_ns;

// What one channel may do on the bus while it starts: its frames go to its own interface.
class SocketCanBus::Link final : public ChannelLink {
 public:
  Link(SocketCanBus& bus, std::size_t joint) : bus_(bus), joint_(joint) {}
  void send(const can::CanFrame& frame, const std::string& context) override {
    can::CanFrame f = frame;
    f.interface = bus_.transport_interface(joint_);
    const can::SendResult r = bus_.transport_->send(std::span<const can::CanFrame>(&f, 1));
    if (r.sent != 1) {
      ++bus_.send_errors_;
      throw HalError(context + ": could not send " + detail::hex(f.id, 3) + " (" +
                     can::to_string(r.status) + ")");
    }
    ++bus_.frames_sent_;
  }
  bool wait_until(const std::function<bool()>& done, double timeout_s) override {
    return bus_.wait_until(done, timeout_s);
  }
  std::int64_t now_ns() const noexcept override { return bus_.clock_(); }

 private:
  SocketCanBus& bus_;
  std::size_t joint_;
};

SocketCanBus::SocketCanBus(Options options) : SocketCanBus(std::move(options), nullptr, nullptr) {}

SocketCanBus::SocketCanBus(Options options, std::unique_ptr<can::CanTransport> transport,
                           Clock clock)
    : plan_(plan_bus(std::move(options))),
      transport_(std::move(transport)),
      clock_(clock != nullptr ? clock : &can::monotonic_ns),
      reads_kernel_(!transport_ || plan_.options.interface_reader),
      events_(std::make_unique<BusEventQueue>()) {
  for (const InterfacePlan& ifc : plan_.interfaces) interface_names_.push_back(ifc.name);
  for (const JointPlan& j : plan_.joints) {
    if (j.options.protocol == DriveProtocol::kCia402) {
      channels_.push_back(std::make_unique<Cia402Channel>(j, plan_.options));
    } else {
      channels_.push_back(std::make_unique<MitChannel>(j, plan_.options));
    }
    channels_.back()->attach_events(events_.get(),
                                    static_cast<std::uint32_t>(channels_.size() - 1));
  }
  transport_index_.assign(plan_.interfaces.size(), 0);
  link_states_.assign(plan_.interfaces.size(), can::LinkState::kErrorActive);
  if (transport_) {
    for (std::size_t i = 0; i < plan_.interfaces.size(); ++i) {
      bool found = false;
      for (std::size_t t = 0; t < transport_->interface_count(); ++t) {
        if (transport_->interface_name(t) == plan_.interfaces[i].name) {
          transport_index_[i] = t;
          found = true;
        }
      }
      if (!found) {
        throw HalError("SocketCAN bus: the transport has no interface '" +
                       plan_.interfaces[i].name + "'");
      }
    }
  }
  // Frame buffers sized once: every command frame of a tick plus SYNC and heartbeat per
  // interface (and the stop's SDO fallback), and room to drain a few ticks of feedback per call.
  std::size_t frames = plan_.interfaces.size() * 3 + 8 + 1;  // + an SDO service frame
  for (const auto& c : channels_) frames += c->max_command_frames() + 2;
  tx_.resize(frames);
  rx_.resize(std::max<std::size_t>(256, channels_.size() * 16));
}

SocketCanBus::~SocketCanBus() {
  stop();
}

std::uint8_t SocketCanBus::transport_interface(std::size_t joint) const noexcept {
  return static_cast<std::uint8_t>(transport_index_[plan_.joints[joint].interface]);
}

void SocketCanBus::open_transport() {
  if (transport_) return;
  can::SocketCanTransport::Options t;
  t.receive_buffer_bytes = plan_.options.receive_buffer_bytes;
  t.kernel_timestamps = plan_.options.kernel_timestamps;
  for (std::size_t i = 0; i < plan_.interfaces.size(); ++i) {
    const InterfacePlan& ifc = plan_.interfaces[i];
    can::SocketCanInterface si;
    si.name = ifc.name;
    for (std::uint32_t id : ifc.receive_ids)
      si.filters.push_back({id, can::kStandardIdMask, false});
    t.fd_frames = t.fd_frames || ifc.options.fd_frames;
    t.interfaces.push_back(std::move(si));
    transport_index_[i] = i;
  }
  transport_ = std::make_unique<can::SocketCanTransport>(std::move(t));
}

void SocketCanBus::pump(std::int64_t timeout_ns) noexcept {
  transport_->wait_readable(timeout_ns);
  for (;;) {
    const can::ReceiveResult r = transport_->receive(rx_);
    const std::int64_t now = clock_();
    for (std::size_t k = 0; k < r.received; ++k) dispatch(rx_[k], now);
    if (!r.more) break;
  }
}

bool SocketCanBus::wait_until(const std::function<bool()>& done, double timeout_s) {
  const std::int64_t deadline = clock_() + to_ns(timeout_s);
  for (;;) {
    const std::int64_t now = clock_();
    std::size_t n = 0;
    maybe_send_heartbeat(now, tx_.data(), n);
    if (n > 0) frames_sent_ += transport_->send(std::span<const can::CanFrame>(tx_.data(), n)).sent;
    if (done()) return true;
    if (now >= deadline) return false;
    pump(std::min<std::int64_t>(deadline - now, 5'000'000));
  }
}

void SocketCanBus::maybe_send_heartbeat(std::int64_t now, can::CanFrame* out,
                                        std::size_t& n) noexcept {
  const SocketCanBusOptions& o = plan_.options;
  if (!(o.host_heartbeat_period_s > 0)) return;
  if (last_heartbeat_ns_ != 0 && now - last_heartbeat_ns_ < to_ns(o.host_heartbeat_period_s)) {
    return;
  }
  last_heartbeat_ns_ = now;
  for (std::size_t i = 0; i < plan_.interfaces.size(); ++i) {
    if (!plan_.interfaces[i].has_cia402) continue;
    can::CanFrame f = canopen::encode_heartbeat(o.host_node_id, canopen::NmtState::kOperational);
    f.interface = static_cast<std::uint8_t>(transport_index_[i]);
    out[n++] = f;
  }
}

void SocketCanBus::dispatch(const can::CanFrame& f, std::int64_t now) noexcept {
  ++frames_received_;
  if (f.interface >= transport_->interface_count() || f.is_extended() ||
      f.id > can::kStandardIdMask) {
    ++malformed_;
    return;
  }
  // The transport's interface back to ours.
  const InterfacePlan* ifc = nullptr;
  for (std::size_t i = 0; i < plan_.interfaces.size(); ++i) {
    if (transport_index_[i] == f.interface) ifc = &plan_.interfaces[i];
  }
  if (ifc == nullptr) {
    ++malformed_;
    return;
  }
  const DispatchEntry& e = ifc->by_id[f.id];
  std::size_t joint = e.joint;
  if (e.kind == FrameKind::kNone) {
    ++malformed_;  // unknown identifier
    return;
  }
  if (e.kind == FrameKind::kMitReply) {
    // Every actuator replies to the same master id; byte 0 names the motor.
    const std::int16_t j = f.len < 1 ? InterfacePlan::kNoMotor : ifc->mit_by_motor[f.data[0]];
    if (j == InterfacePlan::kNoMotor) {
      ++malformed_;
      return;
    }
    joint = static_cast<std::size_t>(j);
  }
  const std::int64_t stamp = f.stamp_ns != 0 ? f.stamp_ns : now;
  switch (channels_[joint]->on_frame(e, f, stamp, started_)) {
    case FrameUse::kUsed:
      break;
    case FrameUse::kMalformed:
      ++malformed_;
      break;
    case FrameUse::kLate:
      ++late_replies_;
      break;
  }
}

void SocketCanBus::wait_first_feedback() {
  // One SYNC per CANopen interface: every drive answers with its TPDOs; MIT motors answered the
  // start-up commands already (and answer every command).
  for (auto& c : channels_) c->expect_first_feedback();
  std::size_t n = 0;
  for (std::size_t i = 0; i < plan_.interfaces.size(); ++i) {
    if (!plan_.interfaces[i].has_cia402) continue;
    tx_[n] = canopen::encode_sync();
    tx_[n++].interface = static_cast<std::uint8_t>(transport_index_[i]);
  }
  if (n == 0) return;
  const can::SendResult r = transport_->send(std::span<const can::CanFrame>(tx_.data(), n));
  frames_sent_ += r.sent;
  if (r.sent != n) {
    throw HalError("SocketCAN bus: could not send SYNC (" + std::string(can::to_string(r.status)) +
                   ")");
  }
  const auto all_in = [this] {
    return std::all_of(channels_.begin(), channels_.end(),
                       [](const auto& c) { return c->has_first_feedback(); });
  };
  if (wait_until(all_in, plan_.options.response_timeout_s)) return;
  for (const auto& c : channels_) {
    if (!c->has_first_feedback()) throw HalError(c->first_feedback_missing());
  }
}

can::CanInterfaceReader SocketCanBus::reader() const {
  if (plan_.options.interface_reader) return plan_.options.interface_reader;
  return &can::read_can_interface;
}

void SocketCanBus::check_interfaces() {
  interface_lines_.clear();
  if (!reads_kernel_) return;  // in-memory: no kernel
  const can::CanInterfaceReader read = reader();
  for (const InterfacePlan& ifc : plan_.interfaces) {
    const can::CanInterfaceInfo info = read(ifc.name);
    const auto configured = static_cast<std::uint32_t>(std::llround(ifc.options.bitrate_bps));
    if (info.bittiming_known && info.bitrate_bps != configured) {
      throw HalError("SocketCAN bus: " + ifc.name + " runs at " + std::to_string(info.bitrate_bps) +
                     " bit/s, but hal.socketcan.interfaces gives bitrate_bps " +
                     std::to_string(configured) + " (set it with `ip link set " + ifc.name +
                     " type can bitrate " + std::to_string(configured) +
                     "`; the daemon does not change the interface)");
    }
    if (info.state_known && (info.state == "bus-off" || info.state == "stopped")) {
      throw HalError("SocketCAN bus: " + ifc.name + ": the CAN controller is " + info.state +
                     " (bring it up, or restart it: `ip link set " + ifc.name +
                     " type can restart`)");
    }
    interface_lines_.push_back(info.describe());
  }
}

std::vector<std::string> SocketCanBus::link_report() const {
  std::vector<std::string> lines;
  if (!reads_kernel_) return lines;  // an in-memory bus has no kernel interfaces
  const can::CanInterfaceReader read = reader();
  for (const InterfacePlan& ifc : plan_.interfaces) lines.push_back(read(ifc.name).describe());
  return lines;
}

void SocketCanBus::start() {
  if (started_) return;
  for (const InterfacePlan& ifc : plan_.interfaces) {
    if (!ifc.load.ok) throw HalError("SocketCAN bus: " + ifc.load.message);
  }
  check_interfaces();
  open_transport();
  try {
    // Forget whatever is queued from before (answers to an earlier stop()).
    for (int k = 0; k < 16; ++k) {
      const can::ReceiveResult r = transport_->receive(rx_);
      if (r.received == 0) break;
    }
    last_heartbeat_ns_ = 0;
    for (std::size_t k = 0; k < channels_.size(); ++k) {
      Link link(*this, k);
      channels_[k]->start(link);
    }
    wait_first_feedback();
  } catch (...) {
    shutdown_drives();
    throw;
  }
  const std::int64_t now = clock_();
  for (auto& c : channels_) c->on_started(now);
  started_ = true;
}

BusStatus SocketCanBus::read(JointState& state) noexcept {
  if (!started_) return BusStatus::kNotStarted;
  const std::size_t dof = channels_.size();
  if (state.dof() != dof || static_cast<std::size_t>(state.q.size()) != dof ||
      static_cast<std::size_t>(state.dq.size()) != dof ||
      static_cast<std::size_t>(state.tau.size()) != dof) {
    return BusStatus::kBusError;
  }
  bool bus_error = false;
  for (;;) {
    const can::ReceiveResult r = transport_->receive(rx_);
    const std::int64_t now = clock_();
    for (std::size_t k = 0; k < r.received; ++k) dispatch(rx_[k], now);
    if (r.status != can::TransportStatus::kOk) bus_error = true;
    if (!r.more) break;
  }
  const std::int64_t now = clock_();
  std::uint64_t error_frames = 0;
  for (std::size_t i = 0; i < transport_index_.size(); ++i) {
    const std::size_t t = transport_index_[i];
    error_frames += transport_->counters(t).error_frames;
    const can::LinkState ls = transport_->link_state(t);
    if (ls == can::LinkState::kBusOff) bus_error = true;
    // The controller's fault confinement state (ISO 11898-1), from the kernel's error frames:
    // each change is an event.
    if (ls != link_states_[i]) {
      link_states_[i] = ls;
      BusEvent e;
      e.kind = BusEventKind::kLinkState;
      e.link = static_cast<std::uint32_t>(i);
      e.stamp_ns = now;
      e.value = static_cast<std::uint32_t>(ls);
      events_->push(e);
    }
  }
  bus_errors_.store(error_frames, std::memory_order_relaxed);

  bool partial = false, fault = false;
  for (std::size_t k = 0; k < dof; ++k) {
    const ChannelSample s = channels_[k]->sample(now);
    const auto i = static_cast<Eigen::Index>(k);
    state.q[i] = s.q;
    state.dq[i] = s.dq;
    state.tau[i] = s.tau;
    state.stamp_ns[k] = s.stamp_ns;
    state.drive_fault[k] = s.fault;
    if (!s.fresh) partial = true;
    if (s.fault != 0) fault = true;
  }
  if (bus_error) return BusStatus::kBusError;
  if (fault) return BusStatus::kDriveFault;
  if (partial) return BusStatus::kPartialFeedback;
  return BusStatus::kOk;
}

BusStatus SocketCanBus::write(const Eigen::Ref<const Eigen::VectorXd>& tau) noexcept {
  if (!started_) return BusStatus::kNotStarted;
  if (static_cast<std::size_t>(tau.size()) != channels_.size()) return BusStatus::kBusError;
  std::size_t n = 0;
  for (std::size_t k = 0; k < channels_.size(); ++k) {
    const std::size_t first = n;
    n += channels_[k]->encode_command(tau[static_cast<Eigen::Index>(k)], &tx_[n]);
    for (std::size_t f = first; f < n; ++f) tx_[f].interface = transport_interface(k);
  }
  // SYNC after the RPDOs: the drives apply the set-points and sample their feedback on it.
  for (std::size_t i = 0; i < plan_.interfaces.size(); ++i) {
    if (!plan_.interfaces[i].has_cia402) continue;
    tx_[n] = canopen::encode_sync();
    tx_[n++].interface = static_cast<std::uint8_t>(transport_index_[i]);
  }
  const std::int64_t now = clock_();
  n += service_tick(now, &tx_[n]);  // after the SYNC: the cyclic exchange goes first
  maybe_send_heartbeat(now, tx_.data(), n);
  const can::SendResult r = transport_->send(std::span<const can::CanFrame>(tx_.data(), n));
  frames_sent_.fetch_add(r.sent, std::memory_order_relaxed);
  if (r.sent != n || r.status != can::TransportStatus::kOk) {
    send_errors_.fetch_add(n - r.sent, std::memory_order_relaxed);
    return BusStatus::kBusError;
  }
  return BusStatus::kOk;
}

void SocketCanBus::shutdown_drives() noexcept {
  if (!transport_) return;
  std::size_t n = 0;
  const auto add = [&](std::size_t k, std::size_t (DriveChannel::*encode)(can::CanFrame*)) {
    const std::size_t first = n;
    n += (channels_[k].get()->*encode)(&tx_[n]);
    for (std::size_t f = first; f < n; ++f) tx_[f].interface = transport_interface(k);
  };
  for (std::size_t k = 0; k < channels_.size(); ++k) add(k, &DriveChannel::encode_shutdown);
  for (std::size_t i = 0; i < plan_.interfaces.size(); ++i) {
    if (!plan_.interfaces[i].has_cia402) continue;
    tx_[n] = canopen::encode_sync();
    tx_[n++].interface = static_cast<std::uint8_t>(transport_index_[i]);
  }
  // The same by SDO, in case the PDOs are not running (drive not operational, mapping failed).
  for (std::size_t k = 0; k < channels_.size(); ++k) {
    add(k, &DriveChannel::encode_shutdown_fallback);
  }
  const can::SendResult r = transport_->send(std::span<const can::CanFrame>(tx_.data(), n));
  frames_sent_.fetch_add(r.sent, std::memory_order_relaxed);
  if (r.sent != n) send_errors_.fetch_add(n - r.sent, std::memory_order_relaxed);
}

bool SocketCanBus::request_fault_reset() noexcept {
  if (!started_) return false;
  const std::int64_t until = clock_() + to_ns(plan_.options.enable_timeout_s);
  bool any = false;
  for (auto& c : channels_) any = c->request_fault_reset(until) || any;
  return any;
}

bool SocketCanBus::request_power(bool on) noexcept {
  if (!started_) return false;
  for (const auto& c : channels_) {
    if (!c->can_leave_power()) return false;
  }
  const std::int64_t until = clock_() + to_ns(plan_.options.enable_timeout_s);
  for (auto& c : channels_) c->request_power(on, until);
  return true;
}

void SocketCanBus::stop() noexcept {
  if (!started_) return;
  started_ = false;
  // A transfer under way ends here (no more write() to drive it), as a timeout. Only the
  // thread that drives the bus leaves kSdoRunning, so a plain store publishes it.
  if (sdo_.state.load(std::memory_order_acquire) == kSdoRunning) {
    sdo_.timed_out = true;
    sdo_.state.store(kSdoFinished, std::memory_order_release);
  }
  shutdown_drives();
}

std::size_t SocketCanBus::service_tick(std::int64_t now, can::CanFrame* out) noexcept {
  int state = sdo_.state.load(std::memory_order_acquire);
  if (state == kSdoPending) {
    if (!sdo_.state.compare_exchange_strong(state, kSdoRunning, std::memory_order_acq_rel)) {
      return 0;  // withdrawn by cancel_sdo() just now
    }
    if (!channels_[sdo_.joint]->begin_service(&sdo_.transfer)) {
      sdo_.timed_out = false;
      sdo_.state.store(kSdoFinished, std::memory_order_release);
      return 0;
    }
    sdo_deadline_ns_ = 0;
    state = kSdoRunning;
  }
  if (state != kSdoRunning) return 0;
  const bool expired = sdo_deadline_ns_ != 0 && now >= sdo_deadline_ns_;
  DriveChannel::ServiceEnd end = DriveChannel::ServiceEnd::kRunning;
  const std::size_t n = channels_[sdo_.joint]->service_frames(expired, out, end);
  for (std::size_t f = 0; f < n; ++f) out[f].interface = transport_interface(sdo_.joint);
  if (end == DriveChannel::ServiceEnd::kRunning) {
    if (n > 0) sdo_deadline_ns_ = now + sdo_.timeout_ns;  // a request went out: await its answer
    return n;
  }
  sdo_.timed_out = end == DriveChannel::ServiceEnd::kTimedOut;
  sdo_.state.store(kSdoFinished, std::memory_order_release);
  return n;
}

bool SocketCanBus::submit_sdo(std::size_t joint, const canopen::SdoClientTransfer& transfer,
                              double answer_timeout_s) noexcept {
  if (joint >= channels_.size() || plan_.joints[joint].options.protocol != DriveProtocol::kCia402 ||
      !(answer_timeout_s > 0)) {
    return false;
  }
  const int state = sdo_.state.load(std::memory_order_acquire);
  if (state == kSdoPending || state == kSdoRunning) return false;
  sdo_.transfer = transfer;
  sdo_.joint = joint;
  sdo_.timeout_ns = to_ns(answer_timeout_s);
  sdo_.timed_out = false;
  sdo_.state.store(kSdoPending, std::memory_order_release);
  return true;
}

bool SocketCanBus::collect_sdo(canopen::SdoClientTransfer& out, bool& timed_out) noexcept {
  if (sdo_.state.load(std::memory_order_acquire) != kSdoFinished) return false;
  out = sdo_.transfer;
  timed_out = sdo_.timed_out;
  sdo_.state.store(kSdoIdle, std::memory_order_release);
  return true;
}

bool SocketCanBus::cancel_sdo() noexcept {
  int pending = kSdoPending;
  return sdo_.state.compare_exchange_strong(pending, kSdoIdle, std::memory_order_acq_rel);
}

BusCounters SocketCanBus::counters() const noexcept {
  BusCounters c;
  c.frames_sent = frames_sent_.load(std::memory_order_relaxed);
  c.frames_received = frames_received_.load(std::memory_order_relaxed);
  c.malformed_frames = malformed_.load(std::memory_order_relaxed);
  c.send_errors = send_errors_.load(std::memory_order_relaxed);
  c.bus_errors = bus_errors_.load(std::memory_order_relaxed);
  c.late_replies = late_replies_.load(std::memory_order_relaxed);
  return c;
}

std::size_t SocketCanBus::take_events(BusEvent* out, std::size_t max) noexcept {
  return events_->take(out, max);
}

std::uint64_t SocketCanBus::events_lost() const noexcept {
  return events_->lost();
}

std::vector<std::string> SocketCanBus::describe() const {
  std::vector<std::string> lines;
  for (const InterfacePlan& ifc : plan_.interfaces) lines.push_back(ifc.load.message);
  for (const std::string& l : interface_lines_) lines.push_back(l);
  for (const auto& c : channels_) lines.push_back(c->describe());
  return lines;
}

double SocketCanBus::rated_torque_Nm(std::size_t joint) const {
  if (joint >= channels_.size()) throw HalError("SocketCAN bus: joint index out of range");
  return channels_[joint]->rated_torque_Nm();
}

can::LinkState SocketCanBus::link_state(std::size_t index) const noexcept {
  if (!transport_ || index >= transport_index_.size()) return can::LinkState::kErrorActive;
  return transport_->link_state(transport_index_[index]);
}

}  // namespace ctracc::hal
