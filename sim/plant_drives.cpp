#include "ctracc/sim/plant_drives.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "ctracc/hal/protocol/cia402_state.hpp"
#include "ctracc/hal/protocol/cob_id.hpp"
#include "ctracc/hal/protocol/joint_units.hpp"
#include "ctracc/hal/protocol/nmt.hpp"
#include "ctracc/hal/protocol/sync.hpp"

namespace ctracc::sim {

namespace canopen = hal::protocol::canopen;
namespace cia402 = hal::protocol::cia402;

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

std::int32_t saturate_int32(double v) noexcept {
  if (!std::isfinite(v)) return 0;
  const double r = std::round(v);
  if (r >= 2147483647.0) return std::numeric_limits<std::int32_t>::max();
  if (r <= -2147483648.0) return std::numeric_limits<std::int32_t>::min();
  return static_cast<std::int32_t>(r);
}

}  // namespace

// One joint: its drive emulator and the sink that routes the drive's output through the fault
// injection of the owner.
struct PlantDrives::Joint final : DriveFrameSink {
  PlantDrives* owner = nullptr;
  std::size_t index = 0;
  std::uint8_t iface = 0;
  hal::SocketCanJointOptions config;  // the host's options of this joint, as it has them
  hal::protocol::JointScaling scaling;
  double counts_per_rad = 0.0, velocity_units_per_rad_s = 0.0;
  std::unique_ptr<Cia402DriveEmulator> cia;
  std::unique_ptr<MitActuatorEmulator> mit;
  // Holding brake (CiA 402 joints, settings.brakes).
  std::int64_t power_off_since_ns = 0;  // 0: the power stage is on
  bool brake_closed = false;
  bool ever_powered = false;  // in operation at least once since power-on
  double brake_q = 0.0;       // where the brake holds the joint, rad

  void emit(const hal::can::CanFrame& frame, Kind kind) noexcept override {
    owner->queue(*this, frame, kind);
  }
  void event(DriveEvent e, std::uint32_t value) noexcept override {
    owner->record(static_cast<int>(index), PlantEvent::kDrive, e, value);
  }
  std::string where() const {
    return fmt::format("{} ({} {} on {})", config.name, cia ? "node" : "MIT motor", config.node_id,
                       config.interface);
  }
};

