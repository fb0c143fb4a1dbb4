// CiA 402 statusword/controlword coding and the power drive state machine, driven by the
// input: statuswords decode to the state their pattern defines; a DriveStateMachine fed
// arbitrary controlwords and internal events always reports a defined statusword of its own
// state; and from wherever the input left it, the host's next_controlword() brings the drive to
// Operation enabled within a bounded number of exchanges (with the drive's internal events
// finishing as they would: fault reaction, quick stop ramp).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "ctracc/hal/protocol/cia402_drive.hpp"
#include "ctracc/hal/protocol/cia402_state.hpp"
#include "fuzz_support.hpp"

using namespace ctracc::hal::protocol::cia402;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ctracc::fuzz::ByteReader in(data, size);

  // Any statusword: defined patterns decode to their state, and that state's own statusword
  // (as a drive reports it) decodes back to it.
  const std::uint16_t status = in.u16();
  const State decoded = state_from_statusword(status);
  CTRACC_FUZZ_CHECK(std::string_view(to_string(decoded)) != "unknown");
  if (!is_defined_statusword(status)) CTRACC_FUZZ_CHECK(decoded == State::kNotReadyToSwitchOn);
  CTRACC_FUZZ_CHECK(std::string_view(to_string(command_from_controlword(in.u16()))) != "unknown");

  DriveStateMachine::Options options;
  options.quick_stop_option_code = static_cast<std::int16_t>(in.u8() % 10);
  options.voltage_present = (in.u8() & 1) != 0;
  DriveStateMachine drive(options);
  drive.power_on();
  drive.initialisation_done();

  // Up to 64 steps: a controlword, or an internal event.
  for (int step = 0; step < 64 && in.remaining() > 0; ++step) {
    const std::uint8_t op = in.u8();
    int t = DriveStateMachine::kNoTransition;
    switch (op % 8) {
      case 0:
        t = drive.raise_fault();
        break;
      case 1:
        t = drive.fault_reaction_done();
        break;
      case 2:
        t = drive.quick_stop_done();
        break;
      case 3:
        drive.set_warning((op & 0x80) != 0);
        break;
      default:
        t = drive.apply_controlword(in.u16());
        break;
    }
    CTRACC_FUZZ_CHECK(t == DriveStateMachine::kNoTransition || (t >= 1 && t <= 16));
    const std::uint16_t sw = drive.statusword();
    CTRACC_FUZZ_CHECK(is_defined_statusword(sw));
    CTRACC_FUZZ_CHECK(state_from_statusword(sw) == drive.state());
    CTRACC_FUZZ_CHECK(drive.follows_setpoints() == (drive.state() == State::kOperationEnabled));
  }

  // The host walk from here. Fault reset is allowed; a drive in Fault reaction active or Quick
  // stop active finishes that by itself. Bounded: Fault -> (drop bit 7) -> reset -> Switch on
  // disabled -> Ready -> Switched on -> Enabled is at most 7 exchanges, plus the internal ends.
  std::uint16_t previous = in.u16();
  bool reached = false;
  for (int exchange = 0; exchange < 12; ++exchange) {
    const State seen = state_from_statusword(drive.statusword());
    if (seen == State::kOperationEnabled) {
      reached = true;
      break;
    }
    if (seen == State::kFaultReactionActive) drive.fault_reaction_done();
    if (seen == State::kNotReadyToSwitchOn) drive.initialisation_done();
    const std::uint16_t cw = next_controlword(seen, previous, true);
    drive.apply_controlword(cw);
    if (drive.state() == State::kQuickStopActive) drive.quick_stop_done();
    previous = cw;
  }
  CTRACC_FUZZ_CHECK(reached);
  // Once enabled, the host's controlword keeps it there.
  drive.apply_controlword(next_controlword(State::kOperationEnabled, previous, true));
  CTRACC_FUZZ_CHECK(drive.state() == State::kOperationEnabled);
  return 0;
}
