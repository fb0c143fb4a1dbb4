#include "ctracc/hal/protocol/mit.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "frame_access.hpp"

namespace ctracc::hal::protocol::mit {

namespace {

constexpr std::uint8_t special_byte(Special s) noexcept {
  switch (s) {
    case Special::kEnterMotorMode:
      return 0xFC;
    case Special::kExitMotorMode:
      return 0xFD;
    case Special::kSetZero:
      return 0xFE;
    case Special::kNone:
      break;
  }
  return 0x00;
}

Special special_of(const can::CanFrame& f) noexcept {
  for (unsigned i = 0; i < 7; ++i) {
    if (f.data[i] != 0xFF) return Special::kNone;
  }
  switch (f.data[7]) {
    case 0xFC:
      return Special::kEnterMotorMode;
    case 0xFD:
      return Special::kExitMotorMode;
    case 0xFE:
      return Special::kSetZero;
    default:
      return Special::kNone;
  }
}

double clamp(double x, double lo, double hi) noexcept {
  if (std::isnan(x)) return lo;
  return x < lo ? lo : (x > hi ? hi : x);
}

}  // namespace

void validate(const Ranges& r) {
  const auto check = [](double lo, double hi, const char* name) {
    if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) {
      throw std::invalid_argument(std::string("MIT range ") + name +
                                  ": need finite min < max, got [" + std::to_string(lo) + ", " +
                                  std::to_string(hi) + "]");
    }
    // uint_to_float computes u (max - min) / (2^bits - 1) + min with u up to 65535 (the 16-bit
    // position): that product must stay finite, or codes decode to inf or NaN (0 · inf) although
    // both ends are finite, e.g. [-1.7e308, 1.7e308].
    if (!std::isfinite((hi - lo) * 65535.0)) {
      char text[160];
      std::snprintf(text, sizeof text,
                    ": [%g, %g] is too wide (max - min times 65535 is beyond a double)", lo, hi);
      throw std::invalid_argument(std::string("MIT range ") + name + text);
    }
  };
  check(r.p_min_rad, r.p_max_rad, "position (p_min_rad, p_max_rad)");
  check(r.v_min_rad_s, r.v_max_rad_s, "velocity (v_min_rad_s, v_max_rad_s)");
  check(r.kp_min, r.kp_max, "kp (kp_min, kp_max)");
  check(r.kd_min, r.kd_max, "kd (kd_min, kd_max)");
  check(r.t_min_Nm, r.t_max_Nm, "torque (t_min_Nm, t_max_Nm)");
}

std::uint32_t float_to_uint(double x, double min, double max, unsigned bits) noexcept {
  const double full = static_cast<double>((1u << bits) - 1u);
  const double u = (clamp(x, min, max) - min) * full / (max - min);
  // Truncation as the firmware's float_to_uint; the guard keeps rounding error inside the range.
  const double t = std::floor(u);
  return static_cast<std::uint32_t>(t < 0.0 ? 0.0 : (t > full ? full : t));
}

double uint_to_float(std::uint32_t u, double min, double max, unsigned bits) noexcept {
  const double full = static_cast<double>((1u << bits) - 1u);
  return static_cast<double>(u) * (max - min) / full + min;
}

can::CanFrame encode_special(std::uint32_t motor_id, Special special) noexcept {
  can::CanFrame f = detail::frame(motor_id, 8);
  for (unsigned i = 0; i < 7; ++i) f.data[i] = 0xFF;
  f.data[7] = special_byte(special);
  return f;
}

can::CanFrame encode_command(std::uint32_t motor_id, const Command& c, const Ranges& r) noexcept {
  const std::uint32_t p = float_to_uint(c.position_rad, r.p_min_rad, r.p_max_rad, 16);
  const std::uint32_t v = float_to_uint(c.velocity_rad_s, r.v_min_rad_s, r.v_max_rad_s, 12);
  const std::uint32_t kp = float_to_uint(c.kp, r.kp_min, r.kp_max, 12);
  const std::uint32_t kd = float_to_uint(c.kd, r.kd_min, r.kd_max, 12);
  std::uint32_t t = float_to_uint(c.torque_Nm, r.t_min_Nm, r.t_max_Nm, 12);
  if (p == 0xFFFF && v == 0xFFF && kp == 0xFFF && kd == 0xFFF && t >= 0xFFC && t <= 0xFFE) {
    t = 0xFFB;  // would read as enter/exit motor mode or set zero
  }
  can::CanFrame f = detail::frame(motor_id, 8);
  f.data[0] = static_cast<std::uint8_t>(p >> 8);
  f.data[1] = static_cast<std::uint8_t>(p & 0xFF);
  f.data[2] = static_cast<std::uint8_t>(v >> 4);
  f.data[3] = static_cast<std::uint8_t>(((v & 0xF) << 4) | (kp >> 8));
  f.data[4] = static_cast<std::uint8_t>(kp & 0xFF);
  f.data[5] = static_cast<std::uint8_t>(kd >> 4);
  f.data[6] = static_cast<std::uint8_t>(((kd & 0xF) << 4) | (t >> 8));
  f.data[7] = static_cast<std::uint8_t>(t & 0xFF);
  return f;
}