PlantDrives::PlantDrives(Plant plant, Options options)
    : plant_(std::move(plant)), options_(std::move(options)), rng_(options_.settings.faults.seed) {
  const std::size_t n = options_.joints.size();
  if (n != plant_.dof()) {
    throw EmulatorError(
        fmt::format("plant drives: {} drives for a plant of {} joints", n, plant_.dof()));
  }
  if (!(options_.max_step_s > 0.0) || !(options_.idle_step_s > 0.0) ||
      !(options_.max_gap_s > 0.0)) {
    throw EmulatorError("plant drives: max_step_s, idle_step_s and max_gap_s must be > 0");
  }
  const InjectedFaults& f = options_.settings.faults;
  if (!(f.drop_fraction >= 0.0 && f.drop_fraction <= 1.0))
    throw EmulatorError("plant drives: drop_fraction must be in [0, 1]");
  if (!(f.delay_s >= 0.0)) throw EmulatorError("plant drives: delay_s must be >= 0");
  for (int joint : {f.silent_joint, f.fault_joint, f.mute_heartbeat_joint, f.mode_stuck_joint,
                    f.sdo_abort_joint, f.device_type_joint}) {
    if (joint >= static_cast<int>(n))
      throw EmulatorError(
          fmt::format("plant drives: fault injection names joint {} of {}", joint + 1, n));
  }
  for (int joint :
       {f.mute_heartbeat_joint, f.mode_stuck_joint, f.sdo_abort_joint, f.device_type_joint}) {
    if (joint >= 0 &&
        options_.joints[static_cast<std::size_t>(joint)].protocol != hal::DriveProtocol::kCia402)
      throw EmulatorError(fmt::format(
          "plant drives: fault injection for CiA 402 drives names joint {}, an MIT joint",
          joint + 1));
  }
  if (f.sdo_abort_joint >= 0 && (f.sdo_abort_index == 0 || f.sdo_abort_code == 0))
    throw EmulatorError("plant drives: the SDO abort injection needs an index and an abort code");
  if (!(f.mute_heartbeat_after_s >= 0.0) || !(f.mute_heartbeat_for_s > 0.0))
    throw EmulatorError("plant drives: mute_heartbeat_after_s must be >= 0 and _for_s > 0");
  const std::vector<double>& rated = options_.settings.rated_torque_Nm;
  if (!rated.empty() && rated.size() != n) {
    throw EmulatorError(
        fmt::format("plant drives: {} rated torques for {} joints", rated.size(), n));
  }

  for (std::size_t k = 0; k < n; ++k) {
    auto j = std::make_unique<Joint>();
    j->owner = this;
    j->index = k;
    j->config = options_.joints[k];
    if (j->config.name.empty()) j->config.name = "joint" + std::to_string(k + 1);
    const auto it =
        std::find(options_.interfaces.begin(), options_.interfaces.end(), j->config.interface);
    if (it == options_.interfaces.end()) {
      throw EmulatorError(fmt::format("plant drives: joint '{}': interface '{}' is not open",
                                      j->config.name, j->config.interface));
    }
    j->iface = static_cast<std::uint8_t>(it - options_.interfaces.begin());
    try {
      hal::protocol::validate(j->config.units);
    } catch (const std::invalid_argument& e) {
      throw EmulatorError(
          fmt::format("plant drives: joint '{}': units: {}", j->config.name, e.what()));
    }
    const hal::protocol::JointUnits& u = j->config.units;
    const double vcpr =
        u.velocity_counts_per_rev != 0.0 ? u.velocity_counts_per_rev : u.counts_per_rev;
    // Inverse of the host's JointScaling (hal/protocol/joint_units.hpp).
    j->counts_per_rad = u.direction * u.counts_per_rev * u.gear_ratio / kTwoPi;
    j->velocity_units_per_rad_s = u.direction * vcpr * u.gear_ratio / kTwoPi;
    if (j->config.protocol == hal::DriveProtocol::kCia402) {
      const double rated_Nm = u.rated_torque_Nm > 0.0 ? u.rated_torque_Nm
                              : rated.empty()         ? 1.0
                                                      : rated[k];
      if (!(rated_Nm > 0.0) || rated_Nm > 4294967.295)
        throw EmulatorError(
            fmt::format("plant drives: joint '{}': rated torque {} N m", j->config.name, rated_Nm));
      Cia402DriveEmulator::Options d;
      d.node_id = j->config.node_id;
      d.interface = j->iface;
      d.stored_pdos = j->config.cia402.pdo;
      d.rated_torque_mNm = static_cast<std::uint32_t>(std::llround(rated_Nm * 1000.0));
      const int joint = static_cast<int>(k);
      d.defects.mode_stuck = f.mode_stuck_joint == joint;
      if (f.sdo_abort_joint == joint) {
        d.defects.sdo_abort_index = f.sdo_abort_index;
        d.defects.sdo_abort_code = f.sdo_abort_code;
      }
      if (f.device_type_joint == joint) d.device_type = f.device_type;
      j->scaling = hal::protocol::JointScaling(u, d.rated_torque_mNm / 1000.0);
      j->cia = std::make_unique<Cia402DriveEmulator>(d);
    } else {
      MitActuatorEmulator::Options m;
      m.motor_id = j->config.node_id;
      m.master_id = j->config.mit.master_id;
      m.interface = j->iface;
      m.ranges = j->config.mit.ranges;
      m.timeout_s = options_.settings.mit_timeout_s;
      j->scaling = hal::protocol::JointScaling(u, 0.0);
      j->mit = std::make_unique<MitActuatorEmulator>(m);
    }
    for (const auto& other : joints_) {
      if (other->iface == j->iface && other->config.node_id == j->config.node_id &&
          (other->cia != nullptr) == (j->cia != nullptr)) {
        throw EmulatorError(fmt::format("plant drives: joints '{}' and '{}' have the same {} {}",
                                        other->config.name, j->config.name,
                                        j->cia ? "node-ID" : "motor ID", j->config.node_id));
      }
    }
    joints_.push_back(std::move(j));
  }
  const auto size = static_cast<Eigen::Index>(n);
  tau_ = Eigen::VectorXd::Zero(size);
  q_meas_ = Eigen::VectorXd::Zero(size);
  dq_meas_ = Eigen::VectorXd::Zero(size);
  q_hold_ = Eigen::VectorXd::Zero(size);
  dq_hold_ = Eigen::VectorXd::Zero(size);
  queue_.reserve(options_.queue_capacity);
  events_.resize(std::max<std::size_t>(options_.event_capacity, 1));
}

