// The MIT actuator protocol: replies (host side) and commands (drive side) decoded from
// arbitrary frames under ranges that are either the firmware defaults or taken from the input
// (kept only when mit::validate() accepts them, as the config module and SocketCanBus do).
// Properties: every decoded value is finite and inside its range; a command the host encodes
// never reads as a special frame; the position unwrapper's code is congruent to the last reply's
// code modulo 2^16.
#include "ctracc/hal/protocol/mit.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "fuzz_support.hpp"

using namespace ctracc::hal;
using namespace ctracc::hal::protocol;

namespace {

// Inside [lo, hi] up to the rounding of uint_to_float (a few ulps of the range).
bool inside(double x, double lo, double hi) {
  const double slack = 1e-12 * (std::fabs(lo) + std::fabs(hi));
  return std::isfinite(x) && x >= lo - slack && x <= hi + slack;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ctracc::fuzz::ByteReader in(data, size);
  mit::Ranges r;
  if ((in.u8() & 1) != 0) {
    r.p_min_rad = in.f64();
    r.p_max_rad = in.f64();
    r.v_min_rad_s = in.f64();
    r.v_max_rad_s = in.f64();
    r.kp_min = in.f64();
    r.kp_max = in.f64();
    r.kd_min = in.f64();
    r.kd_max = in.f64();
    r.t_min_Nm = in.f64();
    r.t_max_Nm = in.f64();
    try {
      mit::validate(r);
    } catch (const std::invalid_argument&) {
      return 0;
    }
  }
  const std::uint32_t master_id = in.u16() & can::kStandardIdMask;
  const can::CanFrame frame = ctracc::fuzz::read_frame(in);

  mit::Reply reply;
  const DecodeStatus s = mit::decode_reply(frame, master_id, r, reply);
  CTRACC_FUZZ_CHECK(static_cast<unsigned>(s) <= static_cast<unsigned>(DecodeStatus::kBadValue));
  if (s == DecodeStatus::kOk) {
    CTRACC_FUZZ_CHECK(can::is_well_formed(frame) && frame.id == master_id);
    CTRACC_FUZZ_CHECK(frame.len >= 6 && frame.len <= 8);
    CTRACC_FUZZ_CHECK(reply.motor_id == frame.data[0]);
    CTRACC_FUZZ_CHECK(inside(reply.position_rad, r.p_min_rad, r.p_max_rad));
    CTRACC_FUZZ_CHECK(inside(reply.velocity_rad_s, r.v_min_rad_s, r.v_max_rad_s));
    CTRACC_FUZZ_CHECK(inside(reply.torque_Nm, r.t_min_Nm, r.t_max_Nm));
    mit::PositionUnwrapper unwrap;
    const std::uint16_t start = static_cast<std::uint16_t>(in.u16());
    unwrap.update(start, r);
    const double q = unwrap.update(reply.position_code, r);
    CTRACC_FUZZ_CHECK(std::isfinite(q));
    CTRACC_FUZZ_CHECK(static_cast<std::uint16_t>(unwrap.unwrapped_code() & 0xFFFF) ==
                      reply.position_code);
  }

  mit::Command command;
  mit::Special special = mit::Special::kNone;
  const DecodeStatus c = mit::decode_command(frame, r, command, special);
  CTRACC_FUZZ_CHECK(static_cast<unsigned>(c) <= static_cast<unsigned>(DecodeStatus::kBadValue));
  if (c == DecodeStatus::kOk) {
    CTRACC_FUZZ_CHECK(can::is_well_formed(frame) && frame.len == 8);
    if (special != mit::Special::kNone) {
      CTRACC_FUZZ_CHECK(ctracc::fuzz::same_frame(mit::encode_special(frame.id, special), frame));
    } else {
      CTRACC_FUZZ_CHECK(inside(command.position_rad, r.p_min_rad, r.p_max_rad));
      CTRACC_FUZZ_CHECK(inside(command.velocity_rad_s, r.v_min_rad_s, r.v_max_rad_s));
      CTRACC_FUZZ_CHECK(inside(command.kp, r.kp_min, r.kp_max));
      CTRACC_FUZZ_CHECK(inside(command.kd, r.kd_min, r.kd_max));
      CTRACC_FUZZ_CHECK(inside(command.torque_Nm, r.t_min_Nm, r.t_max_Nm));
    }
  }

  // Host side: any command (values from the input, NaN and infinities included) encodes to a
  // frame that the drive never takes for enter/exit motor mode or set zero.
  mit::Command host;
  host.position_rad = in.f64();
  host.velocity_rad_s = in.f64();
  host.kp = in.f64();
  host.kd = in.f64();
  host.torque_Nm = in.f64();
  const can::CanFrame out = mit::encode_command(frame.id & can::kStandardIdMask, host, r);
  mit::Command back;
  mit::Special sp = mit::Special::kEnterMotorMode;
  CTRACC_FUZZ_CHECK(mit::decode_command(out, r, back, sp) == DecodeStatus::kOk);
  CTRACC_FUZZ_CHECK(sp == mit::Special::kNone);
  return 0;
}
