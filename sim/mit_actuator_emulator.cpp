#include "ctracc/sim/mit_actuator_emulator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "ctracc/sim/drive_emulator_options.hpp"

namespace ctracc::sim {

namespace mit = hal::protocol::mit;

MitActuatorEmulator::MitActuatorEmulator(Options options) : options_(options) {
  const std::string at = "emulated MIT actuator " + std::to_string(options_.motor_id);
  if (options_.motor_id == 0) throw EmulatorError(at + ": motor CAN-ID must be 1..255");
  if (options_.master_id > hal::can::kStandardIdMask || options_.master_id == options_.motor_id)
    throw EmulatorError(at + ": master_id must be an 11-bit CAN-ID other than the motor's");
  try {
    mit::validate(options_.ranges);
  } catch (const std::invalid_argument& e) {
    throw EmulatorError(at + ": " + e.what());
  }
  if (!(options_.timeout_s >= 0.0)) throw EmulatorError(at + ": timeout_s must be >= 0");
}

void MitActuatorEmulator::on_frame(const hal::can::CanFrame& f, std::int64_t now_ns,
                                   double position_rad, double velocity_rad_s,
                                   DriveFrameSink& out) noexcept {
  mit::Command c;
  mit::Special special = mit::Special::kNone;
  if (mit::decode_command(f, options_.ranges, c, special) != hal::protocol::DecodeStatus::kOk) {
    ++counters_.malformed;
    out.event(DriveEvent::kMalformed, f.id);
    return;
  }
  switch (special) {
    case mit::Special::kEnterMotorMode:
      ++counters_.specials;
      if (!faulted_) {
        if (!motor_mode_) out.event(DriveEvent::kMotorMode, 1);
        motor_mode_ = true;
        last_command_ns_ = now_ns;
      }
      break;
    case mit::Special::kExitMotorMode:
      ++counters_.specials;
      if (motor_mode_) out.event(DriveEvent::kMotorMode, 0);
      motor_mode_ = false;
      torque_Nm_ = 0.0;
      break;
    case mit::Special::kSetZero:
      ++counters_.specials;
      zero_rad_ = position_rad;
      out.event(DriveEvent::kSetZero, 0);
      break;
    case mit::Special::kNone: {
      ++counters_.commands;
      last_command_ns_ = now_ns;
      if (!motor_mode_) {
        torque_Nm_ = 0.0;
        break;
      }
      const double p = position_rad - zero_rad_;
      const double t =
          c.torque_Nm + c.kp * (c.position_rad - p) + c.kd * (c.velocity_rad_s - velocity_rad_s);
      torque_Nm_ = std::clamp(t, options_.ranges.t_min_Nm, options_.ranges.t_max_Nm);
      break;
    }
  }
  if (faulted_) return;
  reported_position_rad_ = position_rad - zero_rad_;
  reported_velocity_rad_s_ = velocity_rad_s;
  hal::can::CanFrame reply =
      mit::encode_reply(options_.master_id, options_.motor_id, position_rad - zero_rad_,
                        velocity_rad_s, torque_Nm_, options_.ranges);
  reply.interface = options_.interface;
  out.emit(reply, DriveFrameSink::Kind::kReply);
  ++counters_.replies;
}

void MitActuatorEmulator::poll(std::int64_t now_ns, DriveFrameSink& out) noexcept {
  if (!motor_mode_ || !(options_.timeout_s > 0.0) || torque_Nm_ == 0.0) return;
  if (static_cast<double>(now_ns - last_command_ns_) * 1e-9 > options_.timeout_s) {
    torque_Nm_ = 0.0;
    ++counters_.timeouts;
    out.event(DriveEvent::kCommandTimeout, 0);
  }
}

void MitActuatorEmulator::fault(DriveFrameSink& out) noexcept {
  faulted_ = true;
  if (motor_mode_) out.event(DriveEvent::kMotorMode, 0);
  motor_mode_ = false;
  torque_Nm_ = 0.0;
  out.event(DriveEvent::kFault, 0);
}

}  // namespace ctracc::sim