PlantDrives::~PlantDrives() = default;

const Cia402DriveEmulator* PlantDrives::cia402(std::size_t joint) const noexcept {
  return joint < joints_.size() ? joints_[joint]->cia.get() : nullptr;
}

const MitActuatorEmulator* PlantDrives::mit(std::size_t joint) const noexcept {
  return joint < joints_.size() ? joints_[joint]->mit.get() : nullptr;
}

std::int32_t PlantDrives::position_counts(std::size_t joint, double q_rad) const noexcept {
  const Joint& j = *joints_[joint];
  return saturate_int32((q_rad - j.config.units.offset_rad) * j.counts_per_rad);
}

std::int32_t PlantDrives::velocity_units(std::size_t joint, double dq_rad_s) const noexcept {
  return saturate_int32(dq_rad_s * joints_[joint]->velocity_units_per_rad_s);
}

double PlantDrives::actuator_position_rad(std::size_t joint, double q_rad) const noexcept {
  const Joint& j = *joints_[joint];
  return j.config.units.direction * j.config.units.gear_ratio * (q_rad - j.config.units.offset_rad);
}

void PlantDrives::power_on(std::int64_t now_ns) noexcept {
  now_ns_ = now_ns;
  plant_ns_ = now_ns;
  const InjectedFaults& f = options_.settings.faults;
  if (!silence_on_ && f.silent_joint >= 0 && f.silent_from_power_on) {
    silence_on_ = true;
    record(f.silent_joint, PlantEvent::kSilenceBegins, DriveEvent::kBootUp, 0);
  }
  for (auto& j : joints_) {
    if (j->cia) j->cia->power_on(now_ns, *j);
  }
  update_brakes(now_ns);  // unpowered at power-on: the brakes are closed from the start
}

void PlantDrives::integrate_to(std::int64_t now_ns) noexcept {
  if (plant_ns_ == 0) plant_ns_ = now_ns;
  if (now_ns <= plant_ns_) return;
  double dt = static_cast<double>(now_ns - plant_ns_) * 1e-9;
  plant_ns_ = now_ns;
  if (dt > options_.max_gap_s) {
    dt = options_.max_gap_s;
    ++counters_.gaps_clipped;
  }
  const auto pieces = static_cast<long>(std::ceil(dt / options_.max_step_s - 1e-9));
  const double h = dt / static_cast<double>(std::max(1L, pieces));
  for (long k = 0; k < std::max(1L, pieces); ++k) {
    if (!plant_.step(tau_, h)) {
      ++counters_.integration_failures;
      record(-1, PlantEvent::kIntegrationFailed, DriveEvent::kBootUp, 0);
      return;
    }
    hold_braked_joints();
  }
  ++counters_.integrations;
  update_brakes(now_ns);  // from here on, per the drives' power state now
}