DecodeStatus decode_reply(const can::CanFrame& frame, std::uint32_t master_id, const Ranges& r,
                          Reply& out) noexcept {
  if (const DecodeStatus s = detail::check_classic_standard(frame); s != DecodeStatus::kOk) {
    return s;
  }
  if (frame.id != master_id) return DecodeStatus::kWrongId;
  if (frame.len < 6 || frame.len > 8) return DecodeStatus::kWrongLength;
  const auto& d = frame.data;
  const std::uint32_t p = (std::uint32_t{d[1]} << 8) | d[2];
  const std::uint32_t v = (std::uint32_t{d[3]} << 4) | (d[4] >> 4);
  const std::uint32_t i = ((std::uint32_t{d[4]} & 0xF) << 8) | d[5];
  out.motor_id = d[0];
  out.position_code = static_cast<std::uint16_t>(p);
  out.position_rad = uint_to_float(p, r.p_min_rad, r.p_max_rad, 16);
  out.velocity_rad_s = uint_to_float(v, r.v_min_rad_s, r.v_max_rad_s, 12);
  out.torque_Nm = uint_to_float(i, r.t_min_Nm, r.t_max_Nm, 12);
  return DecodeStatus::kOk;
}

DecodeStatus decode_command(const can::CanFrame& frame, const Ranges& r, Command& out,
                            Special& special) noexcept {
  if (const DecodeStatus s = detail::check_classic_standard(frame); s != DecodeStatus::kOk) {
    return s;
  }
  if (frame.len != 8) return DecodeStatus::kWrongLength;
  special = special_of(frame);
  if (special != Special::kNone) return DecodeStatus::kOk;
  const auto& d = frame.data;
  const std::uint32_t p = (std::uint32_t{d[0]} << 8) | d[1];
  const std::uint32_t v = (std::uint32_t{d[2]} << 4) | (d[3] >> 4);
  const std::uint32_t kp = ((std::uint32_t{d[3]} & 0xF) << 8) | d[4];
  const std::uint32_t kd = (std::uint32_t{d[5]} << 4) | (d[6] >> 4);
  const std::uint32_t t = ((std::uint32_t{d[6]} & 0xF) << 8) | d[7];
  out.position_rad = uint_to_float(p, r.p_min_rad, r.p_max_rad, 16);
  out.velocity_rad_s = uint_to_float(v, r.v_min_rad_s, r.v_max_rad_s, 12);
  out.kp = uint_to_float(kp, r.kp_min, r.kp_max, 12);
  out.kd = uint_to_float(kd, r.kd_min, r.kd_max, 12);
  out.torque_Nm = uint_to_float(t, r.t_min_Nm, r.t_max_Nm, 12);
  return DecodeStatus::kOk;
}

can::CanFrame encode_reply(std::uint32_t master_id, std::uint8_t motor_id, double position_rad,
                           double velocity_rad_s, double torque_Nm, const Ranges& r) noexcept {
  // Position: the firmware's (int) conversion of a multi-turn angle keeps only the low 16 bits.
  double u = std::isfinite(position_rad)
                 ? std::floor((position_rad - r.p_min_rad) * 65535.0 / (r.p_max_rad - r.p_min_rad))
                 : 0.0;
  u = std::fmod(u, 65536.0);
  if (u < 0) u += 65536.0;
  const auto p = static_cast<std::uint32_t>(u) & 0xFFFF;
  const std::uint32_t v = float_to_uint(velocity_rad_s, r.v_min_rad_s, r.v_max_rad_s, 12);
  const std::uint32_t i = float_to_uint(torque_Nm, r.t_min_Nm, r.t_max_Nm, 12);
  can::CanFrame f = detail::frame(master_id, 6);
  f.data[0] = motor_id;
  f.data[1] = static_cast<std::uint8_t>(p >> 8);
  f.data[2] = static_cast<std::uint8_t>(p & 0xFF);
  f.data[3] = static_cast<std::uint8_t>(v >> 4);
  f.data[4] = static_cast<std::uint8_t>(((v & 0xF) << 4) | (i >> 8));
  f.data[5] = static_cast<std::uint8_t>(i & 0xFF);
  return f;
}

double PositionUnwrapper::update(std::uint16_t position_code, const Ranges& r) noexcept {
  if (!initialised_) {
    code_ = position_code;
    initialised_ = true;
  } else {
    // Shortest signed step modulo 2^16.
    code_ += static_cast<std::int16_t>(static_cast<std::uint16_t>(position_code - last_));
  }
  last_ = position_code;
  return static_cast<double>(code_) * (r.p_max_rad - r.p_min_rad) / 65535.0 + r.p_min_rad;
}

}  // namespace ctracc::hal::protocol::mit
