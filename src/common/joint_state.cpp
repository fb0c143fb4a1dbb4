#include "ctracc/common/joint_state.hpp"

namespace ctracc::common {

const char* to_string(BusStatus status) noexcept {
  switch (status) {
    case BusStatus::kOk:
      return "ok";
    case BusStatus::kPartialFeedback:
      return "partial-feedback";
    case BusStatus::kDriveFault:
      return "drive-fault";
    case BusStatus::kBusError:
      return "bus-error";
    case BusStatus::kNotStarted:
      return "not-started";
  }
  return "unknown";
}

}  // namespace ctracc::common