void PlantDrives::update_brakes(std::int64_t now_ns) noexcept {
  if (!options_.settings.brakes) return;
  for (auto& jp : joints_) {
    Joint& j = *jp;
    if (!j.cia) continue;
    const cia402::State s = j.cia->power_state();
    const bool powered =
        s == cia402::State::kOperationEnabled || s == cia402::State::kQuickStopActive;
    if (powered) {
      j.power_off_since_ns = 0;
      j.ever_powered = true;
      if (j.brake_closed) {
        j.brake_closed = false;
        record(static_cast<int>(j.index), PlantEvent::kBrakeOpened, DriveEvent::kBootUp, 0);
      }
      continue;
    }
    if (j.power_off_since_ns == 0) j.power_off_since_ns = now_ns;
    // A drive that has not been in operation since power-on has its brake closed from the
    // start (an unpowered brake is closed); later ones close brake_delay_s after leaving.
    const double delay_s = j.ever_powered ? options_.settings.brake_delay_s : 0.0;
    if (!j.brake_closed && static_cast<double>(now_ns - j.power_off_since_ns) * 1e-9 >= delay_s) {
      j.brake_closed = true;
      j.brake_q = plant_.q()[static_cast<Eigen::Index>(j.index)];
      tau_[static_cast<Eigen::Index>(j.index)] = 0.0;  // the power stage off behind the brake
      record(static_cast<int>(j.index), PlantEvent::kBrakeClosed, DriveEvent::kBootUp,
             static_cast<std::uint32_t>(static_cast<std::int32_t>(std::lround(j.brake_q * 1e6))));
      hold_braked_joints();
    }
  }
}

void PlantDrives::hold_braked_joints() noexcept {
  if (!options_.settings.brakes) return;
  bool any = false;
  for (const auto& jp : joints_) any = any || jp->brake_closed;
  if (!any) return;
  // A closed brake is a rigid lock: the joint keeps its position and has no velocity; the
  // other joints move on from the same instant.
  q_hold_ = plant_.q();
  dq_hold_ = plant_.dq();
  for (const auto& jp : joints_) {
    if (!jp->brake_closed) continue;
    const auto k = static_cast<Eigen::Index>(jp->index);
    q_hold_[k] = jp->brake_q;
    dq_hold_[k] = 0.0;
  }
  plant_.reset(q_hold_, dq_hold_, plant_.time());
}

void PlantDrives::refresh_torque(Joint& j) noexcept {
  const auto k = static_cast<Eigen::Index>(j.index);
  if (j.cia && options_.settings.brakes && !j.brake_closed &&
      j.cia->power_state() == cia402::State::kSwitchedOn &&
      j.cia->disable_operation_option_code() == 1) {
    // "Disable operation" with 605Ch = 1 ("slow down with slow down ramp; disable of the drive
    // function", CiA 402-2) and a holding brake: the emulated motor has no speed loop of its
    // own, so its slow-down is to keep the last torque (the host has brought the arm to rest)
    // while the brake closes (brake_delay_s); only then is the power stage off
    // (update_brakes), and the arm does not drop in between. With 605Ch = 0 ("disable drive
    // function") or a manufacturer's code the power stage is off at once, below: the joint is
    // free until its brake has closed.
    return;
  }
  tau_[k] = j.cia ? j.scaling.torque_Nm(j.cia->applied_torque_per_mille())
                  : j.scaling.mit_torque_Nm(j.mit->torque_Nm());
}

double PlantDrives::schedule_time_s(std::int64_t now_ns) const noexcept {
  return t0_ns_ == 0 ? -1.0 : static_cast<double>(now_ns - t0_ns_) * 1e-9;
}

void PlantDrives::start_cyclic(std::int64_t now_ns) noexcept {
  if (t0_ns_ != 0) return;
  t0_ns_ = now_ns;
  record(-1, PlantEvent::kCyclicStart, DriveEvent::kBootUp, 0);
  run_schedule(now_ns);
}

void PlantDrives::run_schedule(std::int64_t now_ns) noexcept {
  if (t0_ns_ == 0) return;
  const double t = schedule_time_s(now_ns);
  const InjectedFaults& f = options_.settings.faults;
  if (!drop_on_ && f.drop_fraction > 0.0 && t >= f.drop_after_s) {
    drop_on_ = true;
    record(-1, PlantEvent::kDropBegins, DriveEvent::kBootUp,
           static_cast<std::uint32_t>(std::lround(f.drop_fraction * 1000.0)));
  }
  if (!delay_on_ && f.delay_s > 0.0 && t >= f.delay_after_s) {
    delay_on_ = true;
    record(-1, PlantEvent::kDelayBegins, DriveEvent::kBootUp,
           static_cast<std::uint32_t>(std::lround(f.delay_s * 1e6)));
  }
  if (f.mute_heartbeat_joint >= 0) {
    const bool mute =
        t >= f.mute_heartbeat_after_s && t - f.mute_heartbeat_after_s < f.mute_heartbeat_for_s;
    if (mute != mute_on_) {
      mute_on_ = mute;
      joints_[static_cast<std::size_t>(f.mute_heartbeat_joint)]->cia->set_heartbeat_muted(mute);
      record(f.mute_heartbeat_joint, mute ? PlantEvent::kMuteBegins : PlantEvent::kMuteEnds,
             DriveEvent::kBootUp, 0);
    }
  }
  if (!silence_on_ && f.silent_joint >= 0 && t >= f.silent_after_s) {
    silence_on_ = true;
    record(f.silent_joint, PlantEvent::kSilenceBegins, DriveEvent::kBootUp, 0);
  }
  if (!fault_done_ && f.fault_joint >= 0 && t >= f.fault_after_s) {
    fault_done_ = true;
    raise_fault(static_cast<std::size_t>(f.fault_joint), f.fault_code, now_ns);
  }
  if (!stop_on_ && t >= f.stop_after_s) {
    stop_on_ = true;
    record(-1, PlantEvent::kStopBegins, DriveEvent::kBootUp, 0);
  }
}

void PlantDrives::raise_fault(std::size_t joint, std::uint16_t error_code,
                              std::int64_t now_ns) noexcept {
  if (joint >= joints_.size()) return;
  now_ns_ = now_ns;
  Joint& j = *joints_[joint];
  integrate_to(now_ns);  // the old torque acted until now
  record(static_cast<int>(joint), PlantEvent::kFaultInjected, DriveEvent::kBootUp, error_code);
  if (j.cia) {
    j.cia->raise_fault(error_code, 0x01, j);  // error register bit 0: generic error
  } else {
    j.mit->fault(j);
  }
  refresh_torque(j);
}

bool PlantDrives::power_cycle(std::size_t joint, std::int64_t now_ns) noexcept {
  if (joint >= joints_.size() || !joints_[joint]->cia) return false;
  now_ns_ = now_ns;
  Joint& j = *joints_[joint];
  integrate_to(now_ns);
  j.cia->power_on(now_ns, j);
  refresh_torque(j);  // a drive that has just booted applies no torque
  update_brakes(now_ns);
  return true;
}

void PlantDrives::on_frame(const hal::can::CanFrame& f, std::int64_t now_ns) noexcept {
  now_ns_ = now_ns;
  ++counters_.frames_in;
  run_schedule(now_ns);
  if (f.is_error() || f.is_extended() || f.is_remote() || f.is_fd()) return;
  if (f.id == canopen::kSyncId) {
    std::uint8_t counter = 0;
    if (canopen::decode_sync(f, counter) == hal::protocol::DecodeStatus::kOk)
      handle_sync(f.interface, now_ns);
    return;
  }
  for (auto& jp : joints_) {
    Joint& j = *jp;
    if (j.iface != f.interface) continue;
    if (j.cia) {
      // A set-point that takes effect at once (SDO 6071h, controlword by SDO, event-driven
      // RPDO): the old torque acted until now.
      const std::int16_t before = j.cia->applied_torque_per_mille();
      j.cia->on_frame(f, now_ns, j);
      if (j.cia->applied_torque_per_mille() != before) {
        integrate_to(now_ns);
        refresh_torque(j);
      }
    } else if (j.mit->addressed(f)) {
      integrate_to(now_ns);
      plant_.measure(q_meas_, dq_meas_);
      const auto k = static_cast<Eigen::Index>(j.index);
      const double direction_gear = j.config.units.direction * j.config.units.gear_ratio;
      const std::uint64_t commands = j.mit->counters().commands;
      j.mit->on_frame(f, now_ns, actuator_position_rad(j.index, q_meas_[k]),
                      direction_gear * dq_meas_[k], j);
      refresh_torque(j);
      if (j.mit->counters().commands != commands && j.mit->motor_mode()) start_cyclic(now_ns);
    }
  }
}

void PlantDrives::handle_sync(std::uint8_t interface, std::int64_t now_ns) noexcept {
  ++counters_.syncs;
  integrate_to(now_ns);  // the torques of the last period acted until this SYNC
  bool operational = false;
  for (auto& jp : joints_) {
    Joint& j = *jp;
    if (j.iface != interface || !j.cia) continue;
    if (j.cia->sync_apply(now_ns, j)) operational = true;
    refresh_torque(j);  // the new set-points act from this SYNC on
  }
  if (!operational) return;
  start_cyclic(now_ns);
  // The drives sample their actual values at the SYNC (CiA 402 cyclic synchronous modes).
  plant_.measure(q_meas_, dq_meas_);
  for (auto& jp : joints_) {
    Joint& j = *jp;
    if (j.iface != interface || !j.cia) continue;
    const auto k = static_cast<Eigen::Index>(j.index);
    j.cia->set_actual(position_counts(j.index, q_meas_[k]), velocity_units(j.index, dq_meas_[k]),
                      j.scaling.torque_per_mille(tau_[k]));
    j.cia->sync_transmit(j);
  }
}

void PlantDrives::poll(std::int64_t now_ns) noexcept {
  now_ns_ = now_ns;
  run_schedule(now_ns);
  if (plant_ns_ != 0 && static_cast<double>(now_ns - plant_ns_) * 1e-9 >= options_.idle_step_s) {
    integrate_to(now_ns);
  }
  for (auto& jp : joints_) {
    Joint& j = *jp;
    if (j.cia) {
      const std::int16_t before = j.cia->applied_torque_per_mille();
      j.cia->poll(now_ns, j);  // a heartbeat-consumer fault switches the power stage off
      if (j.cia->applied_torque_per_mille() != before) {
        integrate_to(now_ns);
        refresh_torque(j);
      }
    } else {
      const double before = j.mit->torque_Nm();
      j.mit->poll(now_ns, j);
      if (j.mit->torque_Nm() != before) {
        integrate_to(now_ns);
        refresh_torque(j);
      }
    }
  }
}

void PlantDrives::queue(const Joint& j, const hal::can::CanFrame& frame,
                        DriveFrameSink::Kind kind) noexcept {
  const InjectedFaults& f = options_.settings.faults;
  if (stop_on_ || (silence_on_ && static_cast<int>(j.index) == f.silent_joint)) {
    ++counters_.frames_suppressed;
    return;
  }
  std::int64_t due = now_ns_;
  if (kind == DriveFrameSink::Kind::kReply) {
    if (drop_on_) {
      const double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;  // uniform [0, 1)
      if (u < f.drop_fraction) {
        ++counters_.replies_dropped;
        return;
      }
    }
    if (delay_on_) {
      due += static_cast<std::int64_t>(std::llround(f.delay_s * 1e9));
      ++counters_.replies_delayed;
    }
  }
  if (queue_.size() >= options_.queue_capacity) {
    ++counters_.queue_overflows;
    return;
  }
  queue_.push_back({due, frame});
}

std::size_t PlantDrives::take_due(std::int64_t now_ns, std::span<hal::can::CanFrame> out) noexcept {
  std::size_t n = 0, keep = 0;
  for (std::size_t i = 0; i < queue_.size(); ++i) {
    if (queue_[i].due_ns <= now_ns && n < out.size()) {
      out[n++] = queue_[i].frame;
    } else {
      queue_[keep++] = queue_[i];
    }
  }
  queue_.resize(keep);  // shrinking keeps the capacity: no allocation
  counters_.frames_out += n;
  return n;
}

std::int64_t PlantDrives::next_due_ns() const noexcept {
  std::int64_t next = std::numeric_limits<std::int64_t>::max();
  for (const Pending& p : queue_) next = std::min(next, p.due_ns);
  return next;
}

void PlantDrives::record(int joint, PlantEvent kind, DriveEvent drive_event,
                         std::uint32_t value) noexcept {
  const std::size_t cap = events_.size();
  if (events_count_ == cap) {
    ++counters_.events_lost;
    return;
  }
  events_[(events_head_ + events_count_) % cap] = Event{now_ns_, joint, kind, drive_event, value};
  ++events_count_;
}

std::size_t PlantDrives::take_events(std::span<Event> out) noexcept {
  std::size_t n = 0;
  while (events_count_ > 0 && n < out.size()) {
    out[n++] = events_[events_head_];
    events_head_ = (events_head_ + 1) % events_.size();
    --events_count_;
  }
  return n;
}

std::string PlantDrives::describe(const Event& e) const {
  const std::string who = e.joint >= 0 && static_cast<std::size_t>(e.joint) < joints_.size()
                              ? joints_[static_cast<std::size_t>(e.joint)]->where()
                              : std::string("all drives");
  const InjectedFaults& f = options_.settings.faults;
  switch (e.kind) {
    case PlantEvent::kCyclicStart:
      return "cyclic exchange started (time 0 of the fault schedule)";
    case PlantEvent::kDropBegins:
      return fmt::format("injected: dropping {:g} % of the replies", f.drop_fraction * 100.0);
    case PlantEvent::kDelayBegins:
      return fmt::format("injected: replies delayed by {:g} ms", f.delay_s * 1e3);
    case PlantEvent::kSilenceBegins:
      return fmt::format("injected: {} falls silent", who);
    case PlantEvent::kFaultInjected:
      if (e.joint >= 0 && joints_[static_cast<std::size_t>(e.joint)]->mit)
        return fmt::format("injected: {} faults (MIT: motor mode off, no more replies)", who);
      return fmt::format("injected: {} faults with error code {:04X}h", who, e.value);
    case PlantEvent::kStopBegins:
      return "injected: every drive stops transmitting";
    case PlantEvent::kIntegrationFailed:
      return "the plant's dynamics failed (singular or non-finite); its state is kept";
    case PlantEvent::kBrakeClosed:
      return fmt::format("{}: brake closed at q = {:.4f} rad", who,
                         static_cast<std::int32_t>(e.value) * 1e-6);
    case PlantEvent::kBrakeOpened:
      return fmt::format("{}: brake opened", who);
    case PlantEvent::kMuteBegins:
      return fmt::format("injected: {} produces no heartbeat", who);
    case PlantEvent::kMuteEnds:
      return fmt::format("injected: {} produces its heartbeat again", who);
    case PlantEvent::kDrive:
      break;
  }
  switch (e.drive_event) {
    case DriveEvent::kNmtState:
      return fmt::format("{}: NMT {}", who,
                         canopen::to_string(static_cast<canopen::NmtState>(e.value)));
    case DriveEvent::kPowerState:
      return fmt::format("{}: {}", who, cia402::to_string(static_cast<cia402::State>(e.value)));
    case DriveEvent::kFault:
      if (e.joint >= 0 && joints_[static_cast<std::size_t>(e.joint)]->mit)
        return fmt::format("{}: fault: motor mode off, no more replies (MIT has no fault message)",
                           who);
      return fmt::format("{}: fault, error code {:04X}h", who, e.value);
    case DriveEvent::kHostHeartbeatLost:
      return fmt::format("{}: heartbeat of the host (node {}) lost: EMCY 8130h", who, e.value);
    case DriveEvent::kMotorMode:
      return fmt::format("{}: motor mode {}", who, e.value != 0 ? "on" : "off");
    case DriveEvent::kMalformed:
      return fmt::format("{}: malformed frame {:03X}h ignored", who, e.value);
    default:
      return fmt::format("{}: {}", who, to_string(e.drive_event));
  }
}

}  // namespace ctracc::sim
